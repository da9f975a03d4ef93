// robobim/GimbalLidarOdometry: 3D odometry of the gimbal LiDAR ->
// nav_msgs/Odometry (~odom_frame, default "gimbal_odom") with the match's 6x6
// covariance, optional TF, diagnostics. Thin: the registration is
// robobim_odometry's GimbalLidarOdometry (ROS-free).
//
// ~input (default "deskewed"):
//   deskewed  subscribes `deskew/points_base` (robobim/Deskew's output in
//             base_link at the sweep stamp, publish_base:=true): already
//             motion-corrected, registered as it is (core deskew off). The
//             pose is that of the cloud's frame.
//   raw       subscribes `velodyne_points` (fields x y z time) and
//             `gimbal/joint_states`: every point is moved into the gimbal's
//             parent link (gimbal_base) with the encoder angle at its firing
//             time (the robot model from robot_description or ~urdf_file,
//             ~robot_config and ~calibration_file),
//             then deskewed at constant velocity and registered (gimbal held
//             or sweeping). The pose is that of the gimbal's parent link.
// A rejected sweep is logged (throttled), counted in the diagnostics and
// skipped; the odometry keeps its state.
#include "robobim/common/pose_buffer.h"
#include "robobim/odometry/gimbal_lidar_odometry.h"
#include "robobim/ros/conversions.h"
#include "robobim/ros/parameters.h"
#include "robobim/ros/point_cloud.h"
#include "robobim/ros/robot.h"

#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_ros/transform_broadcaster.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>

namespace robobim {
namespace odometry {

namespace ra = ros_adapter;

class GimbalLidarOdometryNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    GimbalOdometryOptions o;
    ra::loadConfig(pnh, &o);
    pnh.param<std::string>("input", input_, "deskewed");
    pnh.param<std::string>("odom_frame", odom_frame_, "gimbal_odom");
    pnh.param("publish_tf", publish_tf_, false);
    pnh.param("max_joint_extrapolation", max_joint_extrapolation_, 0.02);
    diagnostics_ = ra::makeDiagnostics(nh, pnh, getName(), "gimbal_lidar_odometry");
    diagnostics_.updater->add("gimbal LiDAR odometry", this, &GimbalLidarOdometryNodelet::diagnose);
    if (input_ == "deskewed") {
      o.deskew = false;  // robobim/Deskew did it with the per-point robot pose and gimbal angle
      sub_cloud_ = nh.subscribe("deskew/points_base", 5, &GimbalLidarOdometryNodelet::onCloud, this);
    } else if (input_ == "raw") {
      o.deskew = true;
      try {
        const ra::LoadedRobot robot = ra::loadRobot(nh, pnh);
        model_ = robot.model;
        NODELET_INFO("GimbalLidarOdometry: %s", robot.describe().c_str());
      } catch (const std::exception& e) {
        last_error_ = std::string("robot model: ") + e.what() + "; not running";
        NODELET_ERROR("GimbalLidarOdometry: %s", last_error_.c_str());
        return;
      }
      pnh.param<std::string>("sensor_frame", sensor_frame_, "");
      sub_joint_ = nh.subscribe("gimbal/joint_states", 200, &GimbalLidarOdometryNodelet::onJoint, this);
      sub_cloud_ = nh.subscribe("velodyne_points", 5, &GimbalLidarOdometryNodelet::onCloud, this);
    } else {
      last_error_ = "~input must be 'deskewed' or 'raw', got '" + input_ + "'; not running";
      NODELET_ERROR("GimbalLidarOdometry: %s", last_error_.c_str());
      return;
    }
    odo_ = std::make_unique<GimbalLidarOdometry>(o);
    pub_ = nh.advertise<nav_msgs::Odometry>("gimbal_lidar_odom", 20);
    if (publish_tf_) tf_ = std::make_unique<tf2_ros::TransformBroadcaster>();
  }

  void onJoint(const sensor_msgs::JointState::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string& joint = model_.gimbal().joint;
    for (size_t i = 0; i < msg->name.size() && i < msg->position.size(); ++i) {
      if (msg->name[i] != joint) continue;
      if (!std::isfinite(msg->position[i]) || !joint_.add(msg->header.stamp.toSec(), msg->position[i]))
        ++joint_rejected_;
      return;
    }
  }

  void onCloud(const sensor_msgs::PointCloud2::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++clouds_in_;
    const ra::CloudView view(*msg, {{"x", ra::kFloat32}, {"y", ra::kFloat32}, {"z", ra::kFloat32},
                                    {"time", ra::kFloat32, input_ == "raw"}});
    if (!view.ok()) return reject(msg->header.stamp.toSec(), view.error());
    const ra::CloudField *fx = view.field("x"), *fy = view.field("y"), *fz = view.field("z"), *ft = view.field("time");
    const size_t n = view.size();
    auto point = [&](size_t i) {
      const uint8_t* p = view.point(i);
      const float t = ft ? ft->as<float>(p) : 0.0f;
      return Eigen::Vector4f(fx->as<float>(p), fy->as<float>(p), fz->as<float>(p), std::isfinite(t) ? t : 0.0f);
    };
    const double stamp = msg->header.stamp.toSec();
    const auto t0 = std::chrono::steady_clock::now();
    std::string child = msg->header.frame_id;
    if (input_ == "raw") {
      const std::string sensor = sensor_frame_.empty() ? msg->header.frame_id : sensor_frame_;
      if (!model_.hasLink(sensor) || !model_.isOnGimbal(sensor))
        return reject(stamp, "frame '" + sensor + "' is not a URDF link on the gimbal");
      if (joint_.empty() || joint_.endTime() + max_joint_extrapolation_ < stamp)
        return reject(stamp, "no gimbal joint state up to the sweep yet");
      const GimbalParams& g = model_.gimbal();
      const Eigen::Isometry3d child_T_sensor = model_.linkPose(g.child_link).inverse() * model_.linkPose(sensor);
      const Eigen::Isometry3d origin = g.origin;
      const Eigen::Vector3d axis = g.axis;
      const size_t dropped = gimbalSweepToMountFrame(
          n, point, stamp,
          [&](double t, double* a) { return joint_.lookup(t, a, max_joint_extrapolation_) == InterpStatus::Ok; },
          [&](double a) {
            Eigen::Isometry3d R = Eigen::Isometry3d::Identity();
            R.linear() = Eigen::AngleAxisd(a, axis).toRotationMatrix();
            return origin * R * child_T_sensor;
          },
          &points_);
      if (dropped > n / 10) return reject(stamp, std::to_string(dropped) + " of " + std::to_string(n) +
                                                     " points without a gimbal angle");
      child = g.parent_link;
      joint_.trimBefore(stamp - 1.0);
    } else {
      points_.clear();
      points_.reserve(n);
      for (size_t i = 0; i < n; ++i) points_.push_back(point(i));
    }
    const GimbalOdometryResult r = odo_->process(stamp, points_);
    last_ms_ = 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!r.ok) return reject(stamp, r.message);
    ++published_;
    last_inliers_ = r.inlier_ratio;
    last_rms_ = r.rms;
    // The covariance of this sweep's match (right perturbation x y z rx ry rz
    // in the child frame) in the message's row-major 6x6 layout.
    double cov[36];
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) cov[i * 6 + j] = r.covariance(i, j);
    const nav_msgs::Odometry out = ra::toOdometryMsg(r.pose, r.velocity.head<3>(), r.velocity.tail<3>(),
                                                     msg->header.stamp, odom_frame_, child, cov);
    if (tf_) tf_->sendTransform(ra::toTransformStamped(r.pose, msg->header.stamp, odom_frame_, child));
    pub_.publish(out);
  }

  void reject(double stamp, const std::string& why) {
    ++rejected_;
    last_error_ = why;
    last_error_time_ = ros::WallTime::now();
    NODELET_WARN_THROTTLE(2.0, "GimbalLidarOdometry: sweep at %.3f: %s", stamp, why.c_str());
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& s) {
    std::lock_guard<std::mutex> lock(mutex_);
    const bool recent = !last_error_.empty() && (ros::WallTime::now() - last_error_time_).toSec() < 5.0;
    if (!odo_) s.summary(diagnostic_msgs::DiagnosticStatus::ERROR, last_error_);
    else if (clouds_in_ == 0) s.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no sweep received yet");
    else if (recent) s.summary(diagnostic_msgs::DiagnosticStatus::WARN, last_error_);
    else s.summary(diagnostic_msgs::DiagnosticStatus::OK, "tracking");
    s.add("input", input_);
    s.add("sweeps in", clouds_in_);
    s.add("published", published_);
    s.add("rejected", rejected_);
    s.add("joint states rejected", joint_rejected_);
    s.add("last runtime [ms]", last_ms_);
    s.add("last inlier ratio", last_inliers_);
    s.add("last rms [m]", last_rms_);
    s.add("last error", last_error_);
  }

  std::mutex mutex_;
  std::unique_ptr<GimbalLidarOdometry> odo_;
  RobotModel model_;
  ScalarBuffer joint_{0.05, 4096};
  std::vector<Eigen::Vector4f> points_;
  std::string input_, odom_frame_, sensor_frame_;
  bool publish_tf_ = false;
  double max_joint_extrapolation_ = 0.02;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_;
  ra::Diagnostics diagnostics_;
  ros::Publisher pub_;
  ros::Subscriber sub_cloud_, sub_joint_;
  uint64_t clouds_in_ = 0, published_ = 0, rejected_ = 0, joint_rejected_ = 0;
  double last_ms_ = 0, last_inliers_ = 0, last_rms_ = 0;
  std::string last_error_;
  ros::WallTime last_error_time_;
};

}  // namespace odometry
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::odometry::GimbalLidarOdometryNodelet, nodelet::Nodelet)
