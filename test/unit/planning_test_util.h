// Helpers shared by the planning unit tests: hand-made grids and a
// brute-force footprint-versus-cells reference.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "robobim/common/occupancy_grid.h"
#include "robobim/common/robot_model.h"
#include "robobim/planning/collision.h"

namespace planning_test {

using robobim::OccupancyGrid2D;
using robobim::Pose2;

inline const std::string kSrc = ROBOBIM_SOURCE_DIR;

inline robobim::RobotModel robot() { return robobim::RobotModel::loadDefault(kSrc); }

// width x height cells of `value`, resolution res, origin (ox, oy, oyaw).
inline OccupancyGrid2D makeGrid(int w, int h, double res = 0.05, int8_t value = 0,
                              Pose2 origin = Pose2()) {
  OccupancyGrid2D g;
  g.width = w;
  g.height = h;
  g.resolution = res;
  g.origin = origin;
  g.data.assign(static_cast<size_t>(w) * h, value);
  return g;
}

// Marks cells whose centres lie in [x0, x1] x [y0, y1] (grid frame metres).
inline void fillRect(OccupancyGrid2D& g, double x0, double y0, double x1, double y1,
                     int8_t value = 100) {
  for (int j = 0; j < g.height; ++j)
    for (int i = 0; i < g.width; ++i) {
      const double x = (i + 0.5) * g.resolution, y = (j + 0.5) * g.resolution;
      if (x >= x0 && x <= x1 && y >= y0 && y <= y1) g.at(i, j) = value;
    }
}

// Separating-axis test: does the convex polygon (CCW) intersect the square
// [x0, x0 + s] x [y0, y0 + s]? Touching counts as intersecting.
inline bool polygonHitsSquare(const std::vector<Eigen::Vector2d>& poly, double x0, double y0,
                              double s) {
  std::vector<Eigen::Vector2d> sq = {{x0, y0}, {x0 + s, y0}, {x0 + s, y0 + s}, {x0, y0 + s}};
  auto separated = [](const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
    for (size_t k = 0; k < a.size(); ++k) {
      const Eigen::Vector2d e = a[(k + 1) % a.size()] - a[k];
      const Eigen::Vector2d n(e.y(), -e.x());
      double amax = -1e300, bmin = 1e300;
      for (const auto& p : a) amax = std::max(amax, n.dot(p));
      for (const auto& p : b) bmin = std::min(bmin, n.dot(p));
      if (bmin > amax + 1e-12) return true;
    }
    return false;
  };
  return !separated(poly, sq) && !separated(sq, poly);
}

inline std::vector<Eigen::Vector2d> placed(const std::vector<Eigen::Vector2d>& poly,
                                           const Pose2& p) {
  std::vector<Eigen::Vector2d> out;
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  for (const auto& v : poly) out.emplace_back(p.x + c * v.x() - s * v.y(), p.y + s * v.x() + c * v.y());
  return out;
}

// Reference: the polygon (base_link frame) at `pose` (grid frame, origin 0)
// touches an obstacle cell or leaves the grid.
inline bool bruteForceHits(const OccupancyGrid2D& g, const std::vector<Eigen::Vector2d>& poly,
                           const Pose2& pose, int occupied_threshold = 65,
                           bool unknown_is_obstacle = true) {
  const auto pw = placed(poly, pose);
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (const auto& p : pw) {
    xmin = std::min(xmin, p.x());
    xmax = std::max(xmax, p.x());
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  }
  const double r = g.resolution;
  for (int j = static_cast<int>(std::floor(ymin / r)) - 1; j <= static_cast<int>(std::floor(ymax / r)) + 1; ++j)
    for (int i = static_cast<int>(std::floor(xmin / r)) - 1; i <= static_cast<int>(std::floor(xmax / r)) + 1; ++i) {
      if (!polygonHitsSquare(pw, i * r, j * r, r)) continue;
      if (!g.inside(i, j)) return true;
      const int v = g.at(i, j);
      if (v < 0 ? unknown_is_obstacle : v >= occupied_threshold) return true;
    }
  return false;
}

}  // namespace planning_test
