# A calibration.yaml whose mounts are visibly off the URDF (nav_laser
# 0.60 0 1.07, gimbal_base 0.15 0 1.03, payload_bay_link), for
# calibrated_robot.test: every nodelet that loads the robot must run on these.
nav_laser: {xyz: [0.65, 0.02, 1.07], rpy: [0.0, 0.0, 0.05]}
gimbal_base: {xyz: [0.12, -0.03, 1.03], rpy: [0.0, 0.01, 0.0]}
payload_bay_link: {xyz: [0.50, 0.0, 0.38]}   # 20 cm forward: the footprint grows 10 cm at the front
gimbal_zero_offset: 0.01
time_offsets: {velodyne_points: -0.002, gimbal: 0.003}
