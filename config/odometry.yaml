# LiDAR odometry front-ends (launch/odometry.launch; docs/calibration.md). The
# sections are the nodelets' names (their private namespaces).
nav_lidar_odometry:        # robobim/NavLidarOdometry: /nav_scan -> /nav_lidar_odom
  odom_frame: nav_odom
  min_range: 0.15          # [m]
  max_range: 25.0          # [m]
  voxel: 0.05              # [m] scan downsampling
  deskew: true             # constant-velocity deskew of each scan
  search_xy: 0.12          # [m] correlative search half window
  search_yaw: 0.05         # [rad]
  submap_keyframes: 12
gimbal_lidar_odometry:     # robobim/GimbalLidarOdometry -> /gimbal_lidar_odom
  input: deskewed          # deskewed: deskew/points_base (robobim/Deskew, publish_base:=true);
                           # raw: velodyne_points + gimbal/joint_states (URDF chain per point)
  odom_frame: gimbal_odom
  publish_tf: false        # odom_frame -> the cloud's frame (off: base_link has its parent in odom)
  min_range: 1.0           # [m] nearer returns dropped (robot body)
  max_range: 60.0          # [m]
  voxel: 0.3               # [m] registration downsampling of a sweep
  map_voxel: 0.2           # [m] submap resolution
  max_iterations: 20
  huber: 0.01              # [m]
  submap_keyframes: 10
  keyframe_distance: 0.4   # [m]
  keyframe_angle: 0.12     # [rad]
  min_points: 200
  max_joint_extrapolation: 0.02   # [s] raw input: joint states may end this long before a point
