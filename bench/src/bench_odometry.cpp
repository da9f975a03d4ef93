// Odometry benchmark driver: the simulator core (ROS-free) drives a route with
// noise on and feeds the three odometries online -- raw wheel odometry
// (/wheel_odom), the nav-LiDAR 2D odometry (/nav_scan) and the gimbal-LiDAR
// 3D odometry (/velodyne_points; gimbal held at an angle, or sweeping with
// every point moved into gimbal_base with the encoder angle at its firing
// time) -- and scores each against the ground truth:
//   - relative pose error per 10 m as evo's RPE does (evo_rpe --delta 10
//     --delta_unit m --all_pairs: every pose i paired with the pose j whose
//     travelled distance along the truth is closest to 10 m further, within
//     the relative tolerance 0.1; error E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j)):
//     translation in % of 10 m (mean, median, max) and rotation in deg/10 m;
//   - the same over 1 s intervals (what the calibration uses): mm and deg,
//     with the roll/pitch part of the rotation error for the 3D odometry;
//   - runtime per scan / sweep (ms, one thread).
// Scenarios: `route` (the world's scripted route, default iamet_2f) and
// `turns` (the calibration bay, left and right arcs at 0.25 rad/s: the
// per-interval accuracy while turning). Last line: one JSON object.
#include "robobim/common/pose_buffer.h"
#include "robobim/odometry/gimbal_lidar_odometry.h"
#include "robobim/odometry/nav_lidar_odometry.h"
#include "robobim/sim/route_follower.h"
#include "robobim/sim/simulator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using namespace robobim;

namespace {

void usage() {
  std::cout << "Usage: bench_odometry [--scenario route|turns] [--world FILE] [--true-mounts FILE|\"\"] [--seed N] [--no-noise]\n"
               "                      [--gimbal hold|sweep] [--angle DEG] [--speed M_S] [--duration S]\n"
               "                      [--no-velodyne] [--threads N]\n"
               "  gimbal-LiDAR odometry options: [--voxel M] [--map-voxel M] [--keyframes N] [--iterations N] [--no-deskew]\n"
               "                                 [--kf-distance M] [--kf-angle RAD] [--huber M] [--min-corr M] [--max-range M]\n";
}

double deg(double r) { return r * 180.0 / M_PI; }

struct Track {
  std::string name;
  std::vector<double> t;                 // true time of each pose
  std::vector<Eigen::Isometry3d> est;    // estimate (sensor in its odom frame)
  std::vector<double> ms;                // runtime per input
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();  // sensor in base_link (truth)
  // When set: the sensor in base_link at a true time (the gimbal LiDAR at
  // the gimbal's true angle: a held gimbal still moves a little).
  std::function<bool(double, Eigen::Isometry3d*)> mount_at;
  int failed = 0;
  std::string first_failure;
};

struct Stats {
  int n = 0;
  double mean = 0, median = 0, max = 0, rmse = 0;
};

Stats stats(std::vector<double> v) {
  Stats s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  double sum = 0, s2 = 0;
  for (double x : v) sum += x, s2 += x * x;
  s.mean = sum / v.size();
  s.rmse = std::sqrt(s2 / v.size());
  std::sort(v.begin(), v.end());
  s.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  s.max = v.back();
  return s;
}

struct Score {
  Stats rpe_pct, rpe_deg;                  // per 10 m
  Stats step_mm, step_deg, step_rp_deg;    // per 1 s
  Stats runtime_ms;
  double path = 0;
  int poses = 0;
  double worst_1s_at = 0;  // [s after the first pose] start of the worst 1 s interval
};

// Roll/pitch part of a small rotation error: the tilt of its z axis.
double tiltDeg(const Eigen::Matrix3d& R) {
  return deg(std::acos(std::min(1.0, std::max(-1.0, R(2, 2)))));
}

Score score(const Track& tr, const PoseBuffer& truth_buf, double delta, double interval) {
  Score sc;
  std::vector<Eigen::Isometry3d> truth, est;
  std::vector<double> t;
  for (size_t k = 0; k < tr.t.size(); ++k) {
    Eigen::Isometry3d b;
    if (truth_buf.lookup(tr.t[k], &b) != InterpStatus::Ok) continue;
    Eigen::Isometry3d m = tr.mount;
    if (tr.mount_at && !tr.mount_at(tr.t[k], &m)) continue;
    truth.push_back(b * m);
    est.push_back(tr.est[k]);
    t.push_back(tr.t[k]);
  }
  sc.poses = static_cast<int>(truth.size());
  sc.runtime_ms = stats(tr.ms);
  if (truth.size() < 2) return sc;
  std::vector<double> dist(truth.size(), 0.0);
  for (size_t i = 1; i < truth.size(); ++i)
    dist[i] = dist[i - 1] + (truth[i].translation() - truth[i - 1].translation()).norm();
  sc.path = dist.back();
  auto err = [&](size_t i, size_t j) {
    return (truth[i].inverse() * truth[j]).inverse() * (est[i].inverse() * est[j]);
  };
  std::vector<double> pct, rdeg, mm, sdeg, rp;
  const double tol = 0.1 * delta;  // evo's default relative delta tolerance
  size_t j = 0;
  for (size_t i = 0; i + 1 < truth.size(); ++i) {
    j = std::max(j, i + 1);
    while (j + 1 < truth.size() && dist[j + 1] - dist[i] <= delta) ++j;
    size_t best = j;
    if (j + 1 < truth.size() && std::abs(dist[j + 1] - dist[i] - delta) < std::abs(dist[j] - dist[i] - delta))
      best = j + 1;
    if (std::abs(dist[best] - dist[i] - delta) > tol) continue;
    const Eigen::Isometry3d E = err(i, best);
    pct.push_back(100.0 * E.translation().norm() / delta);
    rdeg.push_back(deg(Eigen::AngleAxisd(E.linear()).angle()));
  }
  size_t k = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    k = std::max(k, i);
    while (k < truth.size() && t[k] - t[i] < interval - 1e-6) ++k;
    if (k >= truth.size()) break;
    const Eigen::Isometry3d E = err(i, k);
    if (mm.empty() || 1e3 * E.translation().norm() > *std::max_element(mm.begin(), mm.end()))
      sc.worst_1s_at = t[i] - t.front();
    mm.push_back(1e3 * E.translation().norm());
    sdeg.push_back(deg(Eigen::AngleAxisd(E.linear()).angle()));
    rp.push_back(tiltDeg(E.linear()));
  }
  sc.rpe_pct = stats(pct);
  sc.rpe_deg = stats(rdeg);
  sc.step_mm = stats(mm);
  sc.step_deg = stats(sdeg);
  sc.step_rp_deg = stats(rp);
  return sc;
}

Eigen::Isometry3d planar(double x, double y, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, 0);
  return T;
}

std::string num(double v, int prec = 4) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s.precision(prec);
  s << v;
  return s.str();
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario = "route", world, gimbal = "hold", true_mounts = "default";
  uint64_t seed = 1;
  bool noise = true, velodyne = true;
  double angle_deg = 0, speed = 0.6, duration = 0;
  int threads = 2;
  odometry::GimbalOdometryOptions go;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "bench_odometry: " << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--scenario") scenario = next();
    else if (a == "--world") world = next();
    else if (a == "--true-mounts") true_mounts = next();
    else if (a == "--seed") seed = std::stoull(next());
    else if (a == "--no-noise") noise = false;
    else if (a == "--gimbal") gimbal = next();
    else if (a == "--angle") angle_deg = std::stod(next());
    else if (a == "--speed") speed = std::stod(next());
    else if (a == "--duration") duration = std::stod(next());
    else if (a == "--no-velodyne") velodyne = false;
    else if (a == "--threads") threads = std::stoi(next());
    // Gimbal-LiDAR odometry options (the defaults are the library's).
    else if (a == "--voxel") go.voxel = std::stod(next());
    else if (a == "--map-voxel") go.map_voxel = std::stod(next());
    else if (a == "--keyframes") go.submap_keyframes = std::stoi(next());
    else if (a == "--iterations") go.max_iterations = std::stoi(next());
    else if (a == "--no-deskew") go.deskew = false;
    else if (a == "--kf-distance") go.keyframe_distance = std::stod(next());
    else if (a == "--kf-angle") go.keyframe_angle = std::stod(next());
    else if (a == "--huber") go.huber = std::stod(next());
    else if (a == "--min-corr") go.min_correspondence = std::stod(next());
    else if (a == "--max-range") go.max_range = std::stod(next());
    else if (a == "--deskew-bin") go.deskew_time_bin = std::stod(next());
    else if (a == "--converged") {
      go.converged_translation = std::stod(next());
      go.converged_rotation = 0.1 * go.converged_translation;
    }
    else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else {
      std::cerr << "bench_odometry: unknown argument " << a << "\n";
      usage();
      return 2;
    }
  }
  if (scenario != "route" && scenario != "turns") {
    std::cerr << "bench_odometry: --scenario must be route or turns\n";
    return 2;
  }
  if (gimbal != "hold" && gimbal != "sweep") {
    std::cerr << "bench_odometry: --gimbal must be hold or sweep\n";
    return 2;
  }
  const std::string root = ROBOBIM_SOURCE_DIR;
  if (world.empty())
    world = root + (scenario == "route" ? "/config/worlds/iamet_2f.yaml" : "/config/worlds/calibration_bay.yaml");
  if (duration <= 0) duration = scenario == "route" ? 120.0 : 24.0;

  sim::SimConfig c;
  c.world = world;
  // Raw wheel odometry is uncalibrated: by default the example true mounts
  // (wheel radii +0.6 % / -0.5 %, track +1.5 %, sensor mounts a few cm and
  // degrees off the URDF, stream time offsets); "" = the nominal robot.
  c.true_mounts = true_mounts == "default" ? root + "/config/calibration/true_mounts_example.yaml" : true_mounts;
  c.setDefaults(root);
  c.seed = seed;
  c.noise = noise;
  c.velodyne = velodyne;
  c.imu = false;
  c.threads = threads;
  c.gimbal_initial_command = true;
  if (gimbal == "hold") {
    c.gimbal_initial.mode = sim::GimbalCommandData::ANGLE;
    c.gimbal_initial.angle = angle_deg * M_PI / 180;
  } else {
    c.gimbal_initial.mode = sim::GimbalCommandData::SWEEP;
    c.gimbal_initial.sweep_min = -0.6;
    c.gimbal_initial.sweep_max = 0.6;
    c.gimbal_initial.sweep_rate = 0.4;
  }
  c.gimbal_overrides.push_back({"command_timeout", 0.0});
  sim::Simulator sim(c);

  const RobotModel& nominal = sim.nominalModel();
  const RobotModel& truth_model = sim.trueModel();
  const GimbalParams& gp = nominal.gimbal();
  // Sensor in the gimbal's parent (fixed on the robot) as a function of the
  // joint angle, from the nominal URDF: parent_T_joint(0) * R(axis, a) * child_T_sensor.
  const Eigen::Isometry3d child_T_sensor =
      nominal.linkPose(gp.child_link, 0.0).inverse() * nominal.linkPose("velodyne", 0.0);
  auto sensorInMount = [&](double a) {
    Eigen::Isometry3d R = Eigen::Isometry3d::Identity();
    R.linear() = Eigen::AngleAxisd(a, gp.axis).toRotationMatrix();
    return gp.origin * R * child_T_sensor;
  };

  PoseBuffer truth(0.05, 1 << 20);
  Track wheel, nav, lidar;
  wheel.name = "wheel";
  nav.name = "nav_lidar";
  lidar.name = "gimbal_lidar";
  wheel.mount = Eigen::Isometry3d::Identity();
  nav.mount = truth_model.linkPose("nav_laser");
  lidar.mount = gimbal == "hold" ? truth_model.linkPose("velodyne", angle_deg * M_PI / 180)
                                 : truth_model.linkPose(gp.parent_link);
  odometry::NavLidarOdometry nav_odo;
  odometry::GimbalLidarOdometry lidar_odo(go);
  ScalarBuffer joint(0.05, 1 << 20), true_angle(0.05, 1 << 20);
  double angle_lo = 1e9, angle_hi = -1e9;
  if (gimbal == "hold")
    lidar.mount_at = [&](double t, Eigen::Isometry3d* m) {
      double a = 0;
      if (true_angle.lookup(t, &a) != InterpStatus::Ok) return false;
      *m = truth_model.linkPose("velodyne", a);
      return true;
    };

  sim::Pose2D truth_pose;
  bool have_truth = false;
  sim::SimOutputs o;
  // Runtime per scan / sweep: CPU time of this thread (the simulator's
  // ray-casting pool is idle meanwhile); a loaded machine's wall clock is 2x noisy.
  struct clock {
    static double now() {
      timespec ts;
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
      return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    }
  };
  auto cpu_ms = [](double t0) { return 1e3 * (clock::now() - t0); };
  o.ground_truth = [&](const sim::GroundTruthSample& s) {
    truth_pose = s.pose;
    have_truth = true;
    truth.add(s.time, s.pose.isometry());
  };
  o.wheel_odom = [&](const sim::WheelOdomSample& s) {
    wheel.t.push_back(s.true_time);
    wheel.est.push_back(planar(s.pose.x, s.pose.y, s.pose.yaw));
  };
  o.joint_state = [&](const sim::GimbalSample& s) {
    joint.add(s.stamp, s.state.measured_angle);
    true_angle.add(s.true_time, s.state.angle);
    if (s.true_time > sim.config().start_time + 1.0)
      angle_lo = std::min(angle_lo, s.state.angle), angle_hi = std::max(angle_hi, s.state.angle);
  };
  o.nav_scan = [&](const sim::NavScan& s) {
    const auto t0 = clock::now();
    const odometry::NavOdometryResult r = nav_odo.process(s);
    nav.ms.push_back(cpu_ms(t0));
    if (!r.ok && nav.failed++ == 0) nav.first_failure = num(s.stamp) + " s: " + r.message;
    nav.t.push_back(s.true_time);
    nav.est.push_back(planar(r.pose.x(), r.pose.y(), r.pose.z()));
  };
  std::vector<Eigen::Vector4f> pts;
  double prof_deskew = 0, prof_register = 0, prof_submap = 0, prof_iter = 0;
  int prof_n = 0, prof_kf = 0;
  o.velodyne = [&](const sim::VelodyneCloud& cl) {
    const auto t0 = clock::now();
    pts.clear();
    pts.reserve(cl.points.size());
    if (gimbal == "hold") {
      for (const auto& p : cl.points) pts.emplace_back(p.x, p.y, p.z, p.time);
    } else {
      // Every point into the gimbal's parent frame with the encoder angle at
      // its firing time (the joint states lag the sweep's end by < 1 sample).
      odometry::gimbalSweepToMountFrame(cl.points.size(), [&](size_t i) {
        const auto& p = cl.points[i];
        return Eigen::Vector4f(p.x, p.y, p.z, p.time);
      }, cl.stamp, [&](double t, double* a) { return joint.lookup(t, a, 0.02) == InterpStatus::Ok; },
      sensorInMount, &pts);
    }
    const odometry::GimbalOdometryResult r = lidar_odo.process(cl.stamp, pts);
    prof_deskew += r.ms_deskew;
    prof_register += r.ms_register;
    prof_submap += r.ms_submap;
    prof_iter += r.total_iterations;
    prof_kf += r.keyframe ? 1 : 0;
    ++prof_n;
    lidar.ms.push_back(cpu_ms(t0));
    if (!r.ok && lidar.failed++ == 0) lidar.first_failure = num(cl.stamp) + " s: " + r.message;
    lidar.t.push_back(cl.true_time);
    lidar.est.push_back(r.pose);
  };
  sim.setOutputs(o);

  std::vector<Eigen::Vector2d> route;
  if (scenario == "route") {
    route = sim.world().route;
    if (route.empty()) {
      std::cerr << "bench_odometry: world " << world << " has no route\n";
      return 2;
    }
  }
  sim::RouteFollowerParams rp;
  rp.speed = speed;
  std::unique_ptr<sim::RouteFollower> follower;
  if (!route.empty()) follower = std::make_unique<sim::RouteFollower>(route, rp);

  const auto wall0 = std::chrono::steady_clock::now();
  const double t0 = sim.time();
  bool done = false;
  while (sim.time() < t0 + duration && !done) {
    const double t = sim.time() - t0;
    double v = 0, w = 0;
    if (follower) {
      if (have_truth) {
        const sim::RouteCommand cmd = follower->update(truth_pose);
        v = cmd.v;
        w = cmd.omega;
        done = cmd.done;
      }
    } else {
      // Left and right arcs at up to 0.25 rad/s, speed 0.3..0.6 m/s.
      v = 0.45 + 0.15 * std::sin(t * 0.9);
      w = 0.25 * std::sin(t * 2 * M_PI / 12.0);
    }
    sim.commandVelocity(v, w);
    sim.runUntil(sim.time() + 0.02);
  }
  // Let the last scans and sweeps arrive with the robot stopped.
  sim.commandVelocity(0, 0);
  sim.runUntil(sim.time() + 0.3);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  const double delta = 10.0, interval = 1.0;
  std::map<std::string, Score> sc;
  std::vector<Track*> tracks = {&wheel, &nav};
  if (velodyne) tracks.push_back(&lidar);
  for (Track* tr : tracks) sc[tr->name] = score(*tr, truth, delta, interval);

  std::printf("true mounts: %s\n", c.true_mounts.empty() ? "nominal (URDF)" : c.true_mounts.c_str());
  std::printf("odometry on the simulator: scenario %s, world %s, noise %s, gimbal %s%s, %.1f m driven in %.1f s sim (%.0f s wall)\n",
              scenario.c_str(), sim.world().name.c_str(), noise ? "on" : "off", gimbal.c_str(),
              gimbal == "hold" ? (" at " + num(angle_deg) + " deg").c_str() : " (+-34 deg, 0.4 rad/s, encoder angles)",
              sim.distanceDriven(), sim.time() - t0, wall);
  if (sim.distanceDriven() < 20.0)
    std::printf("note: the drive is %.1f m (< 20 m): RPE pairs at 10 m use evo's --all_pairs mode "
                "(overlapping pairs); the default non-overlapping mode would give %d pair(s)\n",
                sim.distanceDriven(), static_cast<int>(sim.distanceDriven() / 10.0) - 1);
  if (gimbal == "hold")
    std::printf("held gimbal: true angle within [%.4f, %.4f] deg after the first second\n", deg(angle_lo),
                deg(angle_hi));
  std::printf("%-13s %6s %8s %8s %8s %9s | %8s %8s %9s | %7s %7s %6s\n", "odometry", "pairs", "RPE %",
              "median", "max", "deg/10m", "1s mm", "1s deg", "1s rp deg", "ms", "max ms", "fail");
  for (Track* tr : tracks) {
    const Score& s = sc[tr->name];
    std::printf("%-13s %6d %8.3f %8.3f %8.3f %9.4f | %8.2f %8.4f %9.4f | %7.2f %7.2f %6d\n", tr->name.c_str(),
                s.rpe_pct.n, s.rpe_pct.mean, s.rpe_pct.median, s.rpe_pct.max, s.rpe_deg.mean, s.step_mm.mean,
                s.step_deg.mean, s.step_rp_deg.mean, s.runtime_ms.median, s.runtime_ms.max, tr->failed);
    std::printf("  %s: worst 1 s interval %.1f mm from t = %.1f s\n", tr->name.c_str(), s.step_mm.max, s.worst_1s_at);
    if (tr->failed) std::printf("  %s first failure: %s\n", tr->name.c_str(), tr->first_failure.c_str());
  }
  if (velodyne && prof_n > 0)
    std::printf("gimbal-LiDAR odometry per sweep (mean): deskew+downsampling %.2f ms, registration %.2f ms "
                "(%.1f iterations over both passes), submap rebuild %.2f ms (keyframe on %.0f %% of sweeps)\n",
                prof_deskew / prof_n, prof_register / prof_n, prof_iter / prof_n, prof_submap / prof_n,
                100.0 * prof_kf / prof_n);
  std::printf("(RPE: mean over pairs 10 m apart; 1 s: mean error of the relative motion over 1 s; "
              "ms: median CPU time per scan / sweep, one thread)\n");

  std::ostringstream j;
  j << "{\"scenario\": \"" << scenario << "\", \"world\": \"" << sim.world().name << "\", \"noise\": "
    << (noise ? "true" : "false") << ", \"gimbal\": \"" << gimbal << "\", \"distance_m\": "
    << num(sim.distanceDriven()) << ", \"sim_time_s\": " << num(sim.time() - t0) << ", \"wall_s\": " << num(wall);
  for (Track* tr : tracks) {
    const Score& s = sc[tr->name];
    const std::string p = tr->name;
    j << ", \"" << p << "_rpe_pct\": " << num(s.rpe_pct.mean) << ", \"" << p << "_rpe_pct_median\": "
      << num(s.rpe_pct.median) << ", \"" << p << "_rpe_pct_max\": " << num(s.rpe_pct.max) << ", \"" << p
      << "_rpe_deg\": " << num(s.rpe_deg.mean) << ", \"" << p << "_rpe_deg_median\": " << num(s.rpe_deg.median)
      << ", \"" << p << "_rpe_deg_max\": " << num(s.rpe_deg.max) << ", \"" << p << "_rpe_pairs\": " << s.rpe_pct.n
      << ", \"" << p << "_1s_mm\": " << num(s.step_mm.mean) << ", \"" << p << "_1s_mm_max\": "
      << num(s.step_mm.max) << ", \"" << p << "_1s_deg\": " << num(s.step_deg.mean) << ", \"" << p
      << "_1s_deg_max\": " << num(s.step_deg.max) << ", \"" << p << "_1s_rollpitch_deg\": "
      << num(s.step_rp_deg.mean) << ", \"" << p << "_1s_rollpitch_deg_max\": " << num(s.step_rp_deg.max)
      << ", \"" << p << "_failed\": " << tr->failed;
    if (tr != &wheel)
      j << ", \"" << p << "_ms\": " << num(s.runtime_ms.median) << ", \"" << p << "_ms_mean\": "
        << num(s.runtime_ms.mean) << ", \"" << p << "_ms_max\": " << num(s.runtime_ms.max);
  }
  if (velodyne && prof_n > 0)
    j << ", \"gimbal_lidar_ms_deskew\": " << num(prof_deskew / prof_n) << ", \"gimbal_lidar_ms_register\": "
      << num(prof_register / prof_n) << ", \"gimbal_lidar_ms_submap\": " << num(prof_submap / prof_n)
      << ", \"gimbal_lidar_iterations\": " << num(prof_iter / prof_n);
  j << "}";
  std::cout << j.str() << std::endl;
  return 0;
}
