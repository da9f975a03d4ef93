// RoboBIM's path planner for the Ackermann chassis: kinodynamic RRT* with
// exact steering curves, refined on a state lattice, then time-parametrised.
// This is the API the nodelet and the CLI use; it keeps OMPL out of sight.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "robobim/common/occupancy_grid.h"
#include "robobim/planning/collision.h"
#include "robobim/planning/lattice.h"
#include "robobim/planning/rrt_options.h"
#include "robobim/planning/trajectory.h"
#include "robobim/planning/types.h"

namespace YAML {
class Node;
}  // namespace YAML

namespace robobim {
class RobotModel;
struct ChassisParams;
namespace planning {

enum class PlanStatus {
  Success = 0,
  InvalidRequest,     // not finite, budget <= 0, no map
  NoFreeSpace,        // the footprint fits nowhere in the map
  StartInCollision,   // (or outside the map)
  GoalInCollision,    // (or outside the map)
  Unreachable,        // proven: no collision-free corridor joins start and goal
  NoPathFound,        // none found within the time budget
};
// "ok", "invalid_request", "no_free_space", "start_in_collision",
// "goal_in_collision", "unreachable", "no_path_found".
const char* toString(PlanStatus status);

struct PlannerOptions {
  // Planning turning radius = chassis minimum x (1 + margin): headroom for the tracker.
  double turning_radius_margin = 0.15;
  bool allow_reverse = true;
  CollisionOptions collision;
  RrtStarOptions rrt;
  LatticeOptions lattice;           // resolution and radius are set from the map and robot
  LatticeSearchOptions lattice_search;
  TrajectoryLimits limits;          // set from the chassis by the constructor
};

// Sets one option by name ("rrt.goal_bias", "lattice.heuristic_weight",
// "collision.margin", "limits.max_lateral_acceleration", ...; see
// plannerOptionNames()). Throws std::invalid_argument naming the option for
// an unknown name or a value that does not parse.
void setPlannerOption(PlannerOptions& options, const std::string& name, const std::string& value);
std::vector<std::string> plannerOptionNames();
// Sets every option of a YAML tree of groups ({turning_radius_margin: 0.15,
// rrt: {goal_bias: 0.05}, ...}, the nodelet's ~options). Returns what was
// wrong (unknown names, bad values, lists), one line each; those are ignored.
std::vector<std::string> setPlannerOptions(PlannerOptions& options, const YAML::Node& tree);

struct PlanRequest {
  Pose2 start, goal;                // map frame, base_link
  double budget = 1.0;              // [s] wall-clock time budget
  bool allow_reverse = true;        // and PlannerOptions::allow_reverse
  bool record_debug = false;        // keep the tree and lattice expansions
};

struct PlanResult {
  PlanStatus status = PlanStatus::InvalidRequest;
  std::string message;              // human-readable reason / summary
  Path path;                        // samples <= 5 cm apart
  Trajectory trajectory;
  double planning_seconds = 0;
  double length = 0;                // [m]
  int cusps = 0;
  double min_turning_radius = 0;    // [m] smallest along the path (inf if straight)
  PlannerOutcome details;           // timings, tree size, debug geometry
};

// Thread-safe: plan() may run in several threads while setMap() swaps in a
// new map (running plans finish on the map they started with).
class PathPlanner {
 public:
  // Chassis limits, footprint (collision boxes of the footprint links) and
  // minimum turning radius from the robot model.
  PathPlanner(const RobotModel& model, const PlannerOptions& options = PlannerOptions());
  PathPlanner(const Footprint& footprint, const ChassisParams& chassis,
              const PlannerOptions& options = PlannerOptions());
  ~PathPlanner();
  PathPlanner(const PathPlanner&) = delete;
  PathPlanner& operator=(const PathPlanner&) = delete;

  // Builds the distance field and free-space index (and, when the resolution
  // changes, the lattice primitives). Throws std::invalid_argument for a
  // malformed grid; the previous map stays in use then.
  void setMap(const OccupancyGrid2D& grid);
  bool hasMap() const;
  PlanResult plan(const PlanRequest& request) const;

  // Re-times a path with other limits (e.g. a live speed scale).
  Trajectory parametrize(const Path& path) const;
  // First index >= from whose pose is not free in the current map, or -1.
  long firstBlocked(const Path& path, size_t from = 0) const;

  // Options given at construction (limits: see trajectoryLimits()).
  const PlannerOptions& options() const;
  TrajectoryLimits trajectoryLimits() const;
  void setTrajectoryLimits(const TrajectoryLimits& limits);
  double turningRadius() const;          // planning radius [m]
  double minTurningRadius() const;       // chassis [m]
  const Footprint& footprint() const;
  std::shared_ptr<const CollisionChecker> checker() const;  // null without a map

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace planning
}  // namespace robobim
