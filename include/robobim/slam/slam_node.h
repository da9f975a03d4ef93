// The ROS-free part of the robobim/Slam nodelet: its parameters beyond
// SlamConfig (frames, output rates, the input watchdogs, the state to load
// at start), so that their defaults live here once (issue 12) and
// config/slam.yaml is checked against them (test_config_defaults).
#pragma once

#include <string>
#include <utility>

namespace robobim {
namespace slam {

struct SlamNodeConfig {
  std::string map_frame = "map", odom_frame = "odom";
  std::string laser_link = "nav_laser";   // the nav LiDAR's link in the robot model
  std::string imu_link = "imu_link";
  double tf_rate = 30.0;                  // [Hz] map -> odom
  double map_rate = 0.5;                  // [Hz] /map, the whole floor
  double local_map_rate = 2.0;            // [Hz] /map_local
  double local_map_half_size = 8.0;       // [m] half side of /map_local around the robot
  double marker_rate = 1.0;               // [Hz] /slam/graph markers (only with a subscriber)
  double odometry_timeout = 1.0;          // [s] a scan this long after the last /wheel_odom is reported
  double odometry_gap = 0.2;              // [s] a longer gap in /wheel_odom is reported
  std::string state_file;                 // a saved state to load at start ("" = start empty)
  double initial_x = 0, initial_y = 0, initial_yaw = 0;  // base_link in map at start (localisation)

  // "" or the first bad parameter (rates and sizes must be > 0).
  std::string check() const {
    const std::pair<const char*, double> positive[] = {
        {"tf_rate", tf_rate}, {"map_rate", map_rate}, {"local_map_rate", local_map_rate},
        {"local_map_half_size", local_map_half_size}, {"marker_rate", marker_rate},
        {"odometry_timeout", odometry_timeout}, {"odometry_gap", odometry_gap}};
    for (const auto& p : positive)
      if (!(p.second > 0)) return std::string(p.first) + " must be > 0 (is " + std::to_string(p.second) + ")";
    return "";
  }
};

template <class V>
void forEachParameter(SlamNodeConfig& c, V&& v) {
  v("map_frame", c.map_frame);
  v("odom_frame", c.odom_frame);
  v("laser_link", c.laser_link);
  v("imu_link", c.imu_link);
  v("tf_rate", c.tf_rate);
  v("map_rate", c.map_rate);
  v("local_map_rate", c.local_map_rate);
  v("local_map_half_size", c.local_map_half_size);
  v("marker_rate", c.marker_rate);
  v("odometry_timeout", c.odometry_timeout);
  v("odometry_gap", c.odometry_gap);
  v("state_file", c.state_file);
  v("initial_x", c.initial_x);
  v("initial_y", c.initial_y);
  v("initial_yaw", c.initial_yaw);
}

}  // namespace slam
}  // namespace robobim
