#include "robobim/planning/lattice.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>

namespace robobim {
namespace planning {

namespace {

constexpr int kGridVectors[StateLattice::kHeadings][2] = {
    {1, 0},  {2, 1},   {1, 1},   {1, 2},   {0, 1},  {-1, 2}, {-1, 1}, {-2, 1},
    {-1, 0}, {-2, -1}, {-1, -1}, {-1, -2}, {0, -1}, {1, -2}, {1, -1}, {2, -1}};
constexpr double kHalfDiagonal = 0.70710678118654752;
// 8-connected grid distances exceed Euclidean ones by at most this factor.
constexpr double kOctileOverEuclid = 1.0823922002923938;

double totalTurning(const SteeringPath& p) {
  double t = 0;
  for (const auto& s : p.segments)
    if (s.type != SegmentType::Straight) t += std::abs(s.length) / p.radius;
  return t;
}

}  // namespace

double StateLattice::headingAngle(int h) {
  static const auto table = [] {
    std::array<double, kHeadings> t{};
    for (int k = 0; k < kHeadings; ++k) t[k] = std::atan2(kGridVectors[k][1], kGridVectors[k][0]);
    return t;
  }();
  return table[((h % kHeadings) + kHeadings) % kHeadings];
}

int StateLattice::nearestHeading(double yaw) {
  int best = 0;
  double best_d = 1e9;
  for (int h = 0; h < kHeadings; ++h) {
    const double d = std::abs(wrapAngle(yaw - headingAngle(h)));
    if (d < best_d) {
      best_d = d;
      best = h;
    }
  }
  return best;
}

StateLattice::StateLattice(const LatticeOptions& options) : options_(options) {
  if (!(options_.resolution > 0)) throw std::invalid_argument("lattice resolution must be > 0");
  if (!(options_.turning_radius > 0)) throw std::invalid_argument("turning radius must be > 0");
  generate();
}

size_t StateLattice::size() const {
  size_t n = 0;
  for (const auto& v : by_heading_) n += v.size();
  return n;
}

void StateLattice::generate() {
  const double res = options_.resolution, R = options_.turning_radius;
  SteeringFunction steer(R, false);
  std::vector<MotionPrimitive> forward;
  for (int h = 0; h < kHeadings; ++h) {
    const double th = headingAngle(h);
    const Pose2 origin(0, 0, th);
    const double unit = std::hypot(kGridVectors[h][0], kGridVectors[h][1]) * res;
    // Straight primitives: multiples of the heading's grid vector.
    std::vector<int> multiples = {std::max(1, int(std::lround(options_.straight_short / unit))),
                                  std::max(1, int(std::lround(options_.straight_long / unit)))};
    multiples.erase(std::unique(multiples.begin(), multiples.end()), multiples.end());
    for (int k : multiples) {
      MotionPrimitive p;
      p.start_heading = p.end_heading = h;
      p.dx = k * kGridVectors[h][0];
      p.dy = k * kGridVectors[h][1];
      p.curve.start = origin;
      p.curve.radius = R;
      p.curve.segments.push_back({SegmentType::Straight, k * unit});
      forward.push_back(p);
    }
    // Turns by one and two heading steps: the shortest Dubins curve (arcs of
    // radius R, no extra loop) from the origin to a cell near the end of the
    // pure arc, so the primitive ends exactly on a lattice state.
    for (int dh : {-2, -1, 1, 2}) {
      const int h2 = (h + dh + kHeadings) % kHeadings;
      const double th2 = headingAngle(h2);
      const double delta = wrapAngle(th2 - th);
      const Eigen::Vector2d arc_end =
          delta > 0 ? Eigen::Vector2d(R * (std::sin(th + delta) - std::sin(th)),
                                      R * (std::cos(th) - std::cos(th + delta)))
                    : Eigen::Vector2d(R * (std::sin(th) - std::sin(th + delta)),
                                      R * (std::cos(th + delta) - std::cos(th)));
      const int window = static_cast<int>(std::ceil(0.6 / res));
      const int ci = static_cast<int>(std::lround(arc_end.x() / res));
      const int cj = static_cast<int>(std::lround(arc_end.y() / res));
      double best_len = std::numeric_limits<double>::infinity();
      MotionPrimitive best;
      for (int dj = -window; dj <= window; ++dj) {
        for (int di = -window; di <= window; ++di) {
          const int ex = ci + di, ey = cj + dj;
          // CSC curves with one turning direction end at the arc's end plus
          // a straight displacement at a heading between th and th2.
          const Eigen::Vector2d v(ex * res - arc_end.x(), ey * res - arc_end.y());
          const double mid = th + 0.5 * delta;
          const double along = v.x() * std::cos(mid) + v.y() * std::sin(mid);
          const double across = -v.x() * std::sin(mid) + v.y() * std::cos(mid);
          if (along < -2 * res || std::abs(across) > along * std::tan(0.5 * std::abs(delta)) + 2 * res)
            continue;
          const SteeringPath c = steer.connectForward(origin, Pose2(ex * res, ey * res, th2));
          if (c.empty() || std::abs(totalTurning(c) - std::abs(delta)) > 1e-6) continue;
          const double len = c.length();
          if (len < best_len - 1e-9) {
            best_len = len;
            best.start_heading = h;
            best.end_heading = h2;
            best.dx = ex;
            best.dy = ey;
            best.curve = c;
          }
        }
      }
      if (std::isfinite(best_len)) forward.push_back(best);
    }
  }
  by_heading_.assign(kHeadings, {});
  for (auto& p : forward) {
    p.reverse = false;
    p.length = p.curve.length();
    p.max_curvature = totalTurning(p.curve) > 0 ? 1.0 / R : 0.0;
    by_heading_[p.start_heading].push_back(p);
    if (options_.allow_reverse) {
      // Reversing retraces a forward primitive in reverse time: it starts at
      // that primitive's end heading and ends at its start heading.
      MotionPrimitive r = p;
      r.reverse = true;
      r.start_heading = p.end_heading;
      r.end_heading = p.start_heading;
      r.dx = -p.dx;
      r.dy = -p.dy;
      r.curve = p.curve.reversed();
      r.curve.start = Pose2(0, 0, headingAngle(r.start_heading));
      by_heading_[r.start_heading].push_back(r);
    }
  }
}

void StateLattice::bindFootprint(const CollisionChecker& checker) {
  const double res = options_.resolution;
  if (std::abs(checker.grid().resolution - res) > 1e-9)
    throw std::invalid_argument("lattice resolution does not match the map resolution");
  const double kmax = 1.0 / options_.turning_radius;
  const double gain = 1.0 + checker.footprint().maxRadius() * kmax;
  const double reach = checker.inflatedFootprint().maxRadius() + 2 * res;
  std::vector<CellRun> runs;
  std::vector<uint8_t> bitmap;
  for (auto& prims : by_heading_) {
    for (auto& p : prims) {
      // Swept cells: the inflated footprint at the certified step (see
      // CollisionChecker::isCurveFree), marked in a bitmap around the motion.
      Path samples;
      p.curve.sample(checker.exactStep(kmax), samples);
      const int half = static_cast<int>(std::ceil((p.length + reach) / res)) + 1;
      const int side = 2 * half + 1;
      bitmap.assign(static_cast<size_t>(side) * side, 0);
      for (const auto& s : samples) {
        runs.clear();
        checker.footprintRuns(Pose2(0.5 * res + s.pose.x, 0.5 * res + s.pose.y, s.pose.yaw), true,
                              runs);
        for (const auto& r : runs)
          std::fill_n(bitmap.begin() + static_cast<size_t>(r.j + half) * side + (r.i0 + half),
                      r.i1 - r.i0 + 1, uint8_t(1));
      }
      // One run per row: from the first to the last marked cell (the swept
      // area is not convex, so this may add a few cells between two lobes;
      // it stays conservative).
      p.swept_runs.clear();
      p.swept_cell_count = 0;
      for (int j = 0; j < side; ++j) {
        const uint8_t* row = bitmap.data() + static_cast<size_t>(j) * side;
        int first = -1, last = -1;
        for (int i = 0; i < side; ++i)
          if (row[i]) {
            if (first < 0) first = i;
            last = i;
          }
        if (first < 0) continue;
        for (int i = first; i <= last; ++i) {
          if (!row[i]) continue;
          int e = i;
          while (e + 1 <= last && row[e + 1]) ++e;
          p.swept_runs.push_back({j - half, i - half, e - half});
          p.swept_cell_count += e - i + 1;
          i = e;
        }
      }
      // Check circles: the inflated footprint's cover at poses every <= 0.1 m,
      // grown by the movement to the middle between two poses.
      p.check_circles.clear();
      Path coarse;
      p.curve.sample(0.05, coarse);
      double spacing = 0;
      for (size_t k = 1; k < coarse.size(); ++k) spacing = std::max(spacing, coarse[k].s - coarse[k - 1].s);
      for (const auto& s : coarse) {
        const double c = std::cos(s.pose.yaw), sn = std::sin(s.pose.yaw);
        for (const auto& circle : checker.inflatedFootprint().coverCircles()) {
          Circle out;
          out.center = Eigen::Vector2d(0.5 * res + s.pose.x + c * circle.center.x() - sn * circle.center.y(),
                                       0.5 * res + s.pose.y + sn * circle.center.x() + c * circle.center.y());
          out.radius = circle.radius + 0.5 * spacing * gain;
          p.check_circles.push_back(out);
        }
      }
    }
  }
  bound_ = true;
}

// ------------------------------------------------------------ LatticePlanner

LatticePlanner::LatticePlanner(std::shared_ptr<const CollisionChecker> checker,
                               std::shared_ptr<const StateLattice> lattice,
                               const LatticeSearchOptions& options)
    : checker_(std::move(checker)), lattice_(std::move(lattice)), options_(options) {
  if (!lattice_->footprintBound())
    throw std::invalid_argument("LatticePlanner: bind the lattice to the footprint first");
}

bool LatticePlanner::primitiveFree(const MotionPrimitive& p, int i, int j) const {
  const double res = checker_->grid().resolution;
  const DistanceField& f = checker_->field();
  bool clear = true;
  for (const auto& c : p.check_circles) {
    const double cx = i * res + c.center.x(), cy = j * res + c.center.y();
    const int ci = static_cast<int>(std::floor(cx / res)), cj = static_cast<int>(std::floor(cy / res));
    const double ddx = cx - (ci + 0.5) * res, ddy = cy - (cj + 0.5) * res;
    const double lb = f.distance(ci, cj) - std::sqrt(ddx * ddx + ddy * ddy) -
                      kHalfDiagonal * res;
    if (lb < c.radius) {
      clear = false;
      break;
    }
  }
  if (clear) return true;
  for (const auto& r : p.swept_runs)
    if (!checker_->isRowFree(j + r.j, i + r.i0, i + r.i1)) return false;
  return true;
}

namespace {

struct Corridor {
  int i0 = 0, j0 = 0, w = 0, h = 0;
  std::vector<uint8_t> mask;
  std::vector<float> cost_to_goal;  // 2D heuristic [m]
  bool inside(int i, int j) const {
    return i >= i0 && j >= j0 && i < i0 + w && j < j0 + h &&
           mask[static_cast<size_t>(j - j0) * w + (i - i0)];
  }
  float heuristic(int i, int j) const {
    if (i < i0 || j < j0 || i >= i0 + w || j >= j0 + h) return std::numeric_limits<float>::infinity();
    return cost_to_goal[static_cast<size_t>(j - j0) * w + (i - i0)];
  }
};

// Open-addressing map from state key to node index (linear probing; keys
// are never erased during a search).
class StateIndex {
 public:
  StateIndex() { rehash(1 << 16); }
  int32_t* find(uint64_t key) {
    for (size_t k = slot(key);; k = (k + 1) & mask_) {
      if (vals_[k] < 0) return nullptr;
      if (keys_[k] == key) return &vals_[k];
    }
  }
  void insert(uint64_t key, int32_t value) {
    if (2 * (size_ + 1) > keys_.size()) rehash(keys_.size() * 2);
    place(key, value);
  }

 private:
  size_t slot(uint64_t key) const {
    key ^= key >> 33;
    key *= 0xff51afd7ed558ccdULL;
    key ^= key >> 33;
    return static_cast<size_t>(key) & mask_;
  }
  void place(uint64_t key, int32_t value) {
    size_t k = slot(key);
    while (vals_[k] >= 0) k = (k + 1) & mask_;
    keys_[k] = key;
    vals_[k] = value;
    ++size_;
  }
  void rehash(size_t capacity) {
    std::vector<uint64_t> keys;
    std::vector<int32_t> vals;
    keys.swap(keys_);
    vals.swap(vals_);
    keys_.assign(capacity, 0);
    vals_.assign(capacity, -1);
    mask_ = capacity - 1;
    size_ = 0;
    for (size_t k = 0; k < keys.size(); ++k)
      if (vals[k] >= 0) place(keys[k], vals[k]);
  }
  std::vector<uint64_t> keys_;
  std::vector<int32_t> vals_;
  size_t mask_ = 0, size_ = 0;
};

struct Node {
  int i, j;
  uint8_t heading;
  uint8_t dir;       // 0 start, 1 forward, 2 reverse (direction of the last motion)
  int32_t parent;
  int32_t prim;      // index into primitives(parent heading), -1 for seeds
  double g;
  bool closed;
  float h = 0;           // weighted heuristic (cached)
  bool h_exact = false;  // includes the Reeds-Shepp/Dubins distance
};

double edgeCost(const SteeringPath& c, int entry_dir, const LatticeSearchOptions& o) {
  double cost = 0;
  int dir = entry_dir;
  for (const auto& s : c.segments) {
    if (std::abs(s.length) < 1e-9) continue;
    const int d = s.length > 0 ? 1 : 2;
    if (dir != 0 && d != dir) cost += o.cusp_penalty;
    dir = d;
    cost += std::abs(s.length) * (d == 2 ? o.reverse_penalty : 1.0);
  }
  return cost;
}

}  // namespace

LatticeResult LatticePlanner::plan(const Pose2& start, const Pose2& goal,
                                   const std::vector<Pose2>& guide,
                                   std::chrono::steady_clock::time_point deadline,
                                   bool record_expansions) const {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  LatticeResult result;
  auto finish = [&](const std::string& why) {
    result.failure = why;
    result.seconds = std::chrono::duration<double>(clock::now() - t0).count();
    return result;
  };
  const CollisionChecker& cc = *checker_;
  const OccupancyGrid2D& grid = cc.grid();
  const double res = grid.resolution;
  const LatticeOptions& lo = lattice_->options();
  const bool reverse_ok = lo.allow_reverse && options_.allow_reverse;
  const SteeringFunction steer(lo.turning_radius, reverse_ok);
  const double kmax = 1.0 / lo.turning_radius;

  const Pose2 goal_g = cc.toGrid(goal);
  const Pose2 start_g = cc.toGrid(start);
  const int gi = static_cast<int>(std::floor(goal_g.x / res));
  const int gj = static_cast<int>(std::floor(goal_g.y / res));

  // Corridor: cells within corridor_radius of the guide path (and of the
  // start and goal), stamped disk by disk.
  Corridor cor;
  {
    std::vector<Eigen::Vector2d> pts;
    auto add = [&](const Pose2& p) {
      const Pose2 g = cc.toGrid(p);
      pts.emplace_back(g.x, g.y);
    };
    add(start);
    for (size_t k = 0; k < guide.size(); ++k) {
      if (k > 0) {
        const Pose2 a = cc.toGrid(guide[k - 1]), b = cc.toGrid(guide[k]);
        const double d = std::hypot(b.x - a.x, b.y - a.y);
        const int n = static_cast<int>(std::ceil(d / (0.25 * options_.corridor_radius)));
        for (int s = 1; s < n; ++s)
          pts.emplace_back(a.x + (b.x - a.x) * s / n, a.y + (b.y - a.y) * s / n);
      }
      add(guide[k]);
    }
    add(goal);
    const double r = options_.corridor_radius;
    double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
    for (const auto& p : pts) {
      xmin = std::min(xmin, p.x());
      ymin = std::min(ymin, p.y());
      xmax = std::max(xmax, p.x());
      ymax = std::max(ymax, p.y());
    }
    cor.i0 = std::max(0, static_cast<int>(std::floor((xmin - r) / res)));
    cor.j0 = std::max(0, static_cast<int>(std::floor((ymin - r) / res)));
    const int i1 = std::min(grid.width - 1, static_cast<int>(std::floor((xmax + r) / res)));
    const int j1 = std::min(grid.height - 1, static_cast<int>(std::floor((ymax + r) / res)));
    if (i1 < cor.i0 || j1 < cor.j0) return finish("corridor outside the map");
    cor.w = i1 - cor.i0 + 1;
    cor.h = j1 - cor.j0 + 1;
    cor.mask.assign(static_cast<size_t>(cor.w) * cor.h, 0);
    const int rc = static_cast<int>(std::ceil(r / res));
    for (const auto& p : pts) {
      const int pi = static_cast<int>(std::floor(p.x() / res));
      const int pj = static_cast<int>(std::floor(p.y() / res));
      for (int dj = -rc; dj <= rc; ++dj)
        for (int di = -rc; di <= rc; ++di) {
          if ((di * di + dj * dj) * res * res > r * r) continue;
          const int i = pi + di - cor.i0, j = pj + dj - cor.j0;
          if (i >= 0 && j >= 0 && i < cor.w && j < cor.h) cor.mask[static_cast<size_t>(j) * cor.w + i] = 1;
        }
    }
  }

  // 2D heuristic: Dijkstra from the goal cell over corridor cells that can
  // hold base_link (the disk between base_link and the footprint's edge
  // must be free), scaled to stay below Euclidean path lengths.
  {
    double r_base = std::numeric_limits<double>::infinity();
    const auto& poly = cc.inflatedFootprint().polygon();
    for (size_t k = 0; k < poly.size(); ++k) {
      const Eigen::Vector2d a = poly[k], b = poly[(k + 1) % poly.size()];
      const Eigen::Vector2d e = (b - a).normalized();
      r_base = std::min(r_base, Eigen::Vector2d(e.y(), -e.x()).dot(a));  // origin inside: > 0
    }
    const float min_edt = static_cast<float>(std::max(0.0, r_base) - kHalfDiagonal * res);
    cor.cost_to_goal.assign(cor.mask.size(), std::numeric_limits<float>::infinity());
    if (!cor.inside(gi, gj)) return finish("goal outside the corridor");
    using QE = std::pair<float, int32_t>;
    std::priority_queue<QE, std::vector<QE>, std::greater<QE>> q;
    const size_t g0 = static_cast<size_t>(gj - cor.j0) * cor.w + (gi - cor.i0);
    cor.cost_to_goal[g0] = 0;
    q.push({0.f, static_cast<int32_t>(g0)});
    const float diag = static_cast<float>(res * std::sqrt(2.0) / kOctileOverEuclid);
    const float straight = static_cast<float>(res / kOctileOverEuclid);
    while (!q.empty()) {
      const auto [d, idx] = q.top();
      q.pop();
      if (d > cor.cost_to_goal[idx]) continue;
      const int i = idx % cor.w, j = idx / cor.w;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          if (!di && !dj) continue;
          const int ni = i + di, nj = j + dj;
          if (ni < 0 || nj < 0 || ni >= cor.w || nj >= cor.h) continue;
          const size_t n = static_cast<size_t>(nj) * cor.w + ni;
          if (!cor.mask[n]) continue;
          if (cc.field().distance(ni + cor.i0, nj + cor.j0) < min_edt) continue;
          const float nd = d + ((di && dj) ? diag : straight);
          if (nd < cor.cost_to_goal[n]) {
            cor.cost_to_goal[n] = nd;
            q.push({nd, static_cast<int32_t>(n)});
          }
        }
    }
  }

  // A* over (cell, heading, last direction).
  std::vector<Node> nodes;
  nodes.reserve(1 << 16);
  StateIndex index;
  auto key = [&](int i, int j, int h, int d) {
    return ((static_cast<uint64_t>(j) * grid.width + i) * StateLattice::kHeadings + h) * 3 + d;
  };
  using QE = std::pair<double, int32_t>;
  std::priority_queue<QE, std::vector<QE>, std::greater<QE>> open;
  const double w = std::max(1.0, options_.heuristic_weight);
  // Cheap part: max of the 2D cost-to-go, the Euclidean distance and the
  // arc needed to turn to the goal heading. The steering distance (exact
  // without obstacles, but ~10 us) is added lazily when a node near the goal
  // is popped.
  auto heuristic = [&](int i, int j, int h) {
    double hv = cor.heuristic(i, j);
    const double x = (i + 0.5) * res, y = (j + 0.5) * res;
    hv = std::max(hv, std::hypot(goal_g.x - x, goal_g.y - y));
    hv = std::max(hv, lo.turning_radius *
                          std::abs(wrapAngle(goal_g.yaw - StateLattice::headingAngle(h))));
    return w * hv;
  };
  auto steeringHeuristic = [&](const Node& n) {
    const double x = (n.i + 0.5) * res, y = (n.j + 0.5) * res;
    if (std::hypot(goal_g.x - x, goal_g.y - y) >= options_.steering_heuristic_radius) return double(n.h);
    return std::max(double(n.h),
                    w * steer.distance(Pose2(x, y, StateLattice::headingAngle(n.heading)), goal_g));
  };

  // Start bridges: exact one-direction curves (Dubins forward or backward,
  // no loop) from the continuous start to lattice states 0.2-1.2 m ahead
  // and behind with nearby headings. They are the start node's successors.
  std::vector<SteeringPath> bridges;
  {
    const int sh = StateLattice::nearestHeading(start_g.yaw);
    const Pose2 start_m = start;
    std::vector<uint64_t> seen;
    for (int dir : {1, -1}) {
      if (dir < 0 && !reverse_ok) continue;
      for (double d : {0.2, 0.35, 0.5, 0.7, 0.9, 1.2}) {
        for (int dh : {0, -1, 1}) {
          const int h = (sh + dh + StateLattice::kHeadings) % StateLattice::kHeadings;
          const double th = StateLattice::headingAngle(h);
          // Roughly where a smooth curve to heading th ends after distance d.
          const double mid = start_g.yaw + 0.5 * wrapAngle(th - start_g.yaw);
          const double ex = start_g.x + dir * d * std::cos(mid);
          const double ey = start_g.y + dir * d * std::sin(mid);
          const int ci = static_cast<int>(std::floor(ex / res));
          const int cj = static_cast<int>(std::floor(ey / res));
          for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di) {
              const int i = ci + di, j = cj + dj;
              const uint64_t k = key(i, j, h, dir > 0 ? 1 : 2);
              if (std::find(seen.begin(), seen.end(), k) != seen.end()) continue;
              seen.push_back(k);
              const Pose2 target = cc.toMap(Pose2((i + 0.5) * res, (j + 0.5) * res, th));
              SteeringPath c = dir > 0 ? steer.connectForward(start_m, target)
                                       : steer.connectBackward(start_m, target);
              double turning = 0;
              for (const auto& sg : c.segments)
                if (sg.type != SegmentType::Straight) turning += std::abs(sg.length) / c.radius;
              if (turning > std::abs(wrapAngle(th - start_g.yaw)) + 0.35) continue;
              if (!cc.isFree(target)) continue;
              const double hv = heuristic(i, j, h);
              if (!std::isfinite(hv)) continue;
              if (!cc.isCurveFree([&c](double s) { return c.at(s); }, c.length(), kmax)) continue;
              const double g0 = c.length() * (dir < 0 ? options_.reverse_penalty : 1.0);
              int32_t* found = index.find(k);
              if (found) {
                Node& n = nodes[*found];
                if (n.g <= g0) continue;
                n.g = g0;
                n.prim = -2 - static_cast<int32_t>(bridges.size());
              } else {
                index.insert(k, static_cast<int32_t>(nodes.size()));
                nodes.push_back({i, j, static_cast<uint8_t>(h), static_cast<uint8_t>(dir > 0 ? 1 : 2),
                                 -1, -2 - static_cast<int32_t>(bridges.size()), g0, false,
                                 static_cast<float>(hv), false});
              }
              bridges.push_back(c);
              open.push({g0 + hv, *index.find(k)});
            }
        }
      }
    }
  }
  // Fallback in tight spots: free lattice states right around the start,
  // joined to the exact start afterwards.
  if (open.empty()) {
    const int si = static_cast<int>(std::floor(start_g.x / res));
    const int sj = static_cast<int>(std::floor(start_g.y / res));
    const int sh = StateLattice::nearestHeading(start_g.yaw);
    for (int dh : {0, -1, 1})
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int i = si + di, j = sj + dj, h = (sh + dh + StateLattice::kHeadings) % StateLattice::kHeadings;
          const Pose2 pg((i + 0.5) * res, (j + 0.5) * res, StateLattice::headingAngle(h));
          if (!cc.isFree(cc.toMap(pg))) continue;
          const double g0 = std::hypot(pg.x - start_g.x, pg.y - start_g.y) +
                            0.5 * lo.turning_radius * std::abs(wrapAngle(pg.yaw - start_g.yaw));
          const double hv = heuristic(i, j, h);
          if (!std::isfinite(hv)) continue;
          const uint64_t k = key(i, j, h, 0);
          if (index.find(k)) continue;
          index.insert(k, static_cast<int32_t>(nodes.size()));
          nodes.push_back({i, j, static_cast<uint8_t>(h), 0, -1, -1, g0, false,
                           static_cast<float>(hv), false});
          open.push({g0 + hv, static_cast<int32_t>(nodes.size() - 1)});
        }
  }
  if (open.empty()) return finish("no free lattice state near the start");

  double best_cost = std::numeric_limits<double>::infinity();
  int32_t best_node = -1;
  SteeringPath best_shot;
  size_t expansions = 0;
  // A direct curve from the start may already do (short queries).
  {
    SteeringPath shot = steer.connect(start, goal);
    const double e = std::hypot(goal.x - start.x, goal.y - start.y);
    if (shot.cusps() <= (e < 1.0 ? 1 : 0) &&
        cc.isCurveFree([&shot](double s) { return shot.at(s); }, shot.length(), kmax)) {
      best_cost = edgeCost(shot, 0, options_);
      best_node = -2;
      best_shot = shot;
    }
  }
  while (!open.empty()) {
    const auto [f, id] = open.top();
    open.pop();
    if (nodes[id].closed) continue;
    if (best_node != -1 && best_cost <= (1.0 + options_.accept_tolerance) * f) break;
    if (!nodes[id].h_exact) {
      nodes[id].h_exact = true;
      const double hv = steeringHeuristic(nodes[id]);
      if (nodes[id].g + hv > f + 1e-9) {
        nodes[id].h = static_cast<float>(hv);
        open.push({nodes[id].g + hv, id});
        continue;
      }
    }
    if (expansions >= options_.max_expansions) break;
    if ((expansions & 63) == 0 && clock::now() > deadline) break;
    nodes[id].closed = true;
    ++expansions;
    const Node n = nodes[id];
    const Pose2 pose_g((n.i + 0.5) * res, (n.j + 0.5) * res, StateLattice::headingAngle(n.heading));
    if (record_expansions) result.expanded.push_back(cc.toMap(pose_g));

    // Analytic expansion: a steering curve straight to the exact goal.
    const double e = std::hypot(goal_g.x - pose_g.x, goal_g.y - pose_g.y);
    if (e < options_.analytic_radius &&
        (e < 1.5 || expansions % std::max(1, options_.analytic_every) == 0)) {
      SteeringPath shot = steer.connect(cc.toMap(pose_g), goal);
      const double c = n.g + edgeCost(shot, n.dir, options_);
      // Shots with cusps only for the last metre: elsewhere the lattice
      // places maneuvers better than a Reeds-Shepp word does.
      if (shot.cusps() <= (e < 1.0 ? 1 : 0) && c < best_cost &&
          cc.isCurveFree([&shot](double s) { return shot.at(s); }, shot.length(), kmax)) {
        best_cost = c;
        best_node = id;
        best_shot = shot;
      }
    }

    const auto& prims = lattice_->primitives(n.heading);
    for (size_t pi = 0; pi < prims.size(); ++pi) {
      const MotionPrimitive& p = prims[pi];
      if (p.reverse && !reverse_ok) continue;
      const int ni = n.i + p.dx, nj = n.j + p.dy;
      if (!cor.inside(ni, nj)) continue;
      const int d = p.reverse ? 2 : 1;
      double c = p.length * (p.reverse ? options_.reverse_penalty : 1.0);
      if (p.start_heading != p.end_heading) c *= options_.turn_penalty;
      if (n.dir != 0 && n.dir != d) c += options_.cusp_penalty;
      const double g = n.g + c;
      const uint64_t k = key(ni, nj, p.end_heading, d);
      int32_t* found = index.find(k);
      if (found && (nodes[*found].closed || nodes[*found].g <= g)) continue;
      if (!primitiveFree(p, n.i, n.j)) continue;
      const double hv = found ? nodes[*found].h : heuristic(ni, nj, p.end_heading);
      if (!std::isfinite(hv)) continue;
      int32_t nid;
      if (!found) {
        nid = static_cast<int32_t>(nodes.size());
        index.insert(k, nid);
        nodes.push_back({ni, nj, static_cast<uint8_t>(p.end_heading), static_cast<uint8_t>(d), id,
                         static_cast<int32_t>(pi), g, false, static_cast<float>(hv), false});
      } else {
        nid = *found;
        nodes[nid].g = g;
        nodes[nid].parent = id;
        nodes[nid].prim = static_cast<int32_t>(pi);
      }
      ++result.generated;
      open.push({g + nodes[nid].h, nid});
    }
  }
  result.expansions = expansions;
  if (best_node == -2) {
    result.found = true;
    result.cost = best_cost;
    result.key_poses = {start, goal};
    result.edges = {best_shot};
    best_shot.sample(0.05, result.path);
    result.seconds = std::chrono::duration<double>(clock::now() - t0).count();
    return result;
  }
  if (best_node < 0) {
    return finish(clock::now() > deadline ? "lattice search ran out of time"
                                          : "lattice search found no path in the corridor");
  }

  // Reconstruct: seed state, primitives, analytic shot.
  std::vector<int32_t> chain;
  for (int32_t id = best_node; id >= 0; id = nodes[id].parent) chain.push_back(id);
  std::reverse(chain.begin(), chain.end());
  std::vector<Pose2> keys;
  std::vector<SteeringPath> edges;
  const bool bridged = nodes[chain.front()].prim <= -2;
  if (bridged) keys.push_back(start);
  for (size_t k = 0; k < chain.size(); ++k) {
    const Node& n = nodes[chain[k]];
    const Pose2 pg((n.i + 0.5) * res, (n.j + 0.5) * res, StateLattice::headingAngle(n.heading));
    if (k == 0 && bridged) edges.push_back(bridges[-2 - n.prim]);
    if (k > 0) {
      const Node& parent = nodes[chain[k - 1]];
      SteeringPath c = lattice_->primitives(parent.heading)[n.prim].curve;
      c.start = cc.toMap(Pose2((parent.i + 0.5) * res, (parent.j + 0.5) * res,
                               StateLattice::headingAngle(parent.heading)));
      edges.push_back(c);
    }
    keys.push_back(cc.toMap(pg));
  }
  if (!best_shot.empty()) {
    edges.push_back(best_shot);
    keys.push_back(goal);
  } else if (!keys.empty()) {
    keys.back() = goal;  // the shot was of zero length: last state is the goal
  }

  // Splice the exact start: connect it to a key pose a little ahead with a
  // one-direction curve (no loop), or with a Reeds-Shepp curve.
  if (!bridged) {
    bool spliced = false;
    double replaced = 0;
    for (size_t k = 1; k < keys.size() && k <= 12 && !spliced; ++k) {
      replaced += edges[k - 1].length();
      const int dir = edges[k - 1].directionAt(0);
      for (int attempt = 0; attempt < 2 && !spliced; ++attempt) {
        SteeringPath c;
        if (attempt == 0)
          c = dir > 0 ? steer.connectForward(start, keys[k]) : steer.connectBackward(start, keys[k]);
        else if (reverse_ok && k <= 3)
          c = steer.connect(start, keys[k]);
        else
          continue;
        if (c.length() > replaced + 0.5) continue;
        if (!cc.isCurveFree([&c](double s) { return c.at(s); }, c.length(), kmax)) continue;
        keys.erase(keys.begin() + 1, keys.begin() + k);
        edges.erase(edges.begin(), edges.begin() + k);
        edges.insert(edges.begin(), c);
        keys.front() = start;
        spliced = true;
      }
    }
    if (!spliced) return finish("could not join the exact start to the lattice path");
  }

  result.found = true;
  result.cost = best_cost;
  result.key_poses = keys;
  result.edges = edges;
  for (size_t k = 0; k < edges.size(); ++k) edges[k].sample(0.05, result.path, k > 0);
  result.seconds = std::chrono::duration<double>(clock::now() - t0).count();
  return result;
}

// ------------------------------------------------------------ shortcutting

namespace {

int edgeDirection(const SteeringPath& e) {
  int dir = 0;
  for (const auto& s : e.segments) {
    if (std::abs(s.length) < 1e-9) continue;
    const int d = s.length > 0 ? 1 : -1;
    if (dir == 0) dir = d;
    else if (d != dir) return 0;
  }
  return dir == 0 ? 1 : dir;
}

}  // namespace

SmoothedPath shortcutPath(const std::vector<Pose2>& key_poses,
                          const std::vector<SteeringPath>& edges,
                          const SteeringFunction& steering, const CollisionChecker& checker,
                          double step, std::chrono::steady_clock::time_point deadline) {
  SmoothedPath out;
  out.key_poses = key_poses;
  out.edges = edges;
  const double kmax = 1.0 / steering.turningRadius();
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Pose2> keys = {out.key_poses.front()};
    std::vector<SteeringPath> es;
    const size_t n = out.edges.size();
    std::vector<int> dirs(n);
    for (size_t k = 0; k < n; ++k) dirs[k] = edgeDirection(out.edges[k]);
    size_t i = 0;
    bool changed = false;
    while (i < n) {
      // Longest run i..j-1 of edges in one direction.
      size_t run_end = i;
      while (run_end < n && dirs[run_end] != 0 && dirs[run_end] == dirs[i]) ++run_end;
      auto tryJoin = [&](size_t j, SteeringPath& c) {
        double old_len = 0;
        for (size_t k = i; k < j; ++k) old_len += out.edges[k].length();
        c = dirs[i] > 0 ? steering.connectForward(out.key_poses[i], out.key_poses[j])
                        : steering.connectBackward(out.key_poses[i], out.key_poses[j]);
        if (c.empty() || c.length() >= old_len - 1e-3) return false;
        return checker.isCurveFree([&c](double s) { return c.at(s); }, c.length(), kmax);
      };
      size_t best_j = i + 1;
      SteeringPath best_c = out.edges[i];
      if (run_end >= i + 2 && std::chrono::steady_clock::now() < deadline) {
        // Galloping search for the farthest joinable key pose in the run.
        size_t lo = i + 1, span = 2;
        SteeringPath c;
        size_t hi = run_end + 1;
        while (i + span <= run_end) {
          if (tryJoin(i + span, c)) {
            lo = i + span;
            best_c = c;
          } else {
            hi = i + span;
            break;
          }
          span *= 2;
        }
        if (hi > run_end) hi = run_end + 1;
        while (hi - lo > 1) {
          const size_t mid = (lo + hi) / 2;
          if (tryJoin(mid, c)) {
            lo = mid;
            best_c = c;
          } else {
            hi = mid;
          }
        }
        best_j = lo;
      }
      if (best_j > i + 1) changed = true;
      es.push_back(best_c);
      keys.push_back(out.key_poses[best_j]);
      i = best_j;
    }
    out.key_poses = keys;
    out.edges = es;
    if (!changed) break;
  }
  out.path.clear();
  for (size_t k = 0; k < out.edges.size(); ++k) out.edges[k].sample(step, out.path, k > 0);
  return out;
}

}  // namespace planning
}  // namespace robobim
