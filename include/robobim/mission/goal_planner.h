// The mission's view of the path planner: "can I get from here to there on
// this map, and how". The cores only see this interface; planner_adapter.h
// puts robobim::planning::PathPlanner behind it, the tests a grid search.
// ROS-free.
#pragma once

#include "robobim/common/geometry.h"
#include "robobim/common/occupancy_grid.h"

#include <memory>
#include <string>
#include <vector>

namespace robobim {
namespace mission {

struct PlanAttempt {
  bool ok = false;
  std::string status;            // the planner's code: "ok", "unreachable", "no_path_found", ...
  std::string message;           // human-readable reason
  std::vector<Pose2> path;       // map frame, start first (may be sparse)
  double length = 0;             // [m]
  int cusps = 0;                 // direction changes
  std::shared_ptr<const void> native;  // the planner's own result (trajectory), for the driver
};

class GoalPlanner {
 public:
  virtual ~GoalPlanner() = default;
  // A new map (the mission calls it when the live map changed). Throws
  // std::invalid_argument for a malformed grid; the previous map stays.
  virtual void setMap(const OccupancyGrid2D& grid) = 0;
  virtual PlanAttempt plan(const Pose2& start, const Pose2& goal) = 0;
  // The footprint at this pose is collision-free on the current map.
  virtual bool isFree(const Pose2& pose) const = 0;
};

}  // namespace mission
}  // namespace robobim
