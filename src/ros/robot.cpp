#include "robobim/ros/robot.h"

#include "robobim/common/file_io.h"

#include <ros/console.h>

#include <stdexcept>

namespace robobim {
namespace ros_adapter {

std::string LoadedRobot::describe() const {
  std::string s = "robot '" + model.name() + "' from " + urdf_source + " + " + robot_config;
  if (!calibration.source.empty())
    s += ", calibrated by " + calibration.source + " (" + std::to_string(calibration.mounts.size()) + " mounts)";
  return s;
}

LoadedRobot loadRobot(const ros::NodeHandle& nh, const ros::NodeHandle& pnh) {
  LoadedRobot r;
  std::string urdf_xml, urdf_file;
  pnh.param<std::string>("urdf_file", urdf_file, "");
  // The robot_description in use (possibly a calibrated URDF) wins over the file.
  if (nh.getParam("robot_description", urdf_xml) && !urdf_xml.empty()) {
    r.urdf_source = "robot_description";
  } else {
    if (urdf_file.empty())
      throw std::runtime_error("neither robot_description nor ~urdf_file is set (the URDF, urdf/robobim.urdf)");
    urdf_xml = readFile(urdf_file, "URDF (~urdf_file)");
    r.urdf_source = urdf_file;
  }
  if (!pnh.getParam("robot_config", r.robot_config) || r.robot_config.empty()) {
    // The old name of the parameter in some nodelets; accepted, with a hint.
    if (pnh.getParam("robot_yaml", r.robot_config) && !r.robot_config.empty())
      ROS_WARN_STREAM(pnh.getNamespace() << ": ~robot_yaml is deprecated, use ~robot_config");
    else
      throw std::runtime_error("~robot_config (config/robot.yaml) is not set");
  }
  r.model = RobotModel::fromStrings(urdf_xml, readFile(r.robot_config, "robot config (~robot_config)"),
                                    r.urdf_source + " + " + r.robot_config);
  std::string calibration_file;
  pnh.param<std::string>("calibration_file", calibration_file, "");
  if (!calibration_file.empty()) {
    r.calibration = CalibrationFile::load(calibration_file, &r.model);
    r.calibration.applyTo(&r.model);
  }
  return r;
}

}  // namespace ros_adapter
}  // namespace robobim
