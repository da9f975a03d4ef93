// The kinematic chain from base_link to a LiDAR frame, with the gimbal joint
// (if the LiDAR rides on it) as the only moving part:
//
//   T_base_sensor(beta) = T_base_joint · R(axis, beta) · T_joint_sensor
//
// where T_base_joint is the gimbal mount (base_link -> gimbal_base) times the
// joint origin, and beta is the TRUE joint angle. Built from the URDF via
// RobotModel, optionally with a calibration file on top; nothing is
// hard-coded (the calibration file, common/calibration_file.h, is applied to
// the RobotModel before the chain is built). ROS-free.
#pragma once

#include <Eigen/Geometry>

#include <string>

namespace robobim {
class RobotModel;

namespace deskew {

struct SensorChain {
  std::string sensor_frame;  // e.g. velodyne
  bool on_gimbal = false;    // false: a fixed LiDAR, the joint terms are unused
  Eigen::Isometry3d base_T_joint = Eigen::Isometry3d::Identity();    // joint frame at beta = 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();                   // unit, joint frame
  Eigen::Isometry3d joint_T_sensor = Eigen::Isometry3d::Identity();  // gimbal child link -> sensor

  Eigen::Isometry3d baseTSensor(double beta_true) const;

  // Chain of `sensor_frame` in the robot model. Throws std::runtime_error when
  // the frame is not a link of the model.
  static SensorChain fromRobotModel(const RobotModel& model, const std::string& sensor_frame);
};

}  // namespace deskew
}  // namespace robobim
