<!--
  Gimbal-aware deskew of the gimbal LiDAR (robobim/Deskew, docs/deskew.md).

  Runs the nodelet in `manager` (the LiDAR driver's or the simulator's manager
  for zero-copy clouds), or in its own manager when `manager` is empty.

  Args:
    manager        nodelet manager to load into ("" = start deskew_manager)
    points         input clouds                (default /velodyne_points)
    joint_states   gimbal joint states         (default /gimbal/joint_states)
    odom           nav_msgs/Odometry pose source (default /wheel_odom)
    imu            sensor_msgs/Imu             (default /imu/data)
    output         output namespace: <output>/points, <output>/points_base (default /deskew)
    target_frame   odom | map | ...            (default odom)
    pose_source    odometry | tf
    calibration    calibration.yaml (mounts, gimbal_zero_offset, time_offsets); "" = URDF only
    on_bad_data    drop | partial
    keep_dropped_as_nan  partial: NaN in place of non-deskewable points (keeps indices) instead of removing
    publish_base   also publish <output>/points_base
    max_wait       [s] wait for motion data covering a sweep ("" = config value)
    max_pending    clouds held while waiting ("" = config value)
    config         parameter file (default config/deskew.yaml)
    bond           false: load without a bond (nodelet option no-bond) (a loaded machine misses bond
                   heartbeats and the loader would unload the nodelet)
-->
<launch>
  <arg name="manager" default=""/>
  <arg name="points" default="/velodyne_points"/>
  <arg name="joint_states" default="/gimbal/joint_states"/>
  <arg name="odom" default="/wheel_odom"/>
  <arg name="imu" default="/imu/data"/>
  <arg name="output" default="/deskew"/>
  <arg name="target_frame" default="odom"/>
  <arg name="pose_source" default="odometry"/>
  <arg name="calibration" default=""/>
  <arg name="on_bad_data" default="drop"/>
  <arg name="keep_dropped_as_nan" default="false"/>
  <arg name="publish_base" default="false"/>
  <arg name="max_wait" default=""/>
  <arg name="max_pending" default=""/>
  <arg name="config" default="$(find robobim)/config/deskew.yaml"/>
  <arg name="bond" default="true"/>
  <arg name="name" default="deskew"/>

  <arg name="bond_flag" value="$(eval '' if arg('bond') else '--no-bond')"/>
  <arg name="own_manager" value="$(eval arg('manager') == '')"/>
  <arg name="manager_name" value="$(eval 'deskew_manager' if arg('manager') == '' else arg('manager'))"/>
  <node if="$(arg own_manager)" pkg="nodelet" type="nodelet" name="deskew_manager" args="manager"
        output="screen"/>

  <node pkg="nodelet" type="nodelet" name="$(arg name)" args="load robobim/Deskew $(arg manager_name) $(arg bond_flag)"
        output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="target_frame" value="$(arg target_frame)"/>
    <param name="pose_source" value="$(arg pose_source)"/>
    <param name="on_bad_data" value="$(arg on_bad_data)"/>
    <param name="keep_dropped_as_nan" value="$(arg keep_dropped_as_nan)"/>
    <param name="publish_base" value="$(arg publish_base)"/>
    <param if="$(eval arg('max_wait') != '')" name="max_wait" value="$(arg max_wait)"/>
    <param if="$(eval arg('max_pending') != '')" name="max_pending" value="$(arg max_pending)"/>
    <param name="calibration_file" value="$(arg calibration)"/>
    <param name="urdf_file" value="$(find robobim)/urdf/robobim.urdf"/>
    <param name="robot_config" value="$(find robobim)/config/robot.yaml"/>
    <param name="lidar_config" value="$(find robobim)/config/sensors/vlp32c.yaml"/>
    <remap from="velodyne_points" to="$(arg points)"/>
    <remap from="gimbal/joint_states" to="$(arg joint_states)"/>
    <remap from="odom" to="$(arg odom)"/>
    <remap from="imu/data" to="$(arg imu)"/>
    <remap from="deskew/points" to="$(arg output)/points"/>
    <remap from="deskew/points_base" to="$(arg output)/points_base"/>
  </node>
</launch>
