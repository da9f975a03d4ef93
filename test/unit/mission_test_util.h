// Helpers shared by the mission unit tests: hand-made grids, a grid-search
// stand-in for the planner (footprint-free reachability, straight segments
// where they fit, and the Ackermann chassis' "cannot turn round in a
// passage narrower than its turning circle"), and a teleporting robot whose
// 2D LiDAR reveals a truth grid into a live map, with a SLAM stand-in that
// reports loop closures when the robot is back at an old place.
#pragma once

#include "robobim/common/occupancy_grid.h"
#include "robobim/mission/explorer.h"
#include "robobim/mission/goal_planner.h"
#include "robobim/mission/grid_analysis.h"

#include <cmath>
#include <deque>
#include <memory>
#include <string>
#include <vector>

namespace mission_test {

using robobim::OccupancyGrid2D;
using robobim::Pose2;
using robobim::wrapAngle;
using namespace robobim::mission;

constexpr double kRes = 0.05;
constexpr double kRobotRadius = 0.36;  // RoboBIM: 0.62 m wide / 2 + 0.05 margin

// w x h metres, every cell `value`, origin at (0, 0).
inline OccupancyGrid2D makeGrid(double w, double h, int8_t value = OccupancyGrid2D::kFree, double res = kRes) {
  return OccupancyGrid2D(static_cast<int>(std::lround(w / res)), static_cast<int>(std::lround(h / res)), res,
                         Pose2(), value);
}

// Cells whose centres lie in [x0, x1] x [y0, y1] (map frame) get `value`.
inline void fillRect(OccupancyGrid2D& g, double x0, double y0, double x1, double y1,
                     int8_t value = OccupancyGrid2D::kOccupied) {
  for (int j = 0; j < g.height; ++j)
    for (int i = 0; i < g.width; ++i) {
      const Eigen::Vector2d c = g.cellCenter(i, j);
      if (c.x() >= x0 && c.x() <= x1 && c.y() >= y0 && c.y() <= y1) g.at(i, j) = value;
    }
}

// A closed room: clear inside [x0, x1] x [y0, y1], walls `t` thick around it.
inline void room(OccupancyGrid2D& g, double x0, double y0, double x1, double y1, double t = 0.2) {
  fillRect(g, x0 - t, y0 - t, x1 + t, y0);
  fillRect(g, x0 - t, y1, x1 + t, y1 + t);
  fillRect(g, x0 - t, y0 - t, x0, y1 + t);
  fillRect(g, x1, y0 - t, x1 + t, y1 + t);
}

// Stand-in planner on the grid.
class GridPlanner : public GoalPlanner {
 public:
  explicit GridPlanner(double radius = kRobotRadius, double turn_diameter = 2.3)
      : radius_(radius), turn_diameter_(turn_diameter) {}
  void setMap(const OccupancyGrid2D& g) override { a_ = std::make_unique<GridAnalysis>(g, radius_); }
  bool isFree(const Pose2& p) const override {
    Cell c;
    return a_ && a_->cellOf({p.x, p.y}, &c) && a_->fits(c);
  }
  PlanAttempt plan(const Pose2& s, const Pose2& g) override {
    ++calls;
    PlanAttempt r;
    if (!a_) return fail(r, "invalid_request", "no map");
    Cell sc, gc;
    if (!a_->cellOf({s.x, s.y}, &sc) || !a_->fits(sc)) {
      if (!a_->nearestFitting({s.x, s.y}, 0.3, &sc)) return fail(r, "start_in_collision", "");
    }
    if (!a_->cellOf({g.x, g.y}, &gc) || !a_->fits(gc)) return fail(r, "goal_in_collision", "");
    if (reach_from_ != sc || reach_.empty() || map_seen_ != a_.get()) {
      reach_ = a_->reachable(sc);
      reach_from_ = sc;
      map_seen_ = a_.get();
    }
    if (reach_.empty() || !reach_[a_->idx(gc.x(), gc.y())]) return fail(r, "unreachable", "not connected");
    if (std::abs(wrapAngle(g.yaw - s.yaw)) > 1.75 && a_->clearance(sc) < 0.5 * turn_diameter_ &&
        a_->clearance(gc) < 0.5 * turn_diameter_ && std::hypot(g.x - s.x, g.y - s.y) < 2.0 * turn_diameter_)
      return fail(r, "no_path_found", "cannot turn round in a passage narrower than the turning circle");
    // Path: straight when it fits, else the geodesic through fitting cells.
    r.path = straight(s, g);
    if (r.path.empty()) r.path = geodesicPath(sc, gc, s, g);
    if (r.path.empty()) return fail(r, "no_path_found", "");
    for (size_t k = 1; k < r.path.size(); ++k)
      r.length += std::hypot(r.path[k].x - r.path[k - 1].x, r.path[k].y - r.path[k - 1].y);
    r.ok = true;
    r.status = "ok";
    return r;
  }
  int calls = 0;

 private:
  PlanAttempt fail(PlanAttempt& r, const std::string& st, const std::string& m) {
    r.ok = false;
    r.status = st;
    r.message = m;
    return r;
  }
  std::vector<Pose2> straight(const Pose2& s, const Pose2& g) const {
    const double d = std::hypot(g.x - s.x, g.y - s.y);
    const int n = std::max(1, static_cast<int>(std::ceil(d / 0.05)));
    std::vector<Pose2> p;
    const double yaw = d > 1e-6 ? std::atan2(g.y - s.y, g.x - s.x) : g.yaw;
    const bool back = std::abs(wrapAngle(yaw - s.yaw)) > M_PI / 2 && std::abs(wrapAngle(yaw - g.yaw)) > M_PI / 2;
    for (int k = 0; k <= n; ++k) {
      const double f = double(k) / n;
      Pose2 q(s.x + f * (g.x - s.x), s.y + f * (g.y - s.y), back ? wrapAngle(yaw + M_PI) : yaw);
      Cell c;
      if (k > 0 && k < n && (!a_->cellOf({q.x, q.y}, &c) || !a_->fits(c))) return {};
      p.push_back(q);
    }
    p.front() = s;
    p.back() = g;
    return p;
  }
  std::vector<Pose2> geodesicPath(const Cell& sc, const Cell& gc, const Pose2& s, const Pose2& g) const {
    const std::vector<float> d = a_->geodesic({gc}, [&](int i, int j) { return a_->fits(i, j); });
    std::vector<Pose2> p{s};
    Cell c = sc;
    for (int guard = 0; c != gc && guard < 100000; ++guard) {
      Cell best = c;
      float bd = d[a_->idx(c.x(), c.y())];
      for (int k = 0; k < 8; ++k) {
        const Cell n(c.x() + kDx8[k], c.y() + kDy8[k]);
        if (!a_->inside(n)) continue;
        if (d[a_->idx(n.x(), n.y())] < bd) bd = d[a_->idx(n.x(), n.y())], best = n;
      }
      if (best == c) return {};
      const Eigen::Vector2d a = a_->center(c), b = a_->center(best);
      p.emplace_back(b.x(), b.y(), std::atan2(b.y() - a.y(), b.x() - a.x()));
      c = best;
    }
    p.push_back(g);
    return p;
  }
  double radius_, turn_diameter_;
  std::unique_ptr<GridAnalysis> a_;
  std::vector<uint8_t> reach_;
  Cell reach_from_ = Cell(-1, -1);
  const GridAnalysis* map_seen_ = nullptr;
};

// A robot that moves along planned paths instantly, a 2D LiDAR that reveals
// the truth grid into the live map, and a SLAM that reports a loop closure
// when the robot is within 0.5 m of a place it passed 8 m of travel earlier.
struct TeleportRun {
  OccupancyGrid2D truth, live;
  Pose2 pose;
  double range = 10.0;
  double t = 0, odometer = 0;
  bool slam_loop_closures = true;
  std::vector<std::pair<Pose2, double>> history;  // pose, odometer
  std::vector<Pose2> goals;                       // reached goals
  std::vector<std::string> reasons;
  double last_closure_odometer = -1e9;
  int loop_closures = 0;

  TeleportRun(const OccupancyGrid2D& truth_grid, const Pose2& start, double lidar_range = 10.0)
      : truth(truth_grid), pose(start), range(lidar_range) {
    live = OccupancyGrid2D(truth.width, truth.height, truth.resolution, truth.origin, OccupancyGrid2D::kUnknown);
    reveal();
  }
  void reveal() {
    const double res = truth.resolution;
    for (int k = 0; k < 1440; ++k) {
      const double a = 2 * M_PI * k / 1440;
      for (double r = 0; r <= range; r += 0.5 * res) {
        int i, j;
        if (!truth.cellOf({pose.x + r * std::cos(a), pose.y + r * std::sin(a)}, &i, &j)) break;
        live.at(i, j) = truth.at(i, j);
        if (truth.at(i, j) >= 65) break;
      }
    }
  }
  // Drives the path; returns the loop closure events SLAM would send.
  void drive(const PlanAttempt& plan, Explorer& ex) {
    double since_reveal = 0;
    for (size_t k = 1; k < plan.path.size(); ++k) {
      const double ds = std::hypot(plan.path[k].x - pose.x, plan.path[k].y - pose.y);
      pose = plan.path[k];
      odometer += ds;
      t += ds / 0.5;
      since_reveal += ds;
      ex.observe(t, pose, odometer);
      history.push_back({pose, odometer});
      if (slam_loop_closures && odometer - last_closure_odometer > 2.0) {
        for (const auto& h : history) {
          if (odometer - h.second < 8.0) break;
          if (std::hypot(h.first.x - pose.x, h.first.y - pose.y) < 0.5) {
            LoopClosureEvent e;
            e.stamp = t;
            e.pose = pose;
            e.source = "teleport-slam";
            ex.onLoopClosure(e);
            ++loop_closures;
            last_closure_odometer = odometer;
            break;
          }
        }
      }
      if (since_reveal > 0.5) reveal(), since_reveal = 0;
    }
    reveal();
  }
  // Runs exploration to the end (or max_steps); returns the number of steps.
  int explore(Explorer& ex, GridPlanner& planner, int max_steps = 400) {
    int steps = 0, waits = 0;
    ex.setMap(live);
    planner.setMap(live);
    for (; steps < max_steps; ++steps) {
      const ExploreStep s = ex.next(t, pose, odometer, planner);
      if (s.kind == ExploreStep::Done) break;
      if (s.kind == ExploreStep::Wait) {
        if (++waits > 100) break;
        t += 1.0;
        ex.setMap(live);
        continue;
      }
      waits = 0;
      drive(s.plan, ex);
      goals.push_back(s.goal);
      reasons.push_back(s.reason);
      ex.reportDrive(true, "", t, pose, odometer);
      ex.setMap(live);
      planner.setMap(live);
    }
    return steps;
  }
  // Share of the truth's free cells that the footprint can reach from `start`
  // (cells within the robot radius of the reachable region) that are known free in the live map.
  double exploredShare(const Pose2& start) const {
    GridAnalysis a(truth, kRobotRadius);
    Cell sc;
    a.cellOf({start.x, start.y}, &sc);
    const std::vector<uint8_t> reach = a.reachable(sc);
    std::vector<Cell> seeds;
    for (int j = 0; j < truth.height; ++j)
      for (int i = 0; i < truth.width; ++i)
        if (reach[a.idx(i, j)]) seeds.emplace_back(i, j);
    const std::vector<float> d = a.geodesic(seeds, [&](int i, int j) { return a.isFree(i, j); });
    size_t total = 0, known = 0;
    for (int j = 0; j < truth.height; ++j)
      for (int i = 0; i < truth.width; ++i) {
        if (!(d[a.idx(i, j)] <= kRobotRadius + 0.05)) continue;
        ++total;
        known += live.at(i, j) >= 0 && live.at(i, j) <= 25;
      }
    return total ? double(known) / total : 0;
  }
};

}  // namespace mission_test
