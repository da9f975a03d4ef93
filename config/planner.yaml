# robobim/Planner (src/planning/planner_nodelet.cpp), private parameters.
# docs/planning.md explains each; `scripts/robobim plan --set help` lists the
# core option names used under `options:`. The defaults are the initialisers of
# planning::PlannerNodeConfig / NavigatorConfig (include/robobim/planning/navigator.h);
# this file shows the same values (test_planning_navigator checks).
map_frame: map
base_frame: base_link
control_rate: 20.0            # [Hz] tracker / cmd_vel
pose_timeout: 0.5             # [s] older TF map->base_link stops the robot
blocked_check_period: 0.5     # [s] re-check the rest of the path against the map
publish_debug_markers: true   # RRT* tree, lattice expansions, path on /planner/markers
map_file: ""                  # optional map_server YAML to plan on until /map arrives
publish_map: false            # also publish map_file on /map (latched)
octomap_file: ""              # optional OctoMap (.bt): its robot-height slab overlays every map
octomap_z_min: 0.05           # [m] (octomap_z_max defaults to the robot's height from the URDF)

# dynamic_reconfigure (cfg/Planner.cfg) starting values
time_budget: 1.0              # [s]
allow_reverse: true
speed_scale: 1.0
goal_position_tolerance: 0.10 # [m]
goal_yaw_tolerance: 0.10      # [rad]
max_cross_track_error: 0.30   # [m] stop (and replan) beyond
max_heading_error: 0.70       # [rad]
k_lateral: 2.0
k_heading: 2.5
min_speed: 0.06               # [m/s]
replan_on_failure: true
max_replans: 3

# Core options (robobim::planning::PlannerOptions), flattened as group.name.
options:
  turning_radius_margin: 0.15   # plan with 1.15 x the chassis' minimum turning radius
  collision:
    unknown_is_obstacle: true
    occupied_threshold: 65
    margin: 0.05                # [m] added to the footprint
  rrt:
    goal_bias: 0.05
    guide_bias: 0.4
    max_extension: 2.5
    informed: true
    refine_factor: 0.5
    use_lattice: true
    guide_fallback_fraction: 0.05   # no RRT* path after this share of the budget: lattice in the 2D corridor
  lattice:
    reverse_penalty: 1.5
    cusp_penalty: 1.0
    heuristic_weight: 2.0
    corridor_radius: 1.5
  limits:
    max_lateral_acceleration: 0.5   # [m/s^2]
    steering_transition: 0.4        # [m]
