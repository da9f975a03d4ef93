// 2D pose-graph SLAM on the navigation LiDAR (RPLiDAR S2), ROS-free.
//
// Local SLAM: every scan is deskewed with the motion prior (wheel odometry,
// IMU yaw rate), moved into base_link with the nav_laser mount and matched
// with Ceres against the older of two active submaps (5 cm probability
// grids of `submap_scans` scans each), the motion prior's prediction as the
// translation and rotation prior. A motion filter decides which scans become
// nodes and are inserted.
//
// Global SLAM: a pose graph of the nodes and submaps (intra-submap and
// odometry constraints). Each sampled node is searched against the finished
// submaps it may overlap by branch and bound over precomputed
// multi-resolution grids, in a window that grows with the pose uncertainty
// accumulated since the last accepted closure (never smaller than the
// configured minimum, 7 m x 7 m x 30 deg). A candidate is accepted only when
// (1) its score passes, (2) no second, distinct peak of the search scores
// nearly as well (a symmetric corridor), (3) the correction it implies fits
// the accumulated uncertainty, (4) after the first closure of a stretch a
// second, consistent candidate confirms it, and (5) after optimisation its
// residual stays small; otherwise it is dropped and the graph is restored.
// Sparse pose adjustment (Ceres, Huber loss on loop closures) runs on its
// own thread or synchronously; it runs only when there are new loop-closure
// constraints, so standing still costs the scan matching and nothing else.
//
// Outputs: optimised node poses (base_link in map; map = the first node),
// map -> odom, loop-closure events, the whole floor and a local window as
// OccupancyGrid2D (rendered from the nodes at their optimised poses), the
// whole state to a file and back, and a localisation-only mode on a loaded
// state (no new nodes or submaps; scans are matched against the loaded map).
#pragma once

#include "robobim/common/geometry.h"
#include "robobim/common/laser_scan.h"
#include "robobim/common/occupancy_grid.h"

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace robobim {
namespace slam {

struct SlamConfig {
  // Input.
  double scan_time_offset = 0.0;   // [s] nav scan stamp - wheel odometry time (calibration)
  double min_range = 0.15;         // [m] closer returns ignored (robot body, dust)
  double max_range = 25.0;         // [m]
  double max_nan_fraction = 0.1;   // more NaN ranges than this: the scan is refused
  int min_points = 50;             // fewer usable returns: the scan is refused
  double max_odometry_gap = 0.25;  // [s] the scan's time must be within this of wheel odometry
  double max_scan_gap = 2.0;       // [s] a longer gap between scans is reported (TF gap)
  bool use_imu = true;             // fuse the IMU yaw rate into the motion prior
  // Grids.
  double resolution = 0.05;        // [m]
  double hit_probability = 0.55;
  double miss_probability = 0.49;
  double insert_voxel = 0.05;      // [m] points inserted into the submaps
  double match_voxel = 0.05;       // [m] points used for matching (adaptive)
  int match_max_points = 600;
  // Local SLAM (scan-to-submap matching).
  double occupied_space_weight = 1.0;
  double translation_weight = 2.0;   // pull towards the motion prior's prediction [1/m]
  double rotation_weight = 5.0;      // [1/rad]
  double realtime_search_linear = 0.15;  // [m] correlative search before Ceres (0 = off)
  double realtime_search_angular = 0.06; // [rad]
  bool surface_refinement = true;    // point-to-line refinement on the submaps' sub-cell surfaces
  int match_max_iterations = 20;
  double min_match_score = 0.35;   // below: the scan is matched but not inserted
  double motion_filter_distance = 0.2;   // [m]
  double motion_filter_angle = 0.0175;   // [rad] (1 deg)
  double motion_filter_time = 0.0;       // [s] 0 = never insert for time alone (flat memory standing still)
  int submap_scans = 40;           // scans per submap (a new one starts every half)
  // Pose graph.
  double intra_sigma_xy = 0.01;    // [m] node-in-submap constraints of local SLAM
  double intra_sigma_yaw = 0.003;  // [rad]
  double odometry_sigma_xy = 0.02;     // [m] per metre travelled (+ 1 mm)
  double odometry_sigma_yaw = 0.01;    // [rad] per metre travelled (+ 1 mrad)
  double loop_sigma_xy = 0.02;     // [m] loop-closure constraints
  double loop_sigma_yaw = 0.005;   // [rad]
  double huber_scale = 2.0;        // [sigmas]
  int optimize_every_n_nodes = 10; // new loop constraints wait at most this many nodes
  int optimization_iterations = 30;
  bool background_optimization = true;  // false: optimise inside addScan (tests, benchmarks)
  // Loop closure.
  int loop_search_every_n_nodes = 2;
  double loop_voxel = 0.1;             // [m] points of the loop search (adaptive)
  int loop_max_points = 200;
  double loop_max_distance = 3.0;      // [m] node to the submap's nearest node, beyond the window
  double loop_min_travel = 10.0;       // [m] path between a submap's last node and the node
  int loop_max_submaps = 4;            // nearest candidate submaps searched per node
  int branch_and_bound_depth = 7;
  double loop_window_xy = 3.5;         // [m] minimum half-window (7 m x 7 m)
  double loop_window_yaw = 0.2618;     // [rad] minimum half-window (30 deg in all)
  double loop_window_max_xy = 15.0;    // [m]
  double loop_window_max_yaw = 1.0;    // [rad]
  double loop_window_sigmas = 3.0;     // window = max(minimum, sigmas * accumulated sigma)
  double drift_xy_per_m = 0.02;        // accumulated uncertainty per metre since the last closure
  double drift_yaw_per_m = 0.002;      // [rad/m]
  double loop_min_score = 0.55;
  double loop_ambiguity_ratio = 0.97;  // a second peak scoring this much of the best: ambiguous
  double loop_ambiguity_radius = 0.6;  // [m] a peak this far from the best is a different one
  double loop_gate_margin_xy = 0.2;    // [m] correction allowed beyond the accumulated sigmas
  double loop_gate_margin_yaw = 0.05;  // [rad]
  int loop_confirmations = 2;          // consistent candidates needed after a long stretch
  double loop_confirm_after = 5.0;     // [m] of travel without closure that asks for confirmation
  double loop_confirm_xy = 0.1;        // [m] two candidates agree within this
  double loop_confirm_yaw = 0.02;      // [rad]
  double loop_max_residual = 4.0;      // [sigmas] after optimisation
  double near_earlier_distance = 1.0;  // [m] a closure event says "near an earlier pose" within this
  // Localisation-only mode (on a loaded state).
  bool localization_only = false;
  double localization_min_score = 0.45;
};

template <class V>
void forEachParameter(SlamConfig& c, V&& v) {
  v("scan_time_offset", c.scan_time_offset);
  v("min_range", c.min_range);
  v("max_range", c.max_range);
  v("max_nan_fraction", c.max_nan_fraction);
  v("min_points", c.min_points);
  v("max_odometry_gap", c.max_odometry_gap);
  v("max_scan_gap", c.max_scan_gap);
  v("use_imu", c.use_imu);
  v("resolution", c.resolution);
  v("hit_probability", c.hit_probability);
  v("miss_probability", c.miss_probability);
  v("insert_voxel", c.insert_voxel);
  v("match_voxel", c.match_voxel);
  v("match_max_points", c.match_max_points);
  v("occupied_space_weight", c.occupied_space_weight);
  v("translation_weight", c.translation_weight);
  v("rotation_weight", c.rotation_weight);
  v("realtime_search_linear", c.realtime_search_linear);
  v("realtime_search_angular", c.realtime_search_angular);
  v("surface_refinement", c.surface_refinement);
  v("match_max_iterations", c.match_max_iterations);
  v("min_match_score", c.min_match_score);
  v("motion_filter_distance", c.motion_filter_distance);
  v("motion_filter_angle", c.motion_filter_angle);
  v("motion_filter_time", c.motion_filter_time);
  v("submap_scans", c.submap_scans);
  v("intra_sigma_xy", c.intra_sigma_xy);
  v("intra_sigma_yaw", c.intra_sigma_yaw);
  v("odometry_sigma_xy", c.odometry_sigma_xy);
  v("odometry_sigma_yaw", c.odometry_sigma_yaw);
  v("loop_sigma_xy", c.loop_sigma_xy);
  v("loop_sigma_yaw", c.loop_sigma_yaw);
  v("huber_scale", c.huber_scale);
  v("optimize_every_n_nodes", c.optimize_every_n_nodes);
  v("optimization_iterations", c.optimization_iterations);
  v("background_optimization", c.background_optimization);
  v("loop_search_every_n_nodes", c.loop_search_every_n_nodes);
  v("loop_voxel", c.loop_voxel);
  v("loop_max_points", c.loop_max_points);
  v("loop_max_distance", c.loop_max_distance);
  v("loop_min_travel", c.loop_min_travel);
  v("loop_max_submaps", c.loop_max_submaps);
  v("branch_and_bound_depth", c.branch_and_bound_depth);
  v("loop_window_xy", c.loop_window_xy);
  v("loop_window_yaw", c.loop_window_yaw);
  v("loop_window_max_xy", c.loop_window_max_xy);
  v("loop_window_max_yaw", c.loop_window_max_yaw);
  v("loop_window_sigmas", c.loop_window_sigmas);
  v("drift_xy_per_m", c.drift_xy_per_m);
  v("drift_yaw_per_m", c.drift_yaw_per_m);
  v("loop_min_score", c.loop_min_score);
  v("loop_ambiguity_ratio", c.loop_ambiguity_ratio);
  v("loop_ambiguity_radius", c.loop_ambiguity_radius);
  v("loop_gate_margin_xy", c.loop_gate_margin_xy);
  v("loop_gate_margin_yaw", c.loop_gate_margin_yaw);
  v("loop_confirmations", c.loop_confirmations);
  v("loop_confirm_after", c.loop_confirm_after);
  v("loop_confirm_xy", c.loop_confirm_xy);
  v("loop_confirm_yaw", c.loop_confirm_yaw);
  v("loop_max_residual", c.loop_max_residual);
  v("near_earlier_distance", c.near_earlier_distance);
  v("localization_only", c.localization_only);
  v("localization_min_score", c.localization_min_score);
}

// Throws std::invalid_argument naming the first bad parameter.
void validate(const SlamConfig& c);

struct LoopClosureEvent {
  double stamp = 0;          // of the node
  int node_id = -1;          // the new node
  int submap_id = -1;        // the earlier submap it matched
  int submap_node_id = -1;   // first node of that submap (its frame's anchor)
  Pose2 relative;            // node pose in the submap frame (the constraint)
  double score = 0;          // correlative match score
  double second_score = 0;   // best distinct second peak (ambiguity check)
  Pose2 correction;          // node's global pose after the closure minus before (in map)
  double travelled = 0;      // [m] path since the submap's last node
  bool near_earlier_pose = false;  // the robot is within near_earlier_distance of the submap's nodes
  double distance_to_earlier = 0;  // [m] to the closest node of that submap
};

struct ScanResult {
  bool ok = false;           // false: refused (message says why); nothing changed
  std::string message;       // refusal, or a warning (low score, gap)
  double stamp = 0;          // node time (stamp - scan_time_offset)
  Pose2 pose;                // base_link in map
  double match_score = 0;
  bool inserted = false;     // became a node
  int node_id = -1;
  bool localized = false;    // localisation-only mode: matched against the loaded map
};

struct NodeInfo {
  int id = -1;
  double stamp = 0;
  Pose2 pose;                // optimised: base_link in map
  Pose2 odometry;            // raw wheel odometry (odom -> base_link) at the node
};

struct ConstraintInfo {
  int type = 0;              // Constraint::Type
  Pose2 from, to;            // global poses of the two ends (for markers)
  int from_id = -1, node_id = -1;
};

struct SlamStats {
  uint64_t scans = 0, nodes = 0, submaps = 0;
  uint64_t refused = 0;               // scans, odometry and IMU samples refused
  uint64_t loop_searches = 0, loop_candidates = 0, loops_accepted = 0, loops_rejected = 0;
  uint64_t optimizations = 0;
  double last_match_score = 0;
  double last_optimization_seconds = 0;
  double last_closure_stamp = -1;
  double scan_rate = 0;              // [Hz] over the last scans
  double travelled = 0;              // [m]
  double uncertainty_xy = 0;         // [m] accumulated since the last closure
  double uncertainty_yaw = 0;        // [rad]
  size_t memory_bytes = 0;           // grids, precomputed grids, node points
  std::string last_refusal;
};

class Slam {
 public:
  // laser_in_base: the nav_laser mount (RobotModel::linkPose("nav_laser"),
  // calibrated); imu_in_base: the IMU mount. Throws on a bad config.
  Slam(const SlamConfig& config, const Eigen::Isometry3d& laser_in_base,
       const Eigen::Isometry3d& imu_in_base = Eigen::Isometry3d::Identity());
  ~Slam();
  Slam(const Slam&) = delete;
  Slam& operator=(const Slam&) = delete;

  // "" or why refused (non-finite, time backwards); a refusal changes nothing.
  std::string addOdometry(double stamp, const Pose2& odom_pose);
  std::string addImu(double stamp, const Eigen::Vector3d& angular_velocity);
  ScanResult addScan(const LaserScan2D& scan);

  // Graph access (what mapping needs): the optimised pose of node k, and a
  // version that increases whenever optimised poses change.
  int nodeCount() const;
  bool nodePose(int id, Pose2* pose) const;
  std::vector<NodeInfo> nodes() const;
  // Points of node k in base_link (as inserted).
  std::vector<Eigen::Vector2d> nodePoints(int id) const;
  std::vector<ConstraintInfo> constraints() const;
  uint64_t graphVersion() const;
  // Called (from the optimising thread, without the SLAM's lock held) after
  // the optimised poses changed.
  void setGraphChangedCallback(std::function<void(uint64_t version)> cb);
  // Called (from addScan's or the optimising thread) for every accepted closure.
  void setLoopClosureCallback(std::function<void(const LoopClosureEvent&)> cb);
  std::vector<LoopClosureEvent> loopClosures() const;

  // base_link in map at the last scan, and map -> odom from it.
  Pose2 currentPose() const;
  Pose2 mapToOdom() const;
  bool hasPose() const;

  // Whole floor and a square window (half_size) around `center`, both axis
  // aligned in map; nodes rendered at their optimised poses.
  OccupancyGrid2D exportMap() const;
  OccupancyGrid2D exportLocalMap(const Pose2& center, double half_size) const;

  // Whole state (config-relevant grid settings, nodes with their points,
  // submaps with their grids, constraints, closures) to a binary file,
  // written atomically; load() replaces the state or throws (naming the
  // problem) and keeps the current one.
  void save(const std::string& path) const;
  void load(const std::string& path);
  // Localisation only: no new nodes or submaps; scans are matched against
  // the loaded map, starting from `initial` (base_link in map) with a
  // correlative search of the loop window around it.
  void setLocalizationOnly(bool on, const Pose2& initial = Pose2());
  bool localizationOnly() const;

  // Runs any pending optimisation now (synchronously) / waits for the thread.
  void optimizeNow();
  void waitForOptimization();
  SlamStats stats() const;
  const SlamConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slam
}  // namespace robobim
