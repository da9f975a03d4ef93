#include "robobim/planning/guide.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

namespace robobim {
namespace planning {

namespace {
constexpr double kHalfDiagonal = 0.70710678118654752;
}

FreeSpaceIndex::FreeSpaceIndex(std::shared_ptr<const CollisionChecker> checker)
    : checker_(std::move(checker)) {
  const OccupancyGrid2D& g = checker_->grid();
  // A free pose keeps the inflated footprint's inscribed disk free, so the
  // cell of its centre is at least (radius - half a cell diagonal) from the
  // nearest obstacle cell centre.
  const double r = checker_->inflatedFootprint().inscribedCircle().radius;
  const float threshold = static_cast<float>(r - kHalfDiagonal * g.resolution);
  feasible_.assign(static_cast<size_t>(g.width) * g.height, 0);
  for (int j = 0; j < g.height; ++j)
    for (int i = 0; i < g.width; ++i)
      if (checker_->field().distance(i, j) >= threshold) {
        feasible_[static_cast<size_t>(j) * g.width + i] = 1;
        cells_.push_back(j * g.width + i);
      }
}

double FreeSpaceIndex::freeArea() const {
  const double r = checker_->grid().resolution;
  return cells_.size() * r * r;
}

Eigen::Vector2d FreeSpaceIndex::centreOf(const Pose2& p) const {
  const Eigen::Vector2d c = checker_->inflatedFootprint().inscribedCircle().center;
  const double cs = std::cos(p.yaw), sn = std::sin(p.yaw);
  return {p.x + cs * c.x() - sn * c.y(), p.y + sn * c.x() + cs * c.y()};
}

Pose2 FreeSpaceIndex::baseFromCentre(const Eigen::Vector2d& centre, double yaw) const {
  const Eigen::Vector2d c = checker_->inflatedFootprint().inscribedCircle().center;
  const double cs = std::cos(yaw), sn = std::sin(yaw);
  return {centre.x() - (cs * c.x() - sn * c.y()), centre.y() - (sn * c.x() + cs * c.y()), yaw};
}

CentreGuide FreeSpaceIndex::guide(const Pose2& start, const Pose2& goal) const {
  CentreGuide out;
  const OccupancyGrid2D& g = checker_->grid();
  const double res = g.resolution;
  auto cellNear = [&](const Pose2& p, int& ci, int& cj) {
    const Eigen::Vector2d c = centreOf(p);
    const Eigen::Vector2i cell = checker_->cellOf(Pose2(c.x(), c.y(), 0));
    for (int r = 0; r <= 1; ++r)
      for (int dj = -r; dj <= r; ++dj)
        for (int di = -r; di <= r; ++di)
          if (centreFeasible(cell.x() + di, cell.y() + dj)) {
            ci = cell.x() + di;
            cj = cell.y() + dj;
            return true;
          }
    return false;
  };
  int si, sj, gi, gj;
  if (!cellNear(start, si, sj) || !cellNear(goal, gi, gj)) return out;
  const size_t n = static_cast<size_t>(g.width) * g.height;
  std::vector<float> cost(n, std::numeric_limits<float>::infinity());
  std::vector<int32_t> parent(n, -1);
  auto id = [&](int i, int j) { return static_cast<int32_t>(j * g.width + i); };
  auto h = [&](int i, int j) {
    const int dx = std::abs(i - gi), dy = std::abs(j - gj);
    return static_cast<float>(res * (std::max(dx, dy) + (std::sqrt(2.0) - 1.0) * std::min(dx, dy)));
  };
  using QE = std::pair<float, int32_t>;
  std::priority_queue<QE, std::vector<QE>, std::greater<QE>> open;
  cost[id(si, sj)] = 0;
  open.push({h(si, sj), id(si, sj)});
  const float diag = static_cast<float>(res * std::sqrt(2.0));
  const float straight = static_cast<float>(res);
  bool found = false;
  while (!open.empty()) {
    const auto [f, c] = open.top();
    open.pop();
    const int i = c % g.width, j = c / g.width;
    if (f > cost[c] + h(i, j) + 1e-4f) continue;
    ++out.expanded;
    if (i == gi && j == gj) {
      found = true;
      break;
    }
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        if (!di && !dj) continue;
        const int ni = i + di, nj = j + dj;
        if (!centreFeasible(ni, nj)) continue;
        const int32_t nc = id(ni, nj);
        const float nd = cost[c] + ((di && dj) ? diag : straight);
        if (nd < cost[nc]) {
          cost[nc] = nd;
          parent[nc] = c;
          open.push({nd + h(ni, nj), nc});
        }
      }
  }
  if (!found) return out;
  out.connected = true;
  out.length = cost[id(gi, gj)];
  std::vector<int32_t> cells;
  for (int32_t c = id(gi, gj); c >= 0; c = parent[c]) cells.push_back(c);
  std::reverse(cells.begin(), cells.end());
  for (int32_t c : cells) {
    const Pose2 m = checker_->toMap(Pose2((c % g.width + 0.5) * res, (c / g.width + 0.5) * res, 0));
    out.points.emplace_back(m.x, m.y);
  }
  const int span = std::max(1, static_cast<int>(std::ceil(0.3 / res)));
  const int np = static_cast<int>(out.points.size());
  out.tangent.resize(np);
  for (int k = 0; k < np; ++k) {
    const Eigen::Vector2d d = out.points[std::min(np - 1, k + span)] - out.points[std::max(0, k - span)];
    out.tangent[k] = d.squaredNorm() > 0 ? std::atan2(d.y(), d.x()) : start.yaw;
  }
  return out;
}

}  // namespace planning
}  // namespace robobim
