#include "robobim/mission/coverage.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <stdexcept>

namespace robobim {
namespace mission {

SurfaceCoverage::SurfaceCoverage(const std::vector<WallSegment>& segments, const CoverageConfig& c)
    : config_(c), segments_(segments) {
  if (!(c.cell > 0) || !(c.wall_height > 0)) throw std::invalid_argument("CoverageConfig: cell and wall_height must be > 0");
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const WallSegment& s : segments_) {
    SegGrid g;
    g.nx = std::max(1, static_cast<int>(std::ceil(s.length / c.cell)));
    g.nz = std::max(1, static_cast<int>(std::ceil(c.wall_height / c.cell)));
    g.count.assign(static_cast<size_t>(g.nx) * g.nz, 0);
    grids_.push_back(std::move(g));
    lo = lo.cwiseMin(s.a).cwiseMin(s.b);
    hi = hi.cwiseMax(s.a).cwiseMax(s.b);
  }
  if (segments_.empty()) return;
  const double pad = c.face_tolerance + hash_cell_;
  hash_min_ = lo - Eigen::Vector2d(pad, pad);
  hash_w_ = static_cast<int>(std::ceil((hi.x() - lo.x() + 2 * pad) / hash_cell_)) + 1;
  hash_h_ = static_cast<int>(std::ceil((hi.y() - lo.y() + 2 * pad) / hash_cell_)) + 1;
  hash_.assign(static_cast<size_t>(hash_w_) * hash_h_, {});
  for (size_t k = 0; k < segments_.size(); ++k) {
    const WallSegment& s = segments_[k];
    const int n = std::max(1, static_cast<int>(std::ceil(s.length / (0.25 * hash_cell_))));
    int last = -1;
    for (int m = 0; m <= n; ++m) {
      const Eigen::Vector2d p = s.a + (s.b - s.a) * (double(m) / n);
      const int hi0 = static_cast<int>((p.x() - hash_min_.x()) / hash_cell_);
      const int hj0 = static_cast<int>((p.y() - hash_min_.y()) / hash_cell_);
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int i = hi0 + di, j = hj0 + dj;
          if (i < 0 || j < 0 || i >= hash_w_ || j >= hash_h_) continue;
          auto& v = hash_[static_cast<size_t>(j) * hash_w_ + i];
          if (v.empty() || v.back() != static_cast<int>(k)) v.push_back(static_cast<int>(k));
        }
      (void)last;
    }
  }
}

size_t SurfaceCoverage::addPoints(const std::vector<Eigen::Vector3f>& points) {
  size_t hits = 0;
  for (const Eigen::Vector3f& pf : points) {
    const Eigen::Vector3d p = pf.cast<double>();
    if (!p.allFinite() || p.z() < 0 || p.z() >= config_.wall_height) continue;
    const int i = static_cast<int>(std::floor((p.x() - hash_min_.x()) / hash_cell_));
    const int j = static_cast<int>(std::floor((p.y() - hash_min_.y()) / hash_cell_));
    if (i < 0 || j < 0 || i >= hash_w_ || j >= hash_h_) continue;
    for (int k : hash_[static_cast<size_t>(j) * hash_w_ + i]) {
      const WallSegment& s = segments_[k];
      const Eigen::Vector2d q(p.x(), p.y());
      const double off = (q - s.a).dot(s.normal);
      if (std::abs(off) > config_.face_tolerance) continue;
      const Eigen::Vector2d u = (s.b - s.a) / s.length;
      const double along = (q - s.a).dot(u);
      if (along < 0 || along >= s.length) continue;
      SegGrid& g = grids_[k];
      const int ix = std::min(g.nx - 1, static_cast<int>(along / config_.cell));
      const int iz = std::min(g.nz - 1, static_cast<int>(p.z() / config_.cell));
      uint16_t& c = g.count[static_cast<size_t>(iz) * g.nx + ix];
      if (c < 65535) ++c;
      ++hits;
      break;
    }
  }
  return hits;
}

size_t SurfaceCoverage::cells() const {
  size_t n = 0;
  for (const auto& g : grids_) n += g.count.size();
  return n;
}

size_t SurfaceCoverage::coveredCells() const {
  size_t n = 0;
  for (const auto& g : grids_)
    for (uint16_t c : g.count) n += c >= config_.min_points;
  return n;
}

double SurfaceCoverage::coverage() const {
  const size_t n = cells();
  return n ? double(coveredCells()) / n : 0.0;
}

double SurfaceCoverage::coverage(int segment) const {
  const SegGrid& g = grids_.at(segment);
  size_t n = 0;
  for (uint16_t c : g.count) n += c >= config_.min_points;
  return g.count.empty() ? 0.0 : double(n) / g.count.size();
}

std::vector<CoverageHole> SurfaceCoverage::holes() const {
  std::vector<CoverageHole> out;
  const double cell_area = config_.cell * config_.cell;
  for (size_t k = 0; k < grids_.size(); ++k) {
    const SegGrid& g = grids_[k];
    std::vector<uint8_t> seen(g.count.size(), 0);
    for (int z = 0; z < g.nz; ++z)
      for (int x = 0; x < g.nx; ++x) {
        const size_t i0 = static_cast<size_t>(z) * g.nx + x;
        if (seen[i0] || g.count[i0] >= config_.min_points) continue;
        CoverageHole h;
        h.segment = static_cast<int>(k);
        int xmin = x, xmax = x, zmin = z, zmax = z, n = 0;
        double sx = 0, sz = 0;
        std::deque<std::pair<int, int>> q{{x, z}};
        seen[i0] = 1;
        while (!q.empty()) {
          const auto [cx, cz] = q.front();
          q.pop_front();
          ++n;
          sx += cx + 0.5, sz += cz + 0.5;
          xmin = std::min(xmin, cx), xmax = std::max(xmax, cx), zmin = std::min(zmin, cz), zmax = std::max(zmax, cz);
          const int nb[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
          for (const auto& d : nb) {
            const int nx = cx + d[0], nz = cz + d[1];
            if (nx < 0 || nz < 0 || nx >= g.nx || nz >= g.nz) continue;
            const size_t m = static_cast<size_t>(nz) * g.nx + nx;
            if (seen[m] || g.count[m] >= config_.min_points) continue;
            seen[m] = 1;
            q.emplace_back(nx, nz);
          }
        }
        h.area = n * cell_area;
        if (h.area < config_.hole_min_area) continue;
        const WallSegment& s = segments_[k];
        const Eigen::Vector2d u = (s.b - s.a) / s.length;
        h.along_min = xmin * config_.cell;
        h.along_max = std::min(s.length, (xmax + 1) * config_.cell);
        h.z_min = zmin * config_.cell;
        h.z_max = (zmax + 1) * config_.cell;
        const Eigen::Vector2d c2 = s.a + u * (sx / n * config_.cell);
        h.center = Eigen::Vector3d(c2.x(), c2.y(), sz / n * config_.cell);
        out.push_back(h);
      }
  }
  std::sort(out.begin(), out.end(), [](const CoverageHole& a, const CoverageHole& b) { return a.area > b.area; });
  return out;
}

std::vector<RescanGoal> SurfaceCoverage::rescanGoals(const GridAnalysis& a, const Pose2& from,
                                                     std::vector<CoverageHole>* unreachable) const {
  std::vector<RescanGoal> out;
  Cell fc;
  if (!a.cellOf({from.x, from.y}, &fc) || !a.fits(fc)) a.nearestFitting({from.x, from.y}, 1.0, &fc);
  const std::vector<uint8_t> reach = a.reachable(fc);
  for (const CoverageHole& h : holes()) {
    const WallSegment& s = segments_[h.segment];
    const Eigen::Vector2d u = (s.b - s.a) / s.length;
    const Eigen::Vector2d base(h.center.x(), h.center.y());
    bool found = false;
    // The re-scan distance first, then closer and farther in 5 cm steps.
    for (int k = 0; k < 80 && !found; ++k) {
      const double d = config_.rescan_distance + ((k % 2) ? -1.0 : 1.0) * 0.05 * ((k + 1) / 2);
      if (d < a.robotRadius()) continue;
      const Eigen::Vector2d p = base + d * s.normal;
      Cell c;
      if (reach.empty() || !a.cellOf(p, &c) || !reach[a.idx(c.x(), c.y())]) continue;
      RescanGoal g;
      g.pose = Pose2(p.x(), p.y(), std::atan2(u.y(), u.x()));
      g.hole = h;
      g.note = "re-scan a " + std::to_string(h.area).substr(0, 5) + " m^2 hole from " + std::to_string(d).substr(0, 4) + " m";
      out.push_back(g);
      found = true;
    }
    if (!found && unreachable) unreachable->push_back(h);
  }
  return out;
}

}  // namespace mission
}  // namespace robobim
