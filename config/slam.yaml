# robobim/Slam parameters (launch/slam.launch loads this file into the
# nodelet's private namespace; docs/slam.md explains the design). Every value
# here equals the default in include/robobim/slam/slam.h / slam_node.h
# (test_config_defaults checks it); change a default there, then here.
# Node: frames, output rates, input watchdogs.
map_frame: map
odom_frame: odom
laser_link: nav_laser        # the nav LiDAR's link in the (calibrated) robot model
imu_link: imu_link
tf_rate: 30.0                # [Hz] map -> odom
map_rate: 0.5                # [Hz] /map (whole floor)
local_map_rate: 2.0          # [Hz] /map_local
local_map_half_size: 8.0     # [m]
marker_rate: 1.0             # [Hz] /slam/graph (only with a subscriber)
odometry_timeout: 1.0        # [s] scans without /wheel_odom for this long are reported
odometry_gap: 0.2            # [s] a longer gap in /wheel_odom is reported
# (state_file, initial_x/y/yaw: slam.launch args)
# Input.
# scan_time_offset [s] (nav scan stamp - wheel odometry time): not set here, the
# calibration file's nav_scan - wheel_odom time offsets (0 without one); set it to override.
min_range: 0.15                    # [m] closer returns ignored (robot body, dust)
max_range: 25.0                    # [m]
max_nan_fraction: 0.1              # more NaN ranges than this: the scan is refused
min_points: 50                     # fewer usable returns: the scan is refused
max_odometry_gap: 0.25             # [s] the scan's time must be within this of wheel odometry
max_scan_gap: 2.0                  # [s] a longer gap between scans is reported (TF gap)
use_imu: true                      # fuse the IMU yaw rate into the motion prior
# Grids.
resolution: 0.05                   # [m]
hit_probability: 0.55
miss_probability: 0.49
insert_voxel: 0.05                 # [m] points inserted into the submaps
match_voxel: 0.05                  # [m] points used for matching (adaptive)
match_max_points: 600
# Local SLAM (scan-to-submap matching).
occupied_space_weight: 1.0
translation_weight: 2.0            # pull towards the motion prior's prediction [1/m]
rotation_weight: 5.0               # [1/rad]
realtime_search_linear: 0.15       # [m] correlative search before Ceres (0 = off)
realtime_search_angular: 0.06      # [rad]
surface_refinement: true           # point-to-line refinement on the submaps' sub-cell surfaces
match_max_iterations: 20
min_match_score: 0.35              # below: the scan is matched but not inserted
motion_filter_distance: 0.2        # [m]
motion_filter_angle: 0.0175        # [rad] (1 deg)
motion_filter_time: 0.0            # [s] 0 = never insert for time alone (flat memory standing still)
submap_scans: 40                   # scans per submap (a new one starts every half)
# Pose graph.
intra_sigma_xy: 0.01               # [m] node-in-submap constraints of local SLAM
intra_sigma_yaw: 0.003             # [rad]
odometry_sigma_xy: 0.02            # [m] per metre travelled (+ 1 mm)
odometry_sigma_yaw: 0.01           # [rad] per metre travelled (+ 1 mrad)
loop_sigma_xy: 0.02                # [m] loop-closure constraints
loop_sigma_yaw: 0.005              # [rad]
huber_scale: 2.0                   # [sigmas]
optimize_every_n_nodes: 10         # new loop constraints wait at most this many nodes
optimization_iterations: 30
background_optimization: true      # false: optimise inside addScan (tests, benchmarks)
# Loop closure.
loop_search_every_n_nodes: 2
loop_voxel: 0.1                    # [m] points of the loop search (adaptive)
loop_max_points: 200
loop_max_distance: 3.0             # [m] node to the submap's nearest node, beyond the window
loop_min_travel: 10.0              # [m] path between a submap's last node and the node
loop_max_submaps: 4                # nearest candidate submaps searched per node
branch_and_bound_depth: 7
loop_window_xy: 3.5                # [m] minimum half-window (7 m x 7 m)
loop_window_yaw: 0.2618            # [rad] minimum half-window (30 deg in all)
loop_window_max_xy: 15.0           # [m]
loop_window_max_yaw: 1.0           # [rad]
loop_window_sigmas: 3.0            # window = max(minimum, sigmas * accumulated sigma)
drift_xy_per_m: 0.02               # accumulated uncertainty per metre since the last closure
drift_yaw_per_m: 0.002             # [rad/m]
loop_min_score: 0.55
loop_ambiguity_ratio: 0.97         # a second peak scoring this much of the best: ambiguous
loop_ambiguity_radius: 0.6         # [m] a peak this far from the best is a different one
loop_gate_margin_xy: 0.2           # [m] correction allowed beyond the accumulated sigmas
loop_gate_margin_yaw: 0.05         # [rad]
loop_confirmations: 2              # consistent candidates needed after a long stretch
loop_confirm_after: 5.0            # [m] of travel without closure that asks for confirmation
loop_confirm_xy: 0.1               # [m] two candidates agree within this
loop_confirm_yaw: 0.02             # [rad]
loop_max_residual: 4.0             # [sigmas] after optimisation
near_earlier_distance: 1.0         # [m] a closure event says "near an earlier pose" within this
# Localisation-only mode (on a loaded state).
localization_only: false
localization_min_score: 0.45
