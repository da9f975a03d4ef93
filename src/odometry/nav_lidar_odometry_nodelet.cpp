// robobim/NavLidarOdometry: /nav_scan -> nav_msgs/Odometry with the match
// covariance, of the nav_laser frame (default) or, with ~base_frame set, of
// base_link through the robot model's (calibrated) nav_laser mount. Frame
// ~odom_frame (default "nav_odom"). Thin: the matcher is robobim_odometry's
// NavLidarOdometry (ROS-free). A rejected scan is logged (throttled) and
// skipped; the odometry keeps its state.
#include "robobim/odometry/nav_lidar_odometry.h"
#include "robobim/ros/conversions.h"
#include "robobim/ros/parameters.h"
#include "robobim/ros/robot.h"

#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>

#include <memory>

namespace robobim {
namespace odometry {

namespace ra = ros_adapter;

class NavLidarOdometryNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    NavOdometryOptions o;
    ra::loadConfig(pnh, &o);
    pnh.param<std::string>("odom_frame", odom_frame_, "nav_odom");
    pnh.param<std::string>("base_frame", base_frame_, "");
    if (!base_frame_.empty()) {
      try {
        const ra::LoadedRobot robot = ra::loadRobot(nh, pnh);
        base_T_nav_ = robot.model.linkPose("nav_laser");
        NODELET_INFO("NavLidarOdometry: odometry of %s via nav_laser at (%.4f, %.4f, %.4f); %s", base_frame_.c_str(),
                     base_T_nav_.translation().x(), base_T_nav_.translation().y(), base_T_nav_.translation().z(),
                     robot.describe().c_str());
      } catch (const std::exception& e) {
        NODELET_FATAL("NavLidarOdometry: ~base_frame '%s' needs the robot model: %s; not running",
                      base_frame_.c_str(), e.what());
        return;
      }
    }
    odo_ = std::make_unique<NavLidarOdometry>(o);
    pub_ = nh.advertise<nav_msgs::Odometry>("nav_lidar_odom", 50);
    sub_ = nh.subscribe("nav_scan", 20, &NavLidarOdometryNodelet::onScan, this);
  }

  void onScan(const sensor_msgs::LaserScan::ConstPtr& msg) {
    LaserScan2D s;
    const std::string bad = ra::fromMsg(*msg, &s);
    const NavOdometryResult r = bad.empty() ? odo_->process(s) : NavOdometryResult();
    if (!r.ok) {
      NODELET_WARN_THROTTLE(2.0, "NavLidarOdometry: scan at %.3f: %s", msg->header.stamp.toSec(),
                            bad.empty() ? r.message.c_str() : bad.c_str());
      return;
    }
    // Covariance of the scan-to-submap increment (x, y, yaw in the scan's
    // frame) into the 6x6 row-major layout; z, roll, pitch are not measured.
    double cov[36] = {0};
    const int map[3] = {0, 1, 5};
    for (int k : {2, 3, 4}) cov[k * 6 + k] = 1e6;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) cov[map[i] * 6 + map[j]] = r.covariance(i, j);
    Eigen::Isometry3d pose = poseFromPlanar(r.pose);
    Eigen::Vector3d twist = r.velocity;  // (vx, vy, w) in the child frame
    std::string child = msg->header.frame_id;
    if (!base_frame_.empty()) {
      // The base's odometry, starting where the base is when the nav_laser's
      // odometry starts: odom_T_base = T_bn * nav_odom_T_nav * T_bn^-1.
      pose = base_T_nav_ * pose * base_T_nav_.inverse();
      twist = adjointPlanar(planarFromPose(base_T_nav_)) * twist;
      child = base_frame_;
    }
    pub_.publish(ra::toOdometryMsg(pose, {twist.x(), twist.y(), 0}, {0, 0, twist.z()}, msg->header.stamp,
                                   odom_frame_, child, cov));
  }

  std::unique_ptr<NavLidarOdometry> odo_;
  std::string odom_frame_, base_frame_;
  Eigen::Isometry3d base_T_nav_ = Eigen::Isometry3d::Identity();
  ros::Publisher pub_;
  ros::Subscriber sub_;
};

}  // namespace odometry
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::odometry::NavLidarOdometryNodelet, nodelet::Nodelet)
