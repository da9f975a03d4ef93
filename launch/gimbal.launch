<!--
  Gimbal MCU driver on real hardware: robobim/GimbalDriver in a nodelet
  manager, plus the robot description so that TF follows the gimbal.

    roslaunch robobim gimbal.launch port:=/dev/ttyACM0

  Args:
    port               serial device of the gimbal MCU (USB CDC or USB-UART bridge)
    baud               UART baud rate (ignored by USB CDC)
    params             driver parameters (default config/gimbal.yaml)
    command_watchdog   > 0: stop keepalives when no /gimbal/command came this long [s]
    description        start description.launch (robot_description, robot_state_publisher)
    manager            nodelet manager name; start_manager:=false to load into an existing one
  Topics (namespace gimbal): command (in), joint_states, status; /diagnostics.
-->
<launch>
  <arg name="port" default="/dev/ttyACM0"/>
  <arg name="baud" default="921600"/>
  <arg name="params" default="$(find robobim)/config/gimbal.yaml"/>
  <arg name="command_watchdog" default="0.0"/>
  <arg name="exclusive" default="true"/>
  <arg name="clock_max_drift" default="0.02"/>
  <arg name="description" default="true"/>
  <arg name="manager" default="gimbal_manager"/>
  <arg name="start_manager" default="true"/>

  <include if="$(arg description)" file="$(find robobim)/launch/description.launch"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)"
        args="manager" output="screen"/>

  <group ns="gimbal">
    <node pkg="nodelet" type="nodelet" name="driver" output="screen"
          args="load robobim/GimbalDriver /$(arg manager)">
      <rosparam command="load" file="$(arg params)"/>
      <param name="port" value="$(arg port)"/>
      <param name="baud" value="$(arg baud)"/>
      <param name="exclusive" value="$(arg exclusive)"/>
      <param name="command_watchdog" value="$(arg command_watchdog)"/>
      <param name="clock_max_drift" value="$(arg clock_max_drift)"/>
      <param name="robot_config" value="$(find robobim)/config/robot.yaml"/>
    </node>
  </group>
</launch>
