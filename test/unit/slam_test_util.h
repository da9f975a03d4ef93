// Shared helpers of the SLAM unit tests: a 2D world of wall segments, a ray
// caster that makes LaserScan2D scans from a true pose, and a drive along a
// polyline with wheel odometry that drifts in a known way. No simulator.
#pragma once

#include "robobim/common/geometry.h"
#include "robobim/common/laser_scan.h"
#include "robobim/slam/probability_grid.h"
#include "robobim/slam/scan_matching.h"

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace robobim {
namespace slam {
namespace test {

struct Segment {
  Eigen::Vector2d a, b;
};

struct World2D {
  std::vector<Segment> walls;
  void box(double x0, double y0, double x1, double y1) {
    walls.push_back({{x0, y0}, {x1, y0}});
    walls.push_back({{x1, y0}, {x1, y1}});
    walls.push_back({{x1, y1}, {x0, y1}});
    walls.push_back({{x0, y1}, {x0, y0}});
  }
  void wall(double x0, double y0, double x1, double y1) { walls.push_back({{x0, y0}, {x1, y1}}); }
  // Distance along the ray from o in direction d (unit) to the first wall; inf if none.
  double cast(const Eigen::Vector2d& o, const Eigen::Vector2d& d, double max_range) const {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& w : walls) {
      const Eigen::Vector2d e = w.b - w.a;
      const double den = d.x() * e.y() - d.y() * e.x();
      if (std::abs(den) < 1e-12) continue;
      const Eigen::Vector2d q = w.a - o;
      const double t = (q.x() * e.y() - q.y() * e.x()) / den;
      const double u = (q.x() * d.y() - q.y() * d.x()) / den;
      if (t > 1e-9 && u >= 0 && u <= 1 && t < best) best = t;
    }
    return best <= max_range ? best : std::numeric_limits<double>::infinity();
  }
};

// Laser at `laser` (in base_link) on a base at `base` (world): a full turn of
// `beams` samples, all at `stamp`.
inline LaserScan2D makeScan(const World2D& w, const Pose2& base, const Pose2& laser, double stamp, int beams = 720,
                            double max_range = 12.0, double noise = 0.0, std::mt19937* rng = nullptr) {
  LaserScan2D s;
  s.stamp = stamp;
  s.angle_min = -M_PI;
  s.angle_increment = 2 * M_PI / beams;
  s.time_increment = 0;
  s.scan_time = 0.1;
  s.range_min = 0.05;
  s.range_max = static_cast<float>(max_range);
  const Pose2 p = compose(base, laser);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < beams; ++i) {
    const double a = p.yaw + s.angle_min + i * s.angle_increment;
    double r = w.cast(Eigen::Vector2d(p.x, p.y), Eigen::Vector2d(std::cos(a), std::sin(a)), max_range);
    if (std::isfinite(r) && noise > 0 && rng) r += noise * n(*rng);
    s.ranges.push_back(static_cast<float>(r));
  }
  return s;
}

// Scan points in the frame of `base` (laser at `laser`).
inline PointCloud2D scanPoints(const LaserScan2D& s, const Pose2& laser) {
  PointCloud2D pts;
  for (size_t i = 0; i < s.ranges.size(); ++i) {
    if (!std::isfinite(s.ranges[i])) continue;
    const double a = s.angle_min + i * s.angle_increment;
    pts.emplace_back(s.ranges[i] * std::cos(a), s.ranges[i] * std::sin(a));
  }
  return transformPoints(pts, laser);
}

// A grid made of the scans from `bases`, each inserted `repeat` times (a
// finished submap: hits and free space near the clamps).
inline ProbabilityGrid gridFromScans(const World2D& w, const std::vector<Pose2>& bases, double res = 0.05,
                                     int repeat = 20) {
  ProbabilityGrid g(res, Eigen::Vector2d::Zero(), 50);
  const GridUpdateTables t = GridUpdateTables::make(0.55, 0.49);
  for (int k = 0; k < repeat; ++k)
    for (const Pose2& b : bases) {
      const LaserScan2D s = makeScan(w, b, Pose2(), 0.0, 1440, 15.0);
      g.insert(transformPoints(scanPoints(s, Pose2()), b), Eigen::Vector2d(b.x, b.y), t);
    }
  return g;
}

// Poses along a polyline every `step` metres of path, heading along it.
inline std::vector<Pose2> samplePath(const std::vector<Eigen::Vector2d>& pts, double step) {
  std::vector<Pose2> out;
  double carry = 0;  // path length since the last sample
  for (size_t k = 0; k + 1 < pts.size(); ++k) {
    const Eigen::Vector2d d = pts[k + 1] - pts[k];
    const double len = d.norm();
    if (len < 1e-12) continue;
    const double yaw = std::atan2(d.y(), d.x());
    double s = out.empty() ? 0.0 : step - carry;
    for (; s < len - 1e-12; s += step) {
      const Eigen::Vector2d p = pts[k] + d * (s / len);
      out.emplace_back(p.x(), p.y(), yaw);
    }
    carry = len - (s - step);
  }
  return out;
}

// The polyline with every inner corner replaced by an arc of `radius`
// (vertices every 2 cm along the arc), as a car-like robot drives it.
inline std::vector<Eigen::Vector2d> roundCorners(const std::vector<Eigen::Vector2d>& pts, double radius) {
  std::vector<Eigen::Vector2d> out{pts.front()};
  for (size_t k = 1; k + 1 < pts.size(); ++k) {
    const Eigen::Vector2d a = (pts[k - 1] - pts[k]).normalized(), b = (pts[k + 1] - pts[k]).normalized();
    const double turn = std::acos(std::max(-1.0, std::min(1.0, -a.dot(b))));  // heading change
    if (turn < 1e-6) {
      out.push_back(pts[k]);
      continue;
    }
    const double cut = radius * std::tan(turn / 2);
    const Eigen::Vector2d p0 = pts[k] + a * cut, p1 = pts[k] + b * cut;
    const Eigen::Vector2d bis = (a + b).normalized();
    const Eigen::Vector2d c = pts[k] + bis * (radius / std::cos(turn / 2));
    const double a0 = std::atan2(p0.y() - c.y(), p0.x() - c.x());
    double a1 = std::atan2(p1.y() - c.y(), p1.x() - c.x());
    double da = wrapAngle(a1 - a0);
    const int n = std::max(2, static_cast<int>(std::abs(da) * radius / 0.02));
    for (int i = 0; i <= n; ++i) {
      const double t = a0 + da * i / n;
      out.emplace_back(c.x() + radius * std::cos(t), c.y() + radius * std::sin(t));
    }
  }
  out.push_back(pts.back());
  return out;
}

// Wheel odometry of a true path with a yaw error per radian turned and per
// metre driven (track and a slow bias) and a scale error.
inline std::vector<Pose2> driftingOdometry(const std::vector<Pose2>& truth, double yaw_scale, double yaw_per_m,
                                           double length_scale) {
  std::vector<Pose2> odo{truth.front()};
  for (size_t k = 1; k < truth.size(); ++k) {
    const Pose2 d = relative(truth[k - 1], truth[k]);
    const double len = std::hypot(d.x, d.y);
    const Pose2 e(d.x * length_scale, d.y * length_scale, d.yaw * (1 + yaw_scale) + yaw_per_m * len);
    odo.push_back(compose(odo.back(), e));
  }
  // Odometry frame = the first pose.
  std::vector<Pose2> out;
  for (const auto& p : odo) out.push_back(relative(odo.front(), p));
  return out;
}

}  // namespace test
}  // namespace slam
}  // namespace robobim
