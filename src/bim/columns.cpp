// Columns: off-surface vertical structures that run from near the floor to
// near the ceiling above them with a small footprint; a circle fit
// (cylinder) or an oriented rectangle (box), whichever fits the points better.
#include "internal.h"
#include "robobim/bim/model.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace robobim {
namespace bim {

namespace {

// Geometric circle fit (Kasa start, Gauss-Newton); returns the rms.
double fitCircle(const std::vector<Eigen::Vector2d>& p, Eigen::Vector2d* c, double* r) {
  const size_t n = p.size();
  Eigen::MatrixXd A(n, 3);
  Eigen::VectorXd b(n);
  for (size_t i = 0; i < n; ++i) A(i, 0) = p[i].x(), A(i, 1) = p[i].y(), A(i, 2) = 1, b(i) = p[i].squaredNorm();
  const Eigen::Vector3d s = A.colPivHouseholderQr().solve(b);
  *c = 0.5 * s.head<2>();
  *r = std::sqrt(std::max(1e-9, s(2) + c->squaredNorm()));
  for (int it = 0; it < 15; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (const auto& q : p) {
      const Eigen::Vector2d d = q - *c;
      const double dist = std::max(1e-9, d.norm());
      const double e = dist - *r;
      const Eigen::Vector3d J(-d.x() / dist, -d.y() / dist, -1);
      H += J * J.transpose(), g += J * e;
    }
    const Eigen::Vector3d step = H.ldlt().solve(-g);
    *c += step.head<2>(), *r += step(2);
    if (step.norm() < 1e-7) break;
  }
  double ss = 0;
  for (const auto& q : p) ss += std::pow((q - *c).norm() - *r, 2);
  return std::sqrt(ss / std::max<size_t>(n, 1));
}

// Oriented rectangle: the yaw (0..90 deg) whose bounding box sides the points
// lie closest to; returns the rms distance to the nearest side.
double fitBox(const std::vector<Eigen::Vector2d>& p, Eigen::Vector2d* center, Eigen::Vector2d* size, double* yaw) {
  double best = std::numeric_limits<double>::infinity();
  auto eval = [&](double th, Eigen::Vector2d* lo, Eigen::Vector2d* hi) {
    const double ct = std::cos(th), st = std::sin(th);
    *lo = Eigen::Vector2d::Constant(1e9), *hi = Eigen::Vector2d::Constant(-1e9);
    std::vector<Eigen::Vector2d> r(p.size());
    for (size_t i = 0; i < p.size(); ++i) {
      r[i] = Eigen::Vector2d(ct * p[i].x() + st * p[i].y(), -st * p[i].x() + ct * p[i].y());
      *lo = lo->cwiseMin(r[i]), *hi = hi->cwiseMax(r[i]);
    }
    double ss = 0;
    for (const auto& q : r) {
      const double d = std::min({q.x() - lo->x(), hi->x() - q.x(), q.y() - lo->y(), hi->y() - q.y()});
      ss += d * d;
    }
    return std::sqrt(ss / std::max<size_t>(p.size(), 1));
  };
  double best_th = 0;
  for (int k = 0; k < 180; ++k) {
    const double th = k * M_PI / 360.0;
    Eigen::Vector2d lo, hi;
    const double e = eval(th, &lo, &hi);
    if (e < best) best = e, best_th = th;
  }
  for (double step = M_PI / 720; step > 1e-4; step *= 0.5)
    for (double th : {best_th - step, best_th + step}) {
      Eigen::Vector2d lo, hi;
      const double e = eval(th, &lo, &hi);
      if (e < best) best = e, best_th = th;
    }
  Eigen::Vector2d lo, hi;
  eval(best_th, &lo, &hi);
  const Eigen::Vector2d mid = 0.5 * (lo + hi);
  const double ct = std::cos(best_th), st = std::sin(best_th);
  *center = Eigen::Vector2d(ct * mid.x() - st * mid.y(), st * mid.x() + ct * mid.y());
  *size = hi - lo;
  *yaw = best_th;
  return best;
}

}  // namespace

std::vector<Column> findColumns(const std::vector<Eigen::Vector3f>& points, const std::vector<bool>& on_surface,
                                const std::vector<Slab>& slabs, double floor_z, const BimParams& params) {
  std::vector<Column> out;
  const double c = params.column_cell, zb = 0.1;
  const double z_lo = floor_z + 0.3;
  // Top of the building above each 0.2 m cell (ceiling points included).
  const double tc = 0.2;
  auto key2 = [](long a, long b) { return (static_cast<std::uint64_t>(a & 0xffffffff) << 32) | (b & 0xffffffff); };
  std::unordered_map<std::uint64_t, float> top;
  for (const auto& p : points) {
    const auto k = key2(std::lround(std::floor(p.x() / tc)), std::lround(std::floor(p.y() / tc)));
    auto it = top.find(k);
    if (it == top.end()) top.emplace(k, p.z());
    else it->second = std::max(it->second, p.z());
  }
  auto topAt = [&](const Eigen::Vector2d& q) {
    float t = -1e9f;
    const long a = std::lround(std::floor(q.x() / tc)), b = std::lround(std::floor(q.y() / tc));
    for (long i = -2; i <= 2; ++i)
      for (long j = -2; j <= 2; ++j) {
        auto it = top.find(key2(a + i, b + j));
        if (it != top.end()) t = std::max(t, it->second);
      }
    return static_cast<double>(t);
  };
  // Off-surface points per column cell: z bins as bits.
  struct Cell {
    std::uint64_t bins = 0;
    float zmax = -1e9f;
    std::vector<int> idx;
  };
  std::unordered_map<std::uint64_t, Cell> cells;
  for (size_t i = 0; i < points.size(); ++i) {
    if (on_surface[i]) continue;
    const auto& p = points[i];
    if (p.z() < z_lo) continue;
    const int bin = static_cast<int>((p.z() - z_lo) / zb);
    if (bin >= 64) continue;
    Cell& cell = cells[key2(std::lround(std::floor(p.x() / c)), std::lround(std::floor(p.y() / c)))];
    cell.bins |= 1ull << bin;
    cell.zmax = std::max(cell.zmax, p.z());
    cell.idx.push_back(static_cast<int>(i));
  }
  (void)slabs;
  std::unordered_map<std::uint64_t, int> tall;  // cell -> component (-1 unlabelled)
  for (auto& kv : cells) {
    const long a = static_cast<long>(static_cast<std::int32_t>(kv.first >> 32));
    const long b = static_cast<long>(static_cast<std::int32_t>(kv.first & 0xffffffff));
    const Eigen::Vector2d q((a + 0.5) * c, (b + 0.5) * c);
    const double ceiling = topAt(q);
    if (ceiling - floor_z < 1.5) continue;
    if (kv.second.zmax < ceiling - params.column_ceiling_reach) continue;
    const int nb = std::max(1, static_cast<int>((ceiling - params.column_ceiling_reach - z_lo) / zb));
    int filled = 0;
    for (int k = 0; k < std::min(nb, 64); ++k) filled += (kv.second.bins >> k) & 1;
    if (filled < params.column_min_fill * nb) continue;
    tall.emplace(kv.first, -1);
  }
  int next = 0;
  for (auto& kv : tall) {
    if (kv.second >= 0) continue;
    std::vector<std::uint64_t> comp, stack{kv.first};
    kv.second = next;
    while (!stack.empty()) {
      const std::uint64_t k = stack.back();
      stack.pop_back();
      comp.push_back(k);
      const long a = static_cast<std::int32_t>(k >> 32), b = static_cast<std::int32_t>(k & 0xffffffff);
      for (long i = -1; i <= 1; ++i)
        for (long j = -1; j <= 1; ++j) {
          auto it = tall.find(key2(a + i, b + j));
          if (it != tall.end() && it->second < 0) it->second = next, stack.push_back(it->first);
        }
    }
    ++next;
    if (comp.size() < 4) continue;
    std::vector<Eigen::Vector2d> xy;
    double zmin = 1e9, zmax = -1e9;
    for (auto k : comp)
      for (int i : cells[k].idx) {
        xy.emplace_back(points[i].x(), points[i].y());
        zmin = std::min<double>(zmin, points[i].z()), zmax = std::max<double>(zmax, points[i].z());
      }
    Eigen::Vector2d lo = xy[0], hi = xy[0];
    for (const auto& q : xy) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
    const Eigen::Vector2d ext = hi - lo;
    if (ext.maxCoeff() > params.max_column_size || ext.minCoeff() < 0.08) continue;
    Column col;
    Eigen::Vector2d cc;
    double r;
    const double e_circle = fitCircle(xy, &cc, &r);
    Eigen::Vector2d bc, bs;
    double yaw;
    const double e_box = fitBox(xy, &bc, &bs, &yaw);
    if (e_circle < e_box && r > 0.03 && 2 * r < params.max_column_size) {
      col.shape = "cylinder", col.center = cc, col.radius = r, col.rms = e_circle;
    } else {
      col.shape = "box", col.center = bc, col.size = bs, col.yaw = yaw, col.rms = e_box;
    }
    col.base = floor_z;
    col.height = topAt(col.center) - floor_z;
    col.points = xy.size();
    out.push_back(col);
  }
  return out;
}

}  // namespace bim
}  // namespace robobim
