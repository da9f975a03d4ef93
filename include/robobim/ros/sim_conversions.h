// The simulator's outputs and inputs as ROS messages (library robobim_ros_sim:
// robobim_ros + robobim_sim): clouds, scans, IMU, wheel odometry, ground
// truth, gimbal joint states and status, the true extrinsics, the world as
// rviz markers, the diagnostics, and robobim/GimbalCommand in. robobim/Simulator calls these
// and converts nothing itself (issue 12); the formats are docs/sim.md's.
#pragma once

#include "robobim/ros/conversions.h"
#include "robobim/sim/sim_node.h"
#include "robobim/sim/simulator.h"

#include <diagnostic_updater/DiagnosticStatusWrapper.h>

#include <nav_msgs/Odometry.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>
#include <visualization_msgs/MarkerArray.h>

#include <robobim/GimbalCommand.h>
#include <robobim/GimbalStatus.h>
#include <robobim/SimExtrinsics.h>

#include <string>

namespace robobim {
namespace ros_adapter {

// The VLP-32C cloud in velodyne_pointcloud's packed PointXYZIRT layout
// (22-byte points, the driver's), stamped with the cloud's sensor stamp.
void toMsg(const sim::VelodyneCloud& cloud, const std::string& frame, sensor_msgs::PointCloud2* msg);
// The same points' noise-free world-frame hits (cloud.truth_world, one per
// point) with the points' intensity, ring and time, in `world_frame`.
void truthToMsg(const sim::VelodyneCloud& cloud, const std::string& world_frame,
                sensor_msgs::PointCloud2* msg);

// IMU sample with the covariances of `config` (white noise density^2 x rate;
// orientation: roll/pitch from gravity 0.2 deg, integrated heading 2 deg).
sensor_msgs::Imu toMsg(const sim::ImuSample& sample, const std::string& frame, const sim::ImuConfig& config);

// Wheel odometry (odom -> base_link) with a dead-reckoning covariance that
// grows with the distance driven (1 % of it in x/y, 0.5 deg per metre in yaw).
nav_msgs::Odometry toMsg(const sim::WheelOdomSample& sample, const std::string& odom_frame,
                         const std::string& base_frame);
// Ground truth of base_link in the world frame, stamped with the true time.
nav_msgs::Odometry toMsg(const sim::GroundTruthSample& sample, const std::string& world_frame,
                         const std::string& base_frame);

// The gimbal joint as the encoder reads it (sensor stamp) and as it truly is
// (true time), for gimbal/joint_states and sim/ground_truth/gimbal.
sensor_msgs::JointState toJointStateMsg(const sim::GimbalSample& sample, const std::string& joint);
sensor_msgs::JointState toTruthJointStateMsg(const sim::GimbalSample& sample, const std::string& joint);
// robobim/GimbalStatus of the axis (reset_cause "sim"), in `frame` (gimbal_base).
robobim::GimbalStatus toGimbalStatusMsg(const sim::GimbalSample& sample, const std::string& frame);

// robobim/GimbalCommand -> the axis' command (validated by the axis).
sim::GimbalCommandData fromMsg(const robobim::GimbalCommand& msg);

// The true and nominal mounts of nav_laser, gimbal_base, imu_link,
// gimbal_link and every link of the true mounts file, the zero and time
// offsets and the wheel scales (latched sim/ground_truth/extrinsics).
robobim::SimExtrinsics toExtrinsicsMsg(const sim::Simulator& sim);

// The world's triangles in `map_frame` (ground truth stays out of TF), one
// TRIANGLE_LIST per surface kind with its colour (empty kinds left out).
visualization_msgs::MarkerArray toMarkerArray(const sim::World& world, const std::string& map_frame);

// The simulator's diagnostics: WARN in collision, on a gimbal fault or when
// slower than 0.9 x the requested real-time factor; time, collisions,
// distance, clamps, rejected commands, gimbal state, VLP-32C counts.
void toDiagnostics(const sim::Simulator& sim, const sim::SimNodeStats& stats,
                   diagnostic_updater::DiagnosticStatusWrapper* status);

}  // namespace ros_adapter
}  // namespace robobim
