// Message <-> core type conversions that are not clouds: poses, transforms,
// odometry, laser scans, occupancy grids, time. The only place that converts
// them (issue 12); nodelets call these and nothing else.
#pragma once

#include "robobim/common/geometry.h"
#include "robobim/common/laser_scan.h"
#include "robobim/common/occupancy_grid.h"

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Pose2D.h>
#include <geometry_msgs/Transform.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/Vector3.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Odometry.h>
#include <ros/time.h>
#include <sensor_msgs/LaserScan.h>

#include <Eigen/Geometry>
#include <string>

namespace robobim {
namespace ros_adapter {

// Poses and transforms (the quaternion is normalised on the way in).
Eigen::Isometry3d toEigen(const geometry_msgs::Pose& pose);
Eigen::Isometry3d toEigen(const geometry_msgs::Transform& transform);
geometry_msgs::Pose toPoseMsg(const Eigen::Isometry3d& pose);
geometry_msgs::Pose toPoseMsg(const Pose2& pose);
geometry_msgs::Transform toTransformMsg(const Eigen::Isometry3d& transform);
geometry_msgs::TransformStamped toTransformStamped(const Eigen::Isometry3d& parent_T_child, const ros::Time& stamp,
                                                   const std::string& parent, const std::string& child);
geometry_msgs::Quaternion yawQuaternion(double yaw);
// Heading of a pose (rotation about z of its x axis).
double yawOf(const geometry_msgs::Quaternion& q);
Pose2 toPose2(const geometry_msgs::Pose& pose);

// nav_msgs/Odometry with pose and twist (in child_frame); covariances zero
// unless given (6x6 row-major, x y z rx ry rz).
nav_msgs::Odometry toOdometryMsg(const Eigen::Isometry3d& pose, const Eigen::Vector3d& linear_velocity,
                                 const Eigen::Vector3d& angular_velocity, const ros::Time& stamp,
                                 const std::string& frame, const std::string& child_frame,
                                 const double* pose_covariance = nullptr, const double* twist_covariance = nullptr);

// Laser scans. fromMsg returns "" or what is wrong with the message (empty
// or non-finite angles, a beam count that does not match the angles).
std::string fromMsg(const sensor_msgs::LaserScan& msg, LaserScan2D* scan);
sensor_msgs::LaserScan toMsg(const LaserScan2D& scan, const std::string& frame);

// Occupancy grids. fromMsg returns "" or what is wrong (sizes, data length).
std::string fromMsg(const nav_msgs::OccupancyGrid& msg, OccupancyGrid2D* grid);
nav_msgs::OccupancyGrid toMsg(const OccupancyGrid2D& grid, const std::string& frame, const ros::Time& stamp);

// ROS time <-> seconds (the cores' time). fromSec refuses negative or
// non-finite seconds by returning ros::Time(0).
inline double toSec(const ros::Time& t) { return t.toSec(); }
ros::Time fromSec(double seconds);

// The transform of an odometry message (header -> child_frame_id), for TF.
geometry_msgs::TransformStamped toTransformStamped(const nav_msgs::Odometry& odom);

// Planar odometry (wheel odometry): pose of child in frame with its (x, y,
// yaw) covariance, twist (v, omega) with its standard deviations; z, roll
// and pitch held by the floor (variance `fixed_variance`).
nav_msgs::Odometry planarOdometryMsg(const Pose2& pose, const Eigen::Matrix3d& covariance, double v, double omega,
                                     double v_sigma, double omega_sigma, const ros::Time& stamp,
                                     const std::string& frame, const std::string& child,
                                     double fixed_variance = 1e-6);

// A vector (e.g. sensor_msgs/Imu angular_velocity) as Eigen.
Eigen::Vector3d toEigen(const geometry_msgs::Vector3& v);
// Planar poses as geometry_msgs/Pose2D (yaw in theta) and back.
geometry_msgs::Pose2D toPose2DMsg(const Pose2& pose);
Pose2 toPose2(const geometry_msgs::Pose2D& pose);

}  // namespace ros_adapter
}  // namespace robobim
