#include "robobim/mission/frontier.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

namespace robobim {
namespace mission {

std::vector<Frontier> extractFrontiers(const GridAnalysis& a, const FrontierConfig& c) {
  const int w = a.width(), h = a.height();
  std::vector<uint8_t> is_f(static_cast<size_t>(w) * h, 0), seen(is_f.size(), 0);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      if (!a.isFree(i, j)) continue;
      for (int k = 0; k < 8; k += 2)
        if (a.isUnknown(i + kDx8[k], j + kDy8[k])) {  // outside the grid counts as unknown
          is_f[a.idx(i, j)] = 1;
          break;
        }
    }
  std::vector<Frontier> out;
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      if (!is_f[a.idx(i, j)] || seen[a.idx(i, j)]) continue;
      Frontier f;
      std::deque<Cell> q{Cell(i, j)};
      seen[a.idx(i, j)] = 1;
      while (!q.empty()) {
        const Cell cc = q.front();
        q.pop_front();
        f.cells.push_back(cc);
        for (int k = 0; k < 8; ++k) {
          const int ni = cc.x() + kDx8[k], nj = cc.y() + kDy8[k];
          if (!a.inside(ni, nj) || !is_f[a.idx(ni, nj)] || seen[a.idx(ni, nj)]) continue;
          seen[a.idx(ni, nj)] = 1;
          q.emplace_back(ni, nj);
        }
      }
      if (static_cast<int>(f.cells.size()) < c.min_cells) continue;
      for (const Cell& cc : f.cells) f.centroid += a.center(cc);
      f.centroid /= static_cast<double>(f.cells.size());
      f.size = f.cells.size() * a.resolution();
      out.push_back(std::move(f));
    }
  return out;
}

void findApproaches(const GridAnalysis& a, const Pose2& robot, const FrontierConfig& c,
                    std::vector<Frontier>* frontiers) {
  Cell rc;
  const Eigen::Vector2d rp(robot.x, robot.y);
  bool robot_ok = a.cellOf(rp, &rc) && a.fits(rc);
  if (!robot_ok) robot_ok = a.nearestFitting(rp, 1.0, &rc);
  std::vector<float> from_robot;
  if (robot_ok) from_robot = a.geodesic({rc}, [&](int i, int j) { return a.fits(i, j); });
  for (Frontier& f : *frontiers) {
    f.approachable = false;
    if (!robot_ok) {
      f.reason = "the robot's own cell has no footprint-free space";
      continue;
    }
    // Geodesic distance from the frontier through free cells, up to the range.
    std::vector<float> df = a.geodesic(f.cells, [&](int i, int j) { return a.isFree(i, j); });
    double best = std::numeric_limits<double>::infinity();
    Cell best_c(0, 0);
    for (size_t k = 0; k < df.size(); ++k) {
      if (!(df[k] <= c.approach_range)) continue;
      if (!std::isfinite(from_robot[k])) continue;  // not reachable (or does not fit)
      // Closest to the frontier; ties towards the robot.
      const double score = df[k] + 1e-3 * from_robot[k];
      if (score < best) best = score, best_c = Cell(static_cast<int>(k % a.width()), static_cast<int>(k / a.width()));
    }
    if (!std::isfinite(best)) {
      bool any_fit = false;
      for (size_t k = 0; k < df.size() && !any_fit; ++k)
        any_fit = df[k] <= c.approach_range && a.fits(static_cast<int>(k % a.width()), static_cast<int>(k / a.width()));
      f.reason = any_fit ? "no approach reachable from the robot (behind a passage the footprint does not fit)"
                         : "no footprint-free approach within " + std::to_string(c.approach_range).substr(0, 4) +
                               " m (the frontier lies in a space narrower than the robot)";
      continue;
    }
    const Eigen::Vector2d p = a.center(best_c);
    Eigen::Vector2d dir = f.centroid - p;
    // Face the nearest frontier cell when the centroid is (almost) under the pose.
    if (dir.norm() < 0.2) {
      double dmin = 1e300;
      for (const Cell& cc : f.cells) {
        const Eigen::Vector2d d = a.center(cc) - p;
        if (d.norm() > 1e-6 && d.norm() < dmin) dmin = d.norm(), dir = d;
      }
    }
    f.approach = Pose2(p.x(), p.y(), std::atan2(dir.y(), dir.x()));
    f.path_distance = from_robot[a.idx(best_c.x(), best_c.y())];
    f.approachable = true;
    f.reason.clear();
  }
}

void FrontierBlacklist::add(const Frontier& f, const std::string& reason, double stamp) {
  BlacklistEntry e;
  e.centroid = f.centroid;
  e.size = f.size;
  e.reason = reason;
  e.stamp = stamp;
  entries_.push_back(e);
}

const BlacklistEntry* FrontierBlacklist::match(const Frontier& f, const GridAnalysis& a) const {
  for (const BlacklistEntry& e : entries_) {
    if ((e.centroid - f.centroid).norm() <= match_distance_) return &e;
    for (const Cell& c : f.cells)
      if ((a.center(c) - e.centroid).norm() <= match_distance_ * 0.5) return &e;
  }
  return nullptr;
}

}  // namespace mission
}  // namespace robobim
