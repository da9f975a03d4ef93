#include "robobim/mission/grid_analysis.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <queue>
#include <stdexcept>

namespace robobim {
namespace mission {

const int kDx8[8] = {1, 1, 0, -1, -1, -1, 0, 1};
const int kDy8[8] = {0, 1, 1, 1, 0, -1, -1, -1};

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// 1D squared distance transform of f (n samples, +inf = no feature) with
// the arg-min: lower envelope of the parabolas of the finite samples.
void dt1d(const float* f, int n, float* d, int* arg, std::vector<int>& v, std::vector<double>& z) {
  v.resize(n);
  z.resize(n + 1);
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (!(f[q] < kInf)) continue;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -1e300;
      z[1] = 1e300;
      continue;
    }
    double s;
    while (true) {
      const int p = v[k];
      s = ((double(f[q]) + double(q) * q) - (double(f[p]) + double(p) * p)) / (2.0 * (q - p));
      if (s <= z[k]) {
        --k;  // never below 0: z[0] = -inf
        continue;
      }
      break;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = 1e300;
  }
  if (k < 0) {
    for (int q = 0; q < n; ++q) d[q] = kInf, arg[q] = -1;
    return;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const double dq = double(q - v[k]);
    d[q] = static_cast<float>(dq * dq + f[v[k]]);
    arg[q] = v[k];
  }
}

}  // namespace

void distanceTransform(int w, int h, const std::vector<uint8_t>& feature, std::vector<float>* dist_sq,
                       std::vector<int32_t>* nearest) {
  const size_t n = static_cast<size_t>(w) * h;
  std::vector<float> col(n);
  std::vector<int32_t> col_arg(n);  // row of the nearest feature in the column pass
  std::vector<int> v;
  std::vector<double> z;
  {
    std::vector<float> f(h), d(h);
    std::vector<int> arg(h);
    for (int i = 0; i < w; ++i) {
      for (int j = 0; j < h; ++j) f[j] = feature[static_cast<size_t>(j) * w + i] ? 0.f : kInf;
      dt1d(f.data(), h, d.data(), arg.data(), v, z);
      for (int j = 0; j < h; ++j) col[static_cast<size_t>(j) * w + i] = d[j], col_arg[static_cast<size_t>(j) * w + i] = arg[j];
    }
  }
  dist_sq->assign(n, kInf);
  nearest->assign(n, -1);
  std::vector<float> d(w);
  std::vector<int> arg(w);
  for (int j = 0; j < h; ++j) {
    const float* f = col.data() + static_cast<size_t>(j) * w;
    dt1d(f, w, d.data(), arg.data(), v, z);
    for (int i = 0; i < w; ++i) {
      const size_t k = static_cast<size_t>(j) * w + i;
      (*dist_sq)[k] = d[i];
      if (arg[i] >= 0) {
        const int row = col_arg[static_cast<size_t>(j) * w + arg[i]];
        (*nearest)[k] = row * w + arg[i];
      }
    }
  }
}

GridAnalysis::GridAnalysis(const OccupancyGrid2D& grid, double robot_radius, const GridClassifier& c)
    : grid_(grid), classifier_(c), robot_radius_(robot_radius) {
  grid_.validate();
  if (!(robot_radius >= 0) || !std::isfinite(robot_radius))
    throw std::invalid_argument("GridAnalysis: robot radius must be >= 0");
  const int w = grid_.width, h = grid_.height;
  cls_.resize(grid_.data.size());
  for (size_t k = 0; k < grid_.data.size(); ++k) {
    const int v = grid_.data[k];
    cls_[k] = v < 0 ? kUnk : (v <= c.free_max ? kFree : (v >= c.occupied_min ? kOcc : kUnk));
  }
  // Padded by one blocked cell on every side: outside the grid is blocked.
  const int pw = w + 2, ph = h + 2;
  std::vector<uint8_t> feature(static_cast<size_t>(pw) * ph, 1);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) feature[static_cast<size_t>(j + 1) * pw + i + 1] = isBlocked(i, j) ? 1 : 0;
  std::vector<float> dsq;
  std::vector<int32_t> near;
  distanceTransform(pw, ph, feature, &dsq, &near);
  dist_.resize(grid_.data.size());
  nearest_.resize(grid_.data.size());
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const size_t p = static_cast<size_t>(j + 1) * pw + i + 1;
      dist_[idx(i, j)] = std::sqrt(dsq[p]) * static_cast<float>(grid_.resolution);
      nearest_[idx(i, j)] = near[p];
    }
}

Cell GridAnalysis::nearestBlocked(int i, int j) const {
  if (!inside(i, j)) return Cell(i, j);
  const int32_t p = nearest_[idx(i, j)];
  const int pw = grid_.width + 2;
  return Cell(p % pw - 1, p / pw - 1);
}

bool GridAnalysis::cellOf(const Eigen::Vector2d& p, Cell* c) const {
  int i, j;
  if (!grid_.cellOf(p, &i, &j)) return false;
  *c = Cell(i, j);
  return true;
}

Eigen::Vector2d GridAnalysis::awayFromWall(const Cell& c) const {
  const Cell b = nearestBlocked(c.x(), c.y());
  Eigen::Vector2d d(c.x() - b.x(), c.y() - b.y());
  if (d.norm() < 1e-9) return Eigen::Vector2d::Zero();
  d.normalize();
  const double co = std::cos(grid_.origin.yaw), so = std::sin(grid_.origin.yaw);
  return {co * d.x() - so * d.y(), so * d.x() + co * d.y()};
}

std::vector<uint8_t> GridAnalysis::reachable(const Cell& from) const {
  std::vector<uint8_t> mask;
  if (!fits(from)) return mask;
  mask.assign(grid_.data.size(), 0);
  std::deque<Cell> q;
  q.push_back(from);
  mask[idx(from.x(), from.y())] = 1;
  while (!q.empty()) {
    const Cell c = q.front();
    q.pop_front();
    for (int k = 0; k < 8; ++k) {
      const int i = c.x() + kDx8[k], j = c.y() + kDy8[k];
      if (!fits(i, j) || mask[idx(i, j)]) continue;
      mask[idx(i, j)] = 1;
      q.emplace_back(i, j);
    }
  }
  return mask;
}

bool GridAnalysis::nearestFitting(const Eigen::Vector2d& p, double max_distance, Cell* out) const {
  Cell c0;
  int i0, j0;
  // Search a square window around p (p may lie outside the grid).
  const double res = grid_.resolution;
  const int r = static_cast<int>(std::ceil(max_distance / res)) + 1;
  if (cellOf(p, &c0)) {
    i0 = c0.x();
    j0 = c0.y();
  } else {
    // Project to grid indices without the bounds check.
    Eigen::Vector2d g = p - Eigen::Vector2d(grid_.origin.x, grid_.origin.y);
    const double co = std::cos(grid_.origin.yaw), so = std::sin(grid_.origin.yaw);
    g = Eigen::Vector2d(co * g.x() + so * g.y(), -so * g.x() + co * g.y());
    i0 = static_cast<int>(std::floor(g.x() / res));
    j0 = static_cast<int>(std::floor(g.y() / res));
  }
  double best = max_distance + 1e-9;
  bool found = false;
  for (int j = std::max(0, j0 - r); j <= std::min(grid_.height - 1, j0 + r); ++j)
    for (int i = std::max(0, i0 - r); i <= std::min(grid_.width - 1, i0 + r); ++i) {
      if (!fits(i, j)) continue;
      const double d = (center(Cell(i, j)) - p).norm();
      if (d < best) best = d, *out = Cell(i, j), found = true;
    }
  return found;
}

std::vector<float> GridAnalysis::geodesic(const std::vector<Cell>& seeds,
                                          const std::function<bool(int, int)>& pass) const {
  std::vector<float> d(grid_.data.size(), kInf);
  using Item = std::pair<float, int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  for (const Cell& s : seeds) {
    if (!inside(s) || !pass(s.x(), s.y())) continue;
    d[idx(s.x(), s.y())] = 0;
    q.emplace(0.f, static_cast<int32_t>(idx(s.x(), s.y())));
  }
  const float res = static_cast<float>(grid_.resolution), diag = res * static_cast<float>(M_SQRT2);
  while (!q.empty()) {
    const auto [dc, k] = q.top();
    q.pop();
    if (dc > d[k]) continue;
    const int ci = k % grid_.width, cj = k / grid_.width;
    for (int n = 0; n < 8; ++n) {
      const int i = ci + kDx8[n], j = cj + kDy8[n];
      if (!inside(i, j) || !pass(i, j)) continue;
      const float nd = dc + ((n & 1) ? diag : res);
      const size_t m = idx(i, j);
      if (nd < d[m]) d[m] = nd, q.emplace(nd, static_cast<int32_t>(m));
    }
  }
  return d;
}

size_t GridAnalysis::countFree() const { return static_cast<size_t>(std::count(cls_.begin(), cls_.end(), kFree)); }

}  // namespace mission
}  // namespace robobim
