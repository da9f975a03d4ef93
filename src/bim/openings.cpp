// Openings of a wall face: cells of the face without points are holes when
// the scan could have seen them (a free line of sight from some sensor
// position on the face's side, within range and not too grazing) and
// occlusions otherwise. Holes -> rectangles whose edges are refined on the
// face's points around them.
#include "internal.h"
#include "robobim/bim/model.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_set>

namespace robobim {
namespace bim {

struct VisibilityMap::Impl {
  double voxel, inv;
  std::unordered_set<std::uint64_t> cells;
  std::uint64_t key(const Eigen::Vector3d& p) const {
    const auto q = [&](double v) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v * inv)) & ((1 << 21) - 1));
    };
    return q(p.x()) | (q(p.y()) << 21) | (q(p.z()) << 42);
  }
};

VisibilityMap::VisibilityMap(const std::vector<Eigen::Vector3f>& points, double voxel) : impl_(new Impl) {
  impl_->voxel = voxel;
  impl_->inv = 1.0 / voxel;
  impl_->cells.reserve(points.size());
  for (const auto& p : points) impl_->cells.insert(impl_->key(p.cast<double>()));
}

VisibilityMap::~VisibilityMap() = default;

bool VisibilityMap::occupied(const Eigen::Vector3d& p) const { return impl_->cells.count(impl_->key(p)) > 0; }

bool VisibilityMap::free(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  const double len = (b - a).norm();
  const int steps = static_cast<int>(std::ceil(len / (0.5 * impl_->voxel)));
  std::uint64_t last = ~0ull;
  for (int k = 1; k <= steps; ++k) {
    const Eigen::Vector3d p = a + (b - a) * (static_cast<double>(k) / steps);
    const std::uint64_t key = impl_->key(p);
    if (key == last) continue;
    last = key;
    if (impl_->cells.count(key)) return false;
  }
  return true;
}

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

constexpr double kEdgeSolid = 0.30;   // [m] of wall beside a hole's cells searched for the edge
constexpr double kEdgeRef = 0.16;     // [m] the outer part of that: the density reference
constexpr double kEdgeSearch = 0.10;  // [m] into the hole's first cells
constexpr double kEdgeBin = 0.02;     // [m] = the run cloud's voxel: one lattice column per bin

// Coordinates v measured from a hole's edge estimate, negative on the wall
// side ([-kEdgeSolid, kEdgeSearch]): the edge as the length of wall the
// points beyond the reference part stand for, e = -kEdgeSolid + kEdgeRef +
// sum(min(count, ref)) / ref * bin, ref = the reference part's mean count per
// bin. Unbiased for a step blurred by symmetric noise; the cap keeps the
// extra points of the reveal at the edge from pushing it into the hole.
bool densityEdge(const std::vector<double>& v, double* edge) {
  const int n_ref = static_cast<int>(std::lround(kEdgeRef / kEdgeBin));
  const int nb = static_cast<int>(std::lround((kEdgeSolid + kEdgeSearch) / kEdgeBin));
  std::vector<double> h(nb, 0.0);
  for (double x : v) {
    const int b = static_cast<int>(std::floor((x + kEdgeSolid) / kEdgeBin));
    if (b >= 0 && b < nb) h[b] += 1;
  }
  double ref = 0;
  for (int b = 0; b < n_ref; ++b) ref += h[b];
  ref /= n_ref;
  if (ref < 3) return false;  // too few points beside the hole to tell
  double sum = 0;
  for (int b = n_ref; b < nb; ++b) sum += std::min(h[b], ref);
  *edge = -kEdgeSolid + kEdgeRef + sum / ref * kEdgeBin;
  return true;
}

}  // namespace

std::vector<Opening> findOpenings(const std::vector<Eigen::Vector3f>& points, const WallFace& face,
                                  const SensorPath& path, const VisibilityMap& vis, double floor_z,
                                  const BimParams& params) {
  std::vector<Opening> out;
  const double c = params.opening_cell;
  const double s0 = face.u_min, z0 = floor_z;
  const int nu = static_cast<int>(std::ceil((face.u_max - s0) / c));
  const int nz = static_cast<int>(std::ceil((face.z_max - z0) / c));
  if (nu < 3 || nz < 3) return out;
  const Eigen::Vector2d u = face.u();
  // Face points in (s, z)
  std::vector<Eigen::Vector2d> sz;
  sz.reserve(face.indices.size());
  std::vector<std::uint8_t> occ(static_cast<size_t>(nu) * nz, 0);
  for (int i : face.indices) {
    const double s = u.dot(points[i].head<2>().cast<double>()), z = points[i].z();
    sz.emplace_back(s, z);
    const int a = static_cast<int>(std::floor((s - s0) / c)), b = static_cast<int>(std::floor((z - z0) / c));
    if (a >= 0 && a < nu && b >= 0 && b < nz) occ[static_cast<size_t>(b) * nu + a] = 1;
  }
  // Sensor positions on the face's side within range of it.
  std::vector<Eigen::Vector3d> origins;
  const Eigen::Vector2d mid = face.at(0.5 * (face.u_min + face.u_max));
  const double half = 0.5 * (face.u_max - face.u_min);
  for (const auto& o : path.positions) {
    const double front = face.normal.dot(o.head<2>()) - face.d;
    if (front < 0.2) continue;
    const double along = std::abs(u.dot(o.head<2>() - mid));
    if (std::hypot(front, std::max(0.0, along - half)) > params.max_range) continue;
    origins.push_back(o);
  }
  const double min_cos = std::cos(params.max_incidence_deg * M_PI / 180.0);
  // 0 = surface, 1 = empty and seen (hole), 2 = empty, not seen (occlusion / out of view)
  std::vector<std::uint8_t> state(occ.size(), 0);
  std::vector<const Eigen::Vector3d*> ok;
  for (int b = 0; b < nz; ++b)
    for (int a = 0; a < nu; ++a) {
      const size_t k = static_cast<size_t>(b) * nu + a;
      if (occ[k]) continue;
      state[k] = 2;
      const Eigen::Vector2d q2 = face.at(s0 + (a + 0.5) * c);
      const Eigen::Vector3d q(q2.x(), q2.y(), z0 + (b + 0.5) * c);
      ok.clear();
      for (const auto& o : origins) {
        const Eigen::Vector3d v = o - q;
        const double dist = v.norm();
        if (dist > params.max_range || dist < 0.3) continue;
        const double front = face.normal.dot(v.head<2>());
        if (front / dist < min_cos) continue;
        ok.push_back(&o);
      }
      if (ok.empty()) continue;
      const size_t stride = std::max<size_t>(1, ok.size() / std::max(1, params.rays_per_cell));
      for (size_t r = 0; r < ok.size(); r += stride) {
        const Eigen::Vector3d& o = *ok[r];
        const double front = face.normal.dot((o - q).head<2>());
        // stop where the ray is 2 voxels in front of the face
        const double t_stop = 1.0 - 2.0 * params.visibility_voxel / front;
        if (t_stop <= 0) continue;
        if (vis.free(o, o + (q - o) * t_stop)) {
          state[k] = 1;
          break;
        }
      }
    }
  if (const char* dir = std::getenv("ROBOBIM_BIM_DEBUG_DIR")) {
    // the face's cells as a PGM (top row = top of the face): surface 255,
    // hole 0, occluded / not seen 128 (for tuning, docs/bim.md)
    static int counter = 0;
    std::ostringstream img;
    img << "P5\n" << nu << " " << nz << "\n255\n";
    for (int b = nz - 1; b >= 0; --b)
      for (int a = 0; a < nu; ++a) {
        const std::uint8_t v = state[static_cast<size_t>(b) * nu + a];
        img.put(static_cast<char>(v == 0 ? 255 : v == 1 ? 0 : 128));
      }
    std::ofstream(std::string(dir) + "/face_" + std::to_string(counter++) + ".pgm", std::ios::binary) << img.str();
  }
  // Connected holes (4-neighbours).
  std::vector<int> label(state.size(), -1);
  int next = 0;
  std::vector<int> stack;
  for (size_t k0 = 0; k0 < state.size(); ++k0) {
    if (state[k0] != 1 || label[k0] >= 0) continue;
    int amin = nu, amax = -1, bmin = nz, bmax = -1, cells = 0;
    stack.assign(1, static_cast<int>(k0));
    label[k0] = next;
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      const int a = k % nu, b = k / nu;
      ++cells;
      amin = std::min(amin, a), amax = std::max(amax, a), bmin = std::min(bmin, b), bmax = std::max(bmax, b);
      const int nb[4][2] = {{a - 1, b}, {a + 1, b}, {a, b - 1}, {a, b + 1}};
      for (const auto& m : nb) {
        if (m[0] < 0 || m[0] >= nu || m[1] < 0 || m[1] >= nz) continue;
        const int kk = m[1] * nu + m[0];
        if (state[kk] == 1 && label[kk] < 0) label[kk] = next, stack.push_back(kk);
      }
    }
    ++next;
    // An opening is bounded by the face on both sides along the wall.
    if (amin == 0 || amax == nu - 1) continue;
    double left = s0 + amin * c, right = s0 + (amax + 1) * c;
    double bottom = z0 + bmin * c, top = z0 + (bmax + 1) * c;
    if (right - left < params.min_opening_width || top - bottom < params.min_opening_height) continue;
    // Share of the rectangle seen empty (the rest: occluded or surface).
    int seen = 0;
    for (int b = bmin; b <= bmax; ++b)
      for (int a = amin; a <= amax; ++a) seen += state[static_cast<size_t>(b) * nu + a] == 1;
    const double fill = static_cast<double>(seen) / ((amax - amin + 1) * (bmax - bmin + 1));
    if (fill < params.min_hole_fill) continue;
    // Refine the edges on the face's points. Default: per row / column the
    // innermost point beside the hole, the median over rows / columns.
    // opening_edge_density: along each side the position where the point
    // density falls off from the wall's beside it (densityEdge).
    const double zr0 = bottom + c, zr1 = top - c, sr0 = left + c, sr1 = right - c;
    const bool door = bottom <= z0 + params.door_floor_gap;
    if (params.opening_edge_density) {
      std::vector<double> lv, rv, tv, bv;
      for (const auto& p : sz) {
        const double s = p.x(), z = p.y();
        if (z > zr0 && z < zr1) {
          if (s < left + kEdgeSearch && s > left - kEdgeSolid) lv.push_back(s - left);
          if (s > right - kEdgeSearch && s < right + kEdgeSolid) rv.push_back(right - s);
        }
        if (s > sr0 && s < sr1) {
          if (z > top - kEdgeSearch && z < top + kEdgeSolid) tv.push_back(top - z);
          if (z < bottom + kEdgeSearch && z > bottom - kEdgeSolid) bv.push_back(z - bottom);
        }
      }
      double e;
      if (densityEdge(lv, &e)) left += e;
      if (densityEdge(rv, &e)) right -= e;
      if (densityEdge(tv, &e)) top -= e;
      if (!door && densityEdge(bv, &e)) bottom += e;
    } else {
      const double margin = 0.3;
      std::vector<double> lefts, rights, tops, bottoms;
      std::vector<double> row_l(bmax - bmin + 1, -1e9), row_r(bmax - bmin + 1, 1e9);
      std::vector<double> col_t(amax - amin + 1, 1e9), col_b(amax - amin + 1, -1e9);
      for (const auto& p : sz) {
        const double s = p.x(), z = p.y();
        if (z > zr0 && z < zr1) {
          const int row = std::clamp(static_cast<int>(std::floor((z - z0) / c)) - bmin, 0, bmax - bmin);
          if (s < left + 0.5 * c && s > left - margin) row_l[row] = std::max(row_l[row], s);
          if (s > right - 0.5 * c && s < right + margin) row_r[row] = std::min(row_r[row], s);
        }
        if (s > sr0 && s < sr1) {
          const int col = std::clamp(static_cast<int>(std::floor((s - s0) / c)) - amin, 0, amax - amin);
          if (z > top - 0.5 * c && z < top + margin) col_t[col] = std::min(col_t[col], z);
          if (z < bottom + 0.5 * c && z > bottom - margin) col_b[col] = std::max(col_b[col], z);
        }
      }
      for (double v : row_l) if (v > -1e8) lefts.push_back(v);
      for (double v : row_r) if (v < 1e8) rights.push_back(v);
      for (double v : col_t) if (v < 1e8) tops.push_back(v);
      for (double v : col_b) if (v > -1e8) bottoms.push_back(v);
      if (lefts.size() >= 2) left = median(lefts);
      if (rights.size() >= 2) right = median(rights);
      if (tops.size() >= 2) top = median(tops);
      if (!door && bottoms.size() >= 2) bottom = median(bottoms);
    }
    if (door) bottom = z0;
    Opening o;
    o.kind = door ? "door" : "window";
    o.width = right - left;
    o.bottom = bottom - floor_z;
    o.top = top - floor_z;
    o.along = 0.5 * (left + right);  // face u for now (extractModel turns it into the wall's)
    o.center = face.at(o.along);
    o.visible_fill = fill;
    out.push_back(o);
  }
  return out;
}

}  // namespace bim
}  // namespace robobim
