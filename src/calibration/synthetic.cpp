#include "robobim/calibration/synthetic.h"

#include "robobim/calibration/geometry.h"
#include "robobim/calibration/wheel_model.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

namespace robobim {
namespace calibration {
namespace {


// Arc step (ds, dphi) as a planar increment.
Eigen::Vector3d arcStep(double ds, double dphi) {
  const double c = ds * sinc(0.5 * dphi);
  return {c * std::cos(0.5 * dphi), c * std::sin(0.5 * dphi), dphi};
}

// (ds, dphi) of a planar increment, inverse of arcStep.
Eigen::Vector2d arcOf(const Eigen::Vector3d& d) {
  const double h = 0.5 * d.z();
  const double along = d.x() * std::cos(h) + d.y() * std::sin(h);
  const double chord = std::hypot(d.x(), d.y());
  return {(along >= 0 ? 1.0 : -1.0) * chord / sinc(h), d.z()};
}

// The true planar trajectory on a fine grid.
struct Trajectory {
  double t0 = 0, dt = 1e-3;
  std::vector<Eigen::Vector3d> poses;
  Eigen::Vector3d at(double t) const {
    const double u = std::clamp((t - t0) / dt, 0.0, static_cast<double>(poses.size() - 1));
    const size_t k = std::min(static_cast<size_t>(u), poses.size() - 2);
    const double a = u - static_cast<double>(k);
    const Eigen::Vector3d d = composePlanar(inversePlanar(poses[k]), poses[k + 1]);
    return composePlanar(poses[k], a * d);
  }
};

Trajectory makeTrajectory(const SyntheticConfig& c) {
  Trajectory tr;
  tr.t0 = -2.0;
  const double t_end = c.duration + 2.0;
  const size_t n = static_cast<size_t>((t_end - tr.t0) / tr.dt) + 2;
  tr.poses.reserve(n);
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();
  const double w0 = c.yaw_rate, v0 = c.speed;
  // One left and one right loop per period (a loop is ~2 pi / w0 long).
  const double period = 2.0 * 2.0 * M_PI / w0 * 1.12;
  for (size_t k = 0; k < n; ++k) {
    tr.poses.push_back(pose);
    const double t = tr.t0 + tr.dt * static_cast<double>(k);
    const double speed_mod = 1.0 + 0.35 * std::sin(2 * M_PI * t / 9.1) + 0.15 * std::sin(2 * M_PI * t / 3.7);
    // Quick turn-rate changes (steering weave) make the time offsets observable.
    const double turn_mod = 1.0 + 0.25 * std::sin(2 * M_PI * t / 5.3 + 1.0) + 0.3 * std::sin(2 * M_PI * t / 2.1);
    double v = 0, w = 0;
    switch (c.motion) {
      case SyntheticMotion::FigureEight:
        v = v0 * speed_mod;
        w = w0 * std::tanh(2.5 * std::sin(2 * M_PI * t / period)) * turn_mod;
        break;
      case SyntheticMotion::StraightLine:
        v = v0 * speed_mod;
        w = 0;
        break;
      case SyntheticMotion::PureRotation:
        v = 0;
        w = w0 * (std::sin(2 * M_PI * t / 12.0) + 0.3 * std::sin(2 * M_PI * t / 3.3));
        break;
      case SyntheticMotion::LeftCircles:
        v = v0 * speed_mod;
        w = w0 * 0.8 * turn_mod;
        break;
    }
    pose = composePlanar(pose, arcStep(v * tr.dt, w * tr.dt));
  }
  return tr;
}

// True gimbal angle profile.
std::function<double(double)> makeGimbalProfile(const SyntheticConfig& c) {
  if (c.gimbal_angles.empty()) return [](double) { return 0.0; };
  if (c.sweep && c.gimbal_angles.size() >= 2) {
    const double lo = std::min(c.gimbal_angles[0], c.gimbal_angles[1]);
    const double hi = std::max(c.gimbal_angles[0], c.gimbal_angles[1]);
    const double mid = 0.5 * (lo + hi), amp = 0.5 * (hi - lo);
    const double period = 2 * M_PI * amp / std::max(c.move_rate, 1e-3);
    return [=](double t) { return mid + amp * std::sin(2 * M_PI * t / period); };
  }
  // Holds with cosine transitions; segment i holds angle i then moves to i+1.
  struct Segment { double start, hold_end, move_end, from, to; };
  auto segs = std::make_shared<std::vector<Segment>>();
  double t = -2.0;
  size_t i = 0;
  while (t < c.duration + 4.0) {
    const double from = c.gimbal_angles[i % c.gimbal_angles.size()];
    const double to = c.gimbal_angles[(i + 1) % c.gimbal_angles.size()];
    const double move = c.gimbal_angles.size() > 1
                            ? std::abs(to - from) / std::max(c.move_rate, 1e-3) * M_PI / 2
                            : 0.0;
    segs->push_back({t, t + c.hold_time + (i == 0 ? 2.0 : 0.0), 0, from, to});
    segs->back().move_end = segs->back().hold_end + move;
    t = segs->back().move_end;
    ++i;
  }
  return [segs](double tt) {
    for (const auto& s : *segs) {
      if (tt < s.hold_end) return s.from;
      if (tt < s.move_end) {
        const double a = (tt - s.hold_end) / (s.move_end - s.hold_end);
        return s.from + (s.to - s.from) * 0.5 * (1 - std::cos(M_PI * a));
      }
    }
    return segs->back().to;
  };
}

}  // namespace

CalibrationData generateSynthetic(const SyntheticConfig& c, const SensorGeometry& geometry,
                                  const CalibrationParameters& truth, SyntheticTruth* ground_truth) {
  if (!(c.duration > 1.0)) throw std::invalid_argument("synthetic duration must be > 1 s");
  std::mt19937 rng(c.seed);
  std::normal_distribution<double> N(0.0, 1.0);
  const auto traj = std::make_shared<Trajectory>(makeTrajectory(c));
  const auto gimbal = makeGimbalProfile(c);
  auto base = [traj](double t) { return poseFromPlanar(traj->at(t)); };
  if (ground_truth) {
    ground_truth->base_pose = base;
    ground_truth->gimbal_angle = gimbal;
  }
  CalibrationData data;
  data.lidar_gimbal_deskewed = true;  // synthetic sweeps have no distortion

  // Wheel odometry: encoders see the true motion through the true intrinsics;
  // the odometry integrates them with the nominal ones.
  const Eigen::Vector3d p_true(truth.left_radius_scale, truth.right_radius_scale, truth.track_scale);
  const double track = geometry.wheel_track;
  Eigen::Vector3d odom = Eigen::Vector3d::Zero();
  const int n_wheel = static_cast<int>(c.duration * c.wheel_rate);
  Eigen::Vector3d prev_true = traj->at(0.0);
  for (int k = 0; k <= n_wheel; ++k) {
    const double t = k / c.wheel_rate;
    const Eigen::Vector3d now_true = traj->at(t);
    if (k > 0) {
      const Eigen::Vector2d arc = arcOf(composePlanar(inversePlanar(prev_true), now_true));
      Eigen::Vector2d enc = WheelOdometryModel::encoderTravel(arc.x(), arc.y(), p_true, track);
      enc.x() += c.wheel_slip * std::sqrt(std::abs(enc.x())) * N(rng);
      enc.y() += c.wheel_slip * std::sqrt(std::abs(enc.y())) * N(rng);
      odom = composePlanar(odom, arcStep(0.5 * (enc.x() + enc.y()), (enc.x() - enc.y()) / track));
    }
    prev_true = now_true;
    OdometrySample s;
    s.stamp = t;
    s.pose = poseFromPlanar(odom);
    data.wheel.push_back(s);
  }

  // Nav LiDAR: planar scan-to-scan increments of the tilted-or-not laser frame.
  const Eigen::Isometry3d X_nav = geometry.navPose(truth);
  {
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    Eigen::Isometry3d prev;
    const double phase = 0.013;
    for (int j = 0;; ++j) {
      const double t = phase + j / c.nav_rate;
      if (t > c.duration) break;
      const Eigen::Isometry3d now = base(t) * X_nav;
      OdometrySample s;
      s.stamp = t + truth.time_offset_nav_scan;
      if (j > 0) {
        Eigen::Vector3d d = planarFromPose(prev.inverse() * now);
        d += Eigen::Vector3d(c.nav_xy * N(rng), c.nav_xy * N(rng), c.nav_yaw * N(rng));
        acc = composePlanar(acc, d);
        s.step_covariance.diagonal() << c.nav_xy * c.nav_xy, c.nav_xy * c.nav_xy, 0, 0, 0,
            c.nav_yaw * c.nav_yaw;
      }
      prev = now;
      s.pose = poseFromPlanar(acc);
      data.nav.push_back(s);
    }
  }

  // Gimbal encoder.
  const int n_gimbal = static_cast<int>(c.duration * c.gimbal_rate);
  for (int k = 0; k <= n_gimbal; ++k) {
    const double t = k / c.gimbal_rate;
    GimbalSample g;
    g.stamp = t + truth.time_offset_gimbal;
    g.angle = gimbal(t) + truth.gimbal_zero_offset + c.gimbal_noise * N(rng);
    data.gimbal.push_back(g);
  }

  // Gimbal LiDAR: 6-DoF sweep-to-sweep increments, and the floor it sees.
  {
    Eigen::Isometry3d acc = Eigen::Isometry3d::Identity(), prev;
    const double phase = 0.047;
    for (int j = 0;; ++j) {
      const double t = phase + j / c.lidar_rate;
      if (t > c.duration) break;
      const Eigen::Isometry3d X = geometry.lidarPose(truth, gimbal(t) + truth.gimbal_zero_offset);
      const Eigen::Isometry3d now = base(t) * X;
      OdometrySample s;
      s.stamp = t + truth.time_offset_lidar;
      if (j > 0) {
        Eigen::Isometry3d d = prev.inverse() * now;
        Eigen::Isometry3d noise = Eigen::Isometry3d::Identity();
        noise.linear() = expSO3(c.lidar_rot * Eigen::Vector3d(N(rng), N(rng), N(rng)));
        noise.translation() = c.lidar_xyz * Eigen::Vector3d(N(rng), N(rng), N(rng));
        acc = acc * d * noise;
        s.step_covariance.diagonal() << c.lidar_xyz * c.lidar_xyz, c.lidar_xyz * c.lidar_xyz,
            c.lidar_xyz * c.lidar_xyz, c.lidar_rot * c.lidar_rot, c.lidar_rot * c.lidar_rot,
            c.lidar_rot * c.lidar_rot;
      }
      prev = now;
      s.pose = acc;
      data.lidar.push_back(s);
      if (c.ground_planes) {
        // Floor z = 0 in base_link: n = R^T e_z, d = e_z . t.
        GroundPlaneObservation g;
        g.stamp = s.stamp;
        Eigen::Vector3d n = X.linear().transpose() * Eigen::Vector3d::UnitZ();
        const Eigen::Vector3d u1 = n.unitOrthogonal(), u2 = n.cross(u1);
        n = expSO3(c.plane_tilt * (N(rng) * u1 + N(rng) * u2)) * n;
        g.normal = n.normalized();
        g.d = X.translation().z() + c.plane_d * N(rng);
        Eigen::Matrix<double, 4, 3> U = Eigen::Matrix<double, 4, 3>::Zero();
        U.block<3, 1>(0, 0) = u1;
        U.block<3, 1>(0, 1) = u2;
        U(3, 2) = 1;
        const double st = std::max(c.plane_tilt, 1e-5), sd = std::max(c.plane_d, 1e-5);
        g.covariance = U * Eigen::Vector3d(st * st, st * st, sd * sd).asDiagonal() * U.transpose();
        g.points = 1000;
        data.ground.push_back(g);
      }
    }
  }
  return data;
}

CalibrationParameters perturbedParameters(const CalibrationParameters& nominal, uint32_t seed) {
  std::mt19937 rng(seed * 7919u + 17u);
  // Magnitudes between lo and hi with a random sign: "a few cm and degrees".
  auto pm = [&rng](double lo, double hi) {
    std::uniform_real_distribution<double> U(lo, hi);
    std::bernoulli_distribution B(0.5);
    return (B(rng) ? 1.0 : -1.0) * U(rng);
  };
  const double deg = M_PI / 180;
  Eigen::VectorXd v = nominal.toVector();
  v[kNavX] += pm(0.01, 0.04);
  v[kNavY] += pm(0.01, 0.04);
  v[kNavZ] += pm(0.005, 0.02);
  v[kNavRoll] += pm(0.2, 1.0) * deg;
  v[kNavPitch] += pm(0.2, 1.0) * deg;
  v[kNavYaw] += pm(1.0, 3.0) * deg;
  v[kGimbalX] += pm(0.01, 0.04);
  v[kGimbalY] += pm(0.01, 0.04);
  v[kGimbalZ] += pm(0.005, 0.03);
  v[kGimbalRoll] += pm(0.5, 2.0) * deg;
  v[kGimbalPitch] += pm(0.5, 2.0) * deg;
  v[kGimbalYaw] += pm(1.0, 3.0) * deg;
  v[kGimbalZeroOffset] += pm(1.0, 4.0) * deg;
  v[kTimeOffsetNavScan] += pm(0.005, 0.03);
  v[kTimeOffsetLidar] += pm(0.005, 0.03);
  v[kTimeOffsetGimbal] += pm(0.002, 0.02);
  v[kLeftRadiusScale] += pm(0.003, 0.015);
  v[kRightRadiusScale] += pm(0.003, 0.015);
  v[kTrackScale] += pm(0.005, 0.03);
  return CalibrationParameters::fromVector(v);
}

}  // namespace calibration
}  // namespace robobim
