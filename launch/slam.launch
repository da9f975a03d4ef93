<!--
  2D pose-graph SLAM on the navigation LiDAR (docs/slam.md): robobim/Slam
  with config/slam.yaml. It publishes TF map -> odom, so the simulator must
  not (sim.launch: set simulator/publish_map_to_odom false, as below when
  sim is true).

  Args:
    manager            nodelet manager to load into ("" = start slam_manager)
    config             parameter file (default config/slam.yaml)
    state_file         a saved state to load at start ("" = start empty)
    localization_only  with state_file: localise on it, add nothing
    initial_x initial_y initial_yaw   base_link in map at start (localisation)
    calibration        calibration.yaml of `robobim calibrate` ("" = nominal mounts, no time offsets)
    sim                true: also turn the simulator's identity map -> odom off
    bond               false: load without a bond
-->
<launch>
  <arg name="manager" default=""/>
  <arg name="config" default="$(find robobim)/config/slam.yaml"/>
  <arg name="state_file" default=""/>
  <arg name="localization_only" default="false"/>
  <arg name="initial_x" default="0.0"/>
  <arg name="initial_y" default="0.0"/>
  <arg name="initial_yaw" default="0.0"/>
  <arg name="calibration" default=""/>
  <arg name="sim" default="false"/>
  <arg name="bond" default="true"/>

  <arg name="bond_flag" value="$(eval '' if arg('bond') else '--no-bond')"/>
  <arg name="own_manager" value="$(eval arg('manager') == '')"/>
  <arg name="manager_name" value="$(eval 'slam_manager' if arg('manager') == '' else arg('manager'))"/>
  <node if="$(arg own_manager)" pkg="nodelet" type="nodelet" name="slam_manager" args="manager" output="screen"/>
  <param if="$(arg sim)" name="simulator/publish_map_to_odom" value="false"/>

  <node pkg="nodelet" type="nodelet" name="slam"
        args="load robobim/Slam $(arg manager_name) $(arg bond_flag)" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="calibration_file" value="$(arg calibration)"/>
    <param name="urdf_file" value="$(find robobim)/urdf/robobim.urdf"/>
    <param name="robot_config" value="$(find robobim)/config/robot.yaml"/>
    <param name="state_file" value="$(arg state_file)"/>
    <param name="localization_only" value="$(arg localization_only)"/>
    <param name="initial_x" value="$(arg initial_x)"/>
    <param name="initial_y" value="$(arg initial_y)"/>
    <param name="initial_yaw" value="$(arg initial_yaw)"/>
  </node>
</launch>
