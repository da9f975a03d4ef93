#include "robobim/ros/robot.h"

#include "robobim/common/file_io.h"
#include "robobim/common/geometry.h"

#include <ros/console.h>
#include <ros/names.h>
#include <ros/ros.h>

#include <stdexcept>

namespace robobim {
namespace ros_adapter {

std::string LoadedRobot::describe() const {
  std::string s = "robot '" + model.name() + "' from " + urdf_source + " + " + robot_config;
  if (!calibration.source.empty())
    s += ", calibrated by " + calibration.source + " (" + std::to_string(calibration.mounts.size()) + " mounts)";
  return s;
}

namespace {

// `name` in `ns` or the nearest namespace above it (what NodeHandle::searchParam
// is for; it found nothing from a standalone nodelet's handle in the root
// namespace, robobim_ros 2026-12).
bool findUpwards(std::string ns, const std::string& name, std::string* value) {
  if (ns.empty()) ns = "/";
  for (;;) {
    if (ros::param::get(ros::names::append(ns, name), *value)) return true;
    if (ns == "/") return false;
    ns = ros::names::parentNamespace(ns);
  }
}

}  // namespace

LoadedRobot loadRobot(const ros::NodeHandle& nh, const ros::NodeHandle& pnh) {
  LoadedRobot r;
  std::string urdf_xml, urdf_file;
  pnh.param<std::string>("urdf_file", urdf_file, "");
  // The robot_description in use (possibly a calibrated URDF) wins over the
  // file; it is searched up the namespace tree (a nodelet's handle lives in
  // its manager's namespace).
  // Without ~urdf_file, robot_description may still be on its way (another
  // roslaunch, e.g. the simulator's, sets it while this one starts): wait up
  // to ~robot_description_timeout [s, wall] for it.
  double timeout = 5.0;
  pnh.param("robot_description_timeout", timeout, timeout);
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(urdf_file.empty() ? timeout : 0.0);
  bool found = false;
  for (bool waited = false;; waited = true) {
    found = findUpwards(nh.getNamespace(), "robot_description", &urdf_xml) && !urdf_xml.empty();
    if (found || ros::WallTime::now() >= deadline || !ros::ok()) break;
    if (!waited) ROS_INFO_STREAM(pnh.getNamespace() << ": waiting up to " << timeout << " s for robot_description");
    ros::WallDuration(0.1).sleep();
  }
  if (found) {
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
  publishRobotModel(pnh, r);
  return r;
}

void publishRobotModel(const ros::NodeHandle& pnh, const LoadedRobot& r) {
  XmlRpc::XmlRpcValue v;
  v["urdf"] = r.urdf_source;
  v["robot_config"] = r.robot_config;
  v["calibration_file"] = r.calibration.source;
  XmlRpc::XmlRpcValue& mounts = v["mounts"];
  for (const std::string& link : r.model.links()) {
    if (r.model.parentLink(link).empty()) continue;
    const Eigen::Isometry3d T = r.model.jointOrigin(link);
    const Eigen::Vector3d rpy = rpyFromRotation(T.linear());
    XmlRpc::XmlRpcValue& m = mounts[link];
    for (int i = 0; i < 3; ++i) {
      m[i] = T.translation()[i];
      m[i + 3] = rpy[i];
    }
  }
  XmlRpc::XmlRpcValue& fp = v["footprint"];
  const auto poly = r.model.footprintPolygon();
  for (size_t i = 0; i < poly.size(); ++i) {
    fp[static_cast<int>(i)][0] = poly[i].x();
    fp[static_cast<int>(i)][1] = poly[i].y();
  }
  pnh.setParam("robot_model", v);
}

}  // namespace ros_adapter
}  // namespace robobim
