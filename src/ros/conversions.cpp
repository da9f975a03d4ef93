#include "robobim/ros/conversions.h"

#include <tf2_eigen/tf2_eigen.h>

#include <cmath>

namespace robobim {
namespace ros_adapter {

Eigen::Isometry3d toEigen(const geometry_msgs::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
  if (q.norm() > 0) t.linear() = q.normalized().toRotationMatrix();
  return t;
}

Eigen::Isometry3d toEigen(const geometry_msgs::Transform& m) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(m.translation.x, m.translation.y, m.translation.z);
  Eigen::Quaterniond q(m.rotation.w, m.rotation.x, m.rotation.y, m.rotation.z);
  if (q.norm() > 0) t.linear() = q.normalized().toRotationMatrix();
  return t;
}

geometry_msgs::Pose toPoseMsg(const Eigen::Isometry3d& t) {
  geometry_msgs::Pose p;
  p.position.x = t.translation().x();
  p.position.y = t.translation().y();
  p.position.z = t.translation().z();
  const Eigen::Quaterniond q(t.linear());
  p.orientation.x = q.x();
  p.orientation.y = q.y();
  p.orientation.z = q.z();
  p.orientation.w = q.w();
  return p;
}

geometry_msgs::Pose toPoseMsg(const Pose2& p) {
  geometry_msgs::Pose m;
  m.position.x = p.x;
  m.position.y = p.y;
  m.orientation = yawQuaternion(p.yaw);
  return m;
}

geometry_msgs::Transform toTransformMsg(const Eigen::Isometry3d& t) {
  geometry_msgs::Transform m;
  m.translation.x = t.translation().x();
  m.translation.y = t.translation().y();
  m.translation.z = t.translation().z();
  const Eigen::Quaterniond q(t.linear());
  m.rotation.x = q.x();
  m.rotation.y = q.y();
  m.rotation.z = q.z();
  m.rotation.w = q.w();
  return m;
}

geometry_msgs::TransformStamped toTransformStamped(const Eigen::Isometry3d& t, const ros::Time& stamp,
                                                   const std::string& parent, const std::string& child) {
  geometry_msgs::TransformStamped m;
  m.header.stamp = stamp;
  m.header.frame_id = parent;
  m.child_frame_id = child;
  m.transform = toTransformMsg(t);
  return m;
}

geometry_msgs::Quaternion yawQuaternion(double yaw) {
  geometry_msgs::Quaternion q;
  q.z = std::sin(0.5 * yaw);
  q.w = std::cos(0.5 * yaw);
  return q;
}

double yawOf(const geometry_msgs::Quaternion& q) {
  // w^2 + x^2 - y^2 - z^2 (= 1 - 2 (y^2 + z^2) for a unit quaternion): any norm, as tf2::getYaw.
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), q.w * q.w + q.x * q.x - q.y * q.y - q.z * q.z);
}

Pose2 toPose2(const geometry_msgs::Pose& p) { return {p.position.x, p.position.y, yawOf(p.orientation)}; }

nav_msgs::Odometry toOdometryMsg(const Eigen::Isometry3d& pose, const Eigen::Vector3d& v, const Eigen::Vector3d& w,
                                 const ros::Time& stamp, const std::string& frame, const std::string& child,
                                 const double* pose_cov, const double* twist_cov) {
  nav_msgs::Odometry o;
  o.header.stamp = stamp;
  o.header.frame_id = frame;
  o.child_frame_id = child;
  o.pose.pose = toPoseMsg(pose);
  o.twist.twist.linear.x = v.x();
  o.twist.twist.linear.y = v.y();
  o.twist.twist.linear.z = v.z();
  o.twist.twist.angular.x = w.x();
  o.twist.twist.angular.y = w.y();
  o.twist.twist.angular.z = w.z();
  for (int i = 0; i < 36; ++i) {
    if (pose_cov) o.pose.covariance[i] = pose_cov[i];
    if (twist_cov) o.twist.covariance[i] = twist_cov[i];
  }
  return o;
}

std::string fromMsg(const sensor_msgs::LaserScan& m, LaserScan2D* s) {
  if (m.ranges.empty()) return "scan has no ranges";
  if (!std::isfinite(m.angle_min) || !std::isfinite(m.angle_increment) || m.angle_increment == 0)
    return "scan angles are not finite or angle_increment is 0";
  if (!std::isfinite(m.time_increment) || !std::isfinite(m.range_min) || !std::isfinite(m.range_max))
    return "scan time_increment or range limits are not finite";
  if (!m.intensities.empty() && m.intensities.size() != m.ranges.size())
    return "scan has " + std::to_string(m.intensities.size()) + " intensities for " +
           std::to_string(m.ranges.size()) + " ranges";
  s->stamp = m.header.stamp.toSec();
  s->angle_min = m.angle_min;
  s->angle_increment = m.angle_increment;
  s->time_increment = m.time_increment;
  s->scan_time = m.scan_time;
  s->range_min = m.range_min;
  s->range_max = m.range_max;
  s->ranges = m.ranges;
  s->intensities = m.intensities;
  return "";
}

sensor_msgs::LaserScan toMsg(const LaserScan2D& s, const std::string& frame) {
  sensor_msgs::LaserScan m;
  m.header.stamp = fromSec(s.stamp);
  m.header.frame_id = frame;
  m.angle_min = static_cast<float>(s.angle_min);
  m.angle_increment = static_cast<float>(s.angle_increment);
  m.angle_max = static_cast<float>(s.angle_min + s.angle_increment * (s.ranges.empty() ? 0 : s.ranges.size() - 1));
  m.time_increment = static_cast<float>(s.time_increment);
  m.scan_time = static_cast<float>(s.scan_time);
  m.range_min = static_cast<float>(s.range_min);
  m.range_max = static_cast<float>(s.range_max);
  m.ranges = s.ranges;
  m.intensities = s.intensities;
  return m;
}

std::string fromMsg(const nav_msgs::OccupancyGrid& msg, OccupancyGrid2D* g) {
  const auto& q = msg.info.origin.orientation;
  const double qn = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (!(qn > 0.5 && qn < 1.5)) return "map origin orientation is not a unit quaternion";
  const Eigen::Matrix3d r =
      Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
  const Eigen::Vector3d rpy = rpyFromRotation(r);
  if (std::abs(rpy.x()) > 1e-3 || std::abs(rpy.y()) > 1e-3)
    return "map origin is tilted (roll/pitch): a 2D grid must lie in the ground plane";
  OccupancyGrid2D out;
  out.width = static_cast<int>(msg.info.width);
  out.height = static_cast<int>(msg.info.height);
  out.resolution = msg.info.resolution;
  out.origin = Pose2(msg.info.origin.position.x, msg.info.origin.position.y, rpy.z());
  out.data = msg.data;
  try {
    out.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  *g = std::move(out);
  return "";
}

nav_msgs::OccupancyGrid toMsg(const OccupancyGrid2D& g, const std::string& frame, const ros::Time& stamp) {
  nav_msgs::OccupancyGrid m;
  m.header.frame_id = frame;
  m.header.stamp = stamp;
  m.info.map_load_time = stamp;
  m.info.resolution = static_cast<float>(g.resolution);
  m.info.width = static_cast<uint32_t>(g.width);
  m.info.height = static_cast<uint32_t>(g.height);
  m.info.origin = toPoseMsg(g.origin);
  m.data = g.data;
  return m;
}

ros::Time fromSec(double s) {
  if (!std::isfinite(s) || s < 0) return ros::Time(0);
  return ros::Time(s);
}

geometry_msgs::TransformStamped toTransformStamped(const nav_msgs::Odometry& odom) {
  geometry_msgs::TransformStamped t;
  t.header = odom.header;
  t.child_frame_id = odom.child_frame_id;
  t.transform.translation.x = odom.pose.pose.position.x;
  t.transform.translation.y = odom.pose.pose.position.y;
  t.transform.translation.z = odom.pose.pose.position.z;
  t.transform.rotation = odom.pose.pose.orientation;
  return t;
}

// Planar odometry with the (x, y, yaw) covariance put into the 6x6 layout.
nav_msgs::Odometry planarOdometryMsg(const Pose2& pose, const Eigen::Matrix3d& cov, double v, double omega,
                                     double v_sigma, double omega_sigma, const ros::Time& stamp,
                                     const std::string& frame, const std::string& child, double fixed) {
  nav_msgs::Odometry o;
  o.header.stamp = stamp;
  o.header.frame_id = frame;
  o.child_frame_id = child;
  o.pose.pose = toPoseMsg(pose);
  const int idx[3] = {0, 1, 5};  // x, y, yaw in (x y z rx ry rz)
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) o.pose.covariance[idx[r] * 6 + idx[c]] = cov(r, c);
  o.pose.covariance[14] = o.pose.covariance[21] = o.pose.covariance[28] = fixed;
  o.twist.twist.linear.x = v;
  o.twist.twist.angular.z = omega;
  o.twist.covariance[0] = v_sigma * v_sigma;
  o.twist.covariance[35] = omega_sigma * omega_sigma;
  o.twist.covariance[7] = o.twist.covariance[14] = o.twist.covariance[21] = o.twist.covariance[28] = fixed;
  return o;
}

Eigen::Vector3d toEigen(const geometry_msgs::Vector3& v) { return Eigen::Vector3d(v.x, v.y, v.z); }

geometry_msgs::Pose2D toPose2DMsg(const Pose2& pose) {
  geometry_msgs::Pose2D m;
  m.x = pose.x;
  m.y = pose.y;
  m.theta = pose.yaw;
  return m;
}

Pose2 toPose2(const geometry_msgs::Pose2D& pose) { return Pose2(pose.x, pose.y, pose.theta); }

}  // namespace ros_adapter
}  // namespace robobim
