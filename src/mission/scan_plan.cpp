#include "robobim/mission/scan_plan.h"

#include "robobim/common/file_io.h"
#include "robobim/common/yaml_reader.h"
#include "robobim/mission/wall_follower.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <queue>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace robobim {
namespace mission {

// --- the scan-parameter table ---------------------------------------------------

void ScanParameterTable::add(const ScanParameterEntry& e) {
  if (!(e.wall_distance > 0) || !std::isfinite(e.wall_distance))
    throw std::invalid_argument("scan parameter entry: wall_distance must be > 0");
  auto it = std::lower_bound(entries_.begin(), entries_.end(), e,
                             [](const ScanParameterEntry& a, const ScanParameterEntry& b) {
                               return a.wall_distance < b.wall_distance;
                             });
  entries_.insert(it, e);
}

const ScanParameterEntry& ScanParameterTable::optimum() const {
  if (entries_.empty()) throw std::logic_error("scan parameter table is empty");
  const ScanParameterEntry* best = nullptr;
  for (const auto& e : entries_) {
    if (!best) {
      best = &e;
      continue;
    }
    if (e.feasible != best->feasible) {
      if (e.feasible) best = &e;
      continue;
    }
    if (e.uniformity > best->uniformity + 1e-9 ||
        (std::abs(e.uniformity - best->uniformity) <= 1e-9 && e.density > best->density))
      best = &e;
  }
  return *best;
}

ScanParameterEntry ScanParameterTable::at(double d) const {
  if (entries_.empty()) throw std::logic_error("scan parameter table is empty");
  if (d <= entries_.front().wall_distance) {
    ScanParameterEntry e = entries_.front();
    e.wall_distance = d;
    return e;
  }
  if (d >= entries_.back().wall_distance) {
    ScanParameterEntry e = entries_.back();
    const double r = e.wall_distance / d;
    e.density *= r * r;
    e.wall_distance = d;
    return e;
  }
  size_t k = 1;
  while (entries_[k].wall_distance < d) ++k;
  const ScanParameterEntry &a = entries_[k - 1], &b = entries_[k];
  const double f = (d - a.wall_distance) / (b.wall_distance - a.wall_distance);
  ScanParameterEntry e = f < 0.5 ? a : b;  // the gimbal command of the nearer entry
  e.wall_distance = d;
  e.speed = a.speed + f * (b.speed - a.speed);
  e.density = a.density + f * (b.density - a.density);
  e.uniformity = a.uniformity + f * (b.uniformity - a.uniformity);
  e.coverage = a.coverage + f * (b.coverage - a.coverage);
  e.feasible = a.feasible && b.feasible;
  return e;
}

std::string ScanParameterTable::toYaml() const {
  std::ostringstream s;
  s.precision(9);
  s << "# Optimal scan parameters per wall distance (robobim scan-params); angles in radians.\nentries:\n";
  for (const auto& e : entries_)
    s << "  - {wall_distance: " << e.wall_distance << ", speed: " << e.speed << ", gimbal_rate: " << e.gimbal_rate
      << ", sweep_min: " << e.sweep_min << ", sweep_max: " << e.sweep_max << ", gimbal_hold: " << e.gimbal_hold
      << ", density: " << e.density << ", uniformity: " << e.uniformity << ", coverage: " << e.coverage
      << ", feasible: " << (e.feasible ? "true" : "false") << "}\n";
  return s.str();
}

ScanParameterTable ScanParameterTable::fromYaml(const std::string& text, const std::string& source) {
  const YamlReader r = YamlReader::parse(text, source);
  r.checkKeys(r.root(), "", {"entries"});
  const YAML::Node list = r.root()["entries"];
  if (!list || !list.IsSequence() || list.size() == 0) r.fail(r.root(), "entries", "expected a non-empty list");
  ScanParameterTable t;
  for (size_t k = 0; k < list.size(); ++k) {
    const YAML::Node n = list[k];
    const std::string entry = "entries[" + std::to_string(k) + "]";
    r.checkKeys(n, entry, {"wall_distance", "speed", "gimbal_rate", "sweep_min", "sweep_max", "gimbal_hold",
                           "density", "uniformity", "coverage", "feasible"});
    ScanParameterEntry e;
    auto num = [&](const char* key, double* v, bool required) {
      if (n[key]) *v = r.number(n[key], entry + "." + key);
      else if (required) r.fail(n, entry, std::string("missing '") + key + "'");
    };
    num("wall_distance", &e.wall_distance, true);
    num("speed", &e.speed, true);
    num("gimbal_rate", &e.gimbal_rate, true);
    num("sweep_min", &e.sweep_min, false);
    num("sweep_max", &e.sweep_max, false);
    num("gimbal_hold", &e.gimbal_hold, false);
    num("density", &e.density, true);
    num("uniformity", &e.uniformity, true);
    num("coverage", &e.coverage, false);
    e.feasible = n["feasible"] ? r.boolean(n["feasible"], entry + ".feasible") : true;
    if (!(e.wall_distance > 0)) r.fail(n["wall_distance"], entry + ".wall_distance", "must be > 0");
    if (!(e.speed > 0)) r.fail(n["speed"], entry + ".speed", "must be > 0");
    t.add(e);
  }
  return t;
}

ScanParameterTable ScanParameterTable::load(const std::string& path) {
  return fromYaml(readFile(path, "scan parameter table"), path);
}

// --- wall segments ------------------------------------------------------------------

namespace {

double pointSegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

void douglasPeucker(const std::vector<Eigen::Vector2d>& p, size_t i0, size_t i1, double tol, std::vector<size_t>* keep) {
  double dmax = -1;
  size_t imax = i0;
  for (size_t k = i0 + 1; k < i1; ++k) {
    const double d = pointSegmentDistance(p[k], p[i0], p[i1]);
    if (d > dmax) dmax = d, imax = k;
  }
  if (dmax > tol) {
    douglasPeucker(p, i0, imax, tol, keep);
    keep->push_back(imax);
    douglasPeucker(p, imax, i1, tol, keep);
  }
}

std::vector<size_t> simplify(const std::vector<Eigen::Vector2d>& p, double tol) {
  std::vector<size_t> keep{0};
  if (p.size() >= 2) {
    douglasPeucker(p, 0, p.size() - 1, tol, &keep);
    keep.push_back(p.size() - 1);
  }
  return keep;
}

struct Regions {
  Cell start_cell;
  std::vector<uint8_t> reach;  // footprint-reachable
  std::vector<uint8_t> in;     // reachable + view_depth
};

bool buildRegions(const GridAnalysis& a, const Pose2& start, const ScanPlanConfig& c, Regions* r) {
  const Eigen::Vector2d p(start.x, start.y);
  if (!a.cellOf(p, &r->start_cell) || !a.fits(r->start_cell)) {
    if (!a.nearestFitting(p, 1.0, &r->start_cell)) return false;
  }
  r->reach = a.reachable(r->start_cell);
  std::vector<Cell> seeds;
  for (int j = 0; j < a.height(); ++j)
    for (int i = 0; i < a.width(); ++i)
      if (r->reach[a.idx(i, j)]) seeds.emplace_back(i, j);
  const std::vector<float> d = a.geodesic(seeds, [&](int i, int j) { return a.isFree(i, j); });
  r->in.assign(d.size(), 0);
  for (size_t k = 0; k < d.size(); ++k) r->in[k] = d[k] <= c.view_depth + c.robot_radius;
  return true;
}

// Line of sight between two map points through cells that are not occupied.
bool lineOfSight(const GridAnalysis& a, const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
  const double d = (q - p).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(d / (0.5 * a.resolution()))));
  for (int k = 1; k < n; ++k) {
    Cell c;
    if (!a.cellOf(p + (q - p) * (double(k) / n), &c) || a.isOccupied(c.x(), c.y())) return false;
  }
  return true;
}

}  // namespace

std::vector<WallSegment> extractWallSegments(const GridAnalysis& a, const Pose2& start, const ScanPlanConfig& c,
                                             double* ignored_length) {
  std::vector<WallSegment> out;
  double ignored = 0;
  Regions r;
  if (!buildRegions(a, start, c, &r)) {
    if (ignored_length) *ignored_length = 0;
    return out;
  }
  const int w = a.width(), h = a.height();
  auto in = [&](int i, int j) { return a.inside(i, j) && r.in[a.idx(i, j)] != 0; };
  // Components of the outside that reach the grid's edge: the outer walls.
  std::vector<uint8_t> outer(static_cast<size_t>(w) * h, 0);
  {
    std::deque<Cell> q;
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i)
        if ((i == 0 || j == 0 || i == w - 1 || j == h - 1) && !in(i, j)) outer[a.idx(i, j)] = 1, q.emplace_back(i, j);
    while (!q.empty()) {
      const Cell cc = q.front();
      q.pop_front();
      for (int k = 0; k < 8; ++k) {
        const int i = cc.x() + kDx8[k], j = cc.y() + kDy8[k];
        if (!a.inside(i, j) || in(i, j) || outer[a.idx(i, j)]) continue;
        outer[a.idx(i, j)] = 1;
        q.emplace_back(i, j);
      }
    }
  }
  std::vector<uint8_t> visited(static_cast<size_t>(w) * h, 0);
  const double res = a.resolution();
  int contour = 0;
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      if (!in(i, j) || visited[a.idx(i, j)]) continue;
      int dir = -1;
      for (int k = 0; k < 8 && dir < 0; k += 2)
        if (!in(i + kDx8[k], j + kDy8[k])) dir = k;
      if (dir < 0) continue;
      const BoundaryTrace t = traceRegionBoundary(in, res, Cell(i, j), dir, std::numeric_limits<double>::infinity(),
                                                  4 * static_cast<size_t>(w) * h);
      if (t.cells.empty()) continue;
      for (const Cell& cc : t.cells) visited[a.idx(cc.x(), cc.y())] = 1;
      // Per cell: wall behind it (an occupied 4-neighbour outside the region)?
      const size_t n = t.cells.size();
      std::vector<int> wall_cell(n, -1);  // index of the occupied neighbour cell, -1 none
      for (size_t k = 0; k < n; ++k) {
        const Cell& cc = t.cells[k];
        for (int d = 0; d < 8; d += 2) {
          const int oi = cc.x() + kDx8[d], oj = cc.y() + kDy8[d];
          if (!in(oi, oj) && a.isOccupied(oi, oj)) {
            wall_cell[k] = static_cast<int>(a.idx(oi, oj));
            break;
          }
        }
      }
      // Maximal runs of wall cells (cyclic for a closed loop).
      size_t begin = 0;
      bool all_wall = true;
      for (size_t k = 0; k < n; ++k) all_wall &= wall_cell[k] >= 0;
      if (!all_wall && t.closed)
        while (wall_cell[begin] >= 0) begin = (begin + 1) % n;  // start after a non-wall cell
      std::vector<std::vector<size_t>> runs;
      std::vector<size_t> cur;
      for (size_t m = 0; m < n; ++m) {
        const size_t k = (begin + m) % n;
        if (wall_cell[k] >= 0) cur.push_back(k);
        else if (!cur.empty()) runs.push_back(cur), cur.clear();
      }
      if (!cur.empty()) runs.push_back(cur);
      for (auto& run : runs) {
        if (all_wall && t.closed) run.push_back(run.front());  // close the loop
        std::vector<Eigen::Vector2d> pts;
        for (size_t k : run) pts.push_back(a.center(t.cells[k]));
        if (pts.size() < 2) {
          ignored += res;
          continue;
        }
        std::vector<size_t> keep;
        if (all_wall && t.closed) {
          // Split the loop at the point farthest from its start first.
          size_t far = 0;
          for (size_t k = 1; k + 1 < pts.size(); ++k)
            if ((pts[k] - pts[0]).norm() > (pts[far] - pts[0]).norm()) far = k;
          std::vector<Eigen::Vector2d> p1(pts.begin(), pts.begin() + far + 1), p2(pts.begin() + far, pts.end());
          for (size_t k : simplify(p1, c.simplify_tolerance)) keep.push_back(k);
          const std::vector<size_t> k2 = simplify(p2, c.simplify_tolerance);
          for (size_t m = 1; m < k2.size(); ++m) keep.push_back(far + k2[m]);
        } else {
          keep = simplify(pts, c.simplify_tolerance);
        }
        const int oc = wall_cell[run.front()];
        const bool island = oc >= 0 && !outer[static_cast<size_t>(oc)];
        for (size_t m = 1; m < keep.size(); ++m) {
          const Eigen::Vector2d p = pts[keep[m - 1]], q = pts[keep[m]];
          const double len = (q - p).norm();
          if (len < c.min_segment) {
            ignored += len;
            continue;
          }
          WallSegment s;
          const Eigen::Vector2d u = (q - p) / len;
          s.normal = Eigen::Vector2d(-u.y(), u.x());  // free side on the left of a->b
          // The face lies half a cell behind the boundary cells' centres.
          s.a = p - 0.5 * res * s.normal;
          s.b = q - 0.5 * res * s.normal;
          s.length = len;
          s.contour = contour;
          s.island = island;
          out.push_back(s);
        }
      }
      ++contour;
    }
  if (ignored_length) *ignored_length = ignored;
  return out;
}

// --- the tour --------------------------------------------------------------------------

namespace {

struct End {
  Eigen::Vector2d p;
  double yaw;  // NaN: any heading (static point)
};

End entryOf(const TourProblem& pr, const TourStop& s) {
  if (!s.reversed) return {pr.first[s.run], pr.first_yaw[s.run]};
  return {pr.last[s.run], std::isnan(pr.last_yaw[s.run]) ? NAN : wrapAngle(pr.last_yaw[s.run] + M_PI)};
}
End exitOf(const TourProblem& pr, const TourStop& s) {
  if (!s.reversed) return {pr.last[s.run], pr.last_yaw[s.run]};
  return {pr.first[s.run], std::isnan(pr.first_yaw[s.run]) ? NAN : wrapAngle(pr.first_yaw[s.run] + M_PI)};
}

double transition(const TourProblem& pr, const End& from, const End& to, bool* reversal) {
  const double d = pr.distance ? pr.distance(from.p, to.p) : (to.p - from.p).norm();
  bool rev = false;
  if (d < pr.turn_diameter && !std::isnan(from.yaw) && !std::isnan(to.yaw)) {
    if (std::abs(wrapAngle(to.yaw - from.yaw)) > 2.0944) rev = true;
    const Eigen::Vector2d v = to.p - from.p;
    if (v.norm() > 0.15 && std::abs(wrapAngle(std::atan2(v.y(), v.x()) - from.yaw)) > 2.0944) rev = true;
  }
  if (reversal) *reversal = rev;
  return d + (rev ? pr.reversal_cost : 0.0);
}

}  // namespace

double tourCost(const TourProblem& p, const std::vector<TourStop>& tour, int* reversals) {
  double cost = 0;
  int revs = 0;
  End cur{p.start, p.start_yaw};
  for (const TourStop& s : tour) {
    bool r;
    cost += transition(p, cur, entryOf(p, s), &r) + p.internal_length[s.run];
    revs += r;
    cur = exitOf(p, s);
  }
  if (reversals) *reversals = revs;
  return cost;
}

std::vector<TourStop> solveTour(const TourProblem& p, int improve_iterations) {
  const size_t n = p.first.size();
  std::vector<TourStop> tour;
  std::vector<uint8_t> used(n, 0);
  End cur{p.start, p.start_yaw};
  for (size_t step = 0; step < n; ++step) {
    double best = std::numeric_limits<double>::infinity();
    TourStop pick;
    for (size_t r = 0; r < n; ++r) {
      if (used[r]) continue;
      for (bool rev : {false, true}) {
        const TourStop s{static_cast<int>(r), rev};
        const double c = transition(p, cur, entryOf(p, s), nullptr);
        if (c < best) best = c, pick = s;
      }
    }
    used[pick.run] = 1;
    tour.push_back(pick);
    cur = exitOf(p, pick);
  }
  double cost = tourCost(p, tour);
  for (int it = 0; it < improve_iterations; ++it) {
    bool improved = false;
    // Orientation flips.
    for (size_t i = 0; i < tour.size(); ++i) {
      tour[i].reversed = !tour[i].reversed;
      const double c = tourCost(p, tour);
      if (c < cost - 1e-9) cost = c, improved = true;
      else tour[i].reversed = !tour[i].reversed;
    }
    // 2-opt: reverse a stretch of the tour (and the direction of each stop in it).
    for (size_t i = 0; i + 1 < tour.size(); ++i)
      for (size_t j = i + 1; j < tour.size(); ++j) {
        std::vector<TourStop> t = tour;
        std::reverse(t.begin() + i, t.begin() + j + 1);
        for (size_t k = i; k <= j; ++k) t[k].reversed = !t[k].reversed;
        const double c = tourCost(p, t);
        if (c < cost - 1e-9) cost = c, tour = t, improved = true;
      }
    // Or-opt: move one stop elsewhere (either direction).
    for (size_t i = 0; i < tour.size(); ++i)
      for (size_t j = 0; j < tour.size(); ++j) {
        if (i == j) continue;
        for (bool flip : {false, true}) {
          std::vector<TourStop> t = tour;
          TourStop s = t[i];
          if (flip) s.reversed = !s.reversed;
          t.erase(t.begin() + i);
          t.insert(t.begin() + j, s);
          const double c = tourCost(p, t);
          if (c < cost - 1e-9) cost = c, tour = t, improved = true;
        }
      }
    if (!improved) break;
  }
  return tour;
}

// --- the plan ------------------------------------------------------------------------------

namespace {

// Driving distances on a coarse grid of the reachable region (memoised per source cell).
class CoarseDistance {
 public:
  CoarseDistance(const GridAnalysis& a, const std::vector<uint8_t>& reach, double cell)
      : a_(a), f_(std::max(1, static_cast<int>(std::lround(cell / a.resolution())))) {
    w_ = (a.width() + f_ - 1) / f_;
    h_ = (a.height() + f_ - 1) / f_;
    pass_.assign(static_cast<size_t>(w_) * h_, 0);
    for (int j = 0; j < a.height(); ++j)
      for (int i = 0; i < a.width(); ++i)
        if (reach[a.idx(i, j)]) pass_[static_cast<size_t>(j / f_) * w_ + i / f_] = 1;
  }
  double operator()(const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
    const int s = coarse(p), t = coarse(q);
    if (s < 0 || t < 0) return 3.0 * (q - p).norm();
    auto it = cache_.find(s);
    if (it == cache_.end()) it = cache_.emplace(s, dijkstra(s)).first;
    const float d = it->second[t];
    if (!std::isfinite(d)) return 3.0 * (q - p).norm();
    return std::max<double>(d, (q - p).norm());
  }

 private:
  int coarse(const Eigen::Vector2d& p) const {
    Cell c;
    if (!a_.cellOf(p, &c)) return -1;
    const int k = (c.y() / f_) * w_ + c.x() / f_;
    return pass_[k] ? k : -1;
  }
  std::vector<float> dijkstra(int s) const {
    std::vector<float> d(pass_.size(), std::numeric_limits<float>::infinity());
    using Item = std::pair<float, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
    d[s] = 0;
    q.emplace(0.f, s);
    const float step = static_cast<float>(f_ * a_.resolution());
    while (!q.empty()) {
      const auto [dc, k] = q.top();
      q.pop();
      if (dc > d[k]) continue;
      const int ci = k % w_, cj = k / w_;
      for (int n = 0; n < 8; ++n) {
        const int i = ci + kDx8[n], j = cj + kDy8[n];
        if (i < 0 || j < 0 || i >= w_ || j >= h_) continue;
        const int m = j * w_ + i;
        if (!pass_[m]) continue;
        const float nd = dc + step * ((n & 1) ? float(M_SQRT2) : 1.f);
        if (nd < d[m]) d[m] = nd, q.emplace(nd, m);
      }
    }
    return d;
  }
  const GridAnalysis& a_;
  int f_, w_ = 0, h_ = 0;
  std::vector<uint8_t> pass_;
  std::unordered_map<int, std::vector<float>> cache_;
};

std::string fmt(double v, int prec = 2) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(prec);
  s << v;
  return s.str();
}

void setParameters(ScanWaypoint& w, const ScanParameterEntry& e, const ScanParameterEntry& opt) {
  w.speed = e.speed;
  w.gimbal_rate = e.gimbal_rate;
  w.sweep_min = e.sweep_min;
  w.sweep_max = e.sweep_max;
  w.gimbal_hold = e.gimbal_hold;
  w.predicted_density = e.density;
  w.predicted_uniformity = e.uniformity;
  w.density_loss = opt.density > 0 ? std::max(0.0, 1.0 - e.density / opt.density) : 0.0;
  w.uniformity_loss = std::max(0.0, opt.uniformity - e.uniformity);
}

}  // namespace

ScanPlan planScan(const GridAnalysis& a, const Pose2& start, const ScanParameterTable& table, const ScanPlanConfig& c) {
  ScanPlan plan;
  plan.start = start;
  if (table.empty()) throw std::invalid_argument("planScan: the scan parameter table is empty");
  plan.optimum = table.optimum();
  if (!plan.optimum.feasible)
    plan.warnings.push_back("no setting meets the optimiser's constraints; planning with the best infeasible one");
  Regions r;
  if (!buildRegions(a, start, c, &r)) {
    plan.warnings.push_back("the footprint fits nowhere within 1 m of the start pose: nothing to plan");
    return plan;
  }
  plan.segments = extractWallSegments(a, start, c, &plan.ignored_length);
  const double dopt = plan.optimum.wall_distance;
  const double dmax = std::min(c.max_distance, std::max(dopt, table.entries().back().wall_distance));
  // Candidate distances by closeness to the optimum.
  std::vector<double> ds;
  for (double d = c.robot_radius; d <= dmax + 1e-9; d += c.distance_step) ds.push_back(d);
  ds.push_back(dopt);
  std::sort(ds.begin(), ds.end(), [dopt](double x, double y) { return std::abs(x - dopt) < std::abs(y - dopt); });
  auto reachable = [&](const Eigen::Vector2d& p) {
    Cell cc;
    return a.cellOf(p, &cc) && r.reach[a.idx(cc.x(), cc.y())];
  };
  double covered_total = 0;
  size_t kept = 0, passes = 0;
  for (size_t si = 0; si < plan.segments.size(); ++si) {
    const WallSegment& s = plan.segments[si];
    plan.wall_length += s.length;
    const Eigen::Vector2d u = (s.b - s.a) / s.length;
    const double yaw = std::atan2(u.y(), u.x());
    const int m = std::max(1, static_cast<int>(std::lround(s.length / c.waypoint_spacing)));
    const double spacing = s.length / m;
    // A pose at distance d from this wall is a pass waypoint when it is
    // reachable, sees the wall, and is not closer to a wall ahead or behind
    // (a corner) than to this one; an opposite wall closer than d (a narrow
    // corridor) is allowed: that is the fallback case.
    auto tryPose = [&](double along, double d, ScanWaypoint* w) {
      const Eigen::Vector2d base = s.a + along * u, p = base + d * s.normal;
      if (!reachable(p) || !lineOfSight(a, base + 0.5 * a.resolution() * s.normal, p)) return false;
      Cell pc;
      a.cellOf(p, &pc);
      if (a.clearance(pc) < d - 2 * a.resolution()) {
        const Cell nb = a.nearestBlocked(pc.x(), pc.y());
        Eigen::Vector2d v = a.center(nb) - p;
        if (v.norm() > 1e-9 && std::abs(v.normalized().dot(u)) > 0.7) return false;  // corner
      }
      w->pose = Pose2(p.x(), p.y(), yaw);
      w->segment = static_cast<int>(si);
      w->along = along;
      w->wall_distance = d;
      w->optimal_distance = dopt;
      setParameters(*w, table.at(d), plan.optimum);
      // A pass covers the wall within 45 deg of incidence either side.
      w->covers_from = std::max(0.0, along - 0.5 * spacing - d);
      w->covers_to = std::min(s.length, along + 0.5 * spacing + d);
      return true;
    };
    std::vector<std::pair<double, double>> cover;  // [s0, s1] along the wall
    auto coveredBy = [](std::vector<std::pair<double, double>> cv, double s0, double s1) {
      double reach_s = s0;
      std::sort(cv.begin(), cv.end());
      for (const auto& iv : cv)
        if (iv.first <= reach_s + 1e-9) reach_s = std::max(reach_s, iv.second);
      return reach_s >= s1 - 1e-9;
    };
    std::vector<int> sample_wp(m, -1);
    std::vector<ScanWaypoint> found(m);
    // Pass 1: the optimum; pass 2: the closest feasible distance where the
    // optimum's passes leave the wall uncovered.
    for (int k = 0; k < m; ++k) {
      if (tryPose((k + 0.5) * spacing, dopt, &found[k])) {
        sample_wp[k] = 1;
        found[k].note = "optimum";
        cover.push_back({found[k].covers_from, found[k].covers_to});
      }
    }
    const std::vector<std::pair<double, double>> cover_opt = cover;
    for (int k = 0; k < m; ++k) {
      if (sample_wp[k] > 0) continue;
      const double along = (k + 0.5) * spacing;
      // Only what the optimum's passes leave uncovered; every such sample gets
      // its waypoint, so a fallback pass is one continuous run.
      if (coveredBy(cover_opt, std::max(0.0, along - 0.5 * spacing), std::min(s.length, along + 0.5 * spacing)))
        continue;
      for (double d : ds) {
        if (!tryPose(along, d, &found[k])) continue;
        sample_wp[k] = 1;
        ScanWaypoint& w = found[k];
        w.note = "closest feasible distance " + fmt(d) + " m (optimum " + fmt(dopt) + " m): density " +
                 fmt(100 * w.density_loss, 0) + " % lower, uniformity " + fmt(w.uniformity_loss, 3) + " lower";
        cover.push_back({w.covers_from, w.covers_to});
        break;
      }
    }
    ScanRun run;
    run.segment = static_cast<int>(si);
    for (int k = 0; k < m; ++k) {
      if (sample_wp[k] < 0) {
        if (!run.waypoints.empty()) plan.runs.push_back(run);
        run.waypoints.clear();
        continue;
      }
      const bool at_opt = found[k].note == "optimum";
      kept += at_opt;
      ++passes;
      run.waypoints.push_back(static_cast<int>(plan.waypoints.size()));
      plan.waypoints.push_back(found[k]);
    }
    if (!run.waypoints.empty()) plan.runs.push_back(run);
    // Gaps no pass covers: a static scan point that sees the gap, or reported.
    std::sort(cover.begin(), cover.end());
    std::vector<std::pair<double, double>> gaps;
    double reach_s = 0;
    for (const auto& iv : cover) {
      if (iv.first > reach_s + 1e-9) gaps.push_back({reach_s, std::min(iv.first, s.length)});
      reach_s = std::max(reach_s, iv.second);
      if (reach_s >= s.length) break;
    }
    if (reach_s < s.length - 1e-9) gaps.push_back({reach_s, s.length});
    double covered_len = 0;
    {
      double lo = 0, got = 0;
      for (const auto& iv : cover) {
        const double a0 = std::max(lo, std::max(0.0, iv.first)), a1 = std::min(s.length, iv.second);
        if (a1 > a0) got += a1 - a0, lo = a1;
      }
      covered_len = got * plan.optimum.coverage;
    }
    for (const auto& g : gaps) {
      if (g.second - g.first < 1e-6) continue;
      const Eigen::Vector2d q = s.a + 0.5 * (g.first + g.second) * u + 0.01 * s.normal;
      double best = std::numeric_limits<double>::infinity();
      Eigen::Vector2d best_p;
      const int rr = static_cast<int>(std::ceil(c.static_range / a.resolution()));
      Cell qc;
      if (a.cellOf(q, &qc)) {
        for (int j = std::max(0, qc.y() - rr); j <= std::min(a.height() - 1, qc.y() + rr); j += 2)
          for (int i = std::max(0, qc.x() - rr); i <= std::min(a.width() - 1, qc.x() + rr); i += 2) {
            if (!r.reach[a.idx(i, j)]) continue;
            const Eigen::Vector2d p = a.center(Cell(i, j));
            const Eigen::Vector2d v = p - q;
            const double dist = v.norm();
            if (dist > c.static_range || dist < 1e-6) continue;
            const double cosi = v.dot(s.normal) / dist;
            if (cosi < 0.2) continue;
            const double score = dist / cosi;
            if (score < best && lineOfSight(a, q, p)) best = score, best_p = p;
          }
      }
      if (!std::isfinite(best)) {
        UnscannedStretch us;
        us.segment = static_cast<int>(si);
        us.from = s.a + g.first * u;
        us.to = s.a + g.second * u;
        us.length = g.second - g.first;
        us.reason = "no reachable pose sees it within " + fmt(c.static_range, 1) +
                    " m (a niche or a space behind a passage the robot does not fit)";
        plan.unscanned.push_back(us);
        continue;
      }
      const double dist = (best_p - q).norm(), cosi = (best_p - q).dot(s.normal) / dist;
      ScanWaypoint w;
      w.pose = Pose2(best_p.x(), best_p.y(), yaw);
      w.segment = static_cast<int>(si);
      w.along = 0.5 * (g.first + g.second);
      w.wall_distance = dist;
      w.optimal_distance = dopt;
      ScanParameterEntry e = table.at(dist);
      e.density *= cosi;  // oblique view
      setParameters(w, e, plan.optimum);
      w.speed = 0;
      w.static_point = true;
      const double sweep = e.gimbal_rate > 0 ? 2.0 * (e.sweep_max - e.sweep_min) / e.gimbal_rate : 0.0;
      w.dwell = c.static_dwell > 0 ? c.static_dwell : std::max(5.0, sweep);
      w.covers_from = g.first;
      w.covers_to = g.second;
      w.note = "static view of a " + fmt(g.second - g.first) + " m stretch no pass reaches, from " + fmt(dist) +
               " m at " + fmt(std::acos(std::clamp(cosi, -1.0, 1.0)) * 180 / M_PI, 0) + " deg incidence";
      ScanRun sr;
      sr.segment = static_cast<int>(si);
      sr.static_point = true;
      sr.waypoints.push_back(static_cast<int>(plan.waypoints.size()));
      plan.waypoints.push_back(w);
      plan.runs.push_back(sr);
      covered_len += (g.second - g.first) * e.coverage * std::min(1.0, cosi / 0.7);
    }
    covered_total += std::min(covered_len, s.length);
  }
  plan.predicted_coverage = plan.wall_length > 0 ? covered_total / plan.wall_length : 0;
  plan.optimum_kept = passes ? double(kept) / passes : 0;
  for (const auto& us : plan.unscanned)
    plan.warnings.push_back("unscannable " + fmt(us.length) + " m of wall from (" + fmt(us.from.x()) + ", " +
                            fmt(us.from.y()) + "): " + us.reason);
  if (plan.ignored_length > 0.5)
    plan.warnings.push_back(fmt(plan.ignored_length) + " m of boundary in pieces shorter than " +
                            fmt(c.min_segment) + " m (corners, clutter) not planned as walls");
  // The tour.
  TourProblem tp;
  CoarseDistance dist(a, r.reach, c.tour_cell);
  tp.distance = [&dist](const Eigen::Vector2d& p, const Eigen::Vector2d& q) { return dist(p, q); };
  tp.start = Eigen::Vector2d(start.x, start.y);
  tp.start_yaw = start.yaw;
  tp.reversal_cost = c.reversal_cost;
  tp.turn_diameter = c.turn_diameter;
  for (const ScanRun& run : plan.runs) {
    const ScanWaypoint &f = plan.waypoints[run.waypoints.front()], &l = plan.waypoints[run.waypoints.back()];
    tp.first.emplace_back(f.pose.x, f.pose.y);
    tp.last.emplace_back(l.pose.x, l.pose.y);
    tp.first_yaw.push_back(run.static_point ? NAN : f.pose.yaw);
    tp.last_yaw.push_back(run.static_point ? NAN : l.pose.yaw);
    double len = 0;
    for (size_t k = 1; k < run.waypoints.size(); ++k) {
      const Pose2 &p = plan.waypoints[run.waypoints[k - 1]].pose, &q = plan.waypoints[run.waypoints[k]].pose;
      len += std::hypot(q.x - p.x, q.y - p.y);
    }
    tp.internal_length.push_back(len);
  }
  if (!plan.runs.empty()) {
    plan.tour = solveTour(tp, c.improve_iterations);
    plan.tour_length = tourCost(tp, plan.tour, &plan.reversals) - plan.reversals * c.reversal_cost;
  }
  return plan;
}

std::vector<ScanWaypoint> ScanPlan::orderedWaypoints() const {
  std::vector<ScanWaypoint> out;
  for (const TourStop& s : tour) {
    const ScanRun& run = runs[s.run];
    std::vector<int> idx = run.waypoints;
    if (s.reversed) std::reverse(idx.begin(), idx.end());
    for (int k : idx) {
      ScanWaypoint w = waypoints[k];
      if (s.reversed && !w.static_point) w.pose.yaw = wrapAngle(w.pose.yaw + M_PI);
      out.push_back(w);
    }
  }
  return out;
}

std::string ScanPlan::summary() const {
  std::ostringstream s;
  int statics = 0;
  for (const auto& w : waypoints) statics += w.static_point;
  s << segments.size() << " wall segments (" << fmt(wall_length, 1) << " m), " << waypoints.size() << " waypoints ("
    << statics << " static) in " << runs.size() << " runs, tour " << fmt(tour_length, 1) << " m with " << reversals
    << " reversals, optimum " << fmt(optimum.wall_distance) << " m at " << fmt(optimum.speed) << " m/s kept at "
    << fmt(100 * optimum_kept, 0) << " % of the passes, predicted coverage " << fmt(100 * predicted_coverage, 1)
    << " %";
  if (!unscanned.empty()) s << ", " << unscanned.size() << " unscannable stretch(es)";
  return s.str();
}

std::string ScanPlan::toYaml() const {
  std::ostringstream s;
  s.precision(6);
  s << "# Scan plan (robobim mission step 2). Angles in radians, map frame.\n";
  s << "summary: \"" << summary() << "\"\n";
  s << "start: [" << start.x << ", " << start.y << ", " << start.yaw << "]\n";
  s << "optimum: {wall_distance: " << optimum.wall_distance << ", speed: " << optimum.speed
    << ", gimbal_rate: " << optimum.gimbal_rate << ", density: " << optimum.density
    << ", uniformity: " << optimum.uniformity << "}\n";
  s << "wall_length: " << wall_length << "\ntour_length: " << tour_length << "\nreversals: " << reversals
    << "\npredicted_coverage: " << predicted_coverage << "\noptimum_kept: " << optimum_kept
    << "\nignored_length: " << ignored_length << "\n";
  s << "segments:\n";
  for (const auto& g : segments)
    s << "  - {a: [" << g.a.x() << ", " << g.a.y() << "], b: [" << g.b.x() << ", " << g.b.y() << "], normal: ["
      << g.normal.x() << ", " << g.normal.y() << "], length: " << g.length << ", contour: " << g.contour
      << ", island: " << (g.island ? "true" : "false") << "}\n";
  s << "waypoints:  # in tour order\n";
  for (const auto& w : orderedWaypoints())
    s << "  - {pose: [" << w.pose.x << ", " << w.pose.y << ", " << w.pose.yaw << "], segment: " << w.segment
      << ", wall_distance: " << w.wall_distance << ", speed: " << w.speed << ", gimbal_rate: " << w.gimbal_rate
      << ", sweep: [" << w.sweep_min << ", " << w.sweep_max << "], gimbal_hold: " << w.gimbal_hold
      << ", density: " << w.predicted_density << ", uniformity: " << w.predicted_uniformity
      << ", static: " << (w.static_point ? "true" : "false") << ", dwell: " << w.dwell << ", note: \"" << w.note
      << "\"}\n";
  s << "unscanned:\n";
  for (const auto& u : unscanned)
    s << "  - {from: [" << u.from.x() << ", " << u.from.y() << "], to: [" << u.to.x() << ", " << u.to.y()
      << "], length: " << u.length << ", reason: \"" << u.reason << "\"}\n";
  s << "warnings:\n";
  for (const auto& w : warnings) s << "  - \"" << w << "\"\n";
  return s.str();
}

double planTourLegs(ScanPlan* plan, GoalPlanner& planner) {
  double total = 0;
  Pose2 cur = plan->start;
  std::vector<TourStop> tour = plan->tour;
  for (const TourStop& s : tour) {
    ScanRun& run = plan->runs[s.run];
    std::vector<int> idx = run.waypoints;
    if (s.reversed) std::reverse(idx.begin(), idx.end());
    std::vector<int> keep;
    for (int k : idx) {
      Pose2 goal = plan->waypoints[k].pose;
      if (s.reversed && !plan->waypoints[k].static_point) goal.yaw = wrapAngle(goal.yaw + M_PI);
      const PlanAttempt r = planner.plan(cur, goal);
      if (!r.ok) {
        plan->warnings.push_back("waypoint at (" + fmt(goal.x) + ", " + fmt(goal.y) + ") dropped: " + r.status +
                                 (r.message.empty() ? "" : ": " + r.message));
        continue;
      }
      total += r.length;
      cur = goal;
      keep.push_back(k);
    }
    if (s.reversed) std::reverse(keep.begin(), keep.end());
    run.waypoints = keep;
  }
  // Runs left empty leave the tour.
  std::vector<TourStop> t;
  for (const TourStop& s : plan->tour)
    if (!plan->runs[s.run].waypoints.empty()) t.push_back(s);
  plan->tour = t;
  return total;
}

}  // namespace mission
}  // namespace robobim
