// Step 1 of the mission, the thesis' Algorithm 3 made complete: right-hand
// wall following on the live map. The follower traces the boundary of the
// footprint-free region (cells where base_link keeps the footprint's half
// width plus a margin from every blocked cell; unknown counts as blocked, so
// the boundary runs along walls and along the edge of what is mapped) with
// the blocked side on the right (Moore-neighbour tracing), looks ahead along
// it, and pushes the point found away from the wall to the wall distance
// (or to the middle of a passage narrower than twice that). So it
//  - turns at inner and outer corners (the traced boundary turns),
//  - goes through a slit the footprint passes with margin (the free region
//    is connected through it) and treats a narrower one as wall,
//  - enters a dead end to its end and backs out (a tight left U-turn of the
//    boundary: the goal is clipped at the end wall; the return leg is
//    proposed with the robot's heading kept, i.e. reversing, while the
//    passage is too narrow to turn in),
//  - moves a goal whose footprint the planner refuses (the disk of the
//    grid analysis is the footprint's half width; the chassis reaches
//    further ahead and behind, e.g. against the end wall of a dead end) back
//    along its heading until the planner's own footprint check passes,
//  - adapts the wall distance and the look-ahead after each planning
//    failure (Algorithm 3's Tolerance.update) and resets them on success,
//  - skips a stretch of boundary it cannot reach after every variant failed
//    (recorded, left for the frontier phase).
// ROS-free; the planner is the caller's (explorer.h).
#pragma once

#include "robobim/common/geometry.h"
#include "robobim/mission/grid_analysis.h"

#include <functional>
#include <string>
#include <vector>

namespace robobim {
namespace mission {

struct WallFollowerConfig {
  double wall_distance = 1.0;       // [m] wanted distance base_link - right wall
  double min_wall_distance = 0.0;   // [m] adaptation floor (0: the robot radius)
  double max_wall_distance = 1.6;   // [m] adaptation ceiling
  double wall_distance_step = 0.2;  // [m] per planning failure
  double lookahead = 1.6;           // [m] along the traced boundary
  double min_goal_distance = 0.5;   // [m] goals closer to the robot are pushed further along
  double tangent_window = 0.3;      // [m] boundary length used for the goal heading
  double turn_diameter = 2.3;       // [m] a left U-turn of the boundary within this arc length is a
                                    // dead end (default ~ 2 x the chassis' minimum turning radius)
  double reanchor_distance = 1.0;   // [m] how far a lost anchor is searched for
  double reverse_heading = 1.75;    // [rad] robot heading this far from the boundary's: also offer
                                    // (first, in a narrow passage) the goal with the heading kept
  double goal_slide = 1.0;          // [m] at most this far a goal is moved back along its heading
                                    // until the footprint check passes (propose's pose_free)
};

template <class V>
void forEachParameter(WallFollowerConfig& c, V&& v) {
  v("wall_distance", c.wall_distance);
  v("min_wall_distance", c.min_wall_distance);
  v("max_wall_distance", c.max_wall_distance);
  v("wall_distance_step", c.wall_distance_step);
  v("lookahead", c.lookahead);
  v("min_goal_distance", c.min_goal_distance);
  v("tangent_window", c.tangent_window);
  v("turn_diameter", c.turn_diameter);
  v("reanchor_distance", c.reanchor_distance);
  v("reverse_heading", c.reverse_heading);
  v("goal_slide", c.goal_slide);
}

struct GoalCandidate {
  Pose2 pose;               // map frame
  std::string reason;       // "follow", "back out of dead end", "dead end: drive to its end", ...
  Cell anchor;              // boundary cell the goal was derived from
  int anchor_dir = 0;       // Moore backtrack direction at the anchor
  double wall_distance = 0; // [m] variant used
  double lookahead = 0;     // [m] variant used
  bool reversing = false;   // heading kept against the boundary direction
  bool dead_end = false;
};

enum class FollowStatus {
  Goal,          // candidates proposed
  NoFreeSpace,   // the footprint fits nowhere near the robot
  NoBoundary,    // nothing blocked around the robot (an open, fully free grid)
};
const char* toString(FollowStatus s);

struct FollowProposal {
  FollowStatus status = FollowStatus::NoFreeSpace;
  std::vector<GoalCandidate> candidates;  // try in order
  std::string message;
  int variant = 0;          // adaptation step
  bool skipped = false;     // every variant failed before: this proposal skips ahead
  std::vector<Eigen::Vector2d> traced;  // boundary cells looked at (map frame), for markers
};

class WallFollower {
 public:
  // robot_radius: what GridAnalysis uses (footprint half width + margin).
  WallFollower(const WallFollowerConfig& config, double robot_radius);

  // The planner's footprint check of a pose (GoalPlanner::isFree).
  using PoseCheck = std::function<bool(const Pose2&)>;
  // The next goal(s) from `pose` on the map `a`. Resumes along the boundary
  // from the last accepted goal (re-anchored if the map moved under it).
  // With `pose_free`, a candidate whose footprint collides is moved back
  // along its heading (towards where the robot comes from, at most
  // goal_slide, never closer to the robot than min_goal_distance) to the
  // first pose that passes; one that cannot be moved free stays as it is.
  FollowProposal propose(const GridAnalysis& a, const Pose2& pose, const PoseCheck& pose_free = PoseCheck());
  // The caller planned (and will drive) to `c`: reset the adaptation and
  // continue from its anchor.
  void accept(const GoalCandidate& c);
  // None of the last proposal's candidates could be planned: next variant
  // (wall distance / look-ahead); after every variant, skip ahead.
  void reject(const std::string& reason);
  // Forget the anchor (e.g. after a relocalisation or a big map change).
  void reset();

  double wallDistance() const;   // of the current variant
  double lookahead() const;
  int variant() const { return variant_; }
  int consecutiveFailures() const { return failures_; }
  int skips() const { return skips_; }
  bool anchored() const { return anchored_; }
  const Cell& anchor() const { return anchor_; }
  // Boundary stretches skipped because no variant could be planned (map frame).
  const std::vector<Eigen::Vector2d>& skippedPoints() const { return skipped_; }
  const std::string& lastFailure() const { return last_failure_; }
  const WallFollowerConfig& config() const { return config_; }
  int variantCount() const;

 private:
  struct Variant {
    double distance, lookahead;
  };
  std::vector<Variant> variants_;
  WallFollowerConfig config_;
  double robot_radius_;
  bool anchored_ = false;
  Cell anchor_ = Cell(0, 0);
  int anchor_dir_ = 0;
  int variant_ = 0, failures_ = 0, skips_ = 0;
  bool skip_next_ = false;
  std::string last_failure_;
  std::vector<Eigen::Vector2d> skipped_;
};

// Moore-neighbour tracing of the boundary of the footprint-free region with
// the blocked side on the right, from a boundary cell `start` whose
// neighbour in direction `dir` is not in the region. Returns up to
// `max_cells` cells (start first) and the backtrack direction at each.
struct BoundaryTrace {
  std::vector<Cell> cells;
  std::vector<int> dirs;
  std::vector<double> arc;  // [m] along the trace
  bool closed = false;      // came back to the start: cells hold the whole loop once
};
BoundaryTrace traceBoundary(const GridAnalysis& a, const Cell& start, int dir, double max_length);
// The same for any region (in(i, j) true inside; false outside the grid).
BoundaryTrace traceRegionBoundary(const std::function<bool(int, int)>& in, double res, const Cell& start, int dir,
                                  double max_length, size_t max_cells);
// A boundary cell of the footprint-free region near p (within max_distance
// [m]) whose outside neighbour faces the nearest blocked cell, preferring
// boundaries of the blocked component that reaches the grid's edge (walls,
// not islands) when `prefer_outer`. False when none.
bool findBoundaryStart(const GridAnalysis& a, const Eigen::Vector2d& p, double max_distance, bool prefer_outer,
                       Cell* cell, int* dir);
bool isBoundaryCell(const GridAnalysis& a, const Cell& c, int dir);

}  // namespace mission
}  // namespace robobim
