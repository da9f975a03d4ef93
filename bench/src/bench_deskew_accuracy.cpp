// Deskew accuracy on the simulator (the scenario): iamet_2f corridor,
// 1.0 m/s with 0.5 rad/s turns (a slalom that stays in the 2.4 m corridor),
// gimbal sweeping +/-60 deg at 30 deg/s, VLP-32C at 600 RPM, range noise off.
// The simulator core is driven directly (no ROS), deterministic for a seed.
//
//  run A, truth inputs: ground-truth poses (100 Hz) and true gimbal angles
//    (250 Hz) -> deskew into `world` -> error against the true hit points.
//  run B, realistic inputs: wheel odometry (50 Hz, slip, wheel radius/track
//    errors), IMU (400 Hz, noise and bias) and the encoder's joint states
//    (250 Hz) -> deskew; compared in base_link at each sweep's first firing
//    (ground-truth pose there) so that the odometry's drift since the start
//    does not count, only what happens within a sweep. Not deskewed = every
//    point with the sensor pose at the stamp. Wall thickness = RMS distance
//    of the points of each true wall to their own fitted plane.
//
//   bench_deskew_accuracy [--seconds S] [--dump FILE] [--every N]
// --dump writes run B's sweeps for the KISS-ICP peer (bench/deskew_kiss_accuracy.py).
// Last line: one JSON object.
#include "robobim/deskew/deskewer.h"
#include "robobim/deskew/evaluation.h"
#include "robobim/deskew/motion_model.h"
#include "robobim/sim/simulator.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <string>
#include <vector>

using namespace robobim;
using namespace robobim::deskew;

namespace {

constexpr double kSpeed = 1.0, kTurn = 0.5;

// +/-0.5 rad/s turns switched on the lateral offset and heading from the
// start line (hysteresis), so the slalom stays in the 2.4 m corridor.
double turnRate(const sim::Pose2D& odom, double previous) {
  const double s = odom.y + 1.0 * std::sin(odom.yaw);
  if (s > 0.1) return -kTurn;
  if (s < -0.1) return kTurn;
  return previous;
}

struct Cloud {
  sim::VelodyneCloud c;
};

struct RunResult {
  size_t sweeps = 0, points = 0;
  PointErrorStats ours, raw, ours_no_imu, base_only, budget_odom, budget_encoder, calibrated;
  double gimbal_lag = 0, distance = 0;
  uint64_t collisions = 0;
  double wall_calibrated = 0;
  double wall_raw = 0, wall_ours = 0, wall_ours_no_imu = 0, wall_base_only = 0;  // RMS over wall points [m]
  size_t wall_points = 0;
  double wall_s = 0;
};

CloudLayout simLayout(size_t n) {
  CloudLayout l;
  l.width = static_cast<std::uint32_t>(n);
  l.point_step = sizeof(sim::VelodynePoint);
  l.row_step = l.width * l.point_step;
  l.x_offset = offsetof(sim::VelodynePoint, x);
  l.y_offset = offsetof(sim::VelodynePoint, y);
  l.z_offset = offsetof(sim::VelodynePoint, z);
  l.time_offset = offsetof(sim::VelodynePoint, time);
  l.time_type = kFloat32;
  l.ring_offset = offsetof(sim::VelodynePoint, ring);
  l.ring_type = kUInt16;
  return l;
}

std::vector<Eigen::Vector3d> xyzOf(const std::vector<std::uint8_t>& data, size_t n) {
  std::vector<Eigen::Vector3d> out(n);
  for (size_t i = 0; i < n; ++i) {
    float v[3];
    std::memcpy(v, data.data() + i * sizeof(sim::VelodynePoint), 12);
    out[i] = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  return out;
}

struct Accumulate {
  std::vector<double> err_ours, err_raw, err_no_imu, err_base_only, err_budget_odom, err_budget_encoder,
      err_calibrated;
  double sq_calibrated = 0;
  double sq_raw = 0, sq_ours = 0, sq_no_imu = 0, sq_base_only = 0;
  size_t wall_n = 0;
  void errors(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& truth,
              std::vector<double>* out) {
    for (size_t i = 0; i < a.size(); ++i)
      if (a[i].allFinite() && truth[i].allFinite()) out->push_back((a[i] - truth[i]).norm());
  }
};

void writeMatrix(std::ofstream& f, const Eigen::Isometry3d& T) {
  const Eigen::Matrix4d m = T.matrix();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) f.write(reinterpret_cast<const char*>(&m(i, j)), 8);
}

// realistic = false: run A (truth inputs, target world); true: run B.
RunResult run(const std::string& root, bool realistic, double seconds, const std::string& dump, int every) {
  sim::SimConfig cfg;
  cfg.setDefaults(root);
  cfg.world = root + "/config/worlds/iamet_2f.yaml";
  cfg.noise = realistic;
  cfg.truth_points = true;
  cfg.vlp_rpm = 600;
  cfg.nav_lidar = false;  // not used here; saves ray casting
  cfg.ground_truth_rate = realistic ? 1000 : 100;  // B: truth only for the evaluation
  // Range noise off for the accuracy figure: a copy of the VLP-32C file with sigma 0.
  const std::string vlp_copy = "/tmp/robobim_bench_vlp32c_" + std::to_string(::getpid()) + ".yaml";
  {
    std::ifstream in(cfg.vlp32c_yaml);
    std::ofstream out(vlp_copy);
    std::string line;
    while (std::getline(in, line)) out << (line.rfind("range_noise_sigma:", 0) == 0 ? "range_noise_sigma: 0.0" : line) << "\n";
  }
  cfg.vlp32c_yaml = vlp_copy;
  if (realistic) {
    // Wheel intrinsics off by a realistic amount (the deskew knows only the nominal ones).
    const std::string mounts = "/tmp/robobim_bench_mounts_" + std::to_string(::getpid()) + ".yaml";
    std::ofstream(mounts) << "wheel: {left_radius_scale: 1.004, right_radius_scale: 0.997, track_scale: 1.01}\n";
    cfg.true_mounts = mounts;
  }
  sim::Simulator simulator(cfg);
  const RobotModel& model = simulator.nominalModel();
  const SensorChain chain = SensorChain::fromRobotModel(model, "velodyne");
  const Eigen::Matrix3d base_R_imu = model.linkPose("imu_link").linear();

  MotionConfig mc;
  mc.use_imu = realistic;
  MotionModel motion(chain, mc);                  // what the deskew sees
  MotionConfig mc_plain = mc;
  mc_plain.use_imu = false;
  MotionModel motion_no_imu(chain, mc_plain);    // realistic without IMU (run B)
  MotionModel truth_motion(chain, MotionConfig());  // ground truth, for evaluation (run B)
  // Error budget (run B): one input realistic, the other true.
  MotionModel odom_true_gimbal(chain, mc), true_pose_encoder(chain, mc_plain);
  // The encoder stream lags the true angle (the sim's 1 kHz control loop
  // samples it): estimated here from the truth, as a calibration would.
  MotionModel calibrated(chain, mc);
  double lag_sum = 0;
  size_t lag_n = 0;
  std::deque<sim::VelodyneCloud> clouds;
  const double t_start = simulator.time();
  // The gimbal reaches its sweep first; then the robot drives.
  const double drive_from = t_start + 2.5, eval_from = drive_from + 1.5, t_end = drive_from + seconds;

  sim::SimOutputs out;
  out.ground_truth = [&](const sim::GroundTruthSample& s) {
    if (realistic) {
      truth_motion.addPose(s.time, s.pose.isometry());
      // The 1 kHz truth thinned to 100 Hz, as in run A.
      if (std::lround(s.time * 1000) % 10 == 0) true_pose_encoder.addPose(s.time, s.pose.isometry());
    } else {
      motion.addPose(s.time, s.pose.isometry());
    }
  };
  out.joint_state = [&](const sim::GimbalSample& s) {
    if (realistic) {
      motion.addGimbalReading(s.stamp, s.state.measured_angle);
      motion_no_imu.addGimbalReading(s.stamp, s.state.measured_angle);
      truth_motion.addGimbalReading(s.true_time, s.state.angle);
      odom_true_gimbal.addGimbalReading(s.true_time, s.state.angle);
      true_pose_encoder.addGimbalReading(s.stamp, s.state.measured_angle);
      calibrated.addGimbalReading(s.stamp, s.state.measured_angle);
      if (std::abs(s.state.velocity) > 0.3 && s.true_time < drive_from)
        lag_sum += (s.state.angle - s.state.measured_angle) / s.state.velocity, ++lag_n;
    } else {
      motion.addGimbalReading(s.true_time, s.state.angle);
    }
  };
  sim::Pose2D odom_pose;
  out.wheel_odom = [&](const sim::WheelOdomSample& s) {
    odom_pose = s.pose;
    if (!realistic) return;
    motion.addPose(s.stamp, s.pose.isometry());
    motion_no_imu.addPose(s.stamp, s.pose.isometry());
    odom_true_gimbal.addPose(s.stamp, s.pose.isometry());
    calibrated.addPose(s.stamp, s.pose.isometry());
  };
  out.imu = [&](const sim::ImuSample& s) {
    if (!realistic) return;
    motion.addAngularVelocity(s.stamp, base_R_imu * s.angular_velocity);
    odom_true_gimbal.addAngularVelocity(s.stamp, base_R_imu * s.angular_velocity);
    calibrated.addAngularVelocity(s.stamp, base_R_imu * s.angular_velocity);
  };
  out.velodyne = [&](const sim::VelodyneCloud& c) { clouds.push_back(c); };
  simulator.setOutputs(out);

  sim::GimbalCommandData sweep;
  sweep.mode = sim::GimbalCommandData::SWEEP;
  sweep.sweep_min = -1.0472;
  sweep.sweep_max = 1.0472;
  sweep.sweep_rate = 0.5236;
  sweep.arm = true;

  DeskewConfig dc;
  Deskewer deskewer(dc), deskewer_no_imu(dc);
  RunResult r;
  Accumulate acc;
  std::ofstream f;
  if (!dump.empty()) f.open(dump, std::ios::binary);
  uint64_t count = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  std::vector<std::uint8_t> out_t, out_b, out_t2, out_b2;
  const double period = 60.0 / cfg.vlp_rpm;

  double next_cmd = t_start, next_gimbal = t_start, turn = kTurn;
  while (simulator.time() < t_end) {
    if (simulator.time() >= next_cmd) {
      const double td = simulator.time() - drive_from;
      if (td >= 0) turn = turnRate(odom_pose, turn);
      simulator.commandVelocity(td >= 0 ? kSpeed : 0.0, td >= 0 ? turn : 0.0);
      // Re-sent like robobim/GimbalCommander does (a repeated SWEEP keeps its direction).
      if (simulator.time() >= next_gimbal) {
        simulator.commandGimbal(sweep);
        sweep.arm = false;
        next_gimbal = simulator.time() + 0.2;
      }
      next_cmd = simulator.time() + 0.05;
    }
    simulator.step();
    // Deskew each sweep once the streams cover it (+ a margin for the 50 Hz odometry).
    while (!clouds.empty() && simulator.time() > clouds.front().stamp + period + 0.05) {
      const sim::VelodyneCloud c = std::move(clouds.front());
      clouds.pop_front();
      if (c.true_time < eval_from || c.points.empty()) continue;
      const bool keep = (count++ % every) == 0;
      if (!keep) continue;
      const size_t n = c.points.size();
      const CloudLayout l = simLayout(n);
      const auto* in = reinterpret_cast<const std::uint8_t*>(c.points.data());
      const size_t bytes = n * sizeof(sim::VelodynePoint);
      out_t.resize(bytes), out_b.resize(bytes), out_t2.resize(bytes), out_b2.resize(bytes);
      DeskewResult res;
      if (!deskewer.prepare(l, in, bytes, c.stamp, &res) ||
          !deskewer.finish(motion, out_t.data(), out_b.data(), &res) || !res.base_written) {
        std::cerr << "bench_deskew_accuracy: sweep at " << c.stamp << " not deskewed: " << res.error << "\n";
        continue;
      }
      std::vector<Eigen::Vector3d> truth(n);
      for (size_t i = 0; i < n; ++i) truth[i] = c.truth_world[i].cast<double>();
      const auto walls = findTruePlanes(truth, 800, 6, 0.002, true);
      std::vector<Eigen::Vector3d> sensor(n);
      for (size_t i = 0; i < n; ++i) sensor[i] = Eigen::Vector3d(c.points[i].x, c.points[i].y, c.points[i].z);
      ++r.sweeps;
      r.points += n;
      if (!realistic) {
        // Run A: deskewed in world vs the true hits; raw = sensor pose at the stamp.
        const auto ours = xyzOf(out_t, n);
        Eigen::Isometry3d at_stamp;
        motion.sensorPose(res.t_first, &at_stamp);
        std::vector<Eigen::Vector3d> raw(n);
        for (size_t i = 0; i < n; ++i) raw[i] = at_stamp * sensor[i];
        acc.errors(ours, truth, &acc.err_ours);
        acc.errors(raw, truth, &acc.err_raw);
        for (const auto& w : walls) {
          size_t a = 0;
          const double tr = planeRms(raw, w.indices, &a), to = planeRms(ours, w.indices);
          acc.sq_raw += tr * tr * a, acc.sq_ours += to * to * a, acc.wall_n += a;
        }
        continue;
      }
      // Run B: everything in base_link at the first firing.
      Eigen::Isometry3d world_T_base_ref, odom_T_base_ref, odom_T_sensor_ref;
      if (truth_motion.basePose(res.t_ref, &world_T_base_ref) != DataStatus::Ok ||
          motion.basePose(res.t_ref, &odom_T_base_ref) != DataStatus::Ok ||
          motion.sensorPose(res.t_ref, &odom_T_sensor_ref) != DataStatus::Ok)
        continue;
      const Eigen::Isometry3d ref_T_world = world_T_base_ref.inverse();
      std::vector<Eigen::Vector3d> truth_base(n), raw(n);
      for (size_t i = 0; i < n; ++i) truth_base[i] = ref_T_world * truth[i];
      const Eigen::Isometry3d base_T_sensor_ref = odom_T_base_ref.inverse() * odom_T_sensor_ref;
      for (size_t i = 0; i < n; ++i) raw[i] = base_T_sensor_ref * sensor[i];
      const auto ours = xyzOf(out_b, n);
      DeskewResult res2;
      deskewer_no_imu.prepare(l, in, bytes, c.stamp, &res2);
      deskewer_no_imu.finish(motion_no_imu, out_t2.data(), out_b2.data(), &res2);
      const auto no_imu = xyzOf(out_b2, n);
      // What LIO-SAM / FAST-LIO2 / Autoware's corrector do: the robot's motion
      // per point, the sensor-to-base transform held at the stamp's gimbal angle.
      std::vector<Eigen::Vector3d> base_only(n);
      for (size_t i = 0; i < n; ++i) {
        Eigen::Isometry3d odom_T_base_i;
        if (motion.basePose(res.t_first + c.points[i].time, &odom_T_base_i) != DataStatus::Ok) {
          base_only[i] = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
          continue;
        }
        base_only[i] = odom_T_base_ref.inverse() * odom_T_base_i * base_T_sensor_ref * sensor[i];
      }
      acc.errors(base_only, truth_base, &acc.err_base_only);
      // With the gimbal latency calibrated.
      if (lag_n > 0) {
        MotionConfig cc = calibrated.config();
        cc.gimbal_time_offset = lag_sum / lag_n;
        calibrated.setConfig(cc);
        DeskewResult rc;
        if (deskewer_no_imu.prepare(l, in, bytes, c.stamp, &rc) &&
            deskewer_no_imu.finish(calibrated, out_t2.data(), out_b2.data(), &rc) && rc.base_written) {
          const auto cal = xyzOf(out_b2, n);
          acc.errors(cal, truth_base, &acc.err_calibrated);
          for (const auto& w : walls) {
            size_t a = 0;
            const double tc = planeRms(cal, w.indices, &a);
            acc.sq_calibrated += tc * tc * a;
          }
        }
      }
      // Error budget: deskew with one stream true. Compared in base_link at
      // the reference of the pose stream used (odometry or truth).
      for (int which = 0; which < 2; ++which) {
        MotionModel& m = which == 0 ? odom_true_gimbal : true_pose_encoder;
        DeskewResult rb;
        if (!deskewer_no_imu.prepare(l, in, bytes, c.stamp, &rb) ||
            !deskewer_no_imu.finish(m, out_t2.data(), out_b2.data(), &rb) || !rb.base_written)
          continue;
        acc.errors(xyzOf(out_b2, n), truth_base, which == 0 ? &acc.err_budget_odom : &acc.err_budget_encoder);
      }
      acc.errors(ours, truth_base, &acc.err_ours);
      acc.errors(raw, truth_base, &acc.err_raw);
      acc.errors(no_imu, truth_base, &acc.err_no_imu);
      for (const auto& w : walls) {
        size_t a = 0;
        const double tr = planeRms(raw, w.indices, &a), to = planeRms(ours, w.indices),
                     tn = planeRms(no_imu, w.indices), tb = planeRms(base_only, w.indices);
        acc.sq_raw += tr * tr * a, acc.sq_ours += to * to * a, acc.sq_no_imu += tn * tn * a, acc.wall_n += a;
        acc.sq_base_only += tb * tb * a;
      }
      if (f.is_open()) {
        // For KISS-ICP: the sweep, the sensor's motion over the previous
        // revolution (its constant-velocity model), the transform from the
        // sensor at the last firing to base_link at the reference, the truth
        // in that frame, the wall indices.
        Eigen::Isometry3d s_last, s_prev;
        if (motion.sensorPose(res.t_last, &s_last) != DataStatus::Ok ||
            motion.sensorPose(res.t_last - period, &s_prev) != DataStatus::Ok)
          continue;
        const std::uint64_t nn = n;
        f.write(reinterpret_cast<const char*>(&nn), 8);
        for (const auto& p : sensor) f.write(reinterpret_cast<const char*>(p.data()), 24);
        for (const auto& p : c.points) {
          const double t = p.time;
          f.write(reinterpret_cast<const char*>(&t), 8);
        }
        writeMatrix(f, s_prev.inverse() * s_last);
        writeMatrix(f, odom_T_base_ref.inverse() * s_last);
        for (const auto& p : truth_base) f.write(reinterpret_cast<const char*>(p.data()), 24);
        const std::uint64_t nw = walls.size();
        f.write(reinterpret_cast<const char*>(&nw), 8);
        for (const auto& w : walls) {
          const std::uint64_t k = w.indices.size();
          f.write(reinterpret_cast<const char*>(&k), 8);
          f.write(reinterpret_cast<const char*>(w.indices.data()), 4 * k);
        }
      }
    }
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  r.collisions = simulator.collisions();
  r.distance = simulator.distanceDriven();
  r.ours = errorStats(&acc.err_ours);
  r.raw = errorStats(&acc.err_raw);
  r.ours_no_imu = errorStats(&acc.err_no_imu);
  r.base_only = errorStats(&acc.err_base_only);
  r.budget_odom = errorStats(&acc.err_budget_odom);
  r.budget_encoder = errorStats(&acc.err_budget_encoder);
  r.calibrated = errorStats(&acc.err_calibrated);
  r.gimbal_lag = lag_n ? lag_sum / lag_n : 0;
  r.wall_points = acc.wall_n;
  if (acc.wall_n) {
    r.wall_raw = std::sqrt(acc.sq_raw / acc.wall_n);
    r.wall_ours = std::sqrt(acc.sq_ours / acc.wall_n);
    r.wall_ours_no_imu = std::sqrt(acc.sq_no_imu / acc.wall_n);
    r.wall_base_only = std::sqrt(acc.sq_base_only / acc.wall_n);
    r.wall_calibrated = std::sqrt(acc.sq_calibrated / acc.wall_n);
  }
  std::remove(vlp_copy.c_str());
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 7.0;
  int every = 1;
  std::string dump;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) seconds = std::atof(argv[++i]);
    else if (a == "--dump" && i + 1 < argc) dump = argv[++i];
    else if (a == "--every" && i + 1 < argc) every = std::max(1, std::atoi(argv[++i]));
    else if (a == "-h" || a == "--help") {
      std::cout << "Usage: bench_deskew_accuracy [--seconds S] [--dump FILE] [--every N]\n";
      return 0;
    } else {
      std::cerr << "bench_deskew_accuracy: unknown argument '" << a << "'\n";
      return 2;
    }
  }
  const std::string root = ROBOBIM_SOURCE_DIR;
  try {
    const RunResult a = run(root, false, seconds, "", every);
    const RunResult b = run(root, true, seconds, dump, every);
    if (a.collisions || b.collisions) {
      std::cerr << "bench_deskew_accuracy: the robot collided in the scenario (runs A/B: " << a.collisions << "/"
                << b.collisions << ")\n";
      return 1;
    }
    const double mm = 1e3;
    std::printf("simulator: iamet_2f corridor, 1.0 m/s with +/-0.5 rad/s turns, gimbal +/-60 deg at 30 deg/s, "
                "VLP-32C 600 RPM, range noise off\n");
    std::printf("%-44s %9s %9s %11s\n", "", "RMS [mm]", "p99 [mm]", "walls [mm]");
    std::printf("A  truth inputs (%zu sweeps, %zu points, %.1f m driven, %lu collisions, %.0f s wall)\n",
                a.sweeps, a.points, a.distance, static_cast<unsigned long>(a.collisions), a.wall_s);
    std::printf("%-44s %9.4f %9.4f %11.4f\n", "   deskewed (into world)", a.ours.rms * mm, a.ours.p99 * mm,
                a.wall_ours * mm);
    std::printf("%-44s %9.2f %9.2f %11.2f\n", "   not deskewed", a.raw.rms * mm, a.raw.p99 * mm, a.wall_raw * mm);
    std::printf("B  wheel odometry + IMU + encoder (%zu sweeps, %.0f s wall; base_link at the stamp)\n",
                b.sweeps, b.wall_s);
    std::printf("%-44s %9.3f %9.3f %11.3f\n", "   deskewed", b.ours.rms * mm, b.ours.p99 * mm, b.wall_ours * mm);
    char label[96];
    std::snprintf(label, sizeof label, "   deskewed, gimbal latency %.2f ms calibrated", b.gimbal_lag * 1e3);
    std::printf("%-44s %9.3f %9.3f %11.3f\n", label, b.calibrated.rms * mm, b.calibrated.p99 * mm,
                b.wall_calibrated * mm);
    std::printf("%-44s %9.3f %9.3f %11.3f\n", "   deskewed without IMU", b.ours_no_imu.rms * mm,
                b.ours_no_imu.p99 * mm, b.wall_ours_no_imu * mm);
    std::printf("%-44s %9.3f %9.3f\n", "   error budget: odometry+IMU, true gimbal", b.budget_odom.rms * mm,
                b.budget_odom.p99 * mm);
    std::printf("%-44s %9.3f %9.3f\n", "   error budget: true poses, encoder gimbal", b.budget_encoder.rms * mm,
                b.budget_encoder.p99 * mm);
    std::printf("%-44s %9.2f %9.2f %11.2f\n", "   robot motion only (gimbal held at stamp)",
                b.base_only.rms * mm, b.base_only.p99 * mm, b.wall_base_only * mm);
    std::printf("%-44s %9.2f %9.2f %11.2f\n", "   not deskewed", b.raw.rms * mm, b.raw.p99 * mm, b.wall_raw * mm);
    std::printf(
        "{\"sweeps_truth\": %zu, \"err_rms_mm_truth_inputs\": %.5f, \"err_p99_mm_truth_inputs\": %.5f, "
        "\"wall_rms_mm_truth_inputs\": %.5f, \"raw_err_rms_mm_truth_inputs\": %.3f, "
        "\"sweeps\": %zu, \"wall_points\": %zu, \"err_rms_mm_realistic\": %.4f, \"err_p99_mm_realistic\": %.4f, "
        "\"err_rms_mm_realistic_no_imu\": %.4f, \"err_rms_mm_raw\": %.3f, \"err_p99_mm_raw\": %.3f, "
        "\"wall_rms_mm_raw\": %.4f, \"wall_rms_mm_ours\": %.4f, \"wall_rms_mm_ours_no_imu\": %.4f, "
        "\"wall_improvement_vs_raw\": %.2f, \"err_rms_mm_base_only\": %.3f, \"wall_rms_mm_base_only\": %.4f, "
        "\"gimbal_latency_ms\": %.3f, \"err_rms_mm_realistic_calibrated\": %.4f, "
        "\"err_p99_mm_realistic_calibrated\": %.4f}\n",
        a.sweeps, a.ours.rms * mm, a.ours.p99 * mm, a.wall_ours * mm, a.raw.rms * mm, b.sweeps, b.wall_points,
        b.ours.rms * mm, b.ours.p99 * mm, b.ours_no_imu.rms * mm, b.raw.rms * mm, b.raw.p99 * mm, b.wall_raw * mm,
        b.wall_ours * mm, b.wall_ours_no_imu * mm, b.wall_ours > 0 ? b.wall_raw / b.wall_ours : 0.0,
        b.base_only.rms * mm, b.wall_base_only * mm, b.gimbal_lag * 1e3, b.calibrated.rms * mm,
        b.calibrated.p99 * mm);
  } catch (const std::exception& e) {
    std::cerr << "bench_deskew_accuracy: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
