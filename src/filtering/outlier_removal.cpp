#include "robobim/filtering/outlier_removal.h"

#include "cell_hash.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace robobim {
namespace filtering {

namespace {
constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

inline std::int64_t cellIndex(float v, double inv) {
  const double s = static_cast<double>(v) * inv;
  std::int64_t i = static_cast<std::int64_t>(s);
  if (s < static_cast<double>(i)) --i;
  return i;
}

// Sorted array of the k smallest values seen (ascending).
struct TopK {
  float* v;
  size_t k, m = 0;
  TopK(float* storage, size_t k_) : v(storage), k(k_) {}
  inline void push(float d2) {
    if (m == k) {
      if (!(d2 < v[k - 1])) return;
      size_t j = k - 1;
      while (j > 0 && v[j - 1] > d2) {
        v[j] = v[j - 1];
        --j;
      }
      v[j] = d2;
      return;
    }
    size_t j = m++;
    while (j > 0 && v[j - 1] > d2) {
      v[j] = v[j - 1];
      --j;
    }
    v[j] = d2;
  }
};
}  // namespace

struct NeighborGrid::Impl {
  double cell = 1, inv = 1;
  size_t n = 0;
  std::vector<float> x, y, z;            // in cell order
  std::vector<std::uint32_t> original;   // cell-order position -> input index
  struct Cell {
    std::int64_t cx, cy, cz;
    std::uint32_t begin, end;
  };
  std::vector<Cell> cells;
  std::vector<std::uint32_t> point_cell;  // input index -> cell
  struct Slot {
    std::int64_t cx, cy, cz;
    std::uint32_t id;
  };
  std::vector<Slot> table;
  std::int64_t lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // occupied cell bounds

  // Dense cell index over the occupied bounds when it is small (fast
  // lookups); the hash table otherwise.
  std::vector<std::uint32_t> dense;
  std::int64_t dn[3] = {0, 0, 0};

  std::uint32_t find(std::int64_t cx, std::int64_t cy, std::int64_t cz) const {
    if (!dense.empty()) {
      if (cx < lo[0] || cy < lo[1] || cz < lo[2] || cx > hi[0] || cy > hi[1] || cz > hi[2]) return kNone;
      return dense[static_cast<size_t>(((cx - lo[0]) * dn[1] + (cy - lo[1])) * dn[2] + (cz - lo[2]))];
    }
    const size_t mask = table.size() - 1;
    size_t i = hashTriple(cx, cy, cz) & mask;
    for (;;) {
      const Slot& s = table[i];
      if (s.id == kNone) return kNone;
      if (s.cx == cx && s.cy == cy && s.cz == cz) return s.id;
      i = (i + 1) & mask;
    }
  }
  std::uint32_t insert(std::int64_t cx, std::int64_t cy, std::int64_t cz) {
    const size_t mask = table.size() - 1;
    size_t i = hashTriple(cx, cy, cz) & mask;
    for (;;) {
      Slot& s = table[i];
      if (s.id == kNone) {
        s = Slot{cx, cy, cz, static_cast<std::uint32_t>(cells.size())};
        cells.push_back(Cell{cx, cy, cz, 0, 0});
        return s.id;
      }
      if (s.cx == cx && s.cy == cy && s.cz == cz) return s.id;
      i = (i + 1) & mask;
    }
  }

  // Appends to `ranges` the [begin, end) of the occupied cells with
  // Chebyshev distance exactly `ring` from cell c (ring 0 = c itself).
  void shell(const Cell& c, std::int64_t ring,
             std::vector<std::pair<std::uint32_t, std::uint32_t>>* ranges) const {
    for (std::int64_t dx = -ring; dx <= ring; ++dx)
      for (std::int64_t dy = -ring; dy <= ring; ++dy) {
        const bool edge_xy = (dx == -ring || dx == ring || dy == -ring || dy == ring);
        const std::int64_t step = edge_xy ? 1 : 2 * ring;
        for (std::int64_t dz = -ring; dz <= ring; dz += (step == 0 ? 1 : step)) {
          const std::uint32_t id = find(c.cx + dx, c.cy + dy, c.cz + dz);
          if (id != kNone) ranges->emplace_back(cells[id].begin, cells[id].end);
        }
      }
  }

  // Smallest distance from (qx,qy,qz) to the outside of the block of cells
  // within Chebyshev distance `ring` of c.
  double margin(const Cell& c, std::int64_t ring, float qx, float qy, float qz) const {
    const double q[3] = {qx, qy, qz};
    const std::int64_t cc[3] = {c.cx, c.cy, c.cz};
    double m = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      const double lo_face = static_cast<double>(cc[a] - ring) * cell;
      const double hi_face = static_cast<double>(cc[a] + ring + 1) * cell;
      m = std::min(m, std::min(q[a] - lo_face, hi_face - q[a]));
    }
    return std::max(0.0, m);
  }

  // True when the block around c at `ring` holds every occupied cell.
  bool covers(const Cell& c, std::int64_t ring) const {
    return c.cx - ring <= lo[0] && c.cx + ring >= hi[0] && c.cy - ring <= lo[1] &&
           c.cy + ring >= hi[1] && c.cz - ring <= lo[2] && c.cz + ring >= hi[2];
  }

  // Coarser grid (4x the cell) over the same points, built on first use:
  // sparse regions are searched there instead of probing many empty cells.
  mutable std::unique_ptr<Impl> coarser;
  const Impl& coarse() const {
    if (!coarser) {
      coarser.reset(new Impl);
      coarser->buildFrom(x, y, z, original, cell * 4);
    }
    return *coarser;
  }

  void buildFrom(const std::vector<float>& xs, const std::vector<float>& ys, const std::vector<float>& zs,
                 const std::vector<std::uint32_t>& ids, double c);

  // Exact k nearest (squared, ascending) of the query point (coordinates q,
  // input index self, which is excluded). Searches rings 0..2 here, then
  // continues on the coarser grid.
  size_t knn(float qx, float qy, float qz, std::uint32_t self, size_t k, float* best,
             std::vector<std::pair<std::uint32_t, std::uint32_t>>* ranges) const {
    const Cell c{cellIndex(qx, inv), cellIndex(qy, inv), cellIndex(qz, inv), 0, 0};
    TopK top(best, k);
    for (std::int64_t ring = 0;; ++ring) {
      ranges->clear();
      shell(c, ring, ranges);
      for (const auto& r : *ranges)
        for (std::uint32_t j = r.first; j < r.second; ++j) {
          if (original[j] == self) continue;
          const float dx = x[j] - qx, dy = y[j] - qy, dz = z[j] - qz;
          top.push(dx * dx + dy * dy + dz * dz);
        }
      if (covers(c, ring)) break;
      if (top.m == k) {
        const double mg = margin(c, ring, qx, qy, qz);
        if (static_cast<double>(top.v[k - 1]) <= mg * mg * (1 - 1e-6)) break;
      }
      if (ring >= 2) return coarse().knn(qx, qy, qz, self, k, best, ranges);
    }
    return top.m;
  }
};

NeighborGrid::NeighborGrid() : impl_(new Impl) {}
NeighborGrid::~NeighborGrid() = default;
NeighborGrid::NeighborGrid(NeighborGrid&&) noexcept = default;
NeighborGrid& NeighborGrid::operator=(NeighborGrid&&) noexcept = default;
double NeighborGrid::cell() const { return impl_->cell; }
size_t NeighborGrid::size() const { return impl_->n; }

void NeighborGrid::build(const Cloud& cloud, double cell) {
  if (!(cell > 0) || !std::isfinite(cell))
    throw std::invalid_argument("NeighborGrid: cell must be a finite number > 0");
  std::vector<float> xs(cloud.size()), ys(cloud.size()), zs(cloud.size());
  std::vector<std::uint32_t> ids(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    xs[i] = cloud[i].x;
    ys[i] = cloud[i].y;
    zs[i] = cloud[i].z;
    ids[i] = static_cast<std::uint32_t>(i);
  }
  impl_->buildFrom(xs, ys, zs, ids, cell);
}

namespace {
int bitWidth(std::uint64_t v) {
  int b = 0;
  while (v) ++b, v >>= 1;
  return b;
}
}  // namespace

void NeighborGrid::Impl::buildFrom(const std::vector<float>& xs, const std::vector<float>& ys,
                                   const std::vector<float>& zs, const std::vector<std::uint32_t>& ids, double c) {
  Impl& g = *this;
  g.coarser.reset();
  g.cell = c;
  g.inv = 1.0 / c;
  g.n = xs.size();
  g.cells.clear();
  g.dense.clear();
  g.table.clear();
  g.point_cell.assign(g.n, kNone);  // indexed by input index (ids may be a permutation)
  for (int a = 0; a < 3; ++a) {
    g.lo[a] = std::numeric_limits<std::int64_t>::max();
    g.hi[a] = std::numeric_limits<std::int64_t>::min();
  }
  std::vector<std::int64_t> cc(3 * g.n);
  for (size_t i = 0; i < g.n; ++i) {
    cc[3 * i] = cellIndex(xs[i], g.inv);
    cc[3 * i + 1] = cellIndex(ys[i], g.inv);
    cc[3 * i + 2] = cellIndex(zs[i], g.inv);
    for (int a = 0; a < 3; ++a) {
      g.lo[a] = std::min(g.lo[a], cc[3 * i + a]);
      g.hi[a] = std::max(g.hi[a], cc[3 * i + a]);
    }
  }
  if (g.n == 0) return;
  // Points sorted by cell (x-major, then y, then z): a cell's points are
  // contiguous and neighbouring cells are near in memory, which keeps the
  // neighbour probes of the queries (processed in this order) in cache.
  std::vector<std::uint32_t> order(g.n);
  const int bx = bitWidth(static_cast<std::uint64_t>(g.hi[0] - g.lo[0]));
  const int by = bitWidth(static_cast<std::uint64_t>(g.hi[1] - g.lo[1]));
  const int bz = bitWidth(static_cast<std::uint64_t>(g.hi[2] - g.lo[2]));
  if (bx + by + bz <= 64) {
    std::vector<std::pair<std::uint64_t, std::uint32_t>> a(g.n), tmp(g.n);
    for (size_t i = 0; i < g.n; ++i)
      a[i] = {(static_cast<std::uint64_t>(cc[3 * i] - g.lo[0]) << (by + bz)) |
                  (static_cast<std::uint64_t>(cc[3 * i + 1] - g.lo[1]) << bz) |
                  static_cast<std::uint64_t>(cc[3 * i + 2] - g.lo[2]),
              static_cast<std::uint32_t>(i)};
    for (int shift = 0; shift < bx + by + bz; shift += 11) {
      size_t count[2049] = {0};
      for (const auto& e : a) ++count[((e.first >> shift) & 2047) + 1];
      if (count[((a.front().first >> shift) & 2047) + 1] == g.n) continue;
      for (int d = 0; d < 2048; ++d) count[d + 1] += count[d];
      for (const auto& e : a) tmp[count[(e.first >> shift) & 2047]++] = e;
      a.swap(tmp);
    }
    for (size_t i = 0; i < g.n; ++i) order[i] = a[i].second;
  } else {
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(), [&](std::uint32_t p, std::uint32_t q) {
      return std::lexicographical_compare(&cc[3 * p], &cc[3 * p + 3], &cc[3 * q], &cc[3 * q + 3]);
    });
  }
  g.x.resize(g.n);
  g.y.resize(g.n);
  g.z.resize(g.n);
  g.original.resize(g.n);
  for (size_t k = 0; k < g.n; ++k) {
    const std::uint32_t i = order[k];
    const std::int64_t* ci = &cc[3 * i];
    if (k == 0 || !std::equal(ci, ci + 3, &cc[3 * order[k - 1]]))
      g.cells.push_back(Cell{ci[0], ci[1], ci[2], static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(k)});
    ++g.cells.back().end;
    g.x[k] = xs[i];
    g.y[k] = ys[i];
    g.z[k] = zs[i];
    g.original[k] = ids[i];
    g.point_cell[ids[i]] = static_cast<std::uint32_t>(g.cells.size() - 1);
  }
  double ncells = 1;
  for (int a = 0; a < 3; ++a) g.dn[a] = g.hi[a] - g.lo[a] + 1, ncells *= static_cast<double>(g.dn[a]);
  if (ncells <= std::max(double(1 << 20), 8.0 * g.n) && ncells <= double(1 << 24)) {
    g.dense.assign(static_cast<size_t>(ncells), kNone);
    for (size_t id = 0; id < g.cells.size(); ++id) {
      const auto& cl = g.cells[id];
      g.dense[static_cast<size_t>(((cl.cx - g.lo[0]) * g.dn[1] + (cl.cy - g.lo[1])) * g.dn[2] + (cl.cz - g.lo[2]))] =
          static_cast<std::uint32_t>(id);
    }
  } else {
    size_t cap = 16;
    while (cap < 2 * g.cells.size()) cap <<= 1;
    g.table.assign(cap, Impl::Slot{0, 0, 0, kNone});
    for (size_t id = 0; id < g.cells.size(); ++id) {
      const auto& cl = g.cells[id];
      const size_t mask = g.table.size() - 1;
      size_t h = hashTriple(cl.cx, cl.cy, cl.cz) & mask;
      while (g.table[h].id != kNone) h = (h + 1) & mask;
      g.table[h] = Impl::Slot{cl.cx, cl.cy, cl.cz, static_cast<std::uint32_t>(id)};
    }
  }
}

void NeighborGrid::kNearestSquared(size_t query, size_t k, std::vector<float>* sq) const {
  const Impl& g = *impl_;
  if (query >= g.n) throw std::out_of_range("NeighborGrid::kNearestSquared: bad query index");
  sq->assign(std::max<size_t>(k, 1), 0.f);
  if (k == 0) {
    sq->clear();
    return;
  }
  const Impl::Cell& c = g.cells[g.point_cell[query]];
  size_t pos = c.begin;
  while (g.original[pos] != query) ++pos;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> ranges;
  const size_t m = g.knn(g.x[pos], g.y[pos], g.z[pos], static_cast<std::uint32_t>(query), k, sq->data(), &ranges);
  sq->resize(m);
}

size_t NeighborGrid::countWithin(size_t query, double radius, size_t stop_at) const {
  const Impl& g = *impl_;
  if (query >= g.n) throw std::out_of_range("NeighborGrid::countWithin: bad query index");
  const Impl::Cell& c = g.cells[g.point_cell[query]];
  size_t pos = c.begin;
  while (g.original[pos] != query) ++pos;
  const std::int64_t rings = static_cast<std::int64_t>(std::ceil(radius * g.inv));
  const double r2 = radius * radius;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> ranges;
  for (std::int64_t ring = 0; ring <= rings; ++ring) g.shell(c, ring, &ranges);
  size_t count = 0;
  for (const auto& r : ranges)
    for (std::uint32_t j = r.first; j < r.second; ++j) {
      if (j == pos) continue;
      const float dx = g.x[j] - g.x[pos], dy = g.y[j] - g.y[pos], dz = g.z[j] - g.z[pos];
      if (static_cast<double>(dx * dx + dy * dy + dz * dz) <= r2) {
        if (++count == stop_at) return count;
      }
    }
  return count;
}

void NeighborGrid::meanKnnDistances(size_t k, std::vector<float>* mean_dists) const {
  const Impl& g = *impl_;
  mean_dists->assign(g.n, 0.f);
  if (k == 0 || g.n == 0) return;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> ranges, scratch;
  std::vector<float> bx, by, bz, d2;  // candidates of the cell's block, contiguous
  std::vector<std::uint32_t> bpos;
  std::vector<float> best(k);
  auto gather = [&](const std::vector<std::pair<std::uint32_t, std::uint32_t>>& rs) {
    for (const auto& r : rs)
      for (std::uint32_t j = r.first; j < r.second; ++j) {
        bx.push_back(g.x[j]);
        by.push_back(g.y[j]);
        bz.push_back(g.z[j]);
        bpos.push_back(j);
      }
  };
  for (const auto& c : g.cells) {
    // Candidates of the 3x3x3 block, shared by every query of this cell;
    // the 5x5x5 shell is added once for the cell when a query needs it.
    bx.clear(), by.clear(), bz.clear(), bpos.clear();
    ranges.clear();
    g.shell(c, 0, &ranges);
    g.shell(c, 1, &ranges);
    gather(ranges);
    const size_t n1 = bx.size();
    bool have2 = false;
    const bool covers1 = g.covers(c, 1), covers2 = g.covers(c, 2);
    for (std::uint32_t pos = c.begin; pos < c.end; ++pos) {
      const float qx = g.x[pos], qy = g.y[pos], qz = g.z[pos];
      TopK top(best.data(), k);
      // Squared distances in one vectorisable pass, then a threshold selection.
      auto scan = [&](size_t from, size_t to) {
        d2.resize(to);
        const float* X = bx.data();
        const float* Y = by.data();
        const float* Z = bz.data();
        float* D = d2.data();
        for (size_t j = from; j < to; ++j) {
          const float dx = X[j] - qx, dy = Y[j] - qy, dz = Z[j] - qz;
          D[j] = dx * dx + dy * dy + dz * dz;
        }
        for (size_t j = from; j < to; ++j) {
          if (top.m == k && !(D[j] < best[k - 1])) continue;
          if (bpos[j] == pos) continue;
          top.push(D[j]);
        }
      };
      scan(0, n1);
      auto exactAt = [&](std::int64_t ring, bool covers) {
        if (covers) return true;
        if (top.m < k) return false;
        const double mg = g.margin(c, ring, qx, qy, qz);
        return static_cast<double>(best[k - 1]) <= mg * mg * (1 - 1e-6);
      };
      size_t m = top.m;
      if (!exactAt(1, covers1)) {
        if (!have2) {
          ranges.clear();
          g.shell(c, 2, &ranges);
          gather(ranges);
          have2 = true;
        }
        scan(n1, bx.size());
        m = top.m;
        if (!exactAt(2, covers2)) m = g.knn(qx, qy, qz, g.original[pos], k, best.data(), &scratch);  // coarser grid
      }
      double sum = 0;
      for (size_t i = 0; i < m; ++i) sum += std::sqrt(static_cast<double>(best[i]));
      (*mean_dists)[g.original[pos]] = m ? static_cast<float>(sum / static_cast<double>(k)) : 0.f;
    }
  }
}

void NeighborGrid::radiusSupport(double radius, size_t min_neighbors, std::vector<char>* keep) const {
  const Impl& g = *impl_;
  keep->assign(g.n, 0);
  if (min_neighbors == 0) {
    keep->assign(g.n, 1);
    return;
  }
  const std::int64_t rings = static_cast<std::int64_t>(std::ceil(radius * g.inv));
  const double r2 = radius * radius;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> block;
  for (const auto& c : g.cells) {
    block.clear();
    for (std::int64_t ring = 0; ring <= rings; ++ring) g.shell(c, ring, &block);
    for (std::uint32_t pos = c.begin; pos < c.end; ++pos) {
      const float qx = g.x[pos], qy = g.y[pos], qz = g.z[pos];
      size_t count = 0;
      for (const auto& r : block) {
        for (std::uint32_t j = r.first; j < r.second; ++j) {
          if (j == pos) continue;
          const float dx = g.x[j] - qx, dy = g.y[j] - qy, dz = g.z[j] - qz;
          if (static_cast<double>(dx * dx + dy * dy + dz * dz) <= r2) ++count;
        }
        if (count >= min_neighbors) break;
      }
      (*keep)[g.original[pos]] = count >= min_neighbors;
    }
  }
}

double suggestKnnCell(const Cloud& cloud, size_t k) {
  if (cloud.size() < 2) return 1.0;
  Eigen::Array3d lo = Eigen::Array3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Array3d hi = -lo;
  for (const auto& p : cloud) {
    const Eigen::Array3d v(p.x, p.y, p.z);
    lo = lo.min(v);
    hi = hi.max(v);
  }
  const Eigen::Array3d ext = (hi - lo).max(1e-3);
  const double n = static_cast<double>(cloud.size());
  // Volume-filling guess, then correct for surface-like data: count the
  // occupied cells of a strided sample; points per occupied cell grow like
  // cell^2 on surfaces.
  double h = std::cbrt(ext.prod() / n) * std::cbrt(static_cast<double>(std::max<size_t>(k, 1)));
  const size_t stride = std::max<size_t>(1, cloud.size() / 4096);
  const double target = std::max(2.0, static_cast<double>(k));
  for (int iter = 0; iter < 2; ++iter) {
    const double inv = 1.0 / h;
    std::vector<std::uint64_t> keys;
    keys.reserve(cloud.size() / stride + 1);
    for (size_t i = 0; i < cloud.size(); i += stride) {
      const auto& p = cloud[i];
      keys.push_back(hashTriple(cellIndex(p.x, inv), cellIndex(p.y, inv), cellIndex(p.z, inv)));
    }
    std::sort(keys.begin(), keys.end());
    const double occupied = static_cast<double>(std::unique(keys.begin(), keys.end()) - keys.begin());
    const double per_cell = (n / occupied);  // the full cloud, assuming the sample covers the same cells
    const double scale = std::sqrt(target / per_cell);
    h *= std::min(4.0, std::max(0.25, scale));
    if (scale > 0.8 && scale < 1.25) break;
  }
  return h;
}

StatisticalOutlierRemoval::StatisticalOutlierRemoval(const StatisticalOutlierParams& p) : params_(p) {
  if (p.mean_k < 1) throw std::invalid_argument("statistical outlier removal: mean_k must be >= 1");
  if (!std::isfinite(p.stddev_mul))
    throw std::invalid_argument("statistical outlier removal: stddev_mul must be finite");
  if (p.cell < 0 || !std::isfinite(p.cell))
    throw std::invalid_argument("statistical outlier removal: cell must be >= 0");
}

void StatisticalOutlierRemoval::filter(const Cloud& in, Cloud* out) {
  if (&in == out) throw std::invalid_argument("StatisticalOutlierRemoval::filter: in and out must differ");
  out->clear();
  mean_dists_.clear();
  threshold_ = std::numeric_limits<double>::infinity();
  if (in.size() <= params_.mean_k) {
    *out = in;
    return;
  }
  const double cell = params_.cell > 0 ? params_.cell : suggestKnnCell(in, params_.mean_k);
  grid_.build(in, cell);
  grid_.meanKnnDistances(params_.mean_k, &mean_dists_);
  // Mean and (n-1) standard deviation exactly as PCL computes them.
  double sum = 0, sq_sum = 0;
  for (const float d : mean_dists_) {
    sum += d;
    sq_sum += d * d;
  }
  const double n = static_cast<double>(mean_dists_.size());
  const double mean = sum / n;
  const double variance = (sq_sum - sum * sum / n) / (n - 1);
  threshold_ = mean + params_.stddev_mul * std::sqrt(std::max(0.0, variance));
  out->reserve(in.size());
  for (size_t i = 0; i < in.size(); ++i)
    if (!(mean_dists_[i] > threshold_)) out->push_back(in[i]);
}

RadiusOutlierRemoval::RadiusOutlierRemoval(const RadiusOutlierParams& p) : params_(p) {
  if (!(p.radius > 0) || !std::isfinite(p.radius))
    throw std::invalid_argument("radius outlier removal: radius must be a finite number > 0");
}

void RadiusOutlierRemoval::filter(const Cloud& in, Cloud* out) {
  if (&in == out) throw std::invalid_argument("RadiusOutlierRemoval::filter: in and out must differ");
  out->clear();
  if (in.empty()) return;
  grid_.build(in, params_.radius);
  grid_.radiusSupport(params_.radius, params_.min_neighbors, &keep_);
  out->reserve(in.size());
  for (size_t i = 0; i < in.size(); ++i)
    if (keep_[i]) out->push_back(in[i]);
}

}  // namespace filtering
}  // namespace robobim
