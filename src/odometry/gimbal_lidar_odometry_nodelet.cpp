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
//             time (URDF from robot_description or ~urdf_file + ~robot_yaml),
//             then deskewed at constant velocity and registered (gimbal held
//             or sweeping). The pose is that of the gimbal's parent link.
// A rejected sweep is logged (throttled), counted in the diagnostics and
// skipped; the odometry keeps its state.
#include "robobim/common/cloud_fields.h"
#include "robobim/common/pose_buffer.h"
#include "robobim/common/robot_model.h"
#include "robobim/odometry/gimbal_lidar_odometry.h"

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_ros/transform_broadcaster.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>

namespace robobim {

namespace {

std::string readFile(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot read " + path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Float32 field reader; NaN when absent.
struct FieldReader {
  int offset = -1;
  explicit FieldReader(const sensor_msgs::PointCloud2& c, const char* name) {
    const sensor_msgs::PointField* f = findField(c, name);
    if (f && f->datatype == sensor_msgs::PointField::FLOAT32) offset = static_cast<int>(f->offset);
  }
  float at(const uint8_t* p) const {
    if (offset < 0) return std::numeric_limits<float>::quiet_NaN();
    float v;
    std::memcpy(&v, p + offset, sizeof v);
    return v;
  }
};

}  // namespace

class GimbalLidarOdometryNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    odometry::GimbalOdometryOptions o;
    pnh.param("min_range", o.min_range, o.min_range);
    pnh.param("max_range", o.max_range, o.max_range);
    pnh.param("voxel", o.voxel, o.voxel);
    pnh.param("map_voxel", o.map_voxel, o.map_voxel);
    pnh.param("max_iterations", o.max_iterations, o.max_iterations);
    pnh.param("huber", o.huber, o.huber);
    pnh.param("submap_keyframes", o.submap_keyframes, o.submap_keyframes);
    pnh.param("keyframe_distance", o.keyframe_distance, o.keyframe_distance);
    pnh.param("keyframe_angle", o.keyframe_angle, o.keyframe_angle);
    pnh.param("min_points", o.min_points, o.min_points);
    pnh.param<std::string>("input", input_, "deskewed");
    pnh.param<std::string>("odom_frame", odom_frame_, "gimbal_odom");
    pnh.param("publish_tf", publish_tf_, false);
    pnh.param("max_joint_extrapolation", max_joint_extrapolation_, 0.02);
    updater_.reset(new diagnostic_updater::Updater(nh, pnh, getName()));
    updater_->setHardwareID("gimbal_lidar_odometry");
    updater_->add("gimbal LiDAR odometry", this, &GimbalLidarOdometryNodelet::diagnose);
    if (input_ == "deskewed") {
      o.deskew = false;  // robobim/Deskew did it with the per-point robot pose and gimbal angle
      sub_cloud_ = nh.subscribe("deskew/points_base", 5, &GimbalLidarOdometryNodelet::onCloud, this);
    } else if (input_ == "raw") {
      o.deskew = true;
      std::string urdf_xml, urdf_file, robot_yaml;
      pnh.param<std::string>("urdf_file", urdf_file, "");
      pnh.param<std::string>("robot_yaml", robot_yaml, "");
      try {
        std::string source = "robot_description";
        if (!nh.getParam("robot_description", urdf_xml) || urdf_xml.empty()) {
          if (urdf_file.empty()) throw std::runtime_error("neither robot_description nor ~urdf_file is set");
          urdf_xml = readFile(urdf_file);
          source = urdf_file;
        }
        if (robot_yaml.empty()) throw std::runtime_error("~robot_yaml (config/robot.yaml) is not set");
        model_ = RobotModel::fromStrings(urdf_xml, readFile(robot_yaml), source);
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
    odo_ = std::make_unique<odometry::GimbalLidarOdometry>(o);
    pub_ = nh.advertise<nav_msgs::Odometry>("gimbal_lidar_odom", 20);
    if (publish_tf_) tf_ = std::make_unique<tf2_ros::TransformBroadcaster>();
    timer_ = nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->update(); });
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
    const std::string bad = checkCloudFields(*msg, input_ == "raw" ? std::initializer_list<const char*>{"x", "y", "z", "time"}
                                                                    : std::initializer_list<const char*>{"x", "y", "z"});
    if (!bad.empty()) return reject(msg->header.stamp.toSec(), bad);
    const FieldReader fx(*msg, "x"), fy(*msg, "y"), fz(*msg, "z"), ft(*msg, "time");
    if (fx.offset < 0 || fy.offset < 0 || fz.offset < 0 || (input_ == "raw" && ft.offset < 0))
      return reject(msg->header.stamp.toSec(), "x, y, z (and time for raw input) must be float32");
    const size_t n = static_cast<size_t>(msg->width) * msg->height;
    auto point = [&](size_t i) {
      const uint8_t* p = &msg->data[i * msg->point_step];
      const float t = ft.offset >= 0 ? ft.at(p) : 0.0f;
      return Eigen::Vector4f(fx.at(p), fy.at(p), fz.at(p), std::isfinite(t) ? t : 0.0f);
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
      const size_t dropped = odometry::gimbalSweepToMountFrame(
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
    const odometry::GimbalOdometryResult r = odo_->process(stamp, points_);
    last_ms_ = 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!r.ok) return reject(stamp, r.message);
    ++published_;
    last_inliers_ = r.inlier_ratio;
    last_rms_ = r.rms;
    nav_msgs::Odometry out;
    out.header.stamp = msg->header.stamp;
    out.header.frame_id = odom_frame_;
    out.child_frame_id = child;
    const Eigen::Quaterniond q(r.pose.linear());
    out.pose.pose.position.x = r.pose.translation().x();
    out.pose.pose.position.y = r.pose.translation().y();
    out.pose.pose.position.z = r.pose.translation().z();
    out.pose.pose.orientation.x = q.x();
    out.pose.pose.orientation.y = q.y();
    out.pose.pose.orientation.z = q.z();
    out.pose.pose.orientation.w = q.w();
    // The covariance of this sweep's match (right perturbation x y z rx ry rz
    // in the child frame) in the message's row-major 6x6 layout.
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) {
        out.pose.covariance[i * 6 + j] = r.covariance(i, j);
        out.twist.covariance[i * 6 + j] = 0;
      }
    out.twist.twist.linear.x = r.velocity[0];
    out.twist.twist.linear.y = r.velocity[1];
    out.twist.twist.linear.z = r.velocity[2];
    out.twist.twist.angular.x = r.velocity[3];
    out.twist.twist.angular.y = r.velocity[4];
    out.twist.twist.angular.z = r.velocity[5];
    if (tf_) {
      geometry_msgs::TransformStamped tf;
      tf.header = out.header;
      tf.child_frame_id = child;
      tf.transform.translation.x = out.pose.pose.position.x;
      tf.transform.translation.y = out.pose.pose.position.y;
      tf.transform.translation.z = out.pose.pose.position.z;
      tf.transform.rotation = out.pose.pose.orientation;
      tf_->sendTransform(tf);
    }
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
  std::unique_ptr<odometry::GimbalLidarOdometry> odo_;
  RobotModel model_;
  ScalarBuffer joint_{0.05, 4096};
  std::vector<Eigen::Vector4f> points_;
  std::string input_, odom_frame_, sensor_frame_;
  bool publish_tf_ = false;
  double max_joint_extrapolation_ = 0.02;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::Publisher pub_;
  ros::Subscriber sub_cloud_, sub_joint_;
  ros::WallTimer timer_;
  uint64_t clouds_in_ = 0, published_ = 0, rejected_ = 0, joint_rejected_ = 0;
  double last_ms_ = 0, last_inliers_ = 0, last_rms_ = 0;
  std::string last_error_;
  ros::WallTime last_error_time_;
};

}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::GimbalLidarOdometryNodelet, nodelet::Nodelet)
