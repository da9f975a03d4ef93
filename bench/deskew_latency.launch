<!-- scripts/bench deskew: robobim/Deskew and the latency probe in one manager
     (wall time). The probe writes its JSON summary to result_file. -->
<launch>
  <arg name="result_file"/>
  <arg name="clouds" default="120"/>
  <include file="$(find robobim)/launch/deskew.launch"/>
  <node pkg="nodelet" type="nodelet" name="latency_probe" args="load robobim/DeskewLatencyProbe deskew_manager"
        output="screen">
    <param name="urdf_file" value="$(find robobim)/urdf/robobim.urdf"/>
    <param name="robot_config" value="$(find robobim)/config/robot.yaml"/>
    <param name="lidar_config" value="$(find robobim)/config/sensors/vlp32c.yaml"/>
    <param name="result_file" value="$(arg result_file)"/>
    <param name="clouds" value="$(arg clouds)"/>
    <remap from="odom" to="/wheel_odom"/>
  </node>
</launch>
