<!--
  Calibration drive (issue 7, docs/calibration.md): drives the robot through
  the calibration manoeuvre - figure-eights (two loops of `radius`, so it
  turns both ways), speed varying +-30 %, the gimbal held at 0, -20, +20 deg
  for `hold_time` s each - records the bag that `robobim calibrate` reads
  (bag mode), and exits when done (robobim/CalibrationDrive is required="true"
  and ends its process after stopping the robot).

    roslaunch robobim calibration_drive.launch bag:=/tmp/calib.bag
    then scripts/robobim calibrate on /tmp/calib.bag (command: docs/calibration.md)

  sim:=true (default): the simulator (sim.launch, gimbal commander off) with
  the drive and a robobim/BagRecorder in its nodelet manager; the drive
  starts once the recorder records and uses /wheel_odom only (no ground
  truth), as on the robot. The manager ends when the drive is done, the
  recorder closes the bag on unload.

  sim:=false: THE REAL ROBOT DRIVES BY ITSELF. The same drive as a standalone
  nodelet on /cmd_vel (bring up the chassis, the gimbal driver and both
  LiDARs first) and `rosbag record` of the same topics. It needs an empty
  floor of about (8 radius + 2) x (4 radius + 2) m (18 x 10 m at the default
  2 m) around the start pose, the first loop to the robot's right, and a
  person at the emergency stop. It refuses to move unless confirm:=true.
  Never run by any test.

  Args:
    sim              true: simulator, false: the real robot (needs confirm:=true)
    confirm          false | true: the area is clear and the e-stop is in hand (sim:=false)
    bag              output bag (default ~/.ros/calibration_drive.bag)
    duration         [s] of manoeuvre (default 180: ~3.5 figure-eights at 0.5 m/s)
    world            simulator world (default the calibration bay)
    true_mounts      simulator's true mounts/offsets ("" = the URDF's nominal ones)
    real_time_factor simulator: 1 = real time, 0 = as fast as possible
    seed noise       simulator noise seed, noise on/off
    velodyne         simulator: false = no gimbal LiDAR (wheels + nav LiDAR calibration only)
    speed speed_variation radius hold_time gimbal_angles   the manoeuvre ([m/s], [-], [m], [s], [rad] list)
-->
<launch>
  <arg name="sim" default="true"/>
  <arg name="confirm" default="false"/>
  <arg name="bag" default="$(env HOME)/.ros/calibration_drive.bag"/>
  <arg name="duration" default="180"/>
  <arg name="world" default="$(find robobim)/config/worlds/calibration_bay.yaml"/>
  <arg name="true_mounts" default="$(find robobim)/config/calibration/true_mounts_example.yaml"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="seed" default="1"/>
  <arg name="noise" default="true"/>
  <arg name="velodyne" default="true"/>
  <arg name="speed" default="0.5"/>
  <arg name="speed_variation" default="0.3"/>
  <arg name="radius" default="2.0"/>
  <arg name="hold_time" default="12.0"/>
  <arg name="gimbal_angles" default="[0.0, -0.35, 0.35]"/>
  <arg name="manager" default="sim_manager"/>

  <!-- What robobim calibrate needs (/wheel_odom, /nav_scan, /velodyne_points,
       /gimbal/joint_states) plus what explains a run; the simulator's ground truth on the sim. -->
  <arg name="topics" value="/wheel_odom /nav_scan /velodyne_points /gimbal/joint_states /gimbal/status
                            /gimbal/command /cmd_vel /tf_static /calibration_drive/done"/>

  <group if="$(arg sim)">
    <include file="$(find robobim)/launch/sim.launch">
      <arg name="world" value="$(arg world)"/>
      <arg name="true_mounts" value="$(arg true_mounts)"/>
      <arg name="real_time_factor" value="$(arg real_time_factor)"/>
      <arg name="seed" value="$(arg seed)"/>
      <arg name="noise" value="$(arg noise)"/>
      <arg name="gimbal" value="none"/>
      <arg name="record" value="false"/>
      <arg name="manager" value="$(arg manager)"/>
      <!-- Backstop only: the drive ends the run long before. -->
      <arg name="duration" value="$(eval float(arg('duration')) + 120)"/>
    </include>
    <param name="simulator/velodyne/enabled" value="$(arg velodyne)"/>
    <param name="simulator/imu/enabled" value="false"/>

    <node pkg="nodelet" type="nodelet" name="calibration_record"
          args="load robobim/BagRecorder $(arg manager)">
      <param name="bag" value="$(arg bag)"/>
      <param name="compression" value="lz4"/>
      <param name="ready_topic" value="/wheel_odom"/>
      <rosparam param="topics" subst_value="true">[/wheel_odom, /nav_scan, /velodyne_points, /gimbal/joint_states,
        /gimbal/status, /gimbal/command, /cmd_vel, /tf_static, /calibration_drive/done,
        /sim/ground_truth/odom, /sim/ground_truth/gimbal, /sim/ground_truth/extrinsics, /sim/collisions]</rosparam>
    </node>

    <node pkg="nodelet" type="nodelet" name="calibration_drive"
          args="load robobim/CalibrationDrive $(arg manager)" output="screen" required="true">
      <param name="sim" value="true"/>
      <param name="wait_for_recorder" value="true"/>
      <param name="duration" value="$(arg duration)"/>
      <param name="speed" value="$(arg speed)"/>
      <param name="speed_variation" value="$(arg speed_variation)"/>
      <param name="radius" value="$(arg radius)"/>
      <param name="hold_time" value="$(arg hold_time)"/>
      <rosparam param="gimbal_angles" subst_value="true">$(arg gimbal_angles)</rosparam>
    </node>
  </group>

  <group unless="$(arg sim)">
    <node pkg="rosbag" type="record" name="calibration_record" output="screen"
          args="--lz4 --buffsize 1024 --chunksize 4096 -O $(arg bag) $(arg topics)"/>
    <node pkg="nodelet" type="nodelet" name="calibration_drive"
          args="standalone robobim/CalibrationDrive" output="screen" required="true">
      <param name="sim" value="false"/>
      <param name="confirm" value="$(arg confirm)"/>
      <param name="duration" value="$(arg duration)"/>
      <param name="speed" value="$(arg speed)"/>
      <param name="speed_variation" value="$(arg speed_variation)"/>
      <param name="radius" value="$(arg radius)"/>
      <param name="hold_time" value="$(arg hold_time)"/>
      <param name="start_delay" value="3.0"/>
      <rosparam param="gimbal_angles" subst_value="true">$(arg gimbal_angles)</rosparam>
    </node>
  </group>
</launch>
