#include "robobim/calibration/calibrator.h"

#include "residuals.h"
#include "robobim/calibration/geometry.h"
#include "robobim/calibration/hand_eye.h"
#include "robobim/calibration/observability.h"
#include "robobim/calibration/wheel_model.h"

#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace robobim {
namespace calibration {

namespace internal {

void LidarTrack::build(const std::vector<OdometrySample>& s) {
  stamps.clear();
  poses.clear();
  segment_rotation.clear();
  for (const auto& x : s) {
    stamps.push_back(x.stamp);
    poses.push_back(x.pose);
  }
  for (size_t k = 0; k + 1 < poses.size(); ++k)
    segment_rotation.push_back(logSO3(poses[k].linear().transpose() * poses[k + 1].linear()));
}

size_t LidarTrack::segment(double t) const {
  auto it = std::upper_bound(stamps.begin(), stamps.end(), t);
  size_t k = it == stamps.begin() ? 0 : static_cast<size_t>(it - stamps.begin()) - 1;
  return std::min(k, stamps.size() - 2);
}

}  // namespace internal

namespace {

using internal::GroundPlaneResidual;
using internal::LidarTrack;
using internal::LidarWheelResidual;
using internal::MountCoordinatePrior;
using internal::NavLidarLoopResidual;
using internal::NavWheelResidual;
using internal::ScalarPrior;

// Huber thresholds on the whitened residual norm: sqrt of the 99% quantile of
// chi-square with 3 and 6 degrees of freedom.
constexpr double kHuber3 = 3.368;
constexpr double kHuber6 = 4.100;
// A held coordinate's prior is this many times stronger than the weak prior.
constexpr double kHoldStrength = 1e4;

enum Group { kGroupNav, kGroupLidar, kGroupLoop, kGroupPlane, kNumGroups };
const char* groupName(int g) {
  static const char* n[] = {"wheel-nav", "wheel-lidar", "nav-lidar loop", "ground plane"};
  return n[g];
}

struct Interval {
  size_t i, j;
};

struct Blocks {
  double nav[7], gb[7], zero[1], tau_n[1], tau_l[1], tau_g[1], wheel[3];
};

void poseToBlock(const Eigen::Isometry3d& T, double* b) {
  Eigen::Quaterniond q(T.linear());
  q.normalize();
  b[0] = q.x(), b[1] = q.y(), b[2] = q.z(), b[3] = q.w();
  b[4] = T.translation().x(), b[5] = T.translation().y(), b[6] = T.translation().z();
}

Eigen::Isometry3d blockToPose(const double* b) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(b[3], b[0], b[1], b[2]).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(b[4], b[5], b[6]);
  return T;
}

Blocks toBlocks(const CalibrationParameters& p) {
  Blocks b;
  poseToBlock(p.nav_laser, b.nav);
  poseToBlock(p.gimbal_base, b.gb);
  b.zero[0] = p.gimbal_zero_offset;
  b.tau_n[0] = p.time_offset_nav_scan;
  b.tau_l[0] = p.time_offset_lidar;
  b.tau_g[0] = p.time_offset_gimbal;
  b.wheel[0] = p.left_radius_scale;
  b.wheel[1] = p.right_radius_scale;
  b.wheel[2] = p.track_scale;
  return b;
}

CalibrationParameters fromBlocks(const Blocks& b) {
  CalibrationParameters p;
  p.nav_laser = blockToPose(b.nav);
  p.gimbal_base = blockToPose(b.gb);
  p.gimbal_zero_offset = b.zero[0];
  p.time_offset_nav_scan = b.tau_n[0];
  p.time_offset_lidar = b.tau_l[0];
  p.time_offset_gimbal = b.tau_g[0];
  p.left_radius_scale = b.wheel[0];
  p.right_radius_scale = b.wheel[1];
  p.track_scale = b.wheel[2];
  return p;
}

Eigen::Vector3d intrinsicsOf(const CalibrationParameters& p) {
  return {p.left_radius_scale, p.right_radius_scale, p.track_scale};
}

// Square-root information of a covariance (upper Cholesky factor of its inverse).
template <int N>
Eigen::Matrix<double, N, N> sqrtInformation(Eigen::Matrix<double, N, N> S) {
  S = 0.5 * (S + S.transpose()).eval();
  S.diagonal().array() += 1e-12;
  const Eigen::Matrix<double, N, N> I = S.inverse();
  return Eigen::LLT<Eigen::Matrix<double, N, N>>(I).matrixU();
}

// Rows x, y, rz of a 6-DoF twist: what a 2D sensor measures.
Eigen::Matrix<double, 3, 6> planarProjection() {
  Eigen::Matrix<double, 3, 6> P = Eigen::Matrix<double, 3, 6>::Zero();
  P(0, 0) = P(1, 1) = P(2, 5) = 1;
  return P;
}

Matrix6d embedPlanar(const Eigen::Matrix3d& S) {
  Matrix6d E = Matrix6d::Zero();
  const int idx[3] = {0, 1, 5};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) E(idx[a], idx[b]) = S(a, b);
  return E;
}

// Everything derived from the data once.
struct Context {
  const CalibrationData* data = nullptr;
  const SensorGeometry* g = nullptr;
  const CalibrationOptions* o = nullptr;
  CalibrationParameters prior;
  WheelOdometryModel wheel;
  std::vector<GimbalSample> gimbal;  // smoothed encoder readings
  LidarTrack track;
  std::vector<Matrix6d> nav_cov, lidar_cov;  // floored step covariances
  std::vector<Interval> nav_iv, lidar_iv, loop_iv;
  std::vector<size_t> planes;
  bool have_nav = false, have_lidar = false, have_loop = false, have_planes = false;

  bool lidarUsed() const { return have_lidar || have_loop || have_planes; }
  bool navUsed() const { return have_nav || have_loop; }
  double readingAt(double t) const { return internal::gimbalReadingAt(gimbal, t); }
  // Encoder range over [t0, t1].
  double readingRange(double t0, double t1) const {
    if (gimbal.empty()) return 0;
    double lo = readingAt(t0), hi = lo;
    auto it = std::lower_bound(gimbal.begin(), gimbal.end(), t0,
                               [](const GimbalSample& s, double t) { return s.stamp < t; });
    for (; it != gimbal.end() && it->stamp <= t1; ++it) lo = std::min(lo, it->angle), hi = std::max(hi, it->angle);
    const double e = readingAt(t1);
    return std::max(hi, e) - std::min(lo, e);
  }
  bool gimbalStill(double t0, double t1) const {
    return data->lidar_gimbal_deskewed || readingRange(t0, t1) <= o->gimbal_still_tolerance;
  }
};

void checkStream(const std::vector<OdometrySample>& s, const char* name) {
  for (size_t k = 0; k < s.size(); ++k) {
    if (!std::isfinite(s[k].stamp) || !s[k].pose.matrix().allFinite())
      throw std::invalid_argument(std::string(name) + " sample " + std::to_string(k) +
                                  " is not finite");
    if (k > 0 && !(s[k].stamp > s[k - 1].stamp))
      throw std::invalid_argument(std::string(name) + " stamps not increasing at sample " +
                                  std::to_string(k));
  }
}

Matrix6d relativeCovariance(const std::vector<OdometrySample>& s, const std::vector<Matrix6d>& cov,
                            size_t i, size_t j) {
  Matrix6d S = Matrix6d::Zero();
  for (size_t k = i + 1; k <= j; ++k) {
    const Eigen::Isometry3d P = s[k].pose.inverse() * s[j].pose;
    const Matrix6d Ad = adjoint(P.inverse());
    S += Ad * cov[k] * Ad.transpose();
  }
  return S;
}

template <typename Ok>
std::vector<Interval> selectIntervals(const std::vector<OdometrySample>& s, double interval,
                                      double stride, Ok ok) {
  std::vector<Interval> out;
  double last = -std::numeric_limits<double>::infinity();
  size_t j = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i].stamp < last + stride - 1e-9) continue;
    j = std::max(j, i + 1);
    while (j < s.size() && s[j].stamp < s[i].stamp + interval - 1e-9) ++j;
    if (j >= s.size()) break;
    bool connected = true;
    for (size_t k = i + 1; k <= j && connected; ++k) connected = s[k].connected;
    if (!connected || !ok(i, j)) continue;
    out.push_back({i, j});
    last = s[i].stamp;
  }
  return out;
}

Context prepare(const CalibrationData& data, const SensorGeometry& g, const CalibrationOptions& o,
                const CalibrationParameters& prior) {
  if (data.wheel.size() < 2)
    throw std::invalid_argument("no wheel odometry (" + std::to_string(data.wheel.size()) +
                                " samples): it is the calibration's reference");
  checkStream(data.wheel, "wheel odometry");
  checkStream(data.nav, "nav-LiDAR odometry");
  checkStream(data.lidar, "gimbal-LiDAR odometry");
  if (data.nav.size() < 3 && data.lidar.size() < 3)
    throw std::invalid_argument("neither nav-LiDAR nor gimbal-LiDAR odometry has data");
  if (!(o.interval > 0) || !(o.stride > 0))
    throw std::invalid_argument("interval and stride must be > 0");
  Context c;
  c.data = &data;
  c.g = &g;
  c.o = &o;
  c.prior = prior;
  c.wheel = WheelOdometryModel(data.wheel, g.wheel_track);
  // Encoder readings: sorted, smoothed (+-5 samples) so that the noise of a
  // held gimbal does not pose as rate information.
  std::vector<GimbalSample> raw = data.gimbal;
  raw.erase(std::remove_if(raw.begin(), raw.end(),
                           [](const GimbalSample& s) { return !std::isfinite(s.stamp) || !std::isfinite(s.angle); }),
            raw.end());
  std::sort(raw.begin(), raw.end(), [](const GimbalSample& a, const GimbalSample& b) { return a.stamp < b.stamp; });
  raw.erase(std::unique(raw.begin(), raw.end(), [](const GimbalSample& a, const GimbalSample& b) { return a.stamp == b.stamp; }),
            raw.end());
  c.gimbal = raw;
  const int h = 5;
  for (int k = 0; k < static_cast<int>(raw.size()); ++k) {
    const int a = std::max(0, k - h), b = std::min(static_cast<int>(raw.size()) - 1, k + h);
    double sum = 0;
    for (int i = a; i <= b; ++i) sum += raw[i].angle;
    c.gimbal[k].angle = sum / (b - a + 1);
  }
  if (c.gimbal.empty()) c.gimbal.push_back({0.0, 0.0});  // no gimbal topic: reading 0

  const NoiseModel& nm = o.noise;
  auto floored = [](const std::vector<OdometrySample>& s, double t_floor, double r_floor, bool planar) {
    std::vector<Matrix6d> out(s.size(), Matrix6d::Zero());
    for (size_t k = 0; k < s.size(); ++k) {
      Matrix6d S = s[k].step_covariance;
      if (!S.allFinite()) S.setZero();
      for (int d = 0; d < 6; ++d) {
        const bool rot = d >= 3;
        if (planar && (d == 2 || d == 3 || d == 4)) continue;
        const double f = rot ? r_floor : t_floor;
        S(d, d) = std::max(S(d, d), f * f);
      }
      out[k] = S;
    }
    return out;
  };
  c.nav_cov = floored(data.nav, nm.nav_xy_per_step, nm.nav_yaw_per_step, true);
  c.lidar_cov = floored(data.lidar, nm.lidar_xyz_per_step, nm.lidar_rot_per_step, false);

  const double m = o.estimate_time_offsets ? o.max_time_offset : 0.02;
  auto wheel_ok = [&](double s0, double s1) { return c.wheel.covers(s0 - m, s1 + m); };
  if (o.use_nav && data.nav.size() >= 3)
    c.nav_iv = selectIntervals(data.nav, o.interval, o.stride, [&](size_t i, size_t j) {
      return wheel_ok(data.nav[i].stamp, data.nav[j].stamp);
    });
  if (data.lidar.size() >= 3) {
    c.track.build(data.lidar);
    if (o.use_lidar)
      c.lidar_iv = selectIntervals(data.lidar, o.interval, o.stride, [&](size_t i, size_t j) {
        return wheel_ok(data.lidar[i].stamp, data.lidar[j].stamp) &&
               c.gimbalStill(data.lidar[i].stamp - m, data.lidar[j].stamp + m);
      });
    if (o.use_loop && data.nav.size() >= 3) {
      const double t_first = data.lidar.front().stamp + m, t_last = data.lidar.back().stamp - m;
      c.loop_iv = selectIntervals(data.nav, o.interval, o.stride, [&](size_t i, size_t j) {
        const double s0 = data.nav[i].stamp, s1 = data.nav[j].stamp;
        if (s0 < t_first || s1 > t_last) return false;
        // The bracketing gimbal-LiDAR samples must be one connected track.
        const size_t a = c.track.segment(s0 - m), b = c.track.segment(s1 + m) + 1;
        for (size_t k = a + 1; k <= b; ++k)
          if (!data.lidar[k].connected) return false;
        return c.gimbalStill(s0 - m, s1 + m);
      });
    }
  }
  if (o.use_ground_plane) {
    double last = -std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < data.ground.size(); ++k) {
      const auto& p = data.ground[k];
      if (!std::isfinite(p.stamp) || !p.normal.allFinite() || !std::isfinite(p.d)) continue;
      if (p.stamp < last + o.ground_plane_stride - 1e-9) continue;
      if (!c.gimbalStill(p.stamp - 0.12 - m, p.stamp + 0.12 + m)) continue;
      c.planes.push_back(k);
      last = p.stamp;
    }
  }
  c.have_nav = c.nav_iv.size() >= 3;
  c.have_lidar = c.lidar_iv.size() >= 3;
  c.have_loop = c.loop_iv.size() >= 3;
  c.have_planes = c.planes.size() >= 3;
  if (!c.have_nav && !c.have_lidar)
    throw std::invalid_argument(
        "no usable hand-eye interval: the sensor odometries do not overlap the wheel odometry "
        "(or the gimbal never stood still in sweeps that were not deskewed)");
  return c;
}

// Which coordinates are estimated at all.
std::vector<bool> activeCoordinates(const Context& c) {
  std::vector<bool> a(kNumParams, false);
  const bool tau = c.o->estimate_time_offsets;
  for (int i = kNavX; i <= kNavYaw; ++i) a[i] = c.navUsed();
  for (int i = kGimbalX; i <= kGimbalZeroOffset; ++i) a[i] = c.lidarUsed();
  a[kTimeOffsetNavScan] = tau && c.navUsed();
  a[kTimeOffsetLidar] = tau && c.lidarUsed();
  a[kTimeOffsetGimbal] = tau && c.lidarUsed() && c.data->gimbal.size() >= 2;
  for (int i = kLeftRadiusScale; i <= kTrackScale; ++i)
    a[i] = c.o->estimate_wheel_intrinsics && (c.have_nav || c.have_lidar);
  return a;
}

// ---------------------------------------------------------------- closed form

double sensorWheelOffset(const Context& c, const std::vector<OdometrySample>& s, bool planar,
                         std::vector<std::string>* log, const char* name) {
  std::vector<double> stamps, rates;
  std::vector<Eigen::Vector3d> w;
  for (size_t k = 1; k < s.size(); ++k) {
    if (!s[k].connected) continue;
    const double dt = s[k].stamp - s[k - 1].stamp;
    const Eigen::Isometry3d d = s[k - 1].pose.inverse() * s[k].pose;
    stamps.push_back(0.5 * (s[k].stamp + s[k - 1].stamp));
    w.push_back(planar ? Eigen::Vector3d(0, 0, planarFromPose(d).z() / dt) : logSO3(d.linear()) / dt);
  }
  // Signed rate about the dominant rotation axis.
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& x : w) C += x * x.transpose();
  const Eigen::Vector3d axis = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(C).eigenvectors().col(2);
  for (const auto& x : w) rates.push_back(x.dot(axis));
  auto ref = [&](double t) { return c.wheel.velocity(t).y(); };
  double corr0 = 0;
  for (size_t k = 0; k < stamps.size(); ++k) corr0 += rates[k] * ref(stamps[k]);
  if (corr0 < 0)
    for (double& r : rates) r = -r;
  double score = 0;
  const double tau = estimateTimeOffset(stamps, rates, ref, c.o->max_time_offset, &score);
  if (log) {
    std::ostringstream m;
    m << name << " time offset by rate cross-correlation: " << tau * 1e3 << " ms (correlation "
      << score << ")";
    log->push_back(m.str());
  }
  return score > 0.3 ? tau : 0.0;
}

// Nominal wheel travel split at the interval's ends.
void wheelTravel(const WheelOdometryModel& w, double t0, double t1, PlanarOdometryInterval* iv) {
  for (const auto& s : w.steps()) {
    if (s.t1 <= t0) continue;
    if (s.t0 >= t1) break;
    const double f = (std::min(s.t1, t1) - std::max(s.t0, t0)) / (s.t1 - s.t0);
    iv->wheel_travel.emplace_back(f * s.right, f * s.left);
    iv->chord_error.push_back(f * s.chord_error);
  }
}

CalibrationParameters closedForm(const Context& c, std::vector<std::string>* log) {
  const CalibrationData& d = *c.data;
  const CalibrationOptions& o = *c.o;
  const SensorGeometry& g = *c.g;
  CalibrationParameters p = c.prior;
  if (o.estimate_time_offsets) {
    if (c.navUsed()) p.time_offset_nav_scan = sensorWheelOffset(c, d.nav, true, log, "nav_scan");
    if (c.lidarUsed() && d.lidar.size() > 10)
      p.time_offset_lidar = sensorWheelOffset(c, d.lidar, false, log, "velodyne_points");
  }
  Eigen::Vector3d intr = intrinsicsOf(c.prior);
  if (c.have_nav) {
    std::vector<PlanarOdometryInterval> ivs;
    for (const auto& iv : c.nav_iv) {
      PlanarOdometryInterval x;
      x.sensor_motion = planarFromPose(d.nav[iv.i].pose.inverse() * d.nav[iv.j].pose);
      wheelTravel(c.wheel, d.nav[iv.i].stamp - p.time_offset_nav_scan,
                  d.nav[iv.j].stamp - p.time_offset_nav_scan, &x);
      ivs.push_back(std::move(x));
    }
    const PlanarOdometryCalibration pc = solvePlanarOdometryCalibration(ivs, g.wheel_track);
    if (pc.ok) {
      if (o.estimate_wheel_intrinsics) intr = pc.intrinsics;
      // Planar pose of the laser in base_link; its tilt and height stay at the prior.
      const Eigen::Isometry3d prior_base = g.navPose(c.prior);
      const Eigen::Vector3d rpy = rpyFromRotation(prior_base.linear());
      const Eigen::Isometry3d X = poseFromXyzRpy(
          Eigen::Vector3d(pc.sensor.x(), pc.sensor.y(), prior_base.translation().z()),
          Eigen::Vector3d(rpy.x(), rpy.y(), pc.sensor.z()));
      p.nav_laser = g.base_T_nav_parent.inverse() * X;
      if (log) {
        std::ostringstream m;
        m << "Censi closed form: nav_laser x " << pc.sensor.x() << " y " << pc.sensor.y()
          << " yaw " << pc.sensor.z() * 180 / M_PI << " deg; wheel scales " << pc.intrinsics.transpose();
        log->push_back(m.str());
      }
    } else if (log) {
      log->push_back("Censi closed form failed: " + pc.message + "; nav_laser starts at the URDF");
    }
  }
  p.left_radius_scale = intr.x();
  p.right_radius_scale = intr.y();
  p.track_scale = intr.z();

  if (c.have_lidar) {
    // Hand-eye per gimbal hold (readings clustered at 0.5 deg).
    std::map<long, std::vector<const Interval*>> holds;
    for (const auto& iv : c.lidar_iv) {
      const double r = c.readingAt(d.lidar[iv.i].stamp - p.time_offset_lidar);
      holds[std::lround(r / (0.5 * M_PI / 180))].push_back(&iv);
    }
    std::vector<std::pair<double, Eigen::Isometry3d>> per_hold;
    for (const auto& [key, ivs] : holds) {
      if (ivs.size() < 8) continue;
      std::vector<MotionPair> pairs;
      double reading = 0;
      for (const Interval* iv : ivs) {
        MotionPair mp;
        mp.A = poseFromPlanar(c.wheel.relativeMotion(d.lidar[iv->i].stamp - p.time_offset_lidar,
                                                     d.lidar[iv->j].stamp - p.time_offset_lidar, intr));
        mp.B = d.lidar[iv->i].pose.inverse() * d.lidar[iv->j].pose;
        pairs.push_back(mp);
        reading += c.readingAt(d.lidar[iv->i].stamp - p.time_offset_lidar);
      }
      reading /= static_cast<double>(ivs.size());
      std::vector<Eigen::Vector3d> normals;
      double z = g.lidarPose(c.prior, reading).translation().z(), dsum = 0;
      for (size_t k : c.planes) {
        const auto& pl = d.ground[k];
        if (std::abs(c.readingAt(pl.stamp - p.time_offset_lidar) - reading) > 0.5 * M_PI / 180) continue;
        normals.push_back(pl.normal);
        dsum += pl.d;
      }
      if (!normals.empty()) z = dsum / static_cast<double>(normals.size());
      const HandEyeSolution sol = solveHandEye(pairs, z, normals);
      if (!sol.ok) continue;
      per_hold.emplace_back(reading, sol.X);
      if (log) {
        std::ostringstream m;
        m << "hand-eye at gimbal reading " << reading * 180 / M_PI << " deg (" << pairs.size()
          << " intervals, " << normals.size() << " floor planes): velodyne at "
          << sol.X.translation().transpose() << " rpy(deg) "
          << (rpyFromRotation(sol.X.linear()) * 180 / M_PI).transpose();
        log->push_back(m.str());
      }
    }
    const int held = gimbalGaugeCoordinate(g, c.prior.gimbal_base);
    const GimbalSplit split = splitGimbalChain(per_hold, g, c.prior.gimbal_base, held);
    if (split.ok) {
      p.gimbal_base = split.gimbal_base;
      p.gimbal_zero_offset = split.zero_offset;
    } else if (log) {
      log->push_back("no gimbal hold with enough turning: gimbal starts at the URDF");
    }
  }
  return p;
}

// ---------------------------------------------------------------- solving

// Each residual's covariance is a * S + b * W: S the sensor odometry's part,
// W the other stream's (wheels, the second LiDAR, floor flatness). (a, b) are
// re-estimated per group after the first solve (variance components).
using Components = std::array<Eigen::Vector2d, kNumGroups>;

struct StageSetup {
  bool weak_prior = true;
  std::vector<int> holds;
  Components components{{Eigen::Vector2d::Ones(), Eigen::Vector2d::Ones(), Eigen::Vector2d::Ones(),
                         Eigen::Vector2d::Ones()}};
  bool want_information = false, want_covariance = false;
  bool solve = true;  // false: only evaluate (information) at the start values
  bool estimate_components = true;
};

struct StageResult {
  CalibrationParameters params;
  ceres::Solver::Summary summary;
  Components components;  // re-estimated (a, b) per group
  std::array<int, kNumGroups> count{{0, 0, 0, 0}};
  Eigen::MatrixXd information;  // coordinates
  Eigen::MatrixXd covariance;   // coordinates
  bool covariance_ok = false;
};

// d(tangent)/d(coordinates) of a pose block: Ceres' quaternion tangent is half
// the left rotation vector; the Euclidean part is the translation itself.
Eigen::Matrix<double, 6, 6> poseTangentFromCoordinates(const double* block) {
  const Eigen::Vector3d rpy = rpyFromRotation(blockToPose(block).linear());
  Eigen::Matrix<double, 6, 6> D = Eigen::Matrix<double, 6, 6>::Zero();
  D.block<3, 3>(0, 3) = 0.5 * rpyToLeftRotationJacobian(rpy);
  D.block<3, 3>(3, 0) = Eigen::Matrix3d::Identity();
  return D;
}

StageResult runStage(const Context& c, const CalibrationParameters& start, const StageSetup& setup) {
  const CalibrationData& d = *c.data;
  const CalibrationOptions& o = *c.o;
  const SensorGeometry& g = *c.g;
  Blocks b = toBlocks(start);
  const Eigen::Vector3d intr = intrinsicsOf(start);
  ceres::Problem problem;
  std::array<std::vector<ceres::ResidualBlockId>, kNumGroups> ids;
  const double overlap = std::min(1.0, o.stride / o.interval);
  const Eigen::Matrix<double, 3, 6> P = planarProjection();

  // Per residual: its block id and the two covariance parts.
  struct Noise {
    Eigen::MatrixXd S, W;
  };
  std::array<std::vector<Noise>, kNumGroups> noise;
  auto whiten = [&](int group, const Eigen::MatrixXd& S, const Eigen::MatrixXd& W) {
    noise[group].push_back({S, W});
    const Eigen::Vector2d& k = setup.components[group];
    return Eigen::MatrixXd(k.x() * S + k.y() * W);
  };
  // Gimbal still to 1e-4 rad (0.006 deg): the cheaper residual forms are exact enough.
  auto still = [&](double t0, double t1) { return c.readingRange(t0, t1) <= 1e-4; };
  const double m = o.estimate_time_offsets ? o.max_time_offset : 0.02;

  for (const auto& iv : (c.have_nav ? c.nav_iv : std::vector<Interval>{})) {
    const double s0 = d.nav[iv.i].stamp, s1 = d.nav[iv.j].stamp;
    const Eigen::Isometry3d B =
        poseFromPlanar(planarFromPose(d.nav[iv.i].pose.inverse() * d.nav[iv.j].pose));
    const Eigen::Matrix3d SB = P * relativeCovariance(d.nav, c.nav_cov, iv.i, iv.j) * P.transpose();
    const Eigen::Matrix3d SA = c.wheel.relativeCovariance(s0 - start.time_offset_nav_scan,
                                                          s1 - start.time_offset_nav_scan, intr, o.noise);
    const Matrix6d Ad = adjoint(g.navPose(start).inverse());
    const Eigen::Matrix3d S = whiten(kGroupNav, SB, P * Ad * embedPlanar(SA) * Ad.transpose() * P.transpose());
    auto* cost = new ceres::AutoDiffCostFunction<NavWheelResidual, 3, 3, 1, 7>(
        new NavWheelResidual(&c.wheel, s0, s1, B, sqrtInformation<3>(S), &g));
    ids[kGroupNav].push_back(problem.AddResidualBlock(
        cost, new ceres::ScaledLoss(new ceres::HuberLoss(kHuber3), overlap, ceres::TAKE_OWNERSHIP),
        b.wheel, b.tau_n, b.nav));
  }
  for (const auto& iv : (c.have_lidar ? c.lidar_iv : std::vector<Interval>{})) {
    const double s0 = d.lidar[iv.i].stamp, s1 = d.lidar[iv.j].stamp;
    const Eigen::Isometry3d B = d.lidar[iv.i].pose.inverse() * d.lidar[iv.j].pose;
    const Matrix6d SB = relativeCovariance(d.lidar, c.lidar_cov, iv.i, iv.j);
    const Eigen::Matrix3d SA = c.wheel.relativeCovariance(s0 - start.time_offset_lidar,
                                                          s1 - start.time_offset_lidar, intr, o.noise);
    const double reading1 = c.readingAt(s1 - start.time_offset_lidar + start.time_offset_gimbal);
    const Matrix6d Ad = adjoint(g.lidarPose(start, reading1).inverse());
    const Matrix6d S = whiten(kGroupLidar, SB, Ad * embedPlanar(SA) * Ad.transpose());
    auto* cost = new ceres::AutoDiffCostFunction<LidarWheelResidual, 6, 3, 1, 7, 1, 1>(
        new LidarWheelResidual(&c.wheel, s0, s1, B, sqrtInformation<6>(S), &g, &c.gimbal,
                               still(s0 - m, s1 + m)));
    ids[kGroupLidar].push_back(problem.AddResidualBlock(
        cost, new ceres::ScaledLoss(new ceres::HuberLoss(kHuber6), overlap, ceres::TAKE_OWNERSHIP),
        b.wheel, b.tau_l, b.gb, b.zero, b.tau_g));
  }
  for (const auto& iv : (c.have_loop ? c.loop_iv : std::vector<Interval>{})) {
    const double s0 = d.nav[iv.i].stamp, s1 = d.nav[iv.j].stamp;
    const Eigen::Isometry3d B =
        poseFromPlanar(planarFromPose(d.nav[iv.i].pose.inverse() * d.nav[iv.j].pose));
    const Eigen::Matrix3d SB = P * relativeCovariance(d.nav, c.nav_cov, iv.i, iv.j) * P.transpose();
    const double shift = start.time_offset_lidar - start.time_offset_nav_scan;
    const size_t a = c.track.segment(s0 + shift), e = c.track.segment(s1 + shift) + 1;
    const Matrix6d SV = relativeCovariance(d.lidar, c.lidar_cov, a, e);
    const double reading1 = c.readingAt(s1 - start.time_offset_nav_scan + start.time_offset_gimbal);
    const Matrix6d Ad = adjoint(g.navPose(start).inverse() * g.lidarPose(start, reading1));
    const Eigen::Matrix3d S = whiten(kGroupLoop, SB, P * Ad * SV * Ad.transpose() * P.transpose());
    auto* cost = new ceres::AutoDiffCostFunction<NavLidarLoopResidual, 3, 7, 7, 1, 1, 1, 1>(
        new NavLidarLoopResidual(s0, s1, B, sqrtInformation<3>(S), &g, &c.gimbal, &c.track,
                                 still(c.track.stamps[a] - m, c.track.stamps[e] + m)));
    ids[kGroupLoop].push_back(problem.AddResidualBlock(
        cost, new ceres::ScaledLoss(new ceres::HuberLoss(kHuber3), overlap, ceres::TAKE_OWNERSHIP),
        b.nav, b.gb, b.zero, b.tau_n, b.tau_l, b.tau_g));
  }
  for (size_t k : (c.have_planes ? c.planes : std::vector<size_t>{})) {
    const GroundPlaneObservation& pl = d.ground[k];
    const double reading = c.readingAt(pl.stamp - start.time_offset_lidar + start.time_offset_gimbal);
    const Eigen::Isometry3d X = g.lidarPose(start, reading);
    const Eigen::Matrix3d R = X.linear();
    Eigen::Matrix<double, 3, 4> J = Eigen::Matrix<double, 3, 4>::Zero();
    J.block<1, 3>(0, 0) = (R.transpose() * Eigen::Vector3d::UnitX()).transpose();
    J.block<1, 3>(1, 0) = (R.transpose() * Eigen::Vector3d::UnitY()).transpose();
    J.block<1, 3>(2, 0) = -(R.transpose() * X.translation()).transpose();
    J(2, 3) = 1;
    const Eigen::Matrix3d floor = Eigen::Vector3d(o.noise.floor_tilt * o.noise.floor_tilt,
                                                  o.noise.floor_tilt * o.noise.floor_tilt,
                                                  o.noise.floor_height * o.noise.floor_height)
                                      .asDiagonal();
    const Eigen::Matrix3d S = whiten(kGroupPlane, J * pl.covariance * J.transpose(), floor);
    auto* cost = new ceres::AutoDiffCostFunction<GroundPlaneResidual, 3, 7, 1, 1, 1>(
        new GroundPlaneResidual(pl.stamp, pl.normal.normalized(), pl.d, sqrtInformation<3>(S), &g,
                                &c.gimbal));
    ids[kGroupPlane].push_back(
        problem.AddResidualBlock(cost, new ceres::HuberLoss(kHuber3), b.gb, b.zero, b.tau_l, b.tau_g));
  }

  using PoseManifold = ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>>;
  for (double* pose : {b.nav, b.gb})
    if (problem.HasParameterBlock(pose)) problem.SetManifold(pose, new PoseManifold());

  // Which coordinates are free in this stage.
  const std::vector<bool> active = activeCoordinates(c);
  std::vector<bool> held(kNumParams, false);
  for (int h : setup.holds) held[h] = true;
  auto block_of = [&](int p) -> double* {
    if (p <= kNavYaw) return b.nav;
    if (p <= kGimbalYaw) return b.gb;
    if (p == kGimbalZeroOffset) return b.zero;
    if (p == kTimeOffsetNavScan) return b.tau_n;
    if (p == kTimeOffsetLidar) return b.tau_l;
    if (p == kTimeOffsetGimbal) return b.tau_g;
    return b.wheel;
  };
  // Scalars that are held or inactive are simply constant.
  for (int p : {kGimbalZeroOffset, kTimeOffsetNavScan, kTimeOffsetLidar, kTimeOffsetGimbal})
    if (problem.HasParameterBlock(block_of(p)) && (held[p] || !active[p]))
      problem.SetParameterBlockConstant(block_of(p));
  if (problem.HasParameterBlock(b.wheel)) {
    const bool all_fixed = (held[kLeftRadiusScale] || !active[kLeftRadiusScale]) &&
                           (held[kRightRadiusScale] || !active[kRightRadiusScale]) &&
                           (held[kTrackScale] || !active[kTrackScale]);
    if (all_fixed) problem.SetParameterBlockConstant(b.wheel);
  }
  const Eigen::VectorXd prior_v = c.prior.toVector();
  for (int p = 0; p < kNumParams; ++p) {
    double* blk = block_of(p);
    if (!problem.HasParameterBlock(blk) || problem.IsParameterBlockConstant(blk)) continue;
    const bool hold = held[p] || !active[p];
    if (!hold && !setup.weak_prior) continue;
    const double w = (hold ? kHoldStrength : 1.0) / o.prior_sigma.sigma(p);
    if (p <= kGimbalYaw) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<MountCoordinatePrior, 1, 7>(
                                   new MountCoordinatePrior(p % 6, prior_v[p], w)),
                               nullptr, blk);
    } else {
      if (p >= kLeftRadiusScale)
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ScalarPrior, 1, 3>(
                                     new ScalarPrior(p - kLeftRadiusScale, prior_v[p], w)),
                                 nullptr, blk);
      else
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ScalarPrior, 1, 1>(
                                     new ScalarPrior(0, prior_v[p], w)),
                                 nullptr, blk);
    }
  }

  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.max_iterations;
  so.num_threads = std::max(1, o.threads);
  // The cost is only piecewise smooth (20 ms wheel steps, encoder samples,
  // Huber): past a relative change of 1e-6 the steps are noise.
  so.function_tolerance = 1e-6;
  so.parameter_tolerance = 1e-8;
  so.gradient_tolerance = 1e-10;
  if (std::getenv("ROBOBIM_CALIB_CHECK_GRADIENTS")) {
    so.check_gradients = true;
    so.gradient_check_relative_precision = 1e-4;
  }
  if (std::getenv("ROBOBIM_CALIB_PROGRESS")) so.minimizer_progress_to_stdout = true;
  StageResult out;
  out.components = setup.components;
  if (setup.solve) ceres::Solve(so, &problem, &out.summary);
  out.params = fromBlocks(b);
  if (o.verbose && setup.solve)
    fprintf(stderr, "[calibration] solve: %s\n  residual eval %.3f s, jacobian eval %.3f s, linear solver %.3f s, total %.3f s\n",
            out.summary.BriefReport().c_str(), out.summary.residual_evaluation_time_in_seconds,
            out.summary.jacobian_evaluation_time_in_seconds, out.summary.linear_solver_time_in_seconds,
            out.summary.total_time_in_seconds);

  // Variance components per group: the EM fixed point of
  // a <- a * e'C^-1 S C^-1 e / tr(C^-1 S) (likewise b), C = a S + b W, on the
  // unwhitened residuals e at the solution, outliers clipped at the 99%
  // chi-square quantile.
  for (int gi = 0; gi < kNumGroups && setup.solve && setup.estimate_components; ++gi) {
    const int dim = gi == kGroupLidar ? 6 : 3;
    const double clip = dim == 6 ? 16.81 : 11.34;
    std::vector<Eigen::VectorXd> e;
    for (size_t r = 0; r < ids[gi].size(); ++r) {
      double cost = 0;
      Eigen::VectorXd rw(dim);
      problem.EvaluateResidualBlock(ids[gi][r], false, &cost, rw.data(), nullptr);
      const Eigen::Vector2d& k = setup.components[gi];
      const Eigen::MatrixXd C = k.x() * noise[gi][r].S + k.y() * noise[gi][r].W;
      // r = U e with U the upper Cholesky factor of C^-1.
      const Eigen::MatrixXd U = Eigen::LLT<Eigen::MatrixXd>(
          (C + 1e-12 * Eigen::MatrixXd::Identity(dim, dim)).inverse()).matrixU();
      e.push_back(U.triangularView<Eigen::Upper>().solve(rw));
    }
    out.count[gi] = static_cast<int>(e.size());
    Eigen::Vector2d ab = setup.components[gi];
    if (e.size() >= 10) {
      for (int it = 0; it < 40; ++it) {
        double na = 0, nb = 0, da = 0, db = 0;
        for (size_t r = 0; r < e.size(); ++r) {
          const Eigen::MatrixXd C = ab.x() * noise[gi][r].S + ab.y() * noise[gi][r].W +
                                    1e-12 * Eigen::MatrixXd::Identity(dim, dim);
          const Eigen::MatrixXd Ci = C.inverse();
          const Eigen::VectorXd u = Ci * e[r];
          const double q = e[r].dot(u), w = q > clip ? clip / q : 1.0;
          na += w * u.dot(noise[gi][r].S * u);
          nb += w * u.dot(noise[gi][r].W * u);
          da += (Ci * noise[gi][r].S).trace();
          db += (Ci * noise[gi][r].W).trace();
        }
        const Eigen::Vector2d next(da > 1e-300 ? ab.x() * na / da : ab.x(),
                                   db > 1e-300 ? ab.y() * nb / db : ab.y());
        const Eigen::Vector2d clamped = next.cwiseMax(1e-4).cwiseMin(1e4);
        const bool done = ((clamped - ab).array().abs() < 1e-3 * ab.array()).all();
        ab = clamped;
        if (done) break;
      }
    }
    out.components[gi] = ab;
  }

  // Ordered parameter blocks with their coordinate ranges.
  struct BlockInfo {
    double* ptr;
    int first, size;  // coordinates
    bool pose;
  };
  std::vector<BlockInfo> blocks;
  const BlockInfo all[] = {{b.nav, kNavX, 6, true},          {b.gb, kGimbalX, 6, true},
                           {b.zero, kGimbalZeroOffset, 1, false}, {b.tau_n, kTimeOffsetNavScan, 1, false},
                           {b.tau_l, kTimeOffsetLidar, 1, false}, {b.tau_g, kTimeOffsetGimbal, 1, false},
                           {b.wheel, kLeftRadiusScale, 3, false}};
  for (const auto& bi : all)
    if (problem.HasParameterBlock(bi.ptr) && !problem.IsParameterBlockConstant(bi.ptr)) blocks.push_back(bi);
  auto coordinateMap = [&](Eigen::MatrixXd* D, int* tangent_size) {
    int nt = 0;
    for (const auto& bi : blocks) nt += bi.size;
    *tangent_size = nt;
    D->setZero(nt, kNumParams);
    int col = 0;
    for (const auto& bi : blocks) {
      if (bi.pose) D->block(col, bi.first, 6, 6) = poseTangentFromCoordinates(bi.ptr);
      else D->block(col, bi.first, bi.size, bi.size).setIdentity();
      col += bi.size;
    }
  };

  if (setup.want_information) {
    // Information of the data residuals (no prior) as this stage weighs them.
    Eigen::MatrixXd D;
    int nt = 0;
    coordinateMap(&D, &nt);
    out.information = Eigen::MatrixXd::Zero(kNumParams, kNumParams);
    for (int gi = 0; gi < kNumGroups; ++gi) {
      if (ids[gi].empty()) continue;
      ceres::Problem::EvaluateOptions eo;
      for (const auto& bi : blocks) eo.parameter_blocks.push_back(bi.ptr);
      eo.residual_blocks = ids[gi];
      eo.num_threads = std::max(1, o.threads);
      ceres::CRSMatrix crs;
      problem.Evaluate(eo, nullptr, nullptr, nullptr, &crs);
      Eigen::MatrixXd Ht = Eigen::MatrixXd::Zero(nt, nt);
      for (int r = 0; r < crs.num_rows; ++r)
        for (int a = crs.rows[r]; a < crs.rows[r + 1]; ++a)
          for (int bb = crs.rows[r]; bb < crs.rows[r + 1]; ++bb)
            Ht(crs.cols[a], crs.cols[bb]) += crs.values[a] * crs.values[bb];
      out.information += D.transpose() * Ht * D;
    }
  }
  if (setup.want_covariance && !blocks.empty()) {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;
    co.num_threads = std::max(1, o.threads);
    ceres::Covariance cov(co);
    std::vector<const double*> ptrs;
    for (const auto& bi : blocks) ptrs.push_back(bi.ptr);
    if (cov.Compute(ptrs, &problem)) {
      Eigen::MatrixXd D;
      int nt = 0;
      coordinateMap(&D, &nt);
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> St(nt, nt);
      if (cov.GetCovarianceMatrixInTangentSpace(ptrs, St.data())) {
        // Coordinates = pinv(D) tangent: D is block diagonal and invertible on the used blocks.
        const Eigen::MatrixXd Dp = D.completeOrthogonalDecomposition().pseudoInverse();
        out.covariance = Dp * St * Dp.transpose();
        out.covariance_ok = true;
      }
    }
  }
  return out;
}

}  // namespace

CalibrationParameters closedFormInitialization(const CalibrationData& data,
                                               const SensorGeometry& geometry,
                                               const CalibrationParameters& prior,
                                               const CalibrationOptions& options,
                                               std::vector<std::string>* log) {
  const Context c = prepare(data, geometry, options, prior);
  return closedForm(c, log);
}

CalibrationResult calibrate(const CalibrationData& data, const SensorGeometry& geometry,
                            const CalibrationParameters& prior, const CalibrationOptions& options) {
  const auto t_start = std::chrono::steady_clock::now();
  CalibrationResult res;
  const Context c = prepare(data, geometry, options, prior);
  std::vector<std::string> log;
  res.initial = closedForm(c, &log);
  if (options.verbose)
    for (const auto& l : log) fprintf(stderr, "[calibration] %s\n", l.c_str());

  // Weak prior; then the residual variances re-estimated per group, and the
  // observability analysis on the data's information at that solution as
  // the final solve will weigh it.
  StageSetup s1;
  // Directions that are unobservable by construction are held in the first
  // solve (a weak prior alone leaves flat, curved valleys that Gauss-Newton
  // crawls along): the rotation of gimbal_base about the gimbal axis, which
  // forms an exact gauge with the zero offset, and z, roll, pitch of the 2D
  // nav LiDAR (planar scan matching sees them at second order at most). The
  // observability analysis below decides from the data alone, so whatever
  // it finds observable is estimated in the final solve.
  if (c.lidarUsed()) s1.holds.push_back(kGimbalX + gimbalGaugeCoordinate(geometry, prior.gimbal_base));
  if (c.navUsed()) s1.holds.insert(s1.holds.end(), {kNavZ, kNavRoll, kNavPitch});
  const StageResult r1 = runStage(c, res.initial, s1);
  StageSetup s2;
  s2.components = r1.components;
  s2.solve = false;
  s2.want_information = true;
  const StageResult r2 = runStage(c, r1.params, s2);
  if (options.verbose)
    for (int gi = 0; gi < kNumGroups; ++gi)
      fprintf(stderr, "[calibration] %-15s %5d residuals, variance components sensor %.3g, other %.3g\n",
              groupName(gi), r1.count[gi], r1.components[gi].x(), r1.components[gi].y());

  const std::vector<bool> active = activeCoordinates(c);
  ObservabilityAnalysis obs =
      analyzeObservability(r2.information, options.prior_sigma, options.observability_ratio, active);
  // A 2D scan matcher measures planar motion only: the nav LiDAR's z, roll
  // and pitch enter the residuals at second order at most, so the spectrum
  // may call one of them observable on noise alone (seen on 1 in 5 simulated
  // drives for roll). They are held by design, not by the data.
  if (c.navUsed())
    for (int p : {kNavZ, kNavRoll, kNavPitch})
      if (obs.observable[p]) {
        obs.observable[p] = false;
        obs.held.push_back(p);
        obs.weak_directions.push_back(std::string(paramName(p)) + " (2D LiDAR: planar motion only, held by design)");
      }

  // Final solve: data only, re-weighted, unobservable coordinates held at the prior.
  StageSetup s3;
  s3.components = r1.components;
  s3.weak_prior = false;
  s3.estimate_components = false;
  s3.holds = obs.held;
  s3.want_covariance = true;
  Eigen::VectorXd v = r1.params.toVector();
  const Eigen::VectorXd pv = prior.toVector();
  for (int h : obs.held) v[h] = pv[h];
  const StageResult r3 = runStage(c, CalibrationParameters::fromVector(v), s3);

  Eigen::VectorXd est = r3.params.toVector();
  for (int h : obs.held) est[h] = pv[h];
  res.params = CalibrationParameters::fromVector(est);
  res.covariance = r3.covariance_ok ? r3.covariance : Eigen::MatrixXd::Zero(kNumParams, kNumParams);
  for (int p = 0; p < kNumParams; ++p) {
    ParameterEstimate& e = res.estimates[p];
    e.value = est[p];
    e.observable = obs.observable[p];
    e.sigma = e.observable && r3.covariance_ok ? std::sqrt(std::max(0.0, r3.covariance(p, p)))
                                               : options.prior_sigma.sigma(p);
  }
  res.information_spectrum = obs.spectrum;
  res.unobservable_directions = obs.weak_directions;

  res.drive = summarizeDrive(data, options);
  res.drive.nav_intervals = static_cast<int>(c.have_nav ? c.nav_iv.size() : 0);
  res.drive.lidar_intervals = static_cast<int>(c.have_lidar ? c.lidar_iv.size() : 0);
  res.drive.loop_intervals = static_cast<int>(c.have_loop ? c.loop_iv.size() : 0);
  res.drive.ground_planes = static_cast<int>(c.have_planes ? c.planes.size() : 0);
  res.verdict = driveVerdict(res.drive, obs.observable, options, c.navUsed(), c.lidarUsed(), &res.notes);
  res.drive_ok = res.verdict.empty();

  res.iterations = static_cast<int>(r1.summary.iterations.size() + r3.summary.iterations.size());
  res.initial_cost = r1.summary.initial_cost;
  res.final_cost = r3.summary.final_cost;
  res.termination = ceres::TerminationTypeToString(r3.summary.termination_type);
  res.runtime = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return res;
}

}  // namespace calibration
}  // namespace robobim
