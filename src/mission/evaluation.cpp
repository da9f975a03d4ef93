#include "robobim/mission/evaluation.h"

#include "robobim/common/cloud_io.h"
#include "robobim/common/file_io.h"
#include "robobim/common/yaml_reader.h"
#include "robobim/mission/grid_analysis.h"
#include "robobim/sim/rasterise.h"
#include "robobim/sim/ray_caster.h"
#include "robobim/sim/world.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <mutex>
#include <tuple>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace robobim {
namespace mission {

namespace {

using Vec3 = Eigen::Vector3d;

// Ericson, Real-Time Collision Detection 5.1.5.
Vec3 closestOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Triangles per cell of a uniform 3D grid (each triangle listed in the cells
// its bounding box, grown by `reach`, overlaps).
class TriangleGrid {
 public:
  TriangleGrid(const sim::TriangleMesh& m, double cell, double reach) : mesh_(m), cell_(cell) {
    const Eigen::AlignedBox3f b = m.bounds();
    lo_ = b.min().cast<double>() - Vec3::Constant(reach + cell);
    const Vec3 hi = b.max().cast<double>() + Vec3::Constant(reach + cell);
    for (int k = 0; k < 3; ++k) n_[k] = std::max(1, static_cast<int>(std::ceil((hi[k] - lo_[k]) / cell)));
    cells_.assign(static_cast<size_t>(n_[0]) * n_[1] * n_[2], {});
    for (size_t t = 0; t < m.size(); ++t) {
      Vec3 tlo = Vec3::Constant(1e300), thi = Vec3::Constant(-1e300);
      for (int v = 0; v < 3; ++v) {
        const Vec3 p = m.vertices[m.triangles[t][v]].cast<double>();
        tlo = tlo.cwiseMin(p), thi = thi.cwiseMax(p);
      }
      int i0[3], i1[3];
      for (int k = 0; k < 3; ++k) {
        i0[k] = std::clamp(static_cast<int>((tlo[k] - reach - lo_[k]) / cell), 0, n_[k] - 1);
        i1[k] = std::clamp(static_cast<int>((thi[k] + reach - lo_[k]) / cell), 0, n_[k] - 1);
      }
      for (int z = i0[2]; z <= i1[2]; ++z)
        for (int y = i0[1]; y <= i1[1]; ++y)
          for (int x = i0[0]; x <= i1[0]; ++x) cells_[index(x, y, z)].push_back(static_cast<int>(t));
    }
  }
  // Distance to the nearest triangle listed in p's cell (inf when none: farther than `reach`).
  double distance(const Vec3& p, int* triangle = nullptr) const {
    int i[3];
    for (int k = 0; k < 3; ++k) {
      i[k] = static_cast<int>(std::floor((p[k] - lo_[k]) / cell_));
      if (i[k] < 0 || i[k] >= n_[k]) return std::numeric_limits<double>::infinity();
    }
    double best = std::numeric_limits<double>::infinity();
    for (int t : cells_[index(i[0], i[1], i[2])]) {
      const auto& tri = mesh_.triangles[t];
      const Vec3 q = closestOnTriangle(p, mesh_.vertices[tri[0]].cast<double>(), mesh_.vertices[tri[1]].cast<double>(),
                                       mesh_.vertices[tri[2]].cast<double>());
      const double d = (q - p).squaredNorm();
      if (d < best) {
        best = d;
        if (triangle) *triangle = t;
      }
    }
    return std::sqrt(best);
  }

 private:
  size_t index(int x, int y, int z) const { return (static_cast<size_t>(z) * n_[1] + y) * n_[0] + x; }
  const sim::TriangleMesh& mesh_;
  double cell_;
  Vec3 lo_;
  int n_[3];
  std::vector<std::vector<int>> cells_;
};

// Points hashed on a voxel grid, for "is there a point within r of q".
class PointHash {
 public:
  PointHash(const std::vector<Eigen::Vector3f>& pts, double voxel) : pts_(pts), voxel_(voxel) {
    order_.resize(pts.size());
    std::vector<std::pair<uint64_t, uint32_t>> keyed(pts.size());
    for (size_t k = 0; k < pts.size(); ++k) keyed[k] = {key(pts[k].cast<double>()), static_cast<uint32_t>(k)};
    std::sort(keyed.begin(), keyed.end());
    for (size_t k = 0; k < keyed.size(); ++k) order_[k] = keyed[k].second;
    for (size_t k = 0; k < keyed.size();) {
      size_t e = k;
      while (e < keyed.size() && keyed[e].first == keyed[k].first) ++e;
      ranges_[keyed[k].first] = {static_cast<uint32_t>(k), static_cast<uint32_t>(e)};
      k = e;
    }
  }
  bool anyWithin(const Vec3& q, double r) const {
    const double r2 = r * r;
    // Exactly the voxels the query's bounding box overlaps (2 x 2 x 2 at
    // most with a voxel of 2 r).
    const int64_t lo[3] = {cellOf(q.x() - r), cellOf(q.y() - r), cellOf(q.z() - r)};
    const int64_t hi[3] = {cellOf(q.x() + r), cellOf(q.y() + r), cellOf(q.z() + r)};
    for (int64_t z = lo[2]; z <= hi[2]; ++z)
      for (int64_t y = lo[1]; y <= hi[1]; ++y)
        for (int64_t x = lo[0]; x <= hi[0]; ++x) {
          auto it = ranges_.find(pack(x, y, z));
          if (it == ranges_.end()) continue;
          for (uint32_t k = it->second.first; k < it->second.second; ++k)
            if ((pts_[order_[k]].cast<double>() - q).squaredNorm() <= r2) return true;
        }
    return false;
  }

 private:
  int64_t cellOf(double v) const { return static_cast<int64_t>(std::floor(v / voxel_)); }
  static uint64_t pack(int64_t x, int64_t y, int64_t z) {
    return (static_cast<uint64_t>(x + (1 << 20)) << 42) | (static_cast<uint64_t>(y + (1 << 20)) << 21) |
           static_cast<uint64_t>(z + (1 << 20));
  }
  uint64_t key(const Vec3& p) const { return pack(cellOf(p.x()), cellOf(p.y()), cellOf(p.z())); }
  const std::vector<Eigen::Vector3f>& pts_;
  double voxel_;
  std::vector<uint32_t> order_;
  std::unordered_map<uint64_t, std::pair<uint32_t, uint32_t>> ranges_;
};

struct Sample {
  Vec3 p, n;
  double area;
  sim::Surface label;
};

// A block of neighbouring samples of one triangle (samples[begin, end)), in
// the parallelogram `corner` of the triangle's plane.
struct Patch {
  Vec3 corner[4];
  int triangle;
  size_t begin, end;
};

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}

double quantile(std::vector<double>& v, double q) {
  if (v.empty()) return NAN;
  const size_t m = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}

double pathLength(const std::vector<TrajectorySample>& t) {
  if (t.size() < 2) return t.empty() ? NAN : 0.0;
  double l = 0;
  for (size_t k = 1; k < t.size(); ++k) l += (t[k].p - t[k - 1].p).head<2>().norm();
  return l;
}

// One end of a measurement line: the surface there, fitted as a plane to the
// points within line_band of the line and line_end_window of the truth end,
// intersected with the line. Returns the position along the line [m] (NaN
// with too few points). The fit starts from the median position along the
// line and is refitted (least squares) without the points farther than
// three robust sigmas from the plane (a reveal, a corner, a stray return),
// so the end is located to sigma / sqrt(points) from the whole patch, not
// from the few points in a thin band around the line.
double measureEnd(const std::vector<Vec3>& pts, const Vec3& d, int* used) {
  *used = static_cast<int>(pts.size());
  if (pts.size() < 5) return NAN;
  Vec3 n = d;
  std::vector<double> s(pts.size());
  for (size_t k = 0; k < pts.size(); ++k) s[k] = pts[k].dot(d);
  double offset = median(s);  // plane n . p = offset
  std::vector<double> res(pts.size()), ares;
  for (int iter = 0; iter < 4; ++iter) {
    for (size_t k = 0; k < pts.size(); ++k) res[k] = n.dot(pts[k]) - offset;
    ares.resize(res.size());
    for (size_t k = 0; k < res.size(); ++k) ares[k] = std::abs(res[k]);
    const double mad = median(ares);
    const double keep = std::max(3.0 * 1.4826 * mad, 1e-4);
    Vec3 c = Vec3::Zero();
    size_t m = 0;
    for (size_t k = 0; k < pts.size(); ++k)
      if (std::abs(res[k]) <= keep) c += pts[k], ++m;
    if (m < 5) break;
    c /= static_cast<double>(m);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (size_t k = 0; k < pts.size(); ++k)
      if (std::abs(res[k]) <= keep) cov += (pts[k] - c) * (pts[k] - c).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    Vec3 nn = es.eigenvectors().col(0);
    if (nn.dot(d) < 0) nn = -nn;
    // A patch too small or too thin across to define a normal: keep the line's.
    if (es.eigenvalues()(1) > 1e-12 && nn.dot(d) > std::cos(45 * M_PI / 180)) n = nn;
    offset = n.dot(c);
    *used = static_cast<int>(m);
  }
  return offset / n.dot(d);
}

// Measures a line from the cloud: the distance between its two end surfaces
// along it (measureEnd).
void measure(MeasurementLine& l, const std::vector<Eigen::Vector3f>& cloud, const EvaluationConfig& c) {
  const Vec3 d = (l.to - l.from) / l.truth;
  std::vector<Vec3> pa, pb;
  for (const auto& pf : cloud) {
    const Vec3 p = pf.cast<double>() - l.from;
    const double s = p.dot(d);
    if (s < -c.line_end_window || s > l.truth + c.line_end_window) continue;
    if ((p - s * d).norm() > c.line_band) continue;
    if (std::abs(s) <= c.line_end_window) pa.push_back(p);
    else if (std::abs(s - l.truth) <= c.line_end_window) pb.push_back(p);
  }
  l.points_from = static_cast<int>(pa.size());
  l.points_to = static_cast<int>(pb.size());
  if (pa.size() < 5 || pb.size() < 5) {
    l.note =
        "too few points at an end (" + std::to_string(pa.size()) + " / " + std::to_string(pb.size()) + ")";
    return;
  }
  int used_a = 0, used_b = 0;
  const double sa = measureEnd(pa, d, &used_a), sb = measureEnd(pb, d, &used_b);
  if (!std::isfinite(sa) || !std::isfinite(sb)) {
    l.note = "no surface fits the points at an end";
    return;
  }
  l.measured = sb - sa;
  l.error = l.measured - l.truth;
  l.error_pct = std::abs(l.error) / l.truth * 100.0;
}

std::string num(double v, int prec = 6) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s.precision(prec);
  s << v;
  return s.str();
}

std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') o += '\\', o += ch;
    else if (ch == '\n') o += "\\n";
    else o += ch;
  }
  return o + "\"";
}

}  // namespace

EvaluationResult evaluateRun(const EvaluationInputs& in, const sim::World& world, const EvaluationConfig& c) {
  const auto t_start = std::chrono::steady_clock::now();
  EvaluationResult r;
  const Eigen::Isometry3d map_T_world = world.mapFromWorld();
  sim::TriangleMesh mesh = world.mesh;
  mesh.transform(map_T_world);
  if (mesh.empty()) throw std::invalid_argument("evaluateRun: the world has no geometry");
  sim::WorkerPool pool(c.threads);

  // Accuracy: distance of every point to the nearest surface.
  const TriangleGrid tgrid(mesh, 0.25, c.outlier_distance);
  r.points = in.cloud.size();
  std::vector<double> dist(in.cloud.size());
  pool.parallelFor(in.cloud.size(), 4096, [&](size_t b, size_t e) {
    for (size_t k = b; k < e; ++k) dist[k] = tgrid.distance(in.cloud[k].cast<double>());
  });
  std::vector<double> inliers;
  inliers.reserve(dist.size());
  double sum = 0;
  for (double d : dist) {
    if (d <= c.outlier_distance) inliers.push_back(d), sum += d;
    else ++r.outliers;
  }
  if (!inliers.empty()) {
    r.accuracy_mean = sum / inliers.size();
    r.accuracy_p95 = quantile(inliers, 0.95);
    r.accuracy_median = quantile(inliers, 0.5);
  }
  if (r.points && r.outliers > 0.01 * r.points)
    r.notes.push_back(std::to_string(r.outliers) + " points (" + num(100.0 * r.outliers / r.points, 3) +
                      " %) farther than " + num(c.outlier_distance, 3) + " m from every surface (not in the accuracy)");

  // The reachable free space (truth) and the viewpoints on it.
  sim::RasterOptions ro;
  ro.resolution = 0.05;
  ro.z_max = c.raster_z_max;
  const OccupancyGrid2D truth = sim::rasteriseWorld(world, map_T_world, ro);
  const GridAnalysis ga(truth, c.robot_radius);
  Cell sc;
  std::vector<uint8_t> reach;
  if (ga.cellOf({0, 0}, &sc) || ga.nearestFitting({0, 0}, 0.5, &sc)) reach = ga.reachable(sc);
  if (reach.empty()) {
    if (!ga.nearestFitting({0, 0}, 0.5, &sc)) {
      r.notes.push_back("the footprint does not fit at the start pose: no reachable free space, nothing observable");
    } else {
      reach = ga.reachable(sc);
    }
  }
  std::vector<uint8_t> reach_free;
  if (!reach.empty()) {
    std::vector<Cell> seeds;
    for (int j = 0; j < ga.height(); ++j)
      for (int i = 0; i < ga.width(); ++i)
        if (reach[ga.idx(i, j)]) seeds.emplace_back(i, j);
    const std::vector<float> gd = ga.geodesic(seeds, [&](int i, int j) { return ga.isFree(i, j); });
    reach_free.assign(gd.size(), 0);
    size_t n = 0;
    for (size_t k = 0; k < gd.size(); ++k) n += (reach_free[k] = gd[k] <= c.robot_radius + ga.resolution());
    r.reachable_free_area = n * ga.resolution() * ga.resolution();
    if (in.has_map) {
      size_t known = 0;
      for (int j = 0; j < ga.height(); ++j)
        for (int i = 0; i < ga.width(); ++i) {
          if (!reach_free[ga.idx(i, j)]) continue;
          int mi, mj;
          if (!in.map.cellOf(ga.center(Cell(i, j)), &mi, &mj)) continue;
          const int v = in.map.at(mi, mj);
          known += v >= 0 && v <= 25;
        }
      r.explored_share = n ? double(known) / n : NAN;
    }
  }
  // Viewpoints: one reachable cell per viewpoint_spacing square.
  const int vf = std::max(1, static_cast<int>(std::lround(c.viewpoint_spacing / ga.resolution())));
  const int vw = (ga.width() + vf - 1) / vf, vh = (ga.height() + vf - 1) / vf;
  std::vector<int> vp_of(static_cast<size_t>(vw) * vh, -1);
  std::vector<Vec3> viewpoints;
  if (!reach.empty())
    for (int J = 0; J < vh; ++J)
      for (int I = 0; I < vw; ++I) {
        double best = 1e300;
        Cell bc(-1, -1);
        for (int j = J * vf; j < std::min(ga.height(), (J + 1) * vf); ++j)
          for (int i = I * vf; i < std::min(ga.width(), (I + 1) * vf); ++i) {
            if (!reach[ga.idx(i, j)]) continue;
            const double d = std::hypot(i - (I + 0.5) * vf, j - (J + 0.5) * vf);
            if (d < best) best = d, bc = Cell(i, j);
          }
        if (bc.x() < 0) continue;
        const Eigen::Vector2d p = ga.center(bc);
        vp_of[static_cast<size_t>(J) * vw + I] = static_cast<int>(viewpoints.size());
        viewpoints.emplace_back(p.x(), p.y(), c.lidar_height);
      }

  // Surface samples, in patches of about 0.25 m (blocks of the subdivision).
  std::vector<Sample> samples;
  std::vector<Patch> patches;
  const int block = std::max(1, static_cast<int>(std::lround(0.25 / c.sample_spacing)));
  for (size_t t = 0; t < mesh.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const Vec3 a = mesh.vertices[tri[0]].cast<double>(), b = mesh.vertices[tri[1]].cast<double>(),
               cc = mesh.vertices[tri[2]].cast<double>();
    const double area = 0.5 * (b - a).cross(cc - a).norm();
    if (area < 1e-9) continue;
    const Vec3 nrm = (b - a).cross(cc - a).normalized();
    const double lmax = std::max({(b - a).norm(), (cc - a).norm(), (cc - b).norm()});
    const int n = std::max(1, static_cast<int>(std::ceil(lmax / c.sample_spacing)));
    const double sample_area = area / (static_cast<double>(n) * n);  // n^2 sub-triangles
    auto at = [&](double u, double v) { return Vec3(a + (u / n) * (b - a) + (v / n) * (cc - a)); };
    for (int bi = 0; bi < n; bi += block)
      for (int bj = 0; bi + bj < n; bj += block) {
        Patch pa;
        pa.triangle = static_cast<int>(t);
        pa.begin = samples.size();
        const int ei = std::min(n, bi + block), ej = std::min(n, bj + block);
        pa.corner[0] = at(bi, bj);
        pa.corner[1] = at(ei, bj);
        pa.corner[2] = at(ei, ej);
        pa.corner[3] = at(bi, ej);
        for (int i = bi; i < ei; ++i)
          for (int j = bj; j < ej && i + j < n; ++j) {
            // Centroids of the sub-triangles of the n x n subdivision (upright and inverted).
            samples.push_back({at(i + 1.0 / 3, j + 1.0 / 3), nrm, sample_area, mesh.labels[t]});
            if (i + j + 1 < n)
              samples.push_back({at(i + 2.0 / 3, j + 2.0 / 3), nrm, sample_area, mesh.labels[t]});
          }
        pa.end = samples.size();
        if (pa.end > pa.begin) patches.push_back(pa);
      }
  }
  // Observable and covered, per sample.
  const sim::RayCaster caster(mesh);
  const PointHash hash(in.cloud, std::max(2 * c.completeness_distance, 0.01));
  const double cos_max = std::cos(c.max_incidence_deg * M_PI / 180.0);
  const int ring_max = static_cast<int>(std::ceil(c.lidar_range / (vf * ga.resolution()))) + 1;
  std::vector<uint8_t> observable(samples.size(), 0), covered(samples.size(), 0);
  // A patch is hidden from a viewpoint when the rays from its four corners
  // to the viewpoint all hit the same triangle, with every corner at least
  // 11 mm behind that triangle's plane: the patch's projection from the
  // viewpoint onto the plane is the convex hull of the four hits, inside the
  // triangle, so every sample's ray (less its first centimetre) crosses it.
  // One test per patch and viewpoint instead of a ray per sample for the
  // surfaces nothing sees (outer faces, wall tops); inconclusive: per sample.
  auto patchHidden = [&](const Patch& pa, const Vec3& vp) {
    int occluder = -1;
    for (const Vec3& q : pa.corner) {
      const Vec3 d = vp - q;
      const double dn = d.norm();
      if (dn < 0.05) return false;
      sim::Ray ray;
      ray.origin = (q + 0.005 * d / dn).cast<float>();
      ray.direction = (d / dn).cast<float>();
      ray.t_max = static_cast<float>(dn - 0.005);
      const sim::RayHit h = caster.cast(ray);
      if (!h.hit() || h.triangle == pa.triangle || (occluder >= 0 && h.triangle != occluder)) return false;
      occluder = h.triangle;
    }
    const Vec3 on = caster.normal(occluder).cast<double>();
    const Vec3 o = mesh.vertices[mesh.triangles[occluder][0]].cast<double>();
    const double side_v = on.dot(vp - o);
    for (const Vec3& q : pa.corner) {
      const double side_q = on.dot(q - o);
      if (side_q * side_v >= 0 || std::abs(side_q) < 0.011) return false;
    }
    return true;
  };
  pool.parallelFor(patches.size(), 8, [&](size_t pb, size_t pe) {
    std::vector<int8_t> hidden(viewpoints.size(), -1);  // of the current patch: -1 not tested yet
    std::vector<int> touched;
    for (size_t pk = pb; pk < pe; ++pk) {
      const Patch& pa = patches[pk];
      for (int v : touched) hidden[v] = -1;
      touched.clear();
      for (size_t k = pa.begin; k < pa.end; ++k) {
        const Sample& s = samples[k];
        int I, J;
        {
          // Coarse viewpoint cell of the sample (may lie outside the grid).
          const double gx = (s.p.x() - truth.origin.x) / ga.resolution(),
                       gy = (s.p.y() - truth.origin.y) / ga.resolution();
          I = static_cast<int>(std::floor(gx / vf));
          J = static_cast<int>(std::floor(gy / vf));
        }
        int tests = 0;
        bool vis = false;
        // Rings of viewpoint cells around the sample's, nearest first; only
        // the ring's perimeter, and no ring beyond the viewpoint grid.
        const int ring_lim = std::min(ring_max, std::max({I, vw - 1 - I, J, vh - 1 - J}));
        for (int ring = 0; ring <= ring_lim && !vis && tests < c.max_view_tests; ++ring)
          for (int dj = -ring; dj <= ring && !vis && tests < c.max_view_tests; ++dj) {
            const int jj = J + dj;
            if (jj < 0 || jj >= vh) continue;
            const int step = (std::abs(dj) == ring || ring == 0) ? 1 : 2 * ring;
            for (int di = -ring; di <= ring && !vis && tests < c.max_view_tests; di += step) {
              const int ii = I + di;
              if (ii < 0 || ii >= vw) continue;
              const int v = vp_of[static_cast<size_t>(jj) * vw + ii];
              if (v < 0) continue;
              const Vec3 d = viewpoints[v] - s.p;
              const double dn = d.norm();
              if (dn > c.lidar_range || dn < c.lidar_min_range) continue;
              if (std::abs(d.dot(s.n)) / dn < cos_max) continue;
              ++tests;
              if (hidden[v] < 0) {
                hidden[v] = patchHidden(pa, viewpoints[v]) ? 1 : 0;
                touched.push_back(v);
              }
              if (hidden[v]) continue;
              // From the sample towards the viewpoint (the same segment, less
              // the centimetre at the sample): an occluder next to the sample
              // (the wall behind an outer face) ends the traversal at once.
              const Vec3 u = d / dn;
              sim::Ray ray;
              ray.origin = (s.p + 0.01 * u).cast<float>();
              ray.direction = u.cast<float>();
              ray.t_max = static_cast<float>(dn - 0.01);
              if (!caster.cast(ray).hit()) vis = true;
            }
          }
        observable[k] = vis;
        if (vis) covered[k] = hash.anyWithin(s.p, c.completeness_distance);
        if (!vis && k == pa.begin) {
          // The first sample sees nothing: when the whole patch is hidden from
          // every viewpoint in range, so are its other samples.
          bool all = true;
          for (size_t v = 0; v < viewpoints.size() && all; ++v) {
            if ((viewpoints[v] - s.p).norm() > c.lidar_range + 0.5) continue;
            if (hidden[v] < 0) {
              hidden[v] = patchHidden(pa, viewpoints[v]) ? 1 : 0;
              touched.push_back(static_cast<int>(v));
            }
            all = hidden[v] == 1;
          }
          if (all) break;  // observable[] stays 0 for the rest of the patch
        }
      }
    }
  });
  for (size_t k = 0; k < samples.size(); ++k) {
    if (!observable[k]) continue;
    SurfaceScore* sc2 = &r.obstacle;
    switch (samples[k].label) {
      case sim::Surface::Floor: sc2 = &r.floor; break;
      case sim::Surface::Ceiling: sc2 = &r.ceiling; break;
      case sim::Surface::Wall: sc2 = &r.wall; break;
      default: sc2 = &r.obstacle; break;
    }
    sc2->observable_area += samples[k].area;
    r.total.observable_area += samples[k].area;
    if (covered[k]) sc2->covered_area += samples[k].area, r.total.covered_area += samples[k].area;
  }
  r.completeness = r.total.completeness();

  // Measurement lines.
  auto castTruth = [&](const Vec3& o, const Vec3& dir, double* t, Vec3* n_hit, sim::Surface* label) {
    sim::Ray ray;
    ray.origin = o.cast<float>();
    ray.direction = dir.cast<float>();
    const sim::RayHit h = caster.cast(ray);
    if (!h.hit()) return false;
    *t = h.t;
    *n_hit = caster.normal(h.triangle).cast<double>();
    *label = caster.label(h.triangle);
    return true;
  };
  if (!in.lines.empty()) {
    for (MeasurementLine l : in.lines) {
      if (!(l.truth > 0)) {
        const Vec3 mid = 0.5 * (l.from + l.to), dir = (l.to - l.from).normalized();
        double t1, t2;
        Vec3 n1, n2;
        sim::Surface s1, s2;
        if (castTruth(mid, dir, &t1, &n1, &s1) && castTruth(mid, -dir, &t2, &n2, &s2)) {
          l.from = mid - t2 * dir;
          l.to = mid + t1 * dir;
          l.truth = t1 + t2;
        } else {
          l.note = "no surface at an end of the line in the world";
          r.lines.push_back(l);
          continue;
        }
      }
      measure(l, in.cloud, c);
      r.lines.push_back(l);
    }
  } else if (!viewpoints.empty()) {
    const Vec3 axes[2] = {map_T_world.linear() * Vec3::UnitX(), map_T_world.linear() * Vec3::UnitY()};
    std::map<std::tuple<int, long, long>, MeasurementLine> unique;
    const double cos10 = std::cos(10 * M_PI / 180);
    for (size_t v = 0; v < viewpoints.size(); v += 2)
      for (int ax = 0; ax < 2; ++ax) {
        const Vec3 mid(viewpoints[v].x(), viewpoints[v].y(), c.line_height), dir = axes[ax];
        double t1, t2;
        Vec3 n1, n2;
        sim::Surface s1, s2;
        if (!castTruth(mid, dir, &t1, &n1, &s1) || !castTruth(mid, -dir, &t2, &n2, &s2)) continue;
        if (s1 != sim::Surface::Wall || s2 != sim::Surface::Wall) continue;
        if (std::abs(n1.dot(dir)) < cos10 || std::abs(n2.dot(dir)) < cos10) continue;
        if (t1 + t2 < c.line_min_length) continue;
        const Vec3 a = mid - t2 * dir, b = mid + t1 * dir;
        const auto key = std::make_tuple(ax, std::lround(a.dot(dir) / 0.05), std::lround(b.dot(dir) / 0.05));
        if (unique.count(key)) continue;
        MeasurementLine l;
        l.from = a;
        l.to = b;
        l.truth = t1 + t2;
        unique[key] = l;
      }
    std::vector<MeasurementLine> all;
    for (auto& kv : unique) all.push_back(kv.second);
    std::sort(all.begin(), all.end(), [](const MeasurementLine& x, const MeasurementLine& y) { return x.truth < y.truth; });
    // Spread over the lengths when there are more than max_lines.
    std::vector<MeasurementLine> pick;
    if (static_cast<int>(all.size()) <= c.max_lines) pick = all;
    else
      for (int k = 0; k < c.max_lines; ++k) pick.push_back(all[k * (all.size() - 1) / (c.max_lines - 1)]);
    for (size_t k = 0; k < pick.size(); ++k) {
      MeasurementLine& l = pick[k];
      std::ostringstream name;
      name.setf(std::ios::fixed);
      name.precision(2);
      name << "auto" << k + 1 << " (" << l.from.x() << ", " << l.from.y() << ") -> (" << l.to.x() << ", " << l.to.y() << ")";
      l.name = name.str();
      measure(l, in.cloud, c);
      r.lines.push_back(l);
    }
  }
  for (const auto& l : r.lines)
    if (std::isfinite(l.error_pct))
      r.measurement_err_pct_max = std::isfinite(r.measurement_err_pct_max) ? std::max(r.measurement_err_pct_max, l.error_pct)
                                                                           : l.error_pct;

  // Trajectories.
  r.path_length = pathLength(in.trajectory);
  r.truth_path_length = pathLength(in.truth);
  const auto& span = in.trajectory.empty() ? in.truth : in.trajectory;
  if (span.size() >= 2) r.mission_time = span.back().t - span.front().t;
  if (!in.trajectory.empty() && !in.truth.empty()) {
    double se = 0;
    size_t n = 0, j = 0;
    for (const auto& s : in.trajectory) {
      while (j + 1 < in.truth.size() && std::abs(in.truth[j + 1].t - s.t) <= std::abs(in.truth[j].t - s.t)) ++j;
      if (std::abs(in.truth[j].t - s.t) > 0.05) continue;
      se += (in.truth[j].p - s.p).head<2>().squaredNorm();
      ++n;
    }
    if (n) r.ate_rmse = std::sqrt(se / n);
    else r.notes.push_back("trajectory and truth share no time stamps (within 50 ms): no trajectory error");
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return r;
}

std::string EvaluationResult::toJson() const {
  std::ostringstream s;
  auto surf = [&](const char* name, const SurfaceScore& x) {
    s << "\"" << name << "\": {\"observable_m2\": " << num(x.observable_area) << ", \"covered_m2\": "
      << num(x.covered_area) << ", \"completeness_pct\": " << num(100 * x.completeness()) << "}";
  };
  s << "{\"points\": " << points << ", \"outliers\": " << outliers << ", \"accuracy_median_mm\": "
    << num(1000 * accuracy_median) << ", \"accuracy_p95_mm\": " << num(1000 * accuracy_p95)
    << ", \"accuracy_mean_mm\": " << num(1000 * accuracy_mean) << ", \"completeness_pct\": " << num(100 * completeness)
    << ", \"surfaces\": {";
  surf("wall", wall);
  s << ", ";
  surf("floor", floor);
  s << ", ";
  surf("ceiling", ceiling);
  s << ", ";
  surf("obstacle", obstacle);
  s << "}, \"measurements\": [";
  for (size_t k = 0; k < lines.size(); ++k) {
    const auto& l = lines[k];
    s << (k ? ", " : "") << "{\"name\": " << quoted(l.name) << ", \"from\": [" << num(l.from.x()) << ", "
      << num(l.from.y()) << ", " << num(l.from.z()) << "], \"to\": [" << num(l.to.x()) << ", " << num(l.to.y())
      << ", " << num(l.to.z()) << "], \"truth_m\": " << num(l.truth, 8) << ", \"measured_m\": " << num(l.measured, 8)
      << ", \"error_mm\": " << num(1000 * l.error) << ", \"error_pct\": " << num(l.error_pct) << ", \"points\": ["
      << l.points_from << ", " << l.points_to << "]" << (l.note.empty() ? "" : ", \"note\": " + quoted(l.note)) << "}";
  }
  s << "], \"measurement_err_pct_max\": " << num(measurement_err_pct_max) << ", \"reachable_free_m2\": "
    << num(reachable_free_area) << ", \"explored_free_pct\": " << num(100 * explored_share)
    << ", \"path_length_m\": " << num(path_length) << ", \"truth_path_length_m\": " << num(truth_path_length)
    << ", \"ate_rmse_m\": " << num(ate_rmse) << ", \"mission_time_s\": " << num(mission_time)
    << ", \"evaluation_s\": " << num(seconds, 4) << ", \"notes\": [";
  for (size_t k = 0; k < notes.size(); ++k) s << (k ? ", " : "") << quoted(notes[k]);
  s << "]}";
  return s.str();
}

std::string EvaluationResult::table() const {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  auto pct = [](double v) {
    std::ostringstream o;
    o.setf(std::ios::fixed);
    o.precision(2);
    if (std::isfinite(v)) o << 100 * v << " %";
    else o << "-";
    return o.str();
  };
  s.precision(2);
  s << "points                 " << points << " (" << outliers << " outliers)\n";
  s << "accuracy median / p95  " << 1000 * accuracy_median << " / " << 1000 * accuracy_p95 << " mm\n";
  s << "completeness           " << pct(completeness) << "  (wall " << pct(wall.completeness()) << ", floor "
    << pct(floor.completeness()) << ", ceiling " << pct(ceiling.completeness()) << ", obstacles "
    << pct(obstacle.completeness()) << "; observable " << total.observable_area << " m^2)\n";
  s << "explored free area     " << pct(explored_share) << " of " << reachable_free_area << " m^2\n";
  s << "path length            " << path_length << " m (truth " << truth_path_length << " m), ATE " << ate_rmse
    << " m, mission time " << mission_time << " s\n";
  s << "measurements:\n";
  s.precision(4);
  for (const auto& l : lines)
    s << "  " << std::left << std::setw(40) << l.name << std::right << " truth " << l.truth << " m, measured "
      << l.measured << " m, error " << std::setprecision(3) << l.error_pct << " %" << std::setprecision(4)
      << (l.note.empty() ? "" : "  (" + l.note + ")") << "\n";
  for (const auto& n : notes) s << "note: " << n << "\n";
  return s.str();
}

// --- readers -------------------------------------------------------------------------

std::vector<Eigen::Vector3f> readCloudXyz(const std::string& path) {
  const CloudFile file = readCloudFile(path);
  std::vector<Eigen::Vector3f> out;
  out.reserve(file.points.size());
  for (const PointXYZI& p : file.points) out.emplace_back(p.x, p.y, p.z);
  return out;
}

std::vector<TrajectorySample> readTum(const std::string& path) {
  std::istringstream s(readFile(path, "TUM trajectory"));
  std::vector<TrajectorySample> out;
  std::string line;
  int n = 0;
  while (std::getline(s, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream l(line);
    double v[8];
    for (double& x : v)
      if (!(l >> x)) throw std::runtime_error(path + ":" + std::to_string(n) + ": expected 't x y z qx qy qz qw'");
    TrajectorySample t;
    t.t = v[0];
    t.p = Vec3(v[1], v[2], v[3]);
    if (!out.empty() && t.t < out.back().t)
      throw std::runtime_error(path + ":" + std::to_string(n) + ": time goes backwards");
    out.push_back(t);
  }
  return out;
}

std::vector<MeasurementLine> readMeasurementLines(const std::string& path, const sim::World& world) {
  const YamlReader r = YamlReader::load(path, "measurement lines file");
  r.checkKeys(r.root(), "", {"lines"});
  const YAML::Node list = r.root()["lines"];
  if (!list || !list.IsSequence()) r.fail(r.root(), "lines", "expected a list");
  const Eigen::Isometry3d map_T_world = world.mapFromWorld();
  std::vector<MeasurementLine> out;
  for (size_t k = 0; k < list.size(); ++k) {
    const YAML::Node n = list[k];
    const std::string entry = "lines[" + std::to_string(k) + "]";
    r.checkKeys(n, entry, {"name", "from", "to", "truth"});
    if (!n["from"] || !n["to"]) r.fail(n, entry, "needs 'from' and 'to'");
    MeasurementLine l;
    l.name = n["name"] ? r.string(n["name"], entry + ".name") : entry;
    l.from = map_T_world * r.vector3(n["from"], entry + ".from");
    l.to = map_T_world * r.vector3(n["to"], entry + ".to");
    if ((l.to - l.from).norm() < 1e-3) r.fail(n, entry, "from and to are the same point");
    if (n["truth"]) {
      l.truth = r.number(n["truth"], entry + ".truth");
      if (!(l.truth > 0)) r.fail(n["truth"], entry + ".truth", "must be > 0");
      // The truth ends: along the line, centred on its midpoint.
      const Vec3 mid = 0.5 * (l.from + l.to), d = (l.to - l.from).normalized();
      l.from = mid - 0.5 * l.truth * d;
      l.to = mid + 0.5 * l.truth * d;
    }
    out.push_back(l);
  }
  return out;
}

}  // namespace mission
}  // namespace robobim
