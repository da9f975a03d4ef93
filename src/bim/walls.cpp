// Vertical segments -> wall faces (oriented, merged, filtered) -> walls
// (paired faces or one face with the default thickness), ends snapped to the
// neighbouring walls' centrelines.
#include "internal.h"
#include "robobim/bim/model.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace robobim {
namespace bim {

void fitLine2D(const std::vector<Eigen::Vector3f>& points, const std::vector<int>& idx, Eigen::Vector2d* n,
               double* d, double* rms) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (int i : idx) c += points[i].head<2>().cast<double>();
  c /= std::max<size_t>(idx.size(), 1);
  Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
  for (int i : idx) {
    const Eigen::Vector2d e = points[i].head<2>().cast<double>() - c;
    C += e * e.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C);
  *n = es.eigenvectors().col(0).normalized();
  *d = n->dot(c);
  if (rms) *rms = idx.empty() ? 0 : std::sqrt(std::max(0.0, es.eigenvalues()(0)) / idx.size());
}

void robustExtent(std::vector<double> v, double window, int support, double* lo, double* hi) {
  if (v.empty()) {
    *lo = *hi = 0;
    return;
  }
  std::sort(v.begin(), v.end());
  const int n = static_cast<int>(v.size());
  const int k = std::min(support, n) - 1;
  *lo = v.front();
  for (int i = 0; i + k < n; ++i)
    if (v[i + k] - v[i] <= window) {
      *lo = v[i];
      break;
    }
  *hi = v.back();
  for (int i = n - 1; i - k >= 0; --i)
    if (v[i] - v[i - k] <= window) {
      *hi = v[i];
      break;
    }
}

namespace {

// Face geometry from its points (normal sign kept from `n_hint`).
bool refitFace(const std::vector<Eigen::Vector3f>& points, WallFace* f, const Eigen::Vector2d& n_hint) {
  if (f->indices.size() < 10) return false;
  Eigen::Vector2d n;
  double d, rms;
  fitLine2D(points, f->indices, &n, &d, &rms);
  if (n.dot(n_hint) < 0) n = -n, d = -d;
  f->normal = n, f->d = d, f->rms = rms;
  std::vector<double> u, z;
  u.reserve(f->indices.size()), z.reserve(f->indices.size());
  const Eigen::Vector2d ua = f->u();
  for (int i : f->indices) {
    u.push_back(ua.dot(points[i].head<2>().cast<double>()));
    z.push_back(points[i].z());
  }
  robustExtent(u, 0.05, 4, &f->u_min, &f->u_max);
  robustExtent(z, 0.05, 4, &f->z_min, &f->z_max);
  f->points = f->indices.size();
  return true;
}

// Sign of the side the sensor was on: +1 when it saw the face along +n.
double sensorSide(const std::vector<Eigen::Vector3f>& points, const WallFace& f, const SensorPath& path,
                  const std::vector<double>& times) {
  double vote = 0;
  if (!times.empty() && !path.times.empty()) {
    const size_t step = std::max<size_t>(1, f.indices.size() / 300);
    for (size_t k = 0; k < f.indices.size(); k += step) {
      const int i = f.indices[k];
      const Eigen::Vector3d o = path.at(times[i]);
      vote += (o.head<2>() - points[i].head<2>().cast<double>()).dot(f.normal) > 0 ? 1 : -1;
    }
    return vote >= 0 ? 1 : -1;
  }
  // Without times: the path position nearest to the face's middle.
  const Eigen::Vector2d mid = f.at(0.5 * (f.u_min + f.u_max));
  double best = std::numeric_limits<double>::infinity();
  for (const auto& p : path.positions) {
    const double dist = (p.head<2>() - mid).squaredNorm();
    if (dist < best) best = dist, vote = (p.head<2>() - mid).dot(f.normal);
  }
  return vote >= 0 ? 1 : -1;
}

// Extent of face b along face a's u axis.
void extentOn(const WallFace& a, const WallFace& b, double* lo, double* hi) {
  const double s0 = a.u().dot(b.at(b.u_min)), s1 = a.u().dot(b.at(b.u_max));
  *lo = std::min(s0, s1), *hi = std::max(s0, s1);
}

double ceilingAbove(const WallFace& f, const std::vector<Slab>& slabs) {
  const Eigen::Vector2d probe = f.at(0.5 * (f.u_min + f.u_max)) + 0.3 * f.normal;
  double best = std::numeric_limits<double>::quiet_NaN(), highest = best;
  for (const Slab& s : slabs) {
    if (s.kind != "ceiling") continue;
    if (!(highest >= s.height)) highest = s.height;
    if (insideConvex(s.outline, probe) && !(best <= s.height)) best = s.height;
  }
  return std::isfinite(best) ? best : highest;
}

}  // namespace

std::vector<WallFace> buildFaces(const std::vector<Eigen::Vector3f>& points, const std::vector<PlaneSegment>& segs,
                                 const SensorPath& path, const std::vector<double>& times,
                                 const std::vector<Slab>& slabs, double floor_z, const BimParams& params) {
  const double sin_tol = std::sin(params.vertical_tolerance_deg * M_PI / 180.0);
  std::vector<WallFace> faces;
  for (const PlaneSegment& s : segs) {
    if (std::abs(s.normal.z()) > sin_tol) continue;
    WallFace f;
    f.indices = s.indices;
    if (!refitFace(points, &f, s.normal.head<2>())) continue;
    if (f.u_max - f.u_min < 0.2 || f.z_max - f.z_min < 0.3) continue;  // too small to matter
    const double side = sensorSide(points, f, path, times);
    if (side < 0) {  // flip: u turns round too
      f.normal = -f.normal;
      f.d = -f.d;
      const double lo = -f.u_max, hi = -f.u_min;
      f.u_min = lo, f.u_max = hi;
    }
    faces.push_back(std::move(f));
  }
  // Merge coplanar faces (same side) that overlap in height and are close along the line.
  const double cos_tol = std::cos(params.coplanar_angle_deg * M_PI / 180.0);
  bool merged = true;
  while (merged) {
    merged = false;
    std::sort(faces.begin(), faces.end(), [](const WallFace& a, const WallFace& b) { return a.points > b.points; });
    for (size_t i = 0; i < faces.size() && !merged; ++i)
      for (size_t j = i + 1; j < faces.size() && !merged; ++j) {
        WallFace& a = faces[i];
        const WallFace& b = faces[j];
        if (a.normal.dot(b.normal) < cos_tol) continue;
        const Eigen::Vector2d bm = b.at(0.5 * (b.u_min + b.u_max)), am = a.at(0.5 * (a.u_min + a.u_max));
        if (std::abs(a.normal.dot(bm) - a.d) > params.coplanar_distance ||
            std::abs(b.normal.dot(am) - b.d) > params.coplanar_distance)
          continue;
        double lo, hi;
        extentOn(a, b, &lo, &hi);
        // side by side along the wall (overlapping in height, a gap between
        // them such as a door), or with params.merge_stacked one above the
        // other (the parts of a wall a drifted pose split by height)
        const double z_overlap = std::min(a.z_max, b.z_max) - std::max(a.z_min, b.z_min);
        const double u_overlap = std::min(a.u_max, hi) - std::max(a.u_min, lo);
        if (z_overlap < 0.2 && !(params.merge_stacked && u_overlap >= 0.3)) continue;
        const double gap = std::max(lo - a.u_max, a.u_min - hi);
        if (gap > params.merge_gap) continue;
        a.indices.insert(a.indices.end(), b.indices.begin(), b.indices.end());
        refitFace(points, &a, a.normal);
        faces.erase(faces.begin() + static_cast<long>(j));
        merged = true;
      }
  }
  std::vector<WallFace> out;
  for (WallFace& f : faces) {
    if (f.u_max - f.u_min < params.min_face_length) continue;
    if (f.z_max - f.z_min < params.min_face_height) continue;
    const double ceiling = ceilingAbove(f, slabs);
    if (std::isfinite(ceiling) && f.z_max < ceiling - params.ceiling_reach) continue;
    if (f.z_min > floor_z + 1.0) continue;  // hangs from the ceiling: not a wall
    out.push_back(std::move(f));
  }
  // Region growing leaves out the points near edges and corners (their
  // normals bend): a face's points are all points within the plane distance
  // of its plane and inside its extent (+ a margin), the extent re-measured.
  // The extent also grows along the line while the plane keeps its points
  // (parts region growing missed: noisy or seen at a grazing angle), across
  // gaps up to params.extend_gap.
  const double m = 0.15, bin = 0.05;
  for (WallFace& f : out) {
    const Eigen::Vector2d u = f.u();
    std::vector<int> cand;
    std::vector<double> cs;
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector2d q = points[i].head<2>().cast<double>();
      if (std::abs(f.normal.dot(q) - f.d) > params.plane_distance) continue;
      const double z = points[i].z();
      if (z < f.z_min - m || z > f.z_max + m) continue;
      cand.push_back(static_cast<int>(i));
      cs.push_back(u.dot(q));
    }
    if (cand.empty()) continue;
    const double lo = *std::min_element(cs.begin(), cs.end()), hi = *std::max_element(cs.begin(), cs.end());
    const int nb = static_cast<int>((hi - lo) / bin) + 1;
    std::vector<int> hist(nb, 0);
    for (double v : cs) ++hist[static_cast<int>((v - lo) / bin)];
    const int b0 = std::clamp(static_cast<int>((f.u_min - lo) / bin), 0, nb - 1);
    const int b1 = std::clamp(static_cast<int>((f.u_max - lo) / bin), 0, nb - 1);
    std::vector<int> inside(hist.begin() + b0, hist.begin() + b1 + 1);
    std::nth_element(inside.begin(), inside.begin() + static_cast<long>(inside.size() / 2), inside.end());
    const double need = std::max(3.0, 0.15 * inside[inside.size() / 2]);
    const int max_gap = static_cast<int>(params.extend_gap / bin);
    int e1 = b1, gap = 0;
    for (int b = b1 + 1; b < nb && gap <= max_gap; ++b) {
      if (hist[b] >= need) e1 = b, gap = 0;
      else ++gap;
    }
    int e0 = b0;
    gap = 0;
    for (int b = b0 - 1; b >= 0 && gap <= max_gap; --b) {
      if (hist[b] >= need) e0 = b, gap = 0;
      else ++gap;
    }
    const double umin = std::min(f.u_min, lo + e0 * bin), umax = std::max(f.u_max, lo + (e1 + 1) * bin);
    std::vector<int> idx;
    std::vector<double> us, zs;
    for (size_t k = 0; k < cand.size(); ++k) {
      if (cs[k] < umin - m || cs[k] > umax + m) continue;
      idx.push_back(cand[k]);
      us.push_back(cs[k]), zs.push_back(points[cand[k]].z());
    }
    if (idx.size() < f.indices.size()) continue;
    f.indices = std::move(idx);
    f.points = f.indices.size();
    robustExtent(us, 0.05, 4, &f.u_min, &f.u_max);
    robustExtent(zs, 0.05, 4, &f.z_min, &f.z_max);
  }
  std::sort(out.begin(), out.end(), [](const WallFace& a, const WallFace& b) { return a.points > b.points; });
  return out;
}

std::vector<Wall> pairFaces(const std::vector<WallFace>& faces, double floor_z, const BimParams& params) {
  struct Candidate {
    int a, b;
    double sep, overlap;
  };
  const double cos_tol = std::cos(params.coplanar_angle_deg * M_PI / 180.0);
  std::vector<Candidate> cand;
  for (size_t i = 0; i < faces.size(); ++i)
    for (size_t j = i + 1; j < faces.size(); ++j) {
      const WallFace &a = faces[i], &b = faces[j];
      if (a.normal.dot(b.normal) > -cos_tol) continue;
      // b lies behind a (a's normal points away from b) and vice versa.
      const Eigen::Vector2d bm = b.at(0.5 * (b.u_min + b.u_max)), am = a.at(0.5 * (a.u_min + a.u_max));
      const double sep_a = a.d - a.normal.dot(bm), sep_b = b.d - b.normal.dot(am);
      const double sep = 0.5 * (sep_a + sep_b);
      if (sep_a < params.min_wall_thickness || sep_b < params.min_wall_thickness) continue;
      if (sep > params.max_wall_thickness) continue;
      double lo, hi;
      extentOn(a, b, &lo, &hi);
      const double overlap = std::min(a.u_max, hi) - std::max(a.u_min, lo);
      if (overlap < params.min_pair_overlap) continue;
      cand.push_back({static_cast<int>(i), static_cast<int>(j), sep, overlap});
    }
  std::sort(cand.begin(), cand.end(), [](const Candidate& x, const Candidate& y) {
    return x.overlap != y.overlap ? x.overlap > y.overlap : x.sep < y.sep;
  });
  std::vector<int> partner(faces.size(), -1);
  for (const Candidate& c : cand)
    if (partner[c.a] < 0 && partner[c.b] < 0) partner[c.a] = c.b, partner[c.b] = c.a;

  std::vector<Wall> walls;
  for (size_t i = 0; i < faces.size(); ++i) {
    const WallFace& a = faces[i];
    const int j = partner[i];
    if (j >= 0 && j < static_cast<int>(i)) continue;  // made with its partner
    Wall w;
    w.face_a = static_cast<int>(i);
    Eigen::Vector2d n = a.normal;
    double c;  // centreline: n . p = c
    double lo = a.u_min, hi = a.u_max, top = a.z_max;
    if (j >= 0) {
      const WallFace& b = faces[j];
      n = (a.normal - b.normal).normalized();
      // distance between the planes along n, through the two faces' middles
      const double da = n.dot(a.at(0.5 * (a.u_min + a.u_max))), db = n.dot(b.at(0.5 * (b.u_min + b.u_max)));
      c = 0.5 * (da + db);
      w.thickness = da - db;
      w.face_b = j;
      double blo, bhi;
      extentOn(a, b, &blo, &bhi);
      lo = std::min(lo, blo), hi = std::max(hi, bhi);
      top = std::max(top, b.z_max);
    } else {
      c = a.d - 0.5 * params.default_thickness;
      w.thickness = params.default_thickness;
      w.one_sided = true;
    }
    const Eigen::Vector2d u(-n.y(), n.x());
    // a's u axis equals u up to the small angle between the faces
    w.start = n * c + u * lo;
    w.end = n * c + u * hi;
    w.base = floor_z;
    w.height = top - floor_z;
    walls.push_back(w);
  }
  // Junctions: snap an end to another wall's centreline when it stops at
  // that wall (within the half thicknesses + tolerance).
  const std::vector<Wall> orig = walls;
  for (size_t i = 0; i < walls.size(); ++i) {
    Wall& w = walls[i];
    const Eigen::Vector2d dir = (orig[i].end - orig[i].start).normalized();
    for (int e = 0; e < 2; ++e) {
      const Eigen::Vector2d E = e == 0 ? orig[i].start : orig[i].end;
      double best = std::numeric_limits<double>::infinity();
      Eigen::Vector2d snap = E;
      for (size_t k = 0; k < orig.size(); ++k) {
        if (k == i) continue;
        const Wall& b = orig[k];
        const Eigen::Vector2d bd = (b.end - b.start).normalized();
        const double cross = dir.x() * bd.y() - dir.y() * bd.x();
        if (std::abs(cross) < 0.5) continue;  // within 30 deg of parallel
        // E + s dir = b.start + r bd
        const Eigen::Vector2d q = b.start - E;
        const double s = (q.x() * bd.y() - q.y() * bd.x()) / cross;
        const double r = (q.x() * dir.y() - q.y() * dir.x()) / cross;
        const double reach = 0.5 * w.thickness + 0.5 * b.thickness + params.junction_tolerance;
        if (std::abs(s) > reach) continue;
        if (r < -reach || r > b.length() + reach) continue;
        // the end must not cross through b: it stops at b from one side
        if (std::abs(s) < best) best = std::abs(s), snap = E + s * dir;
      }
      if (std::isfinite(best)) {
        (e == 0 ? w.start : w.end) = snap;
        (e == 0 ? w.start_joined : w.end_joined) = true;
      }
    }
  }
  return walls;
}

}  // namespace bim
}  // namespace robobim
