#include "robobim/mission/wall_follower.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace robobim {
namespace mission {

const char* toString(FollowStatus s) {
  switch (s) {
    case FollowStatus::Goal: return "goal";
    case FollowStatus::NoFreeSpace: return "no_free_space";
    case FollowStatus::NoBoundary: return "no_boundary";
  }
  return "?";
}

namespace {

int dirIndex(int dx, int dy) {
  for (int k = 0; k < 8; ++k)
    if (kDx8[k] == dx && kDy8[k] == dy) return k;
  return -1;
}

bool hasOutsideNeighbour4(const GridAnalysis& a, const Cell& c) {
  for (int k = 0; k < 8; k += 2)
    if (!a.fits(c.x() + kDx8[k], c.y() + kDy8[k])) return true;
  return false;
}

// Outside (non-fitting) neighbour of c closest in direction to the nearest blocked cell.
int outsideDir(const GridAnalysis& a, const Cell& c) {
  const Cell b = a.nearestBlocked(c.x(), c.y());
  const double want = std::atan2(double(b.y() - c.y()), double(b.x() - c.x()));
  int best = -1;
  double best_d = 1e9;
  for (int k = 0; k < 8; ++k) {
    if (a.fits(c.x() + kDx8[k], c.y() + kDy8[k])) continue;
    const double d = std::abs(wrapAngle(std::atan2(double(kDy8[k]), double(kDx8[k])) - want));
    // 4-neighbours first: a diagonal-only outside cell makes a degenerate start.
    const double score = d + ((k & 1) ? 0.5 : 0.0);
    if (score < best_d) best_d = score, best = k;
  }
  return best;
}

// Components of the non-fitting region; marks those that reach the grid edge.
std::vector<uint8_t> outerMask(const GridAnalysis& a) {
  const int w = a.width(), h = a.height();
  std::vector<uint8_t> outer(static_cast<size_t>(w) * h, 0);
  std::deque<Cell> q;
  for (int i = 0; i < w; ++i)
    for (int j : {0, h - 1})
      if (!a.fits(i, j) && !outer[a.idx(i, j)]) outer[a.idx(i, j)] = 1, q.emplace_back(i, j);
  for (int j = 0; j < h; ++j)
    for (int i : {0, w - 1})
      if (!a.fits(i, j) && !outer[a.idx(i, j)]) outer[a.idx(i, j)] = 1, q.emplace_back(i, j);
  while (!q.empty()) {
    const Cell c = q.front();
    q.pop_front();
    for (int k = 0; k < 8; ++k) {
      const int i = c.x() + kDx8[k], j = c.y() + kDy8[k];
      if (!a.inside(i, j) || a.fits(i, j) || outer[a.idx(i, j)]) continue;
      outer[a.idx(i, j)] = 1;
      q.emplace_back(i, j);
    }
  }
  return outer;
}

// Heading (grid frame) of the trace at index k from the cells within +-w.
double traceTangent(const BoundaryTrace& t, size_t k, double window) {
  size_t a = k, b = k;
  while (a > 0 && t.arc[k] - t.arc[a] < 0.5 * window) --a;
  while (b + 1 < t.cells.size() && t.arc[b] - t.arc[k] < 0.5 * window) ++b;
  if (a == b) {
    if (b + 1 < t.cells.size()) ++b;
    else if (a > 0) --a;
  }
  const Cell d = t.cells[b] - t.cells[a];
  return std::atan2(double(d.y()), double(d.x()));
}

}  // namespace

bool isBoundaryCell(const GridAnalysis& a, const Cell& c, int dir) {
  return dir >= 0 && dir < 8 && a.fits(c) && !a.fits(c.x() + kDx8[dir], c.y() + kDy8[dir]);
}

BoundaryTrace traceRegionBoundary(const std::function<bool(int, int)>& in, double res, const Cell& start, int dir,
                                  double max_length, size_t max_cells) {
  BoundaryTrace t;
  if (dir < 0 || dir >= 8 || !in(start.x(), start.y()) || in(start.x() + kDx8[dir], start.y() + kDy8[dir])) return t;
  t.cells.push_back(start);
  t.dirs.push_back(dir);
  t.arc.push_back(0);
  Cell c = start;
  int b = dir;
  while (t.arc.back() < max_length && t.cells.size() < max_cells) {
    bool found = false;
    for (int m = 1; m <= 8; ++m) {
      const int k = (b + m) % 8;
      const Cell n(c.x() + kDx8[k], c.y() + kDy8[k]);
      if (!in(n.x(), n.y())) continue;
      const int kp = (k + 7) % 8;
      const Cell prev(c.x() + kDx8[kp], c.y() + kDy8[kp]);
      b = dirIndex(prev.x() - n.x(), prev.y() - n.y());
      t.arc.push_back(t.arc.back() + ((k & 1) ? res * M_SQRT2 : res));
      c = n;
      found = true;
      break;
    }
    if (!found || b < 0) break;  // an isolated cell
    if (c == start && b == dir) {  // the whole loop
      t.arc.pop_back();
      t.closed = true;
      break;
    }
    t.cells.push_back(c);
    t.dirs.push_back(b);
  }
  return t;
}

BoundaryTrace traceBoundary(const GridAnalysis& a, const Cell& start, int dir, double max_length) {
  return traceRegionBoundary([&a](int i, int j) { return a.fits(i, j); }, a.resolution(), start, dir, max_length,
                             4 * static_cast<size_t>(a.width()) * a.height() + 8);
}

bool findBoundaryStart(const GridAnalysis& a, const Eigen::Vector2d& p, double max_distance, bool prefer_outer,
                       Cell* cell, int* dir) {
  Cell seed;
  if (!a.cellOf(p, &seed) || !a.fits(seed)) {
    if (!a.nearestFitting(p, std::min(max_distance, 2.0), &seed)) return false;
  }
  const std::vector<float> d = a.geodesic({seed}, [&](int i, int j) { return a.fits(i, j); });
  std::vector<uint8_t> outer;
  if (prefer_outer) outer = outerMask(a);
  double best[2] = {1e300, 1e300};  // [0] outer boundary, [1] any
  Cell best_c[2];
  int best_d[2] = {-1, -1};
  for (int j = 0; j < a.height(); ++j)
    for (int i = 0; i < a.width(); ++i) {
      const float g = d[a.idx(i, j)];
      if (!(g <= max_distance)) continue;
      const Cell c(i, j);
      if (!hasOutsideNeighbour4(a, c)) continue;
      const int k = outsideDir(a, c);
      if (k < 0) continue;
      if (g < best[1]) best[1] = g, best_c[1] = c, best_d[1] = k;
      if (prefer_outer) {
        const int oi = c.x() + kDx8[k], oj = c.y() + kDy8[k];
        const bool is_outer = !a.inside(oi, oj) || outer[a.idx(oi, oj)];
        if (is_outer && g < best[0]) best[0] = g, best_c[0] = c, best_d[0] = k;
      }
    }
  const int pick = (prefer_outer && best_d[0] >= 0) ? 0 : 1;
  if (best_d[pick] < 0) return false;
  *cell = best_c[pick];
  *dir = best_d[pick];
  return true;
}

WallFollower::WallFollower(const WallFollowerConfig& config, double robot_radius)
    : config_(config), robot_radius_(robot_radius) {
  if (!(config.wall_distance > 0) || !(config.lookahead > 0) || !(config.wall_distance_step > 0))
    throw std::invalid_argument("WallFollowerConfig: wall_distance, lookahead and wall_distance_step must be > 0");
  const double dmin = std::max(config.min_wall_distance, robot_radius);
  const double d0 = std::max(config.wall_distance, dmin);
  std::vector<double> distances = {d0};
  for (double d = d0 - config.wall_distance_step; d > dmin - 1e-9; d -= config.wall_distance_step)
    distances.push_back(d);
  if (distances.back() > dmin + 1e-6) distances.push_back(dmin);
  for (double d = d0 + config.wall_distance_step; d < config.max_wall_distance + 1e-9; d += config.wall_distance_step)
    distances.push_back(d);
  for (double f : {1.0, 0.5, 2.0})
    for (double d : distances) variants_.push_back({d, f * config.lookahead});
}

int WallFollower::variantCount() const { return static_cast<int>(variants_.size()); }
double WallFollower::wallDistance() const { return variants_[variant_].distance; }
double WallFollower::lookahead() const { return variants_[variant_].lookahead; }

void WallFollower::reset() {
  anchored_ = false;
  variant_ = 0;
  failures_ = 0;
  skip_next_ = false;
}

void WallFollower::accept(const GoalCandidate& c) {
  anchor_ = c.anchor;
  anchor_dir_ = c.anchor_dir;
  anchored_ = true;
  variant_ = 0;
  failures_ = 0;
  skip_next_ = false;
}

void WallFollower::reject(const std::string& reason) {
  last_failure_ = reason;
  ++failures_;
  if (++variant_ >= static_cast<int>(variants_.size())) {
    variant_ = 0;
    skip_next_ = true;
  }
}

FollowProposal WallFollower::propose(const GridAnalysis& a, const Pose2& pose, const PoseCheck& pose_free) {
  FollowProposal out;
  out.variant = variant_;
  const Eigen::Vector2d rp(pose.x, pose.y);
  Cell robot;
  if (!a.cellOf(rp, &robot) || !a.fits(robot)) {
    if (!a.nearestFitting(rp, 1.0, &robot)) {
      out.status = FollowStatus::NoFreeSpace;
      out.message = "the footprint fits nowhere within 1 m of the robot";
      return out;
    }
  }
  // Anchor: continue from the last accepted goal, re-anchor near it when the
  // map moved, else start at the boundary nearest to the robot (walls first).
  Cell start;
  int dir = 0;
  bool ok = false;
  if (anchored_ && isBoundaryCell(a, anchor_, anchor_dir_)) {
    start = anchor_, dir = anchor_dir_, ok = true;
  } else if (anchored_) {
    ok = findBoundaryStart(a, a.center(anchor_), config_.reanchor_distance, false, &start, &dir);
  }
  if (!ok) ok = findBoundaryStart(a, a.center(robot), std::numeric_limits<double>::infinity(), true, &start, &dir);
  if (!ok) {
    out.status = FollowStatus::NoBoundary;
    out.message = "no boundary of the free space is reachable from the robot";
    return out;
  }
  anchor_ = start;
  anchor_dir_ = dir;
  anchored_ = true;
  const double res = a.resolution();
  if (skip_next_) {
    // Every variant failed from here: skip this stretch of boundary.
    const BoundaryTrace s = traceBoundary(a, start, dir, config_.lookahead);
    skipped_.push_back(a.center(start));
    start = s.cells.back();
    dir = s.dirs.back();
    anchor_ = start;
    anchor_dir_ = dir;
    skip_next_ = false;
    ++skips_;
    out.skipped = true;
  }
  const Variant v = variants_[variant_];
  const double window = config_.tangent_window;
  const BoundaryTrace t = traceBoundary(a, start, dir, v.lookahead + config_.turn_diameter + window + 4 * res);
  if (t.cells.size() < 2) {
    out.status = FollowStatus::NoBoundary;
    out.message = "the boundary at the robot is a single cell";
    return out;
  }
  for (const Cell& c : t.cells) out.traced.push_back(a.center(c));
  // Unwrapped heading along the trace.
  std::vector<double> heading(t.cells.size());
  heading[0] = traceTangent(t, 0, window);
  for (size_t k = 1; k < t.cells.size(); ++k)
    heading[k] = heading[k - 1] + wrapAngle(traceTangent(t, k, window) - heading[k - 1]);

  // The goal index: look-ahead along the trace, at least min_goal_distance from the robot.
  size_t goal = 0;
  while (goal + 1 < t.cells.size() && t.arc[goal] < v.lookahead) ++goal;
  // Dead end: a left U-turn (>= 150 deg) within turn_diameter of arc starting before the goal.
  bool dead_end = false;
  size_t dead_entry = 0;
  for (size_t k1 = 0; k1 <= goal && !dead_end; ++k1) {
    for (size_t k2 = k1 + 1; k2 < t.cells.size() && t.arc[k2] - t.arc[k1] <= config_.turn_diameter; ++k2) {
      if (heading[k2] - heading[k1] >= 150.0 * M_PI / 180.0) {
        dead_end = true;
        dead_entry = k1;
        size_t mid = k1;
        while (mid < k2 && heading[mid] - heading[k1] < 0.5 * M_PI) ++mid;
        goal = mid;
        break;
      }
    }
  }
  auto push = [&](size_t k, double d) {
    const Cell g = t.cells[k];
    const Eigen::Vector2d p0 = a.center(g), n = a.awayFromWall(g);
    Eigen::Vector2d best = p0;
    double best_clr = a.clearance(g);
    for (double s = 0.5 * res; best_clr < d && s <= d + res; s += 0.5 * res) {
      const Eigen::Vector2d q = p0 + s * n;
      Cell qc;
      if (!a.cellOf(q, &qc) || !a.fits(qc)) break;
      const double c = a.clearance(qc);
      if (c < best_clr - res) break;  // past the middle of a passage
      if (c > best_clr) best_clr = c, best = q;
    }
    return best;
  };
  Eigen::Vector2d gp = push(goal, v.distance);
  if (!dead_end)
    while ((gp - rp).norm() < config_.min_goal_distance && goal + 1 < t.cells.size()) {
      goal = std::min(t.cells.size() - 1, goal + static_cast<size_t>(std::ceil(0.1 / res)));
      gp = push(goal, v.distance);
    }
  const double tangent = a.yawToMap(dead_end ? heading[dead_entry] : heading[goal]);
  GoalCandidate fwd;
  fwd.pose = Pose2(gp.x(), gp.y(), wrapAngle(tangent));
  fwd.anchor = t.cells[goal];
  fwd.anchor_dir = t.dirs[goal];
  fwd.wall_distance = v.distance;
  fwd.lookahead = v.lookahead;
  fwd.dead_end = dead_end;
  fwd.reason = dead_end ? "dead end: drive to its end" : "follow";
  GoalCandidate rev = fwd;
  rev.pose.yaw = wrapAngle(tangent + M_PI);
  rev.reversing = true;
  rev.reason = "back out (heading kept, reversing)";
  const bool opposite = std::abs(wrapAngle(pose.yaw - tangent)) > config_.reverse_heading;
  Cell rc;
  const bool narrow = a.cellOf(rp, &rc) && a.clearance(rc) < 0.5 * config_.turn_diameter;
  if (!dead_end && opposite && narrow) {
    rev.reason = "back out of a passage too narrow to turn in (reversing)";
    out.candidates = {rev, fwd};
  } else if (!dead_end && opposite) {
    out.candidates = {fwd, rev};
  } else {
    out.candidates = {fwd};
  }
  if (pose_free)
    for (GoalCandidate& c : out.candidates) {
      if (pose_free(c.pose)) continue;
      // Back along the heading: the leading end of the footprint (the front
      // driving forwards, the rear reversing) leaves the wall it overlaps.
      const double sgn = c.reversing ? 1.0 : -1.0;
      const Eigen::Vector2d dir(std::cos(c.pose.yaw), std::sin(c.pose.yaw)), g0(c.pose.x, c.pose.y);
      const double room = std::min(config_.goal_slide, (g0 - rp).norm() - config_.min_goal_distance);
      for (double s = 0.5 * res; s <= room + 1e-9; s += 0.5 * res) {
        const Eigen::Vector2d q = g0 + sgn * s * dir;
        Cell qc;
        if (!a.cellOf(q, &qc) || !a.fits(qc)) continue;
        const Pose2 qp(q.x(), q.y(), c.pose.yaw);
        if (!pose_free(qp)) continue;
        c.pose = qp;
        c.reason += " (moved back " + std::to_string(static_cast<int>(std::lround(100 * s))) +
                    " cm: the footprint reaches the wall)";
        break;
      }
    }
  out.status = FollowStatus::Goal;
  std::ostringstream m;
  m.precision(3);
  m << fwd.reason << " at wall distance " << v.distance << " m, look-ahead " << v.lookahead << " m";
  if (out.skipped) m << " (skipped a stretch nothing could be planned to)";
  out.message = m.str();
  return out;
}

}  // namespace mission
}  // namespace robobim
