<!-- Nodelets of the robobim package. One <library> per module library; every class is
     robobim::<module>::<Name>Nodelet. -->
<class_libraries>
  <library path="lib/librobobim_deskew_nodelet">
    <class name="robobim/Deskew" type="robobim::deskew::DeskewNodelet"
           base_class_type="nodelet::Nodelet">
      <description>Gimbal-aware per-point motion compensation of LiDAR sweeps: every point moved
        with the robot pose and the gimbal angle at its own firing time (docs/deskew.md).</description>
    </class>
    <class name="robobim/CloudAccumulator" type="robobim::deskew::CloudAccumulatorNodelet"
           base_class_type="nodelet::Nodelet">
      <description>Accumulates deskewed sweeps into one voxel-thinned cloud in map (bounded memory)
        and writes it as PLY and PCD on the ~save service and on shutdown.</description>
    </class>
  </library>
  <library path="lib/librobobim_deskew_bench_nodelets">
    <class name="robobim/DeskewLatencyProbe" type="robobim::deskew::DeskewLatencyProbeNodelet"
           base_class_type="nodelet::Nodelet">
      <description>Benchmark tool: publishes analytic sweeps and motion streams and measures the
        publish -> robobim/Deskew -> subscribe latency in one manager (scripts/bench deskew).</description>
    </class>
  </library>
  <library path="lib/librobobim_odometry_nodelets">
    <class name="robobim/NavLidarOdometry" type="robobim::odometry::NavLidarOdometryNodelet"
           base_class_type="nodelet::Nodelet">
      <description>2D odometry of the navigation LiDAR: /nav_scan (deskewed, correlative search +
        Ceres point-to-line against a keyframe submap) to nav_msgs/Odometry /nav_lidar_odom
        with the match covariance (docs/calibration.md).</description>
    </class>
    <class name="robobim/GimbalLidarOdometry" type="robobim::odometry::GimbalLidarOdometryNodelet"
           base_class_type="nodelet::Nodelet">
      <description>3D odometry of the gimbal LiDAR: deskewed sweeps (deskew/points_base) or raw
        /velodyne_points + gimbal joint states (held or sweeping), point-to-plane against a
        keyframe submap, to nav_msgs/Odometry /gimbal_lidar_odom with the 6x6 match covariance,
        optional TF, diagnostics (docs/calibration.md).</description>
    </class>
  </library>
  <library path="lib/librobobim_filtering_nodelet">
    <class name="robobim/FilterChain" type="robobim::filtering::FilterChainNodelet"
           base_class_type="nodelet::Nodelet">
      <description>Point-cloud filter chain configured in YAML: finite points, self-filter
        (URDF collision shapes at each point's time), range limits, voxel grid,
        statistical and radius outlier removal. Keeps intensity, ring and time.</description>
    </class>
  </library>
  <library path="lib/librobobim_quality_nodelet">
    <class name="robobim/ScanQuality" type="robobim::quality::ScanQualityNodelet"
           base_class_type="nodelet::Nodelet">
      <description>Scan quality of the accumulated cloud per planar surface (density,
        coverage, holes, Ripley-L uniformity) as robobim/ScanQuality, an rviz heat map and
        quality.json; service ~compute_scan_parameters gives the optimal speed, gimbal rate
        and sweep for a wall distance.</description>
    </class>
  </library>
  <library path="lib/librobobim_sim_nodelets">
    <class name="robobim/Simulator" type="robobim::sim::SimulatorNodelet" base_class_type="nodelet::Nodelet">
      <description>Bullet-based simulator of the whole robot: publishes /clock, the VLP-32C
        gimbal LiDAR, RPLiDAR S2, IMU, wheel odometry, gimbal joint states and status, TF and
        ground truth; takes /cmd_vel and /gimbal/command (docs/sim.md).</description>
    </class>
    <class name="robobim/RouteDriver" type="robobim::sim::RouteDriverNodelet" base_class_type="nodelet::Nodelet">
      <description>Drives a simulator world's scripted route with pure pursuit on /cmd_vel.</description>
    </class>
    <class name="robobim/GimbalCommander" type="robobim::sim::GimbalCommanderNodelet" base_class_type="nodelet::Nodelet">
      <description>Repeats one robobim/GimbalCommand (e.g. a sweep) at a fixed rate.</description>
    </class>
    <class name="robobim/BagRecorder" type="robobim::sim::BagRecorderNodelet" base_class_type="nodelet::Nodelet">
      <description>Records topics to a rosbag from inside a nodelet manager, with deep queues
        (no bursts lost at kHz rates faster than real time, unlike rosbag record's 100).</description>
    </class>
  </library>
  <library path="lib/librobobim_gimbal_nodelet">
    <class name="robobim/JointSweep" type="robobim::gimbal::JointSweepNodelet"
           base_class_type="nodelet::Nodelet">
      <description>Publishes sensor_msgs/JointState for the gimbal joint sweeping
        between two angles (bring-up and rviz checks without hardware).</description>
    </class>
    <class name="robobim/GimbalDriver" type="robobim::gimbal::GimbalDriverNodelet"
           base_class_type="nodelet::Nodelet">
      <description>Gimbal MCU driver: robobim/GimbalCommand to the serial protocol,
        telemetry to sensor_msgs/JointState (MCU sample time mapped to ROS time),
        robobim/GimbalStatus and diagnostics; survives unplug/replug.</description>
    </class>
  </library>
  <library path="lib/librobobim_planning_nodelet">
    <class name="robobim/Planner" type="robobim::planning::PlannerNodelet"
           base_class_type="nodelet::Nodelet">
      <description>Kinodynamic RRT* + state-lattice planner for the Ackermann chassis on
        nav_msgs/OccupancyGrid, with a trajectory tracker publishing /cmd_vel. Goals from
        /move_base_simple/goal or the ~plan_path service (robobim/PlanPath).</description>
    </class>
  </library>
  <library path="lib/librobobim_calibration_nodelets">
    <class name="robobim/CalibrationDrive" type="robobim::calibration::CalibrationDriveNodelet"
           base_class_type="nodelet::Nodelet">
      <description>Calibration manoeuvre on /cmd_vel, closed loop on /wheel_odom: figure-eights
        both ways with varying speed, gimbal holds at several angles on /gimbal/command; stops,
        publishes calibration_drive/done and ends the process when done
        (launch/calibration_drive.launch, docs/calibration.md).</description>
    </class>
  </library>
  <library path="lib/librobobim_chassis_nodelets">
    <class name="robobim/ChassisDriver" type="robobim::chassis::ChassisDriverNodelet"
           base_class_type="nodelet::Nodelet">
      <description>Segway RMP CAN driver (slcan or SocketCAN, protocol profile in YAML): cmd_vel in with
        the 200 ms watchdog and the robot's limits, wheel_odom and chassis/status out, latched
        e-stop, explicit enable (docs/chassis.md).</description>
    </class>
    <class name="robobim/ChassisSim" type="robobim::chassis::ChassisSimNodelet"
           base_class_type="nodelet::Nodelet">
      <description>Simulated chassis speaking a protocol profile over slcan on a pty (the simulator's
        chassis model, or a bridge to robobim/Simulator for sim.launch chassis:=can).</description>
    </class>
  </library>
  <library path="lib/librobobim_slam_nodelet">
    <class name="robobim/Slam" type="robobim::slam::SlamNodelet"
           base_class_type="nodelet::Nodelet">
      <description>2D pose-graph SLAM on /nav_scan with /wheel_odom (+ /imu/data): TF map -> odom,
        /map (whole floor), /map_local, /slam/loop_closure, graph markers, diagnostics;
        ~save_map, ~save_state, ~load_state, localisation-only mode (docs/slam.md).</description>
    </class>
  </library>
</class_libraries>
