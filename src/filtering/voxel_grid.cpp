#include "robobim/filtering/voxel_grid.h"

#include "cell_hash.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

namespace robobim {
namespace filtering {

const char* toString(VoxelMode m) {
  return m == VoxelMode::Centroid ? "centroid" : "nearest";
}

VoxelMode voxelModeFromString(const std::string& s) {
  if (s == "centroid") return VoxelMode::Centroid;
  if (s == "nearest" || s == "nearest_to_centroid") return VoxelMode::NearestToCentroid;
  throw std::invalid_argument("voxel mode must be 'centroid' or 'nearest' (got '" + s + "')");
}

namespace {
constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
// |index| stays below 2^62 so that neighbour arithmetic (+/-1) cannot overflow.
constexpr double kMaxIndex = 4.0e18;

inline bool voxelIndex(float v, double inv, std::int64_t* out) {
  const double s = static_cast<double>(v) * inv;
  if (!(std::fabs(s) < kMaxIndex)) return false;
  std::int64_t i = static_cast<std::int64_t>(s);
  if (s < static_cast<double>(i)) --i;  // floor for negatives
  *out = i;
  return true;
}
}  // namespace

struct VoxelGrid::Buffers {
  struct Slot {
    std::int64_t x, y, z;
    std::uint32_t id;
    std::uint32_t generation;  // slot is empty unless generation == current
  };
  struct Acc {
    double sx, sy, sz, si;
    std::uint32_t count;
    std::uint32_t best;   // index of the point nearest the mean
    float best_d2;
  };
  std::vector<Slot> table;
  std::uint32_t generation = 0;
  // Sort path: per-point voxel coordinates, packed keys and the sort buffers.
  std::vector<std::int64_t> ix, iy, iz;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed, tmp;
  std::vector<std::uint32_t> point_voxel;
  std::vector<Acc> acc;

  void reset(size_t n) {
    size_t cap = 16;
    while (cap < 2 * n) cap <<= 1;
    if (table.size() < cap || ++generation == 0) {
      table.assign(std::max(cap, table.size()), Slot{0, 0, 0, kNone, 0});
      generation = 1;
    }
    acc.clear();
  }

  std::uint32_t findOrInsert(std::int64_t x, std::int64_t y, std::int64_t z) {
    const size_t mask = table.size() - 1;
    size_t i = hashTriple(x, y, z) & mask;
    for (;;) {
      Slot& s = table[i];
      if (s.generation != generation) {
        s = Slot{x, y, z, static_cast<std::uint32_t>(acc.size()), generation};
        acc.push_back(Acc{0, 0, 0, 0, 0, kNone, std::numeric_limits<float>::infinity()});
        return s.id;
      }
      if (s.x == x && s.y == y && s.z == z) return s.id;
      i = (i + 1) & mask;
    }
  }
};

VoxelGrid::VoxelGrid(const VoxelGridParams& params) : params_(params), buf_(new Buffers) {
  if (!(params.leaf_size > 0) || !std::isfinite(params.leaf_size))
    throw std::invalid_argument("voxel grid leaf_size must be a finite number > 0");
}
VoxelGrid::~VoxelGrid() = default;
VoxelGrid::VoxelGrid(VoxelGrid&&) noexcept = default;
VoxelGrid& VoxelGrid::operator=(VoxelGrid&&) noexcept = default;

namespace {
int bitWidth(std::uint64_t v) {
  int b = 0;
  while (v) ++b, v >>= 1;
  return b;
}

// Stable LSD radix sort on the low `bits` bits of the key, 11 bits per pass.
void radixSort(std::vector<std::pair<std::uint64_t, std::uint32_t>>* a,
               std::vector<std::pair<std::uint64_t, std::uint32_t>>* tmp, int bits) {
  const size_t n = a->size();
  tmp->resize(n);
  for (int shift = 0; shift < bits; shift += 11) {
    size_t count[2049] = {0};
    for (const auto& e : *a) ++count[((e.first >> shift) & 2047) + 1];
    if (count[((a->front().first >> shift) & 2047) + 1] == n) continue;  // one digit value: nothing to do
    for (int d = 0; d < 2048; ++d) count[d + 1] += count[d];
    for (const auto& e : *a) (*tmp)[count[(e.first >> shift) & 2047]++] = e;
    a->swap(*tmp);
  }
}
}  // namespace

void VoxelGrid::filter(const Cloud& in, Cloud* out) {
  if (&in == out) throw std::invalid_argument("VoxelGrid::filter: in and out must differ");
  Buffers& b = *buf_;
  const size_t n = in.size();
  if (n >= kNone) throw std::invalid_argument("VoxelGrid::filter: cloud too large");
  const double inv = 1.0 / params_.leaf_size;
  skipped_ = 0;
  out->clear();

  // Voxel coordinates (64-bit, anchored at the origin) and their bounds.
  b.ix.resize(n);
  b.iy.resize(n);
  b.iz.resize(n);
  b.point_voxel.assign(n, 0);
  std::int64_t lo[3] = {INT64_MAX, INT64_MAX, INT64_MAX}, hi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
  size_t valid = 0;
  for (size_t i = 0; i < n; ++i) {
    const Point& p = in[i];
    std::int64_t x, y, z;
    if (!isFinite(p) || !voxelIndex(p.x, inv, &x) || !voxelIndex(p.y, inv, &y) || !voxelIndex(p.z, inv, &z)) {
      b.point_voxel[i] = kNone;
      ++skipped_;
      continue;
    }
    b.ix[i] = x, b.iy[i] = y, b.iz[i] = z;
    lo[0] = std::min(lo[0], x), hi[0] = std::max(hi[0], x);
    lo[1] = std::min(lo[1], y), hi[1] = std::max(hi[1], y);
    lo[2] = std::min(lo[2], z), hi[2] = std::max(hi[2], z);
    ++valid;
  }
  voxels_ = 0;
  if (valid == 0) return;
  // Offsets from the minimum need bx + by + bz bits; when they fit in 64
  // (any building: 2^21 voxels per axis is 10 km at 5 mm) the voxels are
  // found by a radix sort of packed keys, otherwise by hashing the triple.
  const int bx = bitWidth(static_cast<std::uint64_t>(hi[0] - lo[0]));
  const int by = bitWidth(static_cast<std::uint64_t>(hi[1] - lo[1]));
  const int bz = bitWidth(static_cast<std::uint64_t>(hi[2] - lo[2]));
  b.acc.clear();
  if (bx + by + bz <= 64) {
    b.keyed.clear();
    b.keyed.reserve(valid);
    for (size_t i = 0; i < n; ++i) {
      if (b.point_voxel[i] == kNone) continue;
      const std::uint64_t key = (static_cast<std::uint64_t>(b.ix[i] - lo[0]) << (by + bz)) |
                                (static_cast<std::uint64_t>(b.iy[i] - lo[1]) << bz) |
                                static_cast<std::uint64_t>(b.iz[i] - lo[2]);
      b.keyed.emplace_back(key, static_cast<std::uint32_t>(i));
    }
    radixSort(&b.keyed, &b.tmp, bx + by + bz);
    // Voxels in key order; the stable sort keeps each voxel's points in
    // input order, so one pass over a voxel's run gives the same sums (and
    // the same nearest point, first on ties) as the input-order passes below.
    const size_t m = b.keyed.size();
    out->reserve(m / 2);
    size_t k = 0;
    while (k < m) {
      const std::uint64_t key = b.keyed[k].first;
      size_t e = k + 1;
      while (e < m && b.keyed[e].first == key) ++e;
      ++voxels_;
      const std::uint32_t count = static_cast<std::uint32_t>(e - k);
      if (count >= params_.min_points) {
        double sx = 0, sy = 0, sz = 0, si = 0;
        for (size_t j = k; j < e; ++j) {
          const Point& p = in[b.keyed[j].second];
          sx += p.x;
          sy += p.y;
          sz += p.z;
          si += p.intensity;
        }
        const double c = count;
        sx /= c, sy /= c, sz /= c, si /= c;
        std::uint32_t best = b.keyed[k].second;
        if (count > 1) {
          float best_d2 = std::numeric_limits<float>::infinity();
          const float mx = static_cast<float>(sx), my = static_cast<float>(sy), mz = static_cast<float>(sz);
          for (size_t j = k; j < e; ++j) {
            const Point& p = in[b.keyed[j].second];
            const float dx = p.x - mx, dy = p.y - my, dz = p.z - mz;
            const float d2 = dx * dx + dy * dy + dz * dz;
            if (d2 < best_d2) best_d2 = d2, best = b.keyed[j].second;
          }
        }
        const Point& nearest = in[best];
        if (params_.mode == VoxelMode::NearestToCentroid) {
          out->push_back(nearest);
        } else {
          Point q;
          q.x = static_cast<float>(sx);
          q.y = static_cast<float>(sy);
          q.z = static_cast<float>(sz);
          q.intensity = static_cast<float>(si);
          q.ring = nearest.ring;
          q.time = nearest.time;
          out->push_back(q);
        }
      }
      k = e;
    }
    return;
  } else {
    b.reset(n);
    for (size_t i = 0; i < n; ++i)
      if (b.point_voxel[i] != kNone) b.point_voxel[i] = b.findOrInsert(b.ix[i], b.iy[i], b.iz[i]);
  }
  // Hashed path: sums in input order (deterministic, like the sorted path's runs).
  for (size_t i = 0; i < n; ++i) {
    const std::uint32_t id = b.point_voxel[i];
    if (id == kNone) continue;
    const Point& p = in[i];
    Buffers::Acc& a = b.acc[id];
    a.sx += p.x;
    a.sy += p.y;
    a.sz += p.z;
    a.si += p.intensity;
    ++a.count;
  }
  voxels_ = b.acc.size();
  for (auto& a : b.acc) {
    const double c = a.count;
    a.sx /= c;
    a.sy /= c;
    a.sz /= c;
    a.si /= c;
  }
  // The point nearest each mean (first one on ties).
  for (size_t i = 0; i < n; ++i) {
    const std::uint32_t id = b.point_voxel[i];
    if (id == kNone) continue;
    Buffers::Acc& a = b.acc[id];
    const float dx = in[i].x - static_cast<float>(a.sx);
    const float dy = in[i].y - static_cast<float>(a.sy);
    const float dz = in[i].z - static_cast<float>(a.sz);
    const float d2 = dx * dx + dy * dy + dz * dz;
    if (d2 < a.best_d2) {
      a.best_d2 = d2;
      a.best = static_cast<std::uint32_t>(i);
    }
  }
  out->reserve(b.acc.size());
  for (const auto& a : b.acc) {
    if (a.count < params_.min_points) continue;
    const Point& nearest = in[a.best];
    if (params_.mode == VoxelMode::NearestToCentroid) {
      out->push_back(nearest);
    } else {
      Point p;
      p.x = static_cast<float>(a.sx);
      p.y = static_cast<float>(a.sy);
      p.z = static_cast<float>(a.sz);
      p.intensity = static_cast<float>(a.si);
      p.ring = nearest.ring;
      p.time = nearest.time;
      out->push_back(p);
    }
  }
}

}  // namespace filtering
}  // namespace robobim
