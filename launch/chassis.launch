<!--
  Chassis driver (docs/chassis.md): robobim/ChassisDriver in a nodelet
  manager, on an slcan USB-CAN adapter (port) or a SocketCAN interface
  (interface), with a protocol profile. sim:=true also starts the simulated
  chassis (robobim/ChassisSim) on a pty behind `port`, in the same manager:

    roslaunch robobim chassis.launch port:=/dev/ttyACM0            # slcan adapter
    roslaunch robobim chassis.launch interface:=can0               # SocketCAN
    roslaunch robobim chassis.launch sim:=true                     # simulated RMP over slcan
    rosservice call /chassis/enable; rostopic pub /cmd_vel ...

  Args:
    port          slcan adapter's serial device (CANable, USBtin, ...); "" with interface
    interface     SocketCAN interface (ip link set can0 up type can bitrate 500000)
    profile       protocol profile (default: the legacy Segway RMP, config/chassis/rmp_legacy.yaml)
    params        driver parameters (default config/chassis.yaml)
    calibration_file  calibration.yaml with the wheel intrinsics ("" = nominal)
    publish_tf    TF odom -> base_link
    auto_enable   enable once at the first link-up
    sim           start robobim/ChassisSim (standalone model) behind `port`
    sim_mode      standalone | bridge (bridge: driven by robobim/Simulator, see sim.launch chassis:=can)
    description   start description.launch (robot_description)
    manager       nodelet manager name; start_manager:=false to load into an existing one
  Topics: cmd_vel (in), chassis/estop (in, std_msgs/Bool), wheel_odom, chassis/status, /diagnostics;
  services chassis/enable, chassis/disable, chassis/reset, chassis/estop.
-->
<launch>
  <arg name="sim" default="false"/>
  <arg name="port" default="$(eval '/tmp/robobim_chassis.tty' if arg('sim') else '/dev/ttyACM0')"/>
  <arg name="interface" default=""/>
  <arg name="profile" default="$(find robobim)/config/chassis/rmp_legacy.yaml"/>
  <arg name="params" default="$(find robobim)/config/chassis.yaml"/>
  <arg name="calibration_file" default=""/>
  <arg name="publish_tf" default="true"/>
  <arg name="auto_enable" default="false"/>
  <arg name="sim_mode" default="standalone"/>
  <arg name="sim_noise" default="true"/>
  <arg name="description" default="true"/>
  <arg name="manager" default="chassis_manager"/>
  <arg name="start_manager" default="true"/>
  <arg name="num_worker_threads" default="4"/>

  <include if="$(arg description)" file="$(find robobim)/launch/description.launch"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)"
        args="manager" output="screen">
    <param name="num_worker_threads" value="$(arg num_worker_threads)"/>
  </node>

  <node if="$(arg sim)" pkg="nodelet" type="nodelet" name="chassis_sim" output="screen"
        args="load robobim/ChassisSim /$(arg manager)">
    <param name="profile" value="$(arg profile)"/>
    <param name="link" value="$(arg port)"/>
    <param name="mode" value="$(arg sim_mode)"/>
    <param name="noise" value="$(arg sim_noise)"/>
    <param name="robot_config" value="$(find robobim)/config/robot.yaml"/>
  </node>

  <node pkg="nodelet" type="nodelet" name="chassis_driver" output="screen"
        args="load robobim/ChassisDriver /$(arg manager)">
    <rosparam command="load" file="$(arg params)"/>
    <param if="$(eval arg('interface') == '')" name="port" value="$(arg port)"/>
    <param unless="$(eval arg('interface') == '')" name="interface" value="$(arg interface)"/>
    <param name="profile" value="$(arg profile)"/>
    <param name="robot_config" value="$(find robobim)/config/robot.yaml"/>
    <param name="calibration_file" value="$(arg calibration_file)"/>
    <param name="publish_tf" value="$(arg publish_tf)"/>
    <param name="auto_enable" value="$(arg auto_enable)"/>
  </node>
</launch>
