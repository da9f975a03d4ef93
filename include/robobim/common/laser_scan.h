// A planar LiDAR scan (the navigation LiDAR, RPLiDAR S2), as the cores see
// it: sensor_msgs/LaserScan without ROS. The simulator's scan derives from it,
// and src/ros converts it to and from the message in one place. ROS-free.
#pragma once

#include <vector>

namespace robobim {

struct LaserScan2D {
  double stamp = 0;            // [s] time of ranges[0]
  double angle_min = 0;        // [rad] angle of ranges[0]
  double angle_increment = 0;  // [rad] between samples
  double time_increment = 0;   // [s] between samples (0: all at stamp)
  double scan_time = 0;        // [s] between scans (0: unknown)
  double range_min = 0, range_max = 0;  // [m]
  std::vector<float> ranges;       // [m]; +inf / NaN = no return (REP 117)
  std::vector<float> intensities;  // empty or one per range
};

}  // namespace robobim
