<!--
  LiDAR odometry front-ends in one nodelet manager (docs/calibration.md):
  robobim/NavLidarOdometry (/nav_scan -> /nav_lidar_odom) and
  robobim/GimbalLidarOdometry (-> /gimbal_lidar_odom), parameters from
  config/odometry.yaml.

  Args:
    manager        nodelet manager to load into ("" = start odometry_manager)
    nav            start the nav-LiDAR odometry (default true)
    gimbal         start the gimbal-LiDAR odometry (default true)
    gimbal_input   deskewed (deskew/points_base of robobim/Deskew, run deskew.launch publish_base:=true)
                   | raw (velodyne_points + gimbal/joint_states, URDF chain per point)
    nav_scan       default /nav_scan
    points_base    deskewed input, default /deskew/points_base
    points         raw input, default /velodyne_points
    joint_states   raw input, default /gimbal/joint_states
    publish_tf     gimbal odometry TF gimbal_odom -> cloud frame (default false)
    config         parameter file (default config/odometry.yaml)
    bond           false: load without a bond
-->
<launch>
  <arg name="manager" default=""/>
  <arg name="nav" default="true"/>
  <arg name="gimbal" default="true"/>
  <arg name="gimbal_input" default="deskewed"/>
  <arg name="nav_scan" default="/nav_scan"/>
  <arg name="points_base" default="/deskew/points_base"/>
  <arg name="points" default="/velodyne_points"/>
  <arg name="joint_states" default="/gimbal/joint_states"/>
  <arg name="publish_tf" default="false"/>
  <arg name="config" default="$(find robobim)/config/odometry.yaml"/>
  <arg name="bond" default="true"/>

  <arg name="bond_flag" value="$(eval '' if arg('bond') else '--no-bond')"/>
  <arg name="own_manager" value="$(eval arg('manager') == '')"/>
  <arg name="manager_name" value="$(eval 'odometry_manager' if arg('manager') == '' else arg('manager'))"/>
  <node if="$(arg own_manager)" pkg="nodelet" type="nodelet" name="odometry_manager" args="manager"
        output="screen"/>
  <!-- The file's sections are the nodelets' private namespaces. -->
  <rosparam command="load" file="$(arg config)"/>

  <node if="$(arg nav)" pkg="nodelet" type="nodelet" name="nav_lidar_odometry"
        args="load robobim/NavLidarOdometry $(arg manager_name) $(arg bond_flag)" output="screen">
    <remap from="nav_scan" to="$(arg nav_scan)"/>
  </node>

  <node if="$(arg gimbal)" pkg="nodelet" type="nodelet" name="gimbal_lidar_odometry"
        args="load robobim/GimbalLidarOdometry $(arg manager_name) $(arg bond_flag)" output="screen">
    <param name="input" value="$(arg gimbal_input)"/>
    <param name="publish_tf" value="$(arg publish_tf)"/>
    <param name="urdf_file" value="$(find robobim)/urdf/robobim.urdf"/>
    <param name="robot_config" value="$(find robobim)/config/robot.yaml"/>
    <remap from="deskew/points_base" to="$(arg points_base)"/>
    <remap from="velodyne_points" to="$(arg points)"/>
    <remap from="gimbal/joint_states" to="$(arg joint_states)"/>
  </node>
</launch>
