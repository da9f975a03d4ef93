// The robot model for every nodelet and tool, from one parameter set applied
// identically everywhere (issue 12):
//   robot_description   (node handle) the URDF in use, or
//   ~urdf_file          a URDF file when robot_description is not set
//   ~robot_config       config/robot.yaml (chassis limits, gimbal limits)
//   ~calibration_file   optional calibration.yaml (robobim calibrate): its
//                       mounts replace the URDF's
// A nodelet that needs the robot calls loadRobotModel() and nothing else.
#pragma once

#include "robobim/common/calibration_file.h"
#include "robobim/common/robot_model.h"

#include <ros/node_handle.h>

#include <string>

namespace robobim {
namespace ros_adapter {

struct LoadedRobot {
  RobotModel model;              // with the calibration's mounts applied
  CalibrationFile calibration;   // empty when ~calibration_file is not set
  std::string urdf_source;       // "robot_description" or the file
  std::string robot_config;      // the robot.yaml path
  std::string describe() const;  // one line for the start-up log
};

// Throws std::runtime_error naming the parameter or file that is missing or bad.
// Without ~urdf_file it waits up to ~robot_description_timeout (5 s wall) for
// robot_description to appear (another roslaunch may be setting it).
// On success the model in use is published as the private parameter
// ~robot_model {urdf, robot_config, calibration_file, mounts: {link: [x, y, z,
// roll, pitch, yaw]}, footprint: [[x, y], ...]}, so a user (and the tests)
// can see which mounts a nodelet runs on.
LoadedRobot loadRobot(const ros::NodeHandle& nh, const ros::NodeHandle& pnh);
void publishRobotModel(const ros::NodeHandle& pnh, const LoadedRobot& robot);
inline RobotModel loadRobotModel(const ros::NodeHandle& nh, const ros::NodeHandle& pnh) {
  return loadRobot(nh, pnh).model;
}

}  // namespace ros_adapter
}  // namespace robobim
