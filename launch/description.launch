<!--
  Robot description: loads the URDF into robot_description and runs
  robot_state_publisher, which turns the gimbal's joint states into TF
  (base_link -> gimbal_base -> gimbal_link -> velodyne).

  Args:
    urdf                   URDF file (default: the package's robobim.urdf)
    calibration            calibrated URDF written by `robobim calibrate`
                           (replaces `urdf` when set), or its calibration.yaml
                           (a .yaml/.yml file: the URDF is made from `urdf` and
                           the YAML by `robobim calibrated-urdf`)
    joint_states           topic with the gimbal joint state
    joint_state_publisher  true: also run joint_state_publisher (all joints at 0
                           unless something publishes on joint_states)
    sweep                  true: run robobim/JointSweep, a gimbal sweep for bring-up
-->
<launch>
  <arg name="urdf" default="$(find robobim)/urdf/robobim.urdf"/>
  <arg name="calibration" default=""/>
  <arg name="joint_states" default="/gimbal/joint_states"/>
  <arg name="joint_state_publisher" default="false"/>
  <arg name="sweep" default="false"/>
  <arg name="publish_frequency" default="50.0"/>

  <arg name="calibration_yaml" value="$(eval arg('calibration').endswith(('.yaml', '.yml')))"/>
  <param unless="$(arg calibration_yaml)" name="robot_description"
         textfile="$(eval arg('calibration') if arg('calibration') else arg('urdf'))"/>
  <param if="$(arg calibration_yaml)" name="robot_description"
         command="$(find robobim)/scripts/robobim calibrated-urdf --calibration $(arg calibration) --urdf $(arg urdf)"/>

  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher">
    <remap from="joint_states" to="$(arg joint_states)"/>
    <param name="publish_frequency" value="$(arg publish_frequency)"/>
  </node>

  <node if="$(arg joint_state_publisher)" pkg="joint_state_publisher" type="joint_state_publisher"
        name="joint_state_publisher">
    <remap from="joint_states" to="$(arg joint_states)"/>
  </node>

  <node if="$(arg sweep)" pkg="nodelet" type="nodelet" name="gimbal_sweep"
        args="standalone robobim/JointSweep">
    <remap from="joint_states" to="$(arg joint_states)"/>
    <param name="min" value="-1.0472"/>
    <param name="max" value="1.0472"/>
    <param name="rate" value="0.5236"/>
  </node>
</launch>
