#include "robobim/calibration/frontend.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace robobim {
namespace calibration {

namespace {

Eigen::Isometry3d planarPose(double x, double y, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, 0);
  return T;
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(3);
  s << std::fixed << v;
  return s.str();
}

}  // namespace

bool fitFloorPlane(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector4d& guess, double gate,
                   double fine_gate, double max_range, int min_points, GroundPlaneObservation* out,
                   std::string* why) {
  Eigen::Vector3d n = guess.head<3>();
  const double nn = n.norm();
  if (!(nn > 0) || !guess.allFinite()) {
    if (why) *why = "invalid floor guess";
    return false;
  }
  n /= nn;
  double d = guess[3] / nn;
  std::vector<Eigen::Vector3d> sel;
  // Three passes: the gate around the guess, then the fine gate around the fit.
  for (int pass = 0; pass < 3; ++pass) {
    const double g = pass == 0 ? gate : fine_gate;
    sel.clear();
    for (const auto& p : points) {
      if (!p.allFinite() || p.norm() > max_range) continue;
      if (std::abs(n.dot(p) + d) < g) sel.push_back(p);
    }
    if (static_cast<int>(sel.size()) < min_points) {
      if (why) *why = "only " + std::to_string(sel.size()) + " floor points (need " + std::to_string(min_points) + ")";
      return false;
    }
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : sel) mean += p;
    mean /= static_cast<double>(sel.size());
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (const auto& p : sel) C += (p - mean) * (p - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
    // A plane: the smallest spread well below the two others.
    if (!(es.eigenvalues()[0] < 0.05 * es.eigenvalues()[1])) {
      if (why) *why = "floor points do not form a plane";
      return false;
    }
    Eigen::Vector3d nf = es.eigenvectors().col(0);
    if (nf.dot(n) < 0) nf = -nf;
    n = nf;
    d = -n.dot(mean);
  }
  if (d <= 0) {
    if (why) *why = "sensor not above the fitted floor";
    return false;
  }
  // Covariance of (n, d): residual r = n.p + d, perturbation n -> n + t1 a + t2 b.
  Eigen::Vector3d t1 = n.unitOrthogonal(), t2 = n.cross(t1);
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  double r2 = 0;
  for (const auto& p : sel) {
    const Eigen::Vector3d J(t1.dot(p), t2.dot(p), 1.0);
    H += J * J.transpose();
    const double r = n.dot(p) + d;
    r2 += r * r;
  }
  const double s2 = std::max(r2 / std::max(1.0, static_cast<double>(sel.size()) - 3.0), 1e-8);
  const Eigen::Matrix3d S = s2 * H.inverse();
  if (!S.allFinite()) {
    if (why) *why = "degenerate floor fit";
    return false;
  }
  Eigen::Matrix<double, 4, 3> B = Eigen::Matrix<double, 4, 3>::Zero();
  B.block<3, 1>(0, 0) = t1;
  B.block<3, 1>(0, 1) = t2;
  B(3, 2) = 1.0;
  out->normal = n;
  out->d = d;
  out->covariance = B * S * B.transpose();
  out->points = static_cast<int>(sel.size());
  return true;
}

CalibrationFrontEnd::CalibrationFrontEnd(const SensorGeometry& geometry, const CalibrationParameters& prior,
                                         const FrontEndOptions& options)
    : geometry_(geometry), prior_(prior), options_(options), nav_(options.nav), nav_second_(options.nav), lidar_(options.lidar),
      lidar_second_([&] {
        odometry::GimbalOdometryOptions o = options.lidar;
        o.deskew = false;  // the front-end deskews for the second pass
        return o;
      }()) {}

CalibrationFrontEnd::~CalibrationFrontEnd() = default;

void CalibrationFrontEnd::note(const std::string& s) {
  if (stats_.messages.size() < 20) stats_.messages.push_back(s);
}

void CalibrationFrontEnd::addWheel(double stamp, double x, double y, double yaw) {
  if (!data_.wheel.empty() && stamp <= data_.wheel.back().stamp) {
    note("wheel_odom " + fmt(stamp) + " s: stamp not after the previous one, dropped");
    return;
  }
  OdometrySample s;
  s.stamp = stamp;
  s.pose = planarPose(x, y, yaw);
  data_.wheel.push_back(s);
}

void CalibrationFrontEnd::addGimbal(double stamp, double reading) {
  if (!std::isfinite(reading) || (!data_.gimbal.empty() && stamp <= data_.gimbal.back().stamp)) return;
  data_.gimbal.push_back({stamp, reading});
}

double CalibrationFrontEnd::gimbalReadingAt(double t) const {
  const auto& g = data_.gimbal;
  if (g.empty()) return 0.0;
  if (t <= g.front().stamp) return g.front().angle;
  if (t >= g.back().stamp) return g.back().angle;
  const auto it = std::lower_bound(g.begin(), g.end(), t,
                                   [](const GimbalSample& s, double v) { return s.stamp < v; });
  const GimbalSample& b = *it;
  const GimbalSample& a = *(it - 1);
  const double u = (t - a.stamp) / std::max(1e-12, b.stamp - a.stamp);
  return a.angle + u * (b.angle - a.angle);
}

void CalibrationFrontEnd::addNavScan(const LaserScan2D& scan) {
  if (!options_.use_nav) return;
  ++stats_.scans;
  const odometry::NavOdometryResult r = nav_.process(scan);
  if (!r.ok) {
    if (r.message.find("match failed") == std::string::npos) ++stats_.scans_rejected;
    else ++stats_.scans_lost;  // the increment into the next good scan is not a measurement
    note("nav_scan " + fmt(scan.stamp) + " s: " + r.message);
    if (options_.nav_two_pass) {
      // The chain of first-pass poses breaks here: finish what is held back.
      finish();
      second_connected_ = false;
    }
    nav_connected_ = false;
    return;
  }
  if (!options_.nav_two_pass) {
    addNavSample(r, scan);
    return;
  }
  pending_.push_back({scan, r.pose});
  if (pending_.size() == 2 && data_.nav.empty() && second_connected_) {
    navSecondPass(nullptr, pending_[0], &pending_[1]);  // the very first scan
  } else if (pending_.size() == 3) {
    navSecondPass(&pending_[0], pending_[1], &pending_[2]);
    pending_.erase(pending_.begin());
  }
}

void CalibrationFrontEnd::finish() {
  finishLidar();
  if (pending_.empty()) return;
  if (pending_.size() == 1) {
    if (data_.nav.empty() || !second_connected_) navSecondPass(nullptr, pending_[0], nullptr);
  } else {
    navSecondPass(&pending_[0], pending_[1], nullptr);
  }
  pending_.clear();
}

void CalibrationFrontEnd::navSecondPass(const PendingScan* before, const PendingScan& scan, const PendingScan* after) {
  using odometry::logSE2;
  // Body twist of the increment a -> b over its time, in a's frame.
  auto twist = [](const PendingScan& a, const PendingScan& b) {
    const double c = std::cos(a.pose.z()), s = std::sin(a.pose.z());
    const Eigen::Vector2d d = b.pose.head<2>() - a.pose.head<2>();
    const Eigen::Vector3d inc(c * d.x() + s * d.y(), -s * d.x() + c * d.y(),
                              std::remainder(b.pose.z() - a.pose.z(), 2 * M_PI));
    return Eigen::Vector3d(logSE2(inc) / (b.scan.stamp - a.scan.stamp));
  };
  odometry::ScanMotionHint hint;
  if (before && after) {
    // The interval before is centred half a period before the stamp, the one
    // after (the scan itself) half a period after: interpolate to the stamp.
    // Body twists: a constant twist is the same in every frame along its
    // own motion, so the two compare without a change of frame.
    const Eigen::Vector3d vb = twist(*before, scan), vf = twist(scan, *after);
    const double half = 0.5 * (after->scan.stamp - before->scan.stamp);
    hint.velocity = 0.5 * (vb + vf);
    hint.acceleration = (vf - vb) / half;
  } else if (after) {
    hint.velocity = twist(scan, *after);
  } else if (before) {
    hint.velocity = twist(*before, scan);
  }
  if (before && second_connected_ && !data_.nav.empty()) {
    hint.has_increment = true;
    const double c = std::cos(before->pose.z()), s = std::sin(before->pose.z());
    const Eigen::Vector2d d = scan.pose.head<2>() - before->pose.head<2>();
    hint.increment = Eigen::Vector3d(c * d.x() + s * d.y(), -s * d.x() + c * d.y(),
                                     std::remainder(scan.pose.z() - before->pose.z(), 2 * M_PI));
  }
  if (!second_connected_) nav_second_.reset();  // a new chain: a new odometry frame
  const odometry::NavOdometryResult r = nav_second_.process(scan.scan, hint);
  if (!r.ok) {
    ++stats_.scans_lost;
    note("nav_scan " + fmt(scan.scan.stamp) + " s (second pass): " + r.message);
    second_connected_ = false;
    nav_connected_ = false;
    return;
  }
  second_connected_ = true;
  addNavSample(r, scan.scan);
}

void CalibrationFrontEnd::addNavSample(const odometry::NavOdometryResult& r, const LaserScan2D& scan) {
  (void)scan;
  OdometrySample s;
  s.stamp = r.stamp;
  s.pose = planarPose(r.pose.x(), r.pose.y(), r.pose.z());
  if (!data_.nav.empty()) {
    // (x, y, yaw) -> (x y z rx ry rz), zero where planar.
    const int map[3] = {0, 1, 5};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) s.step_covariance(map[i], map[j]) = r.covariance(i, j);
  }
  s.connected = nav_connected_;
  nav_connected_ = true;
  data_.nav.push_back(s);
}

void CalibrationFrontEnd::addLidarSweep(double stamp, const std::vector<Eigen::Vector4f>& points) {
  if (!options_.use_lidar) return;
  ++stats_.sweeps;
  const odometry::GimbalOdometryResult r = lidar_.process(stamp, points);
  if (!r.ok) {
    ++stats_.sweeps_rejected;
    note("velodyne_points " + fmt(stamp) + " s: " + r.message);
    lidar_connected_ = false;
    if (options_.lidar_two_pass) {
      finishLidar();
      lidar_second_connected_ = false;
    }
    return;
  }
  if (!options_.lidar_two_pass) {
    addLidarSample(r);
  } else {
    pending_sweeps_.push_back({stamp, points, r.pose});
    if (pending_sweeps_.size() == 2 && data_.lidar.empty() && lidar_second_connected_) {
      lidarSecondPass(nullptr, pending_sweeps_[0], &pending_sweeps_[1]);
    } else if (pending_sweeps_.size() == 3) {
      lidarSecondPass(&pending_sweeps_[0], pending_sweeps_[1], &pending_sweeps_[2]);
      pending_sweeps_.erase(pending_sweeps_.begin());
    }
  }

  if (!options_.ground_planes || stamp < last_floor_stamp_ + options_.floor_stride) return;
  // Floor z = 0 in base_link, seen from the prior LiDAR pose: n = R^T e_z, d = e_z . t.
  const Eigen::Isometry3d X = geometry_.lidarPose(prior_, gimbalReadingAt(stamp));
  Eigen::Vector4d guess;
  guess.head<3>() = X.linear().transpose() * Eigen::Vector3d::UnitZ();
  guess[3] = X.translation().z();
  GroundPlaneObservation g;
  std::string why;
  if (fitFloorPlane(lidar_.lastDeskewed(), guess, options_.floor_gate, options_.floor_fine_gate,
                    options_.floor_max_range,
                    options_.floor_min_points, &g, &why)) {
    g.stamp = stamp;
    data_.ground.push_back(g);
    ++stats_.floors;
    last_floor_stamp_ = stamp;
  } else {
    ++stats_.floors_rejected;
    note("floor at " + fmt(stamp) + " s: " + why);
  }
}

void CalibrationFrontEnd::finishLidar() {
  if (pending_sweeps_.empty()) return;
  if (pending_sweeps_.size() == 1) {
    if (data_.lidar.empty() || !lidar_second_connected_) lidarSecondPass(nullptr, pending_sweeps_[0], nullptr);
  } else {
    lidarSecondPass(&pending_sweeps_[0], pending_sweeps_[1], nullptr);
  }
  pending_sweeps_.clear();
}

void CalibrationFrontEnd::lidarSecondPass(const PendingSweep* before, const PendingSweep& sweep,
                                          const PendingSweep* after) {
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  auto twist = [](const PendingSweep& a, const PendingSweep& b) {
    return Vector6(odometry::logSE3(a.pose.inverse() * b.pose) / (b.stamp - a.stamp));
  };
  // Body twist at the stamp and its rate (see navSecondPass).
  Vector6 v = Vector6::Zero(), acc = Vector6::Zero();
  if (before && after) {
    const Vector6 vb = twist(*before, sweep), vf = twist(sweep, *after);
    v = 0.5 * (vb + vf);
    acc = (vf - vb) / (0.5 * (after->stamp - before->stamp));
  } else if (after) {
    v = twist(sweep, *after);
  } else if (before) {
    v = twist(*before, sweep);
  }
  // Deskew to the stamp: one transform per 0.2 ms of sweep time (a VLP-32C
  // firing group is 55 us; the motion within 0.2 ms is < 0.2 mm).
  constexpr double kBin = 2e-4;
  std::vector<Eigen::Vector4f> pts;
  pts.reserve(sweep.points.size());
  long bin = -1;
  Eigen::Matrix3f R = Eigen::Matrix3f::Identity();
  Eigen::Vector3f t = Eigen::Vector3f::Zero();
  for (const auto& p : sweep.points) {
    const long b = static_cast<long>(std::floor(static_cast<double>(p[3]) / kBin));
    if (b != bin) {
      bin = b;
      const double tc = (static_cast<double>(b) + 0.5) * kBin;
      const Eigen::Isometry3d T = odometry::expSE3(v * tc + acc * (0.5 * tc * tc));
      R = T.linear().cast<float>();
      t = T.translation().cast<float>();
    }
    const Eigen::Vector3f q = R * p.head<3>() + t;
    pts.emplace_back(q.x(), q.y(), q.z(), p[3]);
  }
  if (!lidar_second_connected_) lidar_second_.reset();
  // The first pass's increment is the prediction (the second odometry's
  // constant velocity is wrong by the whole rotation when the gimbal starts
  // or stops between two sweeps).
  const bool chained = before && lidar_second_connected_ && !data_.lidar.empty();
  const odometry::GimbalOdometryResult r =
      chained ? lidar_second_.process(sweep.stamp, pts, before->pose.inverse() * sweep.pose)
              : lidar_second_.process(sweep.stamp, pts);
  if (!r.ok) {
    ++stats_.sweeps_rejected;
    note("velodyne_points " + fmt(sweep.stamp) + " s (second pass): " + r.message);
    lidar_second_connected_ = false;
    lidar_connected_ = false;
    return;
  }
  lidar_second_connected_ = true;
  addLidarSample(r);
}

void CalibrationFrontEnd::addLidarSample(const odometry::GimbalOdometryResult& r) {
  OdometrySample s;
  s.stamp = r.stamp;
  s.pose = r.pose;
  if (!data_.lidar.empty()) s.step_covariance = r.covariance;
  s.connected = lidar_connected_;
  lidar_connected_ = true;
  data_.lidar.push_back(s);
}

}  // namespace calibration
}  // namespace robobim
