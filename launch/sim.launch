<!--
  The simulator (docs/sim.md): robobim/Simulator in a nodelet manager on sim
  time, the robot description (robot_state_publisher driven by the simulated
  /gimbal/joint_states), a gimbal commander, optionally the scripted route
  driver, a rosbag recorder and rviz.

  Args:
    world              world file (YAML of DESIGN.md or a PLY/OBJ/STL mesh)
    true_mounts        YAML with the true mounts/offsets ("" = nominal; docs/interfaces.md)
    seed               noise seed (runs are deterministic for a seed and a command sequence)
    noise              false: all sensors noise-free (geometry checks)
    real_time_factor   1 = real time, 0 = as fast as possible
    duration           [s] of sim time after which the simulator stops ROS (0 = run on)
    gimbal_model       gimbal axis: firmware (the STM32 firmware's control code on its plant
                       model, default) | simple (the simulator's own model)
    gimbal             what the gimbal commander sends: sweep, hold, angle, none
    sweep_min sweep_max sweep_rate gimbal_angle   [rad, rad/s]
    route              true: drive the world's route: with pure pursuit
    route_speed        [m/s]
    rpm timing packets VLP-32C: 300..1200 rpm; velodyne | thesis timing; per-packet clouds
    truth_points       also publish /sim/ground_truth/points (noise-free world-frame hits)
    record bag         record all sensor topics and ground truth to `bag` (robobim/BagRecorder
                       in the simulator's manager: nothing lost at kHz rates); with route,
                       the route starts once the recorder reports sim/recorder_ready
    rviz               open rviz (needs a display)
    chassis            sim: the simulator takes /cmd_vel and publishes /wheel_odom itself;
                       can: the whole chain through the real chassis driver (docs/chassis.md):
                       /cmd_vel -> robobim/ChassisDriver -> slcan on a pty -> robobim/ChassisSim
                       (legacy RMP protocol) -> the simulator's chassis, and its wheels back
                       as status frames -> the driver's /wheel_odom and TF odom -> base_link
-->
<launch>
  <arg name="world" default="$(find robobim)/config/worlds/single_room.yaml"/>
  <arg name="true_mounts" default=""/>
  <arg name="seed" default="1"/>
  <arg name="noise" default="true"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="duration" default="0"/>
  <arg name="gimbal_model" default="firmware"/>
  <arg name="gimbal" default="sweep"/>
  <arg name="sweep_min" default="-1.0472"/>
  <arg name="sweep_max" default="1.0472"/>
  <arg name="sweep_rate" default="0.5236"/>
  <arg name="gimbal_angle" default="0.0"/>
  <arg name="route" default="false"/>
  <arg name="route_speed" default="0.6"/>
  <arg name="route_pose_source" default="odom"/>
  <arg name="rpm" default="600"/>
  <arg name="timing" default="velodyne"/>
  <arg name="packets" default="false"/>
  <arg name="truth_points" default="false"/>
  <arg name="record" default="false"/>
  <arg name="bag" default="$(optenv ROS_HOME /tmp)/robobim_sim.bag"/>
  <arg name="rviz" default="false"/>
  <arg name="manager" default="sim_manager"/>
  <arg name="chassis" default="sim"/>

  <param name="use_sim_time" value="true"/>

  <include file="$(find robobim)/launch/description.launch"/>

  <node pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"
        required="true"/>

  <node pkg="nodelet" type="nodelet" name="simulator" args="load robobim/Simulator $(arg manager)"
        output="screen" required="true">
    <rosparam command="load" file="$(find robobim)/config/sim.yaml"/>
    <param name="package_dir" value="$(find robobim)"/>
    <param name="world" value="$(arg world)"/>
    <param name="true_mounts" value="$(arg true_mounts)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="noise" value="$(arg noise)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="gimbal_model" value="$(arg gimbal_model)"/>
    <param name="truth_points" value="$(arg truth_points)"/>
    <param name="velodyne/rpm" value="$(arg rpm)"/>
    <param name="velodyne/timing" value="$(arg timing)"/>
    <param name="velodyne/packets" value="$(arg packets)"/>
    <remap if="$(eval arg('chassis') == 'can')" from="cmd_vel" to="sim/chassis/cmd_vel"/>
    <remap if="$(eval arg('chassis') == 'can')" from="wheel_odom" to="sim/chassis/wheel_odom"/>
    <param if="$(eval arg('chassis') == 'can')" name="publish_odom_tf" value="false"/>
  </node>

  <include if="$(eval arg('chassis') == 'can')" file="$(find robobim)/launch/chassis.launch">
    <arg name="sim" value="true"/>
    <arg name="sim_mode" value="bridge"/>
    <arg name="port" value="$(optenv ROS_HOME /tmp)/robobim_sim_chassis.tty"/>
    <arg name="auto_enable" value="true"/>
    <arg name="description" value="false"/>
    <arg name="manager" value="$(arg manager)"/>
    <arg name="start_manager" value="false"/>
  </include>

  <node if="$(eval arg('gimbal') != 'none')" pkg="nodelet" type="nodelet" name="gimbal_commander"
        args="load robobim/GimbalCommander $(arg manager)">
    <param name="mode" value="$(arg gimbal)"/>
    <param name="angle" value="$(arg gimbal_angle)"/>
    <param name="sweep_min" value="$(arg sweep_min)"/>
    <param name="sweep_max" value="$(arg sweep_max)"/>
    <param name="sweep_rate" value="$(arg sweep_rate)"/>
    <param name="rate" value="5.0"/>
  </node>

  <node if="$(arg route)" pkg="nodelet" type="nodelet" name="route_driver"
        args="load robobim/RouteDriver $(arg manager)" output="screen">
    <param name="world" value="$(arg world)"/>
    <param name="speed" value="$(arg route_speed)"/>
    <param name="pose_source" value="$(arg route_pose_source)"/>
    <param name="wait_for_recorder" value="$(arg record)"/>
  </node>

  <node if="$(arg record)" pkg="nodelet" type="nodelet" name="record"
        args="load robobim/BagRecorder $(arg manager)">
    <param name="bag" value="$(arg bag)"/>
    <param name="compression" value="lz4"/>
    <rosparam param="topics">[/clock, /tf, /tf_static, /cmd_vel, /imu/data, /wheel_odom, /nav_scan,
      /velodyne_points, /gimbal/command, /gimbal/joint_states, /gimbal/status,
      /sim/ground_truth/odom, /sim/ground_truth/gimbal, /sim/ground_truth/extrinsics,
      /sim/ground_truth/points, /sim/collisions, /sim/route_done, /diagnostics]</rosparam>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find robobim)/rviz/sim.rviz"/>
</launch>
