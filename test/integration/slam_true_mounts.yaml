# slam_sim.test: the robot's wheels as uncalibrated as the example's
# (radii +0.6 % / -0.5 %, track +1.5 %), every sensor mount nominal, so the
# SLAM on the nominal URDF sees the drift of the wheels and nothing else.
wheel: {left_radius_scale: 1.006, right_radius_scale: 0.995, track_scale: 1.015}
