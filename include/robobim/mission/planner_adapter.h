// RoboBIM's path planner (robobim::planning::PathPlanner: RRT* + lattice)
// behind the mission's GoalPlanner interface, and the robot radius the
// mission's grid analysis uses, from the planner's footprint. The only file
// of the mission that sees the planning module's types (library
// robobim_mission_planning), so the planner's grid and pose types can change
// without touching the mission cores (since issue 12 both share robobim::OccupancyGrid2D and Pose2).
#pragma once

#include "robobim/mission/goal_planner.h"

#include <Eigen/Core>
#include <memory>
#include <mutex>
#include <vector>

namespace robobim {
namespace planning {
class PathPlanner;
}  // namespace planning
namespace mission {

class PathPlannerAdapter : public GoalPlanner {
 public:
  // `budget` [s] per plan; allow_reverse as the planner's options say.
  explicit PathPlannerAdapter(std::shared_ptr<planning::PathPlanner> planner, double budget = 1.0,
                              bool allow_reverse = true);
  void setMap(const OccupancyGrid2D& grid) override;
  PlanAttempt plan(const Pose2& start, const Pose2& goal) override;
  bool isFree(const Pose2& pose) const override;
  // PlanAttempt::native of a successful plan holds a planning::PlanResult.
  planning::PathPlanner& planner() { return *planner_; }

 private:
  std::shared_ptr<planning::PathPlanner> planner_;
  double budget_;
  bool allow_reverse_;
};

// Half the footprint's width (base_link's lateral extent, the larger side)
// plus the margin: the clearance base_link needs when driving along a wall.
double robotRadiusFromFootprint(const std::vector<Eigen::Vector2d>& polygon, double margin);

}  // namespace mission
}  // namespace robobim
