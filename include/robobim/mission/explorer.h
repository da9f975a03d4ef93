// Step 1 of the mission as one object: right-hand wall following
// (wall_follower.h) until the mixed loop closure (end_condition.h), then
// frontier exploration of what the loop left (frontier.h), every goal
// checked with the planner (goal_planner.h). It never hangs and never stops
// early: each call plans a bounded number of times, every unreachable
// boundary stretch is skipped and every unreachable frontier blacklisted with
// its reason, and it ends with "explored" (no frontier left but blacklisted
// ones, listed) or with a time or distance budget reached (saying which and
// listing what is left). ROS-free.
#pragma once

#include "robobim/mission/end_condition.h"
#include "robobim/mission/frontier.h"
#include "robobim/mission/goal_planner.h"
#include "robobim/mission/grid_analysis.h"
#include "robobim/mission/wall_follower.h"

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace robobim {
namespace mission {

struct ExplorationBudget {
  double max_time = 3600;      // [s] of mission time in step 1
  double max_distance = 2000;  // [m] driven in step 1
};

struct ExplorerConfig {
  double robot_radius = 0.36;          // [m] footprint half width + margin (GridAnalysis)
  GridClassifier classifier;
  WallFollowerConfig follow;
  FrontierConfig frontier;
  EndConditionConfig end;
  ExplorationBudget budget;
  bool frontier_phase = true;          // false: the thesis' Algorithm 3 alone
  int proposals_per_step = 8;          // follower proposals tried per next() call
  int frontiers_per_step = 4;          // frontiers tried per next() call
  int max_follow_skips = 12;           // boundary stretches skipped before following is abandoned
  double max_follow_distance = 0;      // [m] 0: no limit; else following gives way to frontiers after this
};

enum class ExplorePhase { FollowWall, Frontiers, Done };
const char* toString(ExplorePhase p);

enum class ExploreOutcome { Running, Explored, BudgetTime, BudgetDistance, NoFreeSpace };
const char* toString(ExploreOutcome o);

struct ExploreStep {
  enum Kind { Drive, Wait, Done };  // Wait: nothing planned in this call (or no map yet): call again
  Kind kind = Done;
  Pose2 goal;
  PlanAttempt plan;
  std::string reason;            // "follow", "frontier", ...
  ExplorePhase phase = ExplorePhase::FollowWall;
  int plans_tried = 0;
};

struct FrontierReport {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  double size = 0;
  std::string status;  // "blacklisted: <reason>" or "open"
};

class Explorer {
 public:
  explicit Explorer(const ExplorerConfig& config);

  // The live map; the next call works on it (analysis rebuilt lazily).
  // Throws std::invalid_argument for a malformed grid (the old one stays).
  void setMap(const OccupancyGrid2D& grid);
  bool hasMap() const { return static_cast<bool>(analysis_) || pending_; }
  void onLoopClosure(const LoopClosureEvent& e);
  // The robot's pose as it drives (any rate): records the boundary and
  // checks the end of the loop.
  void observe(double t, const Pose2& pose, double odometer);
  // The next goal (already planned) or Done. `planner` must have the same map.
  ExploreStep next(double t, const Pose2& pose, double odometer, GoalPlanner& planner);
  // The drive to the last goal ended.
  void reportDrive(bool reached, const std::string& why, double t, const Pose2& pose, double odometer);

  ExplorePhase phase() const { return phase_; }
  ExploreOutcome outcome() const { return outcome_; }
  // One line: outcome, why, what is left.
  std::string summary() const;
  const std::string& loopReason() const { return end_.reason(); }
  const MixedLoopClosure& endCondition() const { return end_; }
  const WallFollower& follower() const { return follower_; }
  const FrontierBlacklist& blacklist() const { return blacklist_; }
  FrontierBlacklist& blacklist() { return blacklist_; }
  // Frontiers at the last look (blacklisted ones with their reason).
  const std::vector<FrontierReport>& frontiers() const { return frontier_report_; }
  const std::vector<std::string>& log() const { return log_; }
  const GridAnalysis* analysis() const { return analysis_.get(); }
  // Restore after a restart: phase and blacklist (the follower re-anchors).
  void restore(ExplorePhase phase, double t0, double odometer0);
  double startTime() const { return t0_; }
  double startOdometer() const { return odo0_; }

 private:
  void ensureAnalysis();
  ExploreStep finish(ExploreOutcome o, const std::string& why);
  ExploreStep followStep(double t, const Pose2& pose, double odometer, GoalPlanner& planner);
  ExploreStep frontierStep(double t, const Pose2& pose, GoalPlanner& planner);
  void note(const std::string& s);

  ExplorerConfig config_;
  WallFollower follower_;
  MixedLoopClosure end_;
  FrontierBlacklist blacklist_;
  std::unique_ptr<GridAnalysis> analysis_;
  OccupancyGrid2D pending_grid_;
  bool pending_ = false;
  ExplorePhase phase_ = ExplorePhase::FollowWall;
  ExploreOutcome outcome_ = ExploreOutcome::Running;
  std::string outcome_reason_;
  bool started_ = false;
  double t0_ = 0, odo0_ = 0;
  // The frontier being driven to (phase Frontiers).
  bool frontier_goal_ = false;
  Frontier target_;
  std::vector<std::pair<Eigen::Vector2d, int>> attempts_;  // frontier centroid, failures
  std::vector<std::pair<Eigen::Vector2d, long>> visited_;  // frontier centroid, map updates when its approach was reached
  long map_updates_ = 0;
  std::vector<FrontierReport> frontier_report_;
  std::vector<std::string> log_;
};

}  // namespace mission
}  // namespace robobim
