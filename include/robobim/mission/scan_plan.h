// Step 2 of the mission, the thesis' Algorithm 4 made complete: from the
// saved map, the wall segments (the faces bounding the free space the robot
// reaches or sees into, outer walls and the contours of islands), scan
// waypoints along each at the optimal wall distance and speed of the
// scan-parameter optimiser with its gimbal command; where the optimum cannot
// be kept (narrow corridor, niche, dead end) the feasible distance closest
// to it with the density/uniformity it costs; a stretch no pass can reach
// gets a static scan point that sees it, or is listed as unscannable with
// the reason (a visible surface is never skipped silently). The runs are
// ordered into one tour (nearest neighbour + 2-opt / or-opt / orientation
// flips on driving distance and reversals) and the coverage predicted.
// ROS-free.
#pragma once

#include "robobim/common/geometry.h"
#include "robobim/mission/goal_planner.h"
#include "robobim/mission/grid_analysis.h"

#include <functional>
#include <string>
#include <vector>

namespace robobim {
namespace mission {

// One optimised setting of the scan model at a wall distance (`robobim
// scan-params --distance D`).
struct ScanParameterEntry {
  double wall_distance = 0;   // [m]
  double speed = 0;           // [m/s]
  double gimbal_rate = 0;     // [rad/s] 0: held at gimbal_hold
  double sweep_min = 0, sweep_max = 0;  // [rad]
  double gimbal_hold = 0;     // [rad]
  double density = 0;         // [points/m^2] predicted
  double uniformity = 0;      // Ripley-L score (1 best)
  double coverage = 0;        // [0, 1] of the patch
  bool feasible = false;      // meets the optimiser's constraints
};

class ScanParameterTable {
 public:
  void add(const ScanParameterEntry& e);  // keeps entries sorted by distance
  bool empty() const { return entries_.empty(); }
  const std::vector<ScanParameterEntry>& entries() const { return entries_; }
  // The feasible entry with the best uniformity (ties: the denser); the best
  // infeasible one when none is feasible. Throws std::logic_error when empty.
  const ScanParameterEntry& optimum() const;
  // At any distance: linear in between entries (speed, density, uniformity,
  // coverage; the gimbal command of the nearer entry); beyond the last,
  // density falls with 1/d^2 and coverage and uniformity stay; below the
  // first, the first entry.
  ScanParameterEntry at(double wall_distance) const;
  // YAML: {entries: [{wall_distance, speed, gimbal_rate, sweep_min, sweep_max,
  // gimbal_hold, density, uniformity, coverage, feasible}, ...]} (radians).
  std::string toYaml() const;
  static ScanParameterTable fromYaml(const std::string& text, const std::string& source = "<string>");
  static ScanParameterTable load(const std::string& path);

 private:
  std::vector<ScanParameterEntry> entries_;
};

struct ScanPlanConfig {
  double robot_radius = 0.36;       // [m] as GridAnalysis
  double view_depth = 1.5;          // [m] free space this far beyond the reachable region still counts (niches)
  double simplify_tolerance = 0.08; // [m] Douglas-Peucker on the boundary
  double min_segment = 0.15;        // [m] shorter pieces are reported as ignored length
  double waypoint_spacing = 0.5;    // [m] along a wall
  double distance_step = 0.05;      // [m] search step for the feasible distance
  double max_distance = 4.0;        // [m] never farther from the wall than this
  double static_range = 5.0;        // [m] a static scan point sees a gap from at most this far
  double static_dwell = 0;          // [s] at a static point; 0: one gimbal sweep period (min 5 s)
  double turn_diameter = 2.3;       // [m] a heading change > 120 deg over less than this is a reversal
  double reversal_cost = 4.0;       // [m] tour cost of one reversal
  double tour_cell = 0.2;           // [m] coarse grid of the tour's driving distances
  int improve_iterations = 50;      // 2-opt / or-opt passes at most
};

template <class V>
void forEachParameter(ScanPlanConfig& c, V&& v) {
  v("view_depth", c.view_depth);
  v("simplify_tolerance", c.simplify_tolerance);
  v("min_segment", c.min_segment);
  v("waypoint_spacing", c.waypoint_spacing);
  v("distance_step", c.distance_step);
  v("max_distance", c.max_distance);
  v("static_range", c.static_range);
  v("static_dwell", c.static_dwell);
  v("turn_diameter", c.turn_diameter);
  v("reversal_cost", c.reversal_cost);
  v("tour_cell", c.tour_cell);
  v("improve_iterations", c.improve_iterations);
}

struct WallSegment {
  Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();  // the face, free side on the left of a->b
  Eigen::Vector2d normal = Eigen::Vector2d::Zero();  // unit, into the free space
  double length = 0;
  int contour = 0;      // boundary loop it belongs to
  bool island = false;  // the loop is round an obstacle not joined to the outer walls
};

// Faces of occupied cells bounding the free space that the footprint reaches
// from `start` (plus view_depth beyond), per boundary loop, simplified.
// Boundaries against unknown space (the unmapped, windows to nowhere) are
// not walls. `ignored_length` receives the length of pieces < min_segment.
std::vector<WallSegment> extractWallSegments(const GridAnalysis& a, const Pose2& start, const ScanPlanConfig& c,
                                             double* ignored_length = nullptr);

struct ScanWaypoint {
  Pose2 pose;                    // map frame; yaw = direction of travel
  int segment = -1;
  double along = 0;              // [m] position along the segment
  double covers_from = 0, covers_to = 0;  // [m] stretch of the segment this waypoint scans
  double wall_distance = 0;      // [m] used
  double optimal_distance = 0;   // [m] the optimum
  double speed = 0;              // [m/s] 0 at a static point
  double gimbal_rate = 0;        // [rad/s]
  double sweep_min = 0, sweep_max = 0, gimbal_hold = 0;  // [rad]
  double predicted_density = 0;  // [points/m^2]
  double predicted_uniformity = 0;
  double density_loss = 0;       // [0, 1] vs the optimum's density (0 when kept)
  double uniformity_loss = 0;    // optimum's uniformity - this one's
  bool static_point = false;     // stop and scan (dwell) instead of passing
  double dwell = 0;              // [s]
  std::string note;              // "optimum", "closest feasible distance: ...", "static view of a gap ..."
};

// A stretch of wall scanned in one pass (consecutive feasible waypoints) or a
// static point; the tour drives runs forwards or backwards.
struct ScanRun {
  std::vector<int> waypoints;    // indices into ScanPlan::waypoints, in the segment's a->b order
  int segment = -1;
  bool static_point = false;
};

struct TourStop {
  int run = -1;
  bool reversed = false;         // driven b->a
};

struct UnscannedStretch {
  int segment = -1;
  Eigen::Vector2d from = Eigen::Vector2d::Zero(), to = Eigen::Vector2d::Zero();
  double length = 0;
  std::string reason;
};

struct ScanPlan {
  Pose2 start;
  ScanParameterEntry optimum;
  std::vector<WallSegment> segments;
  std::vector<ScanWaypoint> waypoints;
  std::vector<ScanRun> runs;
  std::vector<TourStop> tour;
  std::vector<UnscannedStretch> unscanned;
  double ignored_length = 0;     // [m] wall in pieces shorter than min_segment
  double wall_length = 0;        // [m] total of the segments
  double tour_length = 0;        // [m] runs + connections (coarse-grid distances)
  int reversals = 0;
  double predicted_coverage = 0; // [0, 1] length-weighted over the wall
  double optimum_kept = 0;       // [0, 1] of the waypoints at the optimal distance
  std::vector<std::string> warnings;
  // The waypoints in tour order, with yaw set to the driving direction.
  std::vector<ScanWaypoint> orderedWaypoints() const;
  std::string summary() const;
  std::string toYaml() const;    // the whole plan (run folder: scan_plan.yaml)
};

ScanPlan planScan(const GridAnalysis& a, const Pose2& start, const ScanParameterTable& table, const ScanPlanConfig& c);

// The tour's cost and the heuristic alone (for tests and the benchmark):
// costs[i][j] between run ends; see scan_plan.cpp. `order` in/out.
struct TourProblem {
  // For run r: entry/exit points and headings when driven forwards
  // (reversed swaps them and turns the headings).
  std::vector<Eigen::Vector2d> first, last;
  std::vector<double> first_yaw, last_yaw, internal_length;
  Eigen::Vector2d start = Eigen::Vector2d::Zero();
  double start_yaw = 0;
  double reversal_cost = 4.0, turn_diameter = 2.3;
  // Driving distance between two points (default Euclidean).
  std::function<double(const Eigen::Vector2d&, const Eigen::Vector2d&)> distance;
};
double tourCost(const TourProblem& p, const std::vector<TourStop>& tour, int* reversals = nullptr);
std::vector<TourStop> solveTour(const TourProblem& p, int improve_iterations = 50);

// Plans every leg of the tour with the planner; a waypoint that cannot be
// reached is dropped with the reason (into plan->warnings, and its run
// shortened), never the whole tour. Returns the planned legs' total length.
double planTourLegs(ScanPlan* plan, GoalPlanner& planner);

}  // namespace mission
}  // namespace robobim
