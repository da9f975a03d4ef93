// Benchmark of the simulator (run by bench/sim): ray-casting throughput on a
// world's VLP-32C rays with the simulator's flat BVH (one thread, and all
// threads), Bullet's btCollisionWorld::rayTest and Bullet's
// btBvhTriangleMeshShape::performRaycast, on the same rays; writes the mesh,
// the rays and the hits for the Open3D peer; then the real-time factor of
// the full sensor suite (VLP-32C + RPLiDAR S2 + IMU + wheel odometry +
// gimbal) driving the world's route. Last line: one JSON object.
#include "robobim/common/robot_model.h"
#include "robobim/sim/firmware_gimbal_axis.h"
#include "robobim/sim/gimbal_axis.h"
#include "robobim/sim/ray_caster.h"
#include "robobim/sim/route_follower.h"
#include "robobim/sim/sensor_config.h"
#include "robobim/sim/simulator.h"
#include "robobim/sim/world.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

using namespace robobim;
using namespace robobim::sim;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Best of `repeats` wall times of fn().
template <class F>
double best(int repeats, F fn) {
  double t = 1e300;
  for (int i = 0; i < repeats; ++i) {
    const double a = now();
    fn();
    t = std::min(t, now() - a);
  }
  return t;
}

// VLP-32C revolutions (600 rpm, the config's timing table and angles) from
// `poses` sensor poses spread along the world's route, the gimbal at angles
// of a +/-60 deg sweep: the rays the simulator casts.
std::vector<Ray> vlpRays(const World& w, const RobotModel& model, const Vlp32Config& v, int poses) {
  std::vector<Eigen::Vector2d> path = w.route;
  path.insert(path.begin(), Eigen::Vector2d(w.start.x, w.start.y));
  std::vector<double> s{0};
  for (size_t i = 1; i < path.size(); ++i) s.push_back(s.back() + (path[i] - path[i - 1]).norm());
  std::vector<Ray> rays;
  const int cycles = static_cast<int>(v.revolutionPeriod() / v.cycle);
  for (int k = 0; k < poses; ++k) {
    const double d = s.back() * (k + 0.5) / poses;
    size_t i = 1;
    while (i + 1 < s.size() && s[i] < d) ++i;
    const double a = (d - s[i - 1]) / std::max(1e-9, s[i] - s[i - 1]);
    const Eigen::Vector2d p = path[i - 1] + a * (path[i] - path[i - 1]);
    const double yaw = std::atan2(path[i].y() - path[i - 1].y(), path[i].x() - path[i - 1].x());
    const double gimbal = 1.0472 * std::sin(2 * M_PI * k / 7.0);
    Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
    base.translation() = Eigen::Vector3d(p.x(), p.y(), 0);
    base.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Isometry3d sensor = base * model.linkPose("velodyne", gimbal);
    for (int c = 0; c < cycles; ++c)
      for (int l = 0; l < v.lasers(); ++l) {
        const double t = c * v.cycle + v.firingOffset(l);
        const double az = 2 * M_PI * t / v.revolutionPeriod() + v.azimuth_offsets[l];
        const double ce = std::cos(v.vertical_angles[l]);
        const Eigen::Vector3d dl(ce * std::cos(az), -ce * std::sin(az), std::sin(v.vertical_angles[l]));
        Ray r;
        r.origin = sensor.translation().cast<float>();
        r.direction = (sensor.linear() * dl).normalized().cast<float>();
        r.t_max = static_cast<float>(v.max_range);
        rays.push_back(r);
      }
  }
  return rays;
}

template <class T>
void writeRaw(const std::string& path, const std::vector<T>& v) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
  if (!out) throw std::runtime_error("cannot write " + path);
}

// Drives the route with every sensor on for `seconds` of sim time; returns
// the real-time factor.
double suiteRealTimeFactor(const std::string& world, int threads, double seconds, const std::string& gimbal_model,
                           size_t* points, double* distance) {
  SimConfig c;
  c.world = world;
  c.setDefaults(ROBOBIM_SOURCE_DIR);
  c.threads = threads;
  c.gimbal_model = gimbal_model;
  c.gimbal_initial_command = true;
  c.gimbal_initial.mode = GimbalCommandData::SWEEP;
  c.gimbal_initial.sweep_min = -1.0472;
  c.gimbal_initial.sweep_max = 1.0472;
  c.gimbal_initial.sweep_rate = 0.5236;
  c.gimbal_initial.arm = true;
  c.gimbal_overrides.push_back({"command_timeout", 0.0});
  if (gimbal_model == "firmware") c.gimbal_overrides.push_back({"pre_aligned", 1.0});
  Simulator sim(c);
  size_t n = 0;
  SimOutputs o;
  o.velodyne = [&](const VelodyneCloud& cl) { n += cl.points.size(); };
  o.nav_scan = [](const NavScan&) {};
  o.imu = [](const ImuSample&) {};
  o.wheel_odom = [](const WheelOdomSample&) {};
  o.ground_truth = [](const GroundTruthSample&) {};
  o.joint_state = [](const GimbalSample&) {};
  sim.setOutputs(o);
  RouteFollowerParams rp;
  RouteFollower follower(sim.world().route, rp);
  const double t0 = sim.time(), w0 = now();
  while (sim.time() < t0 + seconds) {
    const RouteCommand cmd = follower.update(sim.chassis().state().pose);
    sim.commandVelocity(cmd.done ? 0.0 : cmd.v, cmd.done ? 0.0 : cmd.omega);
    sim.runUntil(sim.time() + 0.05);
  }
  const double wall = now() - w0;
  *points = n;
  *distance = sim.distanceDriven();
  return seconds / wall;
}

// CPU time of the gimbal axis alone [us per sim second], sweeping +/-60 deg
// at 30 deg/s with the simulator's 0.5 ms step; best of 3 runs of 20 sim s.
// *rms_deg: RMS of the true angle minus the profile setpoint after 5 s.
double gimbalAxisCost(const std::string& gimbal_model, int* inner_hz, double* rms_deg) {
  SimConfig c;
  c.setDefaults(ROBOBIM_SOURCE_DIR);
  const RobotModel model = RobotModel::loadDefault(ROBOBIM_SOURCE_DIR);
  GimbalCommandData sweep;
  sweep.mode = GimbalCommandData::SWEEP;
  sweep.sweep_min = -1.0472;
  sweep.sweep_max = 1.0472;
  sweep.sweep_rate = 0.5236;
  sweep.arm = true;
  const double seconds = 20, dt = 0.0005;
  double best_wall = 1e300;
  for (int r = 0; r < 3; ++r) {
    std::unique_ptr<GimbalAxis> axis;
    if (gimbal_model == "firmware") {
      FirmwareGimbalParams p = firmwareGimbalParamsFromRobot(model);
      p.command_timeout = 0;
      p.pre_aligned = true;
      axis.reset(new FirmwareGimbalAxis(p));
    } else {
      GimbalAxisParams p = gimbalAxisParamsFromRobot(model);
      p.command_timeout = 0;
      axis.reset(new GimbalAxisModel(p));
    }
    if (!axis->command(sweep, 0).empty()) throw std::runtime_error("gimbal bench: sweep refused");
    const long steps = std::lround(seconds / dt);
    double sink = 0, se = 0;
    long ne = 0;
    const long settled = std::lround(5.0 / dt);
    const double w0 = now();
    for (long k = 0; k < steps; ++k) {
      axis->step(k * dt, dt);
      const GimbalAxisState& s = axis->state();
      sink += s.angle;
      if (k >= settled) {
        se += (s.angle - s.angle_setpoint) * (s.angle - s.angle_setpoint);
        ++ne;
      }
    }
    if (rms_deg) *rms_deg = std::sqrt(se / std::max<long>(1, ne)) * 180 / M_PI;
    best_wall = std::min(best_wall, now() - w0);
    if (!std::isfinite(sink)) throw std::runtime_error("gimbal bench: non-finite angle");
    if (inner_hz) {
      auto* fw = dynamic_cast<FirmwareGimbalAxis*>(axis.get());
      *inner_hz = fw ? fw->params().inner_hz : 0;
    }
  }
  return best_wall / seconds * 1e6;
}

}  // namespace

int main(int argc, char** argv) {
  std::string world = std::string(ROBOBIM_SOURCE_DIR) + "/config/worlds/iamet_2f.yaml";
  std::string out_dir;
  int poses = 20;
  double seconds = 20;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--world" && i + 1 < argc) world = argv[++i];
    else if (a == "--out" && i + 1 < argc) out_dir = argv[++i];
    else if (a == "--poses" && i + 1 < argc) poses = std::stoi(argv[++i]);
    else if (a == "--seconds" && i + 1 < argc) seconds = std::stod(argv[++i]);
    else {
      std::cerr << "usage: bench_sim [--world W] [--out DIR] [--poses N] [--seconds S]\n";
      return 2;
    }
  }
  try {
    const World w = loadWorld(world);
    const RobotModel model = RobotModel::loadDefault(ROBOBIM_SOURCE_DIR);
    const Vlp32Config vlp = Vlp32Config::load(std::string(ROBOBIM_SOURCE_DIR) + "/config/sensors/vlp32c.yaml");
    const std::vector<Ray> rays = vlpRays(w, model, vlp, poses);
    const size_t n = rays.size();
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));

    const double t_build0 = now();
    const RayCaster caster(w.mesh);
    const double t_build = now() - t_build0;
    const BulletRayCaster bullet(w.mesh);
    std::vector<RayHit> hits(n), hits_mt(n), hits_test(n), hits_shape(n);
    const double t1 = best(3, [&] { caster.cast(rays.data(), n, hits.data()); });
    WorkerPool pool(cores);
    const double tmt = best(3, [&] { caster.cast(rays.data(), n, hits_mt.data(), pool); });
    // Bullet is slower: a fifth of the rays is plenty for its rate.
    const size_t nb = n / 5;
    const double ttest = best(2, [&] { bullet.cast(rays.data(), nb, hits_test.data(), BulletRayCaster::Mode::RayTest); });
    const double tshape =
        best(2, [&] { bullet.cast(rays.data(), nb, hits_shape.data(), BulletRayCaster::Mode::ShapeRaycast); });
    size_t agree = 0, hit_count = 0;
    for (size_t i = 0; i < nb; ++i) {
      hit_count += hits[i].hit();
      agree += (hits[i].hit() == hits_test[i].hit()) &&
               (!hits[i].hit() || std::abs(hits[i].t - hits_test[i].t) < 1e-3f);
    }

    if (!out_dir.empty()) {
      std::vector<float> v, r, t;
      std::vector<int32_t> f;
      for (const auto& p : w.mesh.vertices) v.insert(v.end(), {p.x(), p.y(), p.z()});
      for (const auto& tr : w.mesh.triangles) f.insert(f.end(), {tr[0], tr[1], tr[2]});
      for (const auto& ray : rays)
        r.insert(r.end(), {ray.origin.x(), ray.origin.y(), ray.origin.z(), ray.direction.x(), ray.direction.y(),
                           ray.direction.z()});
      for (const auto& h : hits) t.push_back(h.t);
      writeRaw(out_dir + "/vertices.f32", v);
      writeRaw(out_dir + "/triangles.i32", f);
      writeRaw(out_dir + "/rays.f32", r);
      writeRaw(out_dir + "/hits_sim.f32", t);
    }

    // The suite with the firmware gimbal axis (the default) and with the
    // simple model, alternating, best of two each: the difference is the
    // firmware's cost under the same load.
    size_t points1 = 0, points2 = 0, points_simple = 0;
    double dist1 = 0, dist2 = 0, dist_simple = 0;
    double rtf = 0, rtf_simple = 0;
    for (int r = 0; r < 2; ++r) {
      rtf = std::max(rtf, suiteRealTimeFactor(world, cores, seconds, "firmware", &points2, &dist2));
      rtf_simple = std::max(rtf_simple, suiteRealTimeFactor(world, cores, seconds, "simple", &points_simple,
                                                            &dist_simple));
    }
    const double rtf1 = suiteRealTimeFactor(world, 1, seconds, "firmware", &points1, &dist1);
    int fw_hz = 0;
    double fw_rms = 0, simple_rms = 0;
    const double fw_us = gimbalAxisCost("firmware", &fw_hz, &fw_rms);
    const double simple_us = gimbalAxisCost("simple", nullptr, &simple_rms);
    // Controller tick + plant step + the adapter, per inner tick.
    const double fw_ns_per_tick = fw_hz > 0 ? fw_us * 1e3 / fw_hz : 0.0;
    // Share of one sim second's wall time (at the suite's real-time factor).
    const double fw_share = rtf > 0 ? fw_us * 1e-6 * rtf * 100.0 : 0.0;

    const double sim1 = n / t1 / 1e6, simmt = n / tmt / 1e6;
    const double btest = nb / ttest / 1e6, bshape = nb / tshape / 1e6;
    std::printf("world %s: %zu triangles (BVH %zu nodes, depth %d, built in %.1f ms)\n", w.name.c_str(),
                w.mesh.size(), caster.nodeCount(), caster.depth(), 1e3 * t_build);
    std::printf("rays: %zu VLP-32C rays (%d revolutions at 600 rpm along the route), %.1f %% hit\n", n, poses,
                100.0 * hit_count / std::max<size_t>(1, nb));
    std::printf("%-48s %10s %8s\n", "ray caster", "Mrays/s", "threads");
    std::printf("%-48s %10.3f %8d\n", "robobim flat SAH BVH (simulator)", sim1, 1);
    std::printf("%-48s %10.3f %8d\n", "robobim flat SAH BVH (simulator)", simmt, cores);
    std::printf("%-48s %10.3f %8d\n", "Bullet btCollisionWorld::rayTest", btest, 1);
    std::printf("%-48s %10.3f %8d\n", "Bullet btBvhTriangleMeshShape::performRaycast", bshape, 1);
    std::printf("agreement BVH vs Bullet rayTest (1 mm): %.4f\n", static_cast<double>(agree) / nb);
    std::printf("full sensor suite (VLP-32C 600 rpm + RPLiDAR S2 + IMU 400 Hz + odometry + gimbal), %.0f s "
                "sim driving the route: real-time factor %.2f (%d threads), %.2f (1 thread); %.0f points/s, "
                "%.1f m driven\n",
                seconds, rtf, cores, rtf1, points2 / seconds, dist2);
    std::printf("gimbal axis: firmware (10 kHz / 1 kHz controller + plant) %.0f us per sim second "
                "(%.0f ns per inner tick, %.2f %% of the suite's wall time), simple model %.0f us per sim second; "
                "suite real-time factor with the simple model %.2f (firmware %.2f, ratio %.3f); sweep +-60 deg at "
                "30 deg/s tracking RMS %.4f deg (firmware), %.4f deg (simple)\n",
                fw_us, fw_ns_per_tick, fw_share, simple_us, rtf_simple, rtf, rtf_simple > 0 ? rtf / rtf_simple : 0.0,
                fw_rms, simple_rms);
    std::printf("{\"world\": \"%s\", \"triangles\": %zu, \"rays\": %zu, \"threads\": %d, "
                "\"sim_raycaster\": \"flat SAH BVH (robobim::sim::RayCaster)\", "
                "\"sim_mrays_per_s_per_core\": %.4f, \"sim_mrays_per_s\": %.4f, "
                "\"bullet_raytest_mrays_per_s_per_core\": %.4f, \"bullet_shape_raycast_mrays_per_s_per_core\": %.4f, "
                "\"bullet_mrays_per_s_per_core\": %.4f, \"agreement_vs_bullet\": %.5f, "
                "\"realtime_factor\": %.4f, \"realtime_factor_1_thread\": %.4f, \"velodyne_points_per_s\": %.0f, "
                "\"gimbal_model\": \"firmware\", \"realtime_factor_simple_gimbal\": %.4f, "
                "\"realtime_factor_ratio_firmware_vs_simple\": %.4f, \"gimbal_firmware_us_per_sim_s\": %.1f, "
                "\"gimbal_firmware_ns_per_inner_tick\": %.1f, \"gimbal_firmware_share_pct\": %.3f, "
                "\"gimbal_simple_us_per_sim_s\": %.1f, \"gimbal_sweep_rms_deg\": %.4f, "
                "\"gimbal_simple_sweep_rms_deg\": %.4f}\n",
                w.name.c_str(), w.mesh.size(), n, cores, sim1, simmt, btest, bshape, std::max(btest, bshape),
                static_cast<double>(agree) / nb, rtf, rtf1, points2 / seconds, rtf_simple,
                rtf_simple > 0 ? rtf / rtf_simple : 0.0, fw_us, fw_ns_per_tick, fw_share, simple_us,
                fw_rms, simple_rms);
  } catch (const std::exception& e) {
    std::cerr << "bench_sim: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
