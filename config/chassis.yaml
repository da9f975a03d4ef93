# robobim/ChassisDriver (launch/chassis.launch, docs/chassis.md). The
# chassis geometry and its limits are not here: wheelbase, track, steering,
# speed and acceleration limits come from config/robot.yaml (the ceiling),
# the wheel intrinsics from ~calibration_file. The transport (~port or
# ~interface) and ~profile are set by the launch file.
keepalive_rate: 50       # [Hz] motion frames, >= 20 (zero outside ENABLED)
cmd_vel_timeout: 0.15    # [s] command -> 0 this long after the last valid cmd_vel (<= 0.2)
status_timeout: 0.1      # [s] no valid status frame this long -> zero + FAULT (latched)
enable_timeout: 1.0      # [s] the chassis must report a drive mode this soon after enable
reopen_interval: 0.5     # [s] between attempts to open a lost port / socket
estop_repeat: 1.0        # [s] the profile's estop frames are repeated while latched
wheel_error: 0.0001      # [m] odometry: variance of a wheel's displacement = wheel_error * |d|
speed_sigma: 0.02        # [m/s] odometry twist standard deviation
yaw_rate_sigma: 0.02     # [rad/s]
max_odom_step: 0.5       # [m] a larger wheel step in one status cycle is refused (counter reset)
reset_integrators: true  # send the profile's reset_integrators after each (re)connect
serial_baud: 115200      # slcan adapter's serial rate (USB CDC adapters ignore it)
odom_frame: odom
base_frame: base_link
publish_tf: true         # TF odom -> base_link from the wheel odometry
auto_enable: false       # true: enable once at the first link-up (never after ESTOP/FAULT)
# dynamic_reconfigure (cfg/Chassis.cfg): live limits, clamped to robot.yaml's
max_speed: 1.5           # [m/s]
max_reverse_speed: 0.5   # [m/s]
max_acceleration: 1.0    # [m/s^2]
max_deceleration: 1.5    # [m/s^2]
max_steering_angle: 0.5236  # [rad]
max_steering_rate: 1.0   # [rad/s]
