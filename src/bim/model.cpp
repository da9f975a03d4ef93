// The extraction pipeline (model.h) and model.json.
#include "internal.h"
#include "robobim/bim/model.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <unordered_set>

namespace robobim {
namespace bim {

Eigen::Vector3d SensorPath::at(double t) const {
  if (positions.empty()) return Eigen::Vector3d::Zero();
  if (times.size() != positions.size() || times.size() == 1) return positions.front();
  if (t <= times.front()) return positions.front();
  if (t >= times.back()) return positions.back();
  const size_t i = static_cast<size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
  const double dt = times[i + 1] - times[i];
  const double a = dt > 0 ? (t - times[i]) / dt : 0;
  return positions[i] * (1 - a) + positions[i + 1] * a;
}

std::vector<Eigen::Vector2d> hull2D(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y(); });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

bool insideConvex(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& q) {
  if (poly.size() < 3) return false;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[(i + 1) % poly.size()];
    if ((b.x() - a.x()) * (q.y() - a.y()) - (b.y() - a.y()) * (q.x() - a.x()) < 0) return false;
  }
  return true;
}

std::vector<Eigen::Vector3d> thinPath(const SensorPath& path, double spacing) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : path.positions)
    if (out.empty() || (p - out.back()).norm() >= spacing) out.push_back(p);
  if (!path.positions.empty() && (out.back() - path.positions.back()).norm() > 1e-9) out.push_back(path.positions.back());
  return out;
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Horizontal segments -> floor and ceiling slabs.
std::vector<Slab> buildSlabs(const std::vector<Eigen::Vector3f>& points, const std::vector<PlaneSegment>& segs,
                             double sensor_z, const BimParams& params, double* floor_z,
                             std::vector<std::vector<int>>* slab_indices) {
  const double cos_tol = std::cos(params.vertical_tolerance_deg * M_PI / 180.0);
  struct H {
    double z;
    std::vector<int> idx;
    Eigen::Vector2d lo, hi;
  };
  std::vector<H> hs;
  for (const PlaneSegment& s : segs) {
    if (std::abs(s.normal.z()) < cos_tol) continue;
    H h{s.centroid.z(), s.indices, Eigen::Vector2d::Constant(1e9), Eigen::Vector2d::Constant(-1e9)};
    for (int i : h.idx) h.lo = h.lo.cwiseMin(points[i].head<2>().cast<double>()), h.hi = h.hi.cwiseMax(points[i].head<2>().cast<double>());
    hs.push_back(std::move(h));
  }
  // merge coplanar, touching
  bool merged = true;
  while (merged) {
    merged = false;
    for (size_t i = 0; i < hs.size() && !merged; ++i)
      for (size_t j = i + 1; j < hs.size() && !merged; ++j) {
        if (std::abs(hs[i].z - hs[j].z) > params.coplanar_distance) continue;
        const Eigen::Vector2d gap = (hs[j].lo - hs[i].hi).cwiseMax(hs[i].lo - hs[j].hi);
        if (gap.maxCoeff() > 0.5) continue;
        const double ni = hs[i].idx.size(), nj = hs[j].idx.size();
        hs[i].z = (hs[i].z * ni + hs[j].z * nj) / (ni + nj);
        hs[i].idx.insert(hs[i].idx.end(), hs[j].idx.begin(), hs[j].idx.end());
        hs[i].lo = hs[i].lo.cwiseMin(hs[j].lo), hs[i].hi = hs[i].hi.cwiseMax(hs[j].hi);
        hs.erase(hs.begin() + static_cast<long>(j));
        merged = true;
      }
  }
  std::vector<Slab> slabs;
  slab_indices->clear();
  int floor_i = -1;
  double floor_area = 0;
  for (const H& h : hs) {
    std::unordered_set<std::uint64_t> cells;
    std::vector<Eigen::Vector2d> xy;
    double z = 0, zz = 0;
    for (int i : h.idx) {
      const auto& p = points[i];
      cells.insert((static_cast<std::uint64_t>(std::lround(std::floor(p.x() * 10)) & 0xffffffff) << 32) |
                   (std::lround(std::floor(p.y() * 10)) & 0xffffffff));
      z += p.z(), zz += static_cast<double>(p.z()) * p.z();
    }
    const double area = cells.size() * 0.01;
    if (area < params.min_slab_area) continue;
    Slab s;
    s.height = z / h.idx.size();
    s.rms = std::sqrt(std::max(0.0, zz / h.idx.size() - s.height * s.height));
    s.area = area;
    s.points = h.idx.size();
    const size_t step = std::max<size_t>(1, h.idx.size() / 20000);
    for (size_t k = 0; k < h.idx.size(); k += step) xy.push_back(points[h.idx[k]].head<2>().cast<double>());
    s.outline = hull2D(xy);
    if (s.height < sensor_z - 0.5) {
      s.kind = "floor";
      if (area > floor_area) floor_area = area, floor_i = static_cast<int>(slabs.size());
    } else if (s.height > sensor_z + 0.3) {
      s.kind = "ceiling";
    } else {
      continue;  // furniture tops at sensor height
    }
    slabs.push_back(s);
    slab_indices->push_back(h.idx);
  }
  // One floor: the largest low plane; other low planes (tables, benches) go.
  std::vector<Slab> out;
  std::vector<std::vector<int>> idx_out;
  for (size_t i = 0; i < slabs.size(); ++i) {
    if (slabs[i].kind == "floor" && static_cast<int>(i) != floor_i) continue;
    out.push_back(slabs[i]);
    idx_out.push_back((*slab_indices)[i]);
  }
  *slab_indices = idx_out;
  *floor_z = floor_i >= 0 ? slabs[floor_i].height : std::numeric_limits<double>::quiet_NaN();
  return out;
}

}  // namespace

Model extractModel(const std::vector<Eigen::Vector3f>& points, const std::vector<double>& times,
                   const SensorPath& path, const BimParams& params) {
  Model m;
  m.points = points.size();
  auto t0 = Clock::now();
  const std::vector<PlaneSegment> segs = segmentPlanes(points, params);
  m.segments = segs.size();
  m.timing.emplace_back("segmentation", since(t0));

  t0 = Clock::now();
  double sensor_z = 0;
  for (const auto& p : path.positions) sensor_z += p.z();
  sensor_z = path.positions.empty() ? 1.0 : sensor_z / path.positions.size();
  std::vector<std::vector<int>> slab_idx;
  m.slabs = buildSlabs(points, segs, sensor_z, params, &m.floor_z, &slab_idx);
  if (!std::isfinite(m.floor_z)) {
    float zmin = std::numeric_limits<float>::infinity();
    for (const auto& p : points) zmin = std::min(zmin, p.z());
    m.floor_z = points.empty() ? 0.0 : zmin;
  }
  m.timing.emplace_back("slabs", since(t0));

  t0 = Clock::now();
  m.faces = buildFaces(points, segs, path, times, m.slabs, m.floor_z, params);
  m.walls = pairFaces(m.faces, m.floor_z, params);
  m.timing.emplace_back("walls", since(t0));

  t0 = Clock::now();
  SensorPath thin;
  thin.positions = thinPath(path, 0.25);
  const VisibilityMap vis(points, params.visibility_voxel);
  std::vector<std::vector<Opening>> face_openings(m.faces.size());
  for (size_t f = 0; f < m.faces.size(); ++f)
    face_openings[f] = findOpenings(points, m.faces[f], thin, vis, m.floor_z, params);
  for (Wall& w : m.walls) {
    const Eigen::Vector2d dir = (w.end - w.start).normalized();
    for (int f : {w.face_a, w.face_b}) {
      if (f < 0) continue;
      for (Opening o : face_openings[f]) {
        o.face = f;
        o.along = dir.dot(o.center - w.start);
        o.center = w.start + dir * o.along;
        // the same opening seen from both faces: keep the one seen better
        bool dup = false;
        for (Opening& e : w.openings)
          if (std::abs(e.along - o.along) < 0.5 * std::max(e.width, o.width)) {
            dup = true;
            if (o.visible_fill > e.visible_fill) e = o;
          }
        if (!dup) w.openings.push_back(o);
      }
    }
    std::sort(w.openings.begin(), w.openings.end(), [](const Opening& a, const Opening& b) { return a.along < b.along; });
  }
  m.timing.emplace_back("openings", since(t0));

  t0 = Clock::now();
  std::vector<bool> on_surface(points.size(), false);
  for (const auto& f : m.faces)
    for (int i : f.indices) on_surface[i] = true;
  for (const auto& idx : slab_idx)
    for (int i : idx) on_surface[i] = true;
  // also everything within a few cm of a face inside its extent (wall noise)
  for (size_t i = 0; i < points.size(); ++i) {
    if (on_surface[i]) continue;
    const Eigen::Vector2d q = points[i].head<2>().cast<double>();
    for (const auto& f : m.faces) {
      const double dist = f.normal.dot(q) - f.d;
      if (dist < -0.08 || dist > 0.08) continue;
      const double s = f.u().dot(q);
      if (s >= f.u_min - 0.05 && s <= f.u_max + 0.05 && points[i].z() <= f.z_max + 0.05) {
        on_surface[i] = true;
        break;
      }
    }
  }
  m.columns = findColumns(points, on_surface, m.slabs, m.floor_z, params);
  // A box against a wall: its hidden back side is the wall face.
  for (Column& c : m.columns) {
    if (c.shape != "box") continue;
    for (const auto& f : m.faces) {
      for (int axis = 0; axis < 2; ++axis) {
        const Eigen::Vector2d ax = axis == 0 ? Eigen::Vector2d(std::cos(c.yaw), std::sin(c.yaw))
                                             : Eigen::Vector2d(-std::sin(c.yaw), std::cos(c.yaw));
        if (std::abs(ax.dot(f.normal)) < std::cos(5 * M_PI / 180)) continue;
        const double s = f.u().dot(c.center);
        if (s < f.u_min || s > f.u_max) continue;
        // distance from the column centre to the face, along the face normal
        const double dist = f.normal.dot(c.center) - f.d;  // > 0: the column stands in front
        const double half = 0.5 * c.size(axis);
        const double gap = dist - half;
        if (dist > 0 && gap > 0 && gap < 0.12) {
          c.size(axis) += gap;
          c.center -= f.normal * (0.5 * gap);
        }
      }
    }
  }
  m.timing.emplace_back("columns", since(t0));
  return m;
}

namespace {

std::string num(double v, int prec = 4) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << v;
  return s.str();
}
std::string xy(const Eigen::Vector2d& p) { return "[" + num(p.x()) + ", " + num(p.y()) + "]"; }
std::string quote(const std::string& s) {
  std::string o = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') o += '\\';
    o += ch;
  }
  return o + "\"";
}

}  // namespace

std::string modelJson(const Model& m, const BimParams& params, const std::string& source) {
  std::ostringstream o;
  o << "{\n  \"format\": \"robobim-bim-model 1\",\n  \"frame\": \"map\",\n  \"units\": \"m\",\n"
    << "  \"source\": " << quote(source) << ",\n  \"points\": " << m.points << ",\n  \"segments\": " << m.segments
    << ",\n  \"floor_z\": " << num(m.floor_z) << ",\n  \"slabs\": [";
  for (size_t i = 0; i < m.slabs.size(); ++i) {
    const Slab& s = m.slabs[i];
    o << (i ? ",\n" : "\n") << "    {\"kind\": " << quote(s.kind) << ", \"height\": " << num(s.height)
      << ", \"thickness\": " << num(params.slab_thickness) << ", \"area\": " << num(s.area, 2)
      << ", \"points\": " << s.points << ", \"rms\": " << num(s.rms) << ", \"outline\": [";
    for (size_t k = 0; k < s.outline.size(); ++k) o << (k ? ", " : "") << xy(s.outline[k]);
    o << "]}";
  }
  o << "\n  ],\n  \"faces\": [";
  for (size_t i = 0; i < m.faces.size(); ++i) {
    const WallFace& f = m.faces[i];
    o << (i ? ",\n" : "\n") << "    {\"normal\": " << xy(f.normal) << ", \"d\": " << num(f.d) << ", \"start\": "
      << xy(f.at(f.u_min)) << ", \"end\": " << xy(f.at(f.u_max)) << ", \"z_min\": " << num(f.z_min)
      << ", \"z_max\": " << num(f.z_max) << ", \"points\": " << f.points << ", \"rms\": " << num(f.rms) << "}";
  }
  o << "\n  ],\n  \"walls\": [";
  for (size_t i = 0; i < m.walls.size(); ++i) {
    const Wall& w = m.walls[i];
    o << (i ? ",\n" : "\n") << "    {\"start\": " << xy(w.start) << ", \"end\": " << xy(w.end)
      << ", \"length\": " << num(w.length()) << ", \"thickness\": " << num(w.thickness) << ", \"base\": "
      << num(w.base) << ", \"height\": " << num(w.height) << ", \"one_sided\": " << (w.one_sided ? "true" : "false")
      << ", \"start_joined\": " << (w.start_joined ? "true" : "false")
      << ", \"end_joined\": " << (w.end_joined ? "true" : "false") << ", \"faces\": [" << w.face_a
      << (w.face_b >= 0 ? ", " + std::to_string(w.face_b) : std::string()) << "], \"openings\": [";
    for (size_t k = 0; k < w.openings.size(); ++k) {
      const Opening& op = w.openings[k];
      o << (k ? ", " : "") << "{\"kind\": " << quote(op.kind) << ", \"along\": " << num(op.along)
        << ", \"width\": " << num(op.width) << ", \"bottom\": " << num(op.bottom) << ", \"top\": " << num(op.top)
        << ", \"center\": " << xy(op.center) << ", \"visible_fill\": " << num(op.visible_fill, 3)
        << ", \"face\": " << op.face << "}";
    }
    o << "]}";
  }
  o << "\n  ],\n  \"columns\": [";
  for (size_t i = 0; i < m.columns.size(); ++i) {
    const Column& c = m.columns[i];
    o << (i ? ",\n" : "\n") << "    {\"shape\": " << quote(c.shape) << ", \"center\": " << xy(c.center)
      << ", \"radius\": " << num(c.radius) << ", \"size\": " << xy(c.size) << ", \"yaw\": " << num(c.yaw)
      << ", \"base\": " << num(c.base) << ", \"height\": " << num(c.height) << ", \"rms\": " << num(c.rms)
      << ", \"points\": " << c.points << "}";
  }
  o << "\n  ],\n  \"timing\": {";
  for (size_t i = 0; i < m.timing.size(); ++i)
    o << (i ? ", " : "") << quote(m.timing[i].first) << ": " << num(m.timing[i].second, 3);
  o << "},\n  \"parameters\": {";
  bool first = true;
  BimParams p = params;
  forEachParameter(p, [&](const char* name, const auto& v) {
    o << (first ? "" : ", ") << quote(name) << ": " << num(static_cast<double>(v), 6);
    first = false;
  });
  o << "}\n}\n";
  return o.str();
}

}  // namespace bim
}  // namespace robobim
