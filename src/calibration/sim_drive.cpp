#include "robobim/calibration/sim_drive.h"

#include "robobim/calibration/geometry.h"
#include "robobim/calibration/hand_eye.h"
#include "robobim/calibration/manoeuvre.h"
#include "robobim/sim/route_follower.h"
#include "robobim/sim/simulator.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

namespace robobim {
namespace calibration {


TruthErrors compareWithTruth(const CalibrationResult& r, const CalibrationParameters& truth,
                             const CalibrationParameters& nominal, const SensorGeometry& g,
                             const std::vector<double>& angles) {
  const double deg = 180.0 / M_PI;
  TruthErrors e;
  const CalibrationParameters& p = r.params;
  e.nav_xy_mm = 1e3 * (p.nav_laser.translation().head<2>() - truth.nav_laser.translation().head<2>()).norm();
  e.nav_yaw_deg = deg * std::abs(logSO3(p.nav_laser.linear() * truth.nav_laser.linear().transpose()).z());
  CalibrationParameters t = truth;
  const int held = gimbalGaugeCoordinate(g, nominal.gimbal_base);
  const GimbalSplit eq = equivalentGimbalGauge(truth.gimbal_base, truth.gimbal_zero_offset, g, nominal.gimbal_base, held);
  if (eq.ok) {
    t.gimbal_base = eq.gimbal_base;
    t.gimbal_zero_offset = eq.zero_offset;
  }
  e.gimbal_xyz_mm = 1e3 * (p.gimbal_base.translation() - t.gimbal_base.translation()).norm();
  e.gimbal_yaw_deg = deg * std::abs(logSO3(p.gimbal_base.linear() * t.gimbal_base.linear().transpose()).z());
  e.gimbal_zero_deg = deg * std::abs(p.gimbal_zero_offset - t.gimbal_zero_offset);
  for (double a : angles) {
    const double reading = a + truth.gimbal_zero_offset;
    const Eigen::Isometry3d A = g.lidarPose(truth, reading), B = g.lidarPose(p, reading);
    // Rotation error in the base frame, as roll/pitch/yaw.
    const Eigen::Vector3d rpy = rpyFromRotation(B.linear() * A.linear().transpose());
    e.lidar_rollpitch_deg = std::max({e.lidar_rollpitch_deg, deg * std::abs(rpy.x()), deg * std::abs(rpy.y())});
    e.lidar_xyz_mm = std::max(e.lidar_xyz_mm, 1e3 * (A.translation() - B.translation()).norm());
  }
  const int offs[3] = {kTimeOffsetNavScan, kTimeOffsetLidar, kTimeOffsetGimbal};
  const Eigen::VectorXd ev = p.toVector(), tv = t.toVector();
  for (int k : offs)
    if (r.estimates[k].observable) e.time_offset_ms = std::max(e.time_offset_ms, 1e3 * std::abs(ev[k] - tv[k]));
  for (int k : {kLeftRadiusScale, kRightRadiusScale, kTrackScale})
    if (r.estimates[k].observable) e.wheel_pct = std::max(e.wheel_pct, 100 * std::abs(ev[k] - tv[k]));
  return e;
}

SimDriveResult runSimulatedCalibrationDrive(const SimDriveConfig& cfg, const FrontEndOptions& fe_options) {
  const auto t_start = std::chrono::steady_clock::now();
  if (!(cfg.duration > 0)) throw std::runtime_error("calibration drive: duration must be > 0");
  if (cfg.gimbal_angles.empty()) throw std::runtime_error("calibration drive: no gimbal angles");
  sim::SimConfig c;
  c.world = cfg.world.empty() ? cfg.package_dir + "/config/worlds/calibration_bay.yaml" : cfg.world;
  c.true_mounts = cfg.true_mounts;
  c.setDefaults(cfg.package_dir);
  c.seed = cfg.seed;
  c.noise = cfg.noise;
  c.velodyne = cfg.velodyne;
  c.imu = false;
  c.ground_truth_rate = 500;  // for front-end error analysis (SimDriveResult::ground_truth)
  c.threads = cfg.threads;
  c.gimbal_initial_command = true;
  c.gimbal_initial.mode = sim::GimbalCommandData::ANGLE;
  c.gimbal_initial.angle = cfg.gimbal_angles.front();
  c.gimbal_overrides.push_back({"command_timeout", 0.0});
  sim::Simulator sim(c);

  SimDriveResult out;
  out.urdf_path = c.urdf;
  out.nominal = CalibrationParameters::fromRobotModel(sim.nominalModel());
  out.geometry = SensorGeometry::fromRobotModel(sim.nominalModel());
  {
    const CalibrationFile& tm = sim.trueMounts();
    CalibrationParameters t = out.nominal;
    t.nav_laser = tm.mountOr("nav_laser", t.nav_laser);
    t.gimbal_base = tm.mountOr("gimbal_base", t.gimbal_base);
    t.gimbal_zero_offset = tm.gimbal_zero_offset.value_or(0.0);
    const double w = tm.timeOffset("wheel_odom");  // the calibration's time reference
    t.time_offset_nav_scan = tm.timeOffset("nav_scan") - w;
    t.time_offset_lidar = tm.timeOffset("velodyne_points") - w;
    t.time_offset_gimbal = tm.timeOffset("gimbal") - w;
    t.left_radius_scale = tm.left_radius_scale;
    t.right_radius_scale = tm.right_radius_scale;
    t.track_scale = tm.track_scale;
    out.truth = t;
  }

  CalibrationFrontEnd fe(out.geometry, out.nominal, fe_options);
  sim::Pose2D truth_pose;
  bool have_truth = false;
  sim::SimOutputs o;
  o.ground_truth = [&](const sim::GroundTruthSample& s) {
    truth_pose = s.pose;
    have_truth = true;
    out.ground_truth.push_back({s.time, s.pose.x, s.pose.y, s.pose.yaw});
  };
  o.wheel_odom = [&](const sim::WheelOdomSample& s) { fe.addWheel(s.stamp, s.pose.x, s.pose.y, s.pose.yaw); };
  o.joint_state = [&](const sim::GimbalSample& s) { fe.addGimbal(s.stamp, s.state.measured_angle); };
  o.nav_scan = [&](const sim::NavScan& s) { fe.addNavScan(s); };
  std::vector<Eigen::Vector4f> pts;
  o.velodyne = [&](const sim::VelodyneCloud& cl) {
    pts.clear();
    pts.reserve(cl.points.size());
    for (const auto& p : cl.points) pts.emplace_back(p.x, p.y, p.z, p.time);
    fe.addLidarSweep(cl.stamp, pts);
  };
  sim.setOutputs(o);

  // The figure-eight of robobim/CalibrationDrive (manoeuvre.h), laid out at
  // the start pose (calibration_bay: (cx, cy) heading +y) and followed one
  // loop at a time: a follower on the whole multi-lap figure projected the
  // robot onto the exit leg at the crossing and ended the drive there.
  ManoeuvreConfig mc;
  mc.duration = cfg.duration;
  mc.radius = cfg.radius;
  mc.speed = cfg.speed;
  mc.speed_variation = cfg.speed_variation;
  mc.gimbal_angles = cfg.gimbal_angles;
  mc.hold_time = cfg.hold_time;
  CalibrationManoeuvre manoeuvre(mc);

  const double t0 = sim.time();
  size_t hold = 0;
  double next_hold = t0 + cfg.hold_time;
  while (sim.time() < t0 + cfg.duration) {
    const double t = sim.time() - t0;
    if (sim.time() >= next_hold) {
      ++hold;
      next_hold += cfg.hold_time;
      sim::GimbalCommandData g;
      g.mode = sim::GimbalCommandData::ANGLE;
      g.angle = cfg.gimbal_angles[hold % cfg.gimbal_angles.size()];
      sim.commandGimbal(g);
    }
    double v = 0, w = 0;
    if (have_truth) {
      const ManoeuvreCommand cmd = manoeuvre.update(t, truth_pose);
      v = cmd.v;
      w = cmd.omega;
    }
    sim.commandVelocity(v, w);
    sim.runUntil(sim.time() + 0.02);
  }
  fe.finish();
  out.data = fe.data();
  out.stats = fe.stats();
  out.distance = sim.distanceDriven();
  out.collisions = sim.collisions();
  out.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return out;
}

}  // namespace calibration
}  // namespace robobim
