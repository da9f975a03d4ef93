// 3D odometry of the gimbal LiDAR (VLP-32C sweeps), ROS-free.
//
// Per sweep: points deskewed to the sweep stamp (first firing) with the
// sensor's own constant velocity -- valid while the gimbal holds; sweeps
// that the deskew module already corrected for gimbal motion can be given
// with deskew = false -- downsampled, and registered scan-to-submap with
// point-to-plane Gauss-Newton (Huber) on a k-d tree of the last keyframes'
// points with PCA normals. The pose is the LiDAR frame in the odometry's own
// fixed frame (its first sweep), the covariance that of the match as a right
// perturbation (x y z rx ry rz, in this sweep's frame). Nothing here depends
// on the extrinsics being calibrated.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace robobim {
namespace odometry {

struct GimbalOdometryOptions {
  double min_range = 1.0;            // [m] nearer returns dropped (robot body, arm)
  double max_range = 60.0;           // [m]
  double voxel = 0.3;                // [m] registration downsampling of a sweep
  double map_voxel = 0.2;            // [m] submap resolution (coarser averages the range noise:
                                     // 0.15 -> 0.2 took the tilt error over 1 s from 0.13 to 0.04 deg)
  bool deskew = true;                // constant-velocity deskew to the stamp
  int max_iterations = 20;
  double max_correspondence = 1.0;   // [m] first iteration, shrinks to `min_correspondence`
  double min_correspondence = 0.1;   // [m]
  double huber = 0.01;               // [m] (0.05 let edge voxels bias roll/pitch by ~0.4 deg/s)
  // Stop iterating once an update is below these (and the gate has shrunk).
  double converged_translation = 1e-4;  // [m] (1e-5/1e-6: 18 iterations, 1e-4/1e-5: 13, same accuracy)
  double converged_rotation = 1e-5;     // [rad]
  // Deskew transforms are computed once per time bin of this width (and the
  // point moved with its bin's): 20 us = 0.01 mm and 0.03 mm at 10 m at 1 m/s, 0.5 rad/s.
  double deskew_time_bin = 20e-6;       // [s] 0: exact per point
  int submap_keyframes = 10;
  double keyframe_distance = 0.4;    // [m]
  double keyframe_angle = 0.12;      // [rad]
  int min_points = 200;
};

template <class Visit>
void forEachParameter(GimbalOdometryOptions& o, Visit&& v) {
  v("min_range", o.min_range);
  v("max_range", o.max_range);
  v("voxel", o.voxel);
  v("map_voxel", o.map_voxel);
  v("max_iterations", o.max_iterations);
  v("max_correspondence", o.max_correspondence);
  v("min_correspondence", o.min_correspondence);
  v("huber", o.huber);
  v("converged_translation", o.converged_translation);
  v("converged_rotation", o.converged_rotation);
  v("deskew_time_bin", o.deskew_time_bin);
  v("submap_keyframes", o.submap_keyframes);
  v("keyframe_distance", o.keyframe_distance);
  v("keyframe_angle", o.keyframe_angle);
  v("min_points", o.min_points);
}

struct GimbalOdometryResult {
  bool ok = false;
  std::string message;
  double stamp = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();   // LiDAR in the odom frame
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> velocity = Eigen::Matrix<double, 6, 1>::Zero();  // body (v, w)
  int points = 0;
  double inlier_ratio = 0;
  double rms = 0;
  int iterations = 0;                // of the last pass
  int total_iterations = 0;          // of both passes
  bool keyframe = false;
  // Where the time went [ms]: deskew + downsampling, registration, submap rebuild.
  double ms_deskew = 0, ms_register = 0, ms_submap = 0;
};

class GimbalLidarOdometry {
 public:
  explicit GimbalLidarOdometry(const GimbalOdometryOptions& options = {});
  ~GimbalLidarOdometry();
  GimbalLidarOdometry(GimbalLidarOdometry&&) noexcept;
  GimbalLidarOdometry& operator=(GimbalLidarOdometry&&) noexcept;

  // `points`: x y z [m] in the LiDAR frame and time [s] after `stamp`.
  GimbalOdometryResult process(double stamp, const std::vector<Eigen::Vector4f>& points);
  // The same with the increment since the previous processed sweep known
  // from outside (a first pass over the recording): it replaces the
  // constant-velocity prediction, which a gimbal starting or stopping
  // between two sweeps makes wrong by its whole rotation.
  GimbalOdometryResult process(double stamp, const std::vector<Eigen::Vector4f>& points,
                               const Eigen::Isometry3d& predicted_increment);
  void reset();
  const GimbalOdometryOptions& options() const;
  // Every point of the last sweep within range, deskewed (LiDAR frame at the stamp).
  const std::vector<Eigen::Vector3d>& lastDeskewed() const;

 private:
  GimbalOdometryResult processSweep(double stamp, const std::vector<Eigen::Vector4f>& points,
                                    const Eigen::Isometry3d* predicted_increment);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A sweep taken while the gimbal moves, re-expressed in the gimbal's parent
// frame (gimbal_base, fixed on the robot), so that process() can deskew and
// register it like a sweep of a fixed sensor: point i (`point(i)`: x y z in
// the sensor frame at its firing, time after `stamp`) is moved with
// `mount_T_sensor(angle)`, the angle being `angle_at(stamp + time)` (false:
// angle unknown, the point is dropped). Times are kept. Returns the number
// of points dropped.
size_t gimbalSweepToMountFrame(size_t n, const std::function<Eigen::Vector4f(size_t)>& point, double stamp,
                               const std::function<bool(double, double*)>& angle_at,
                               const std::function<Eigen::Isometry3d(double)>& mount_T_sensor,
                               std::vector<Eigen::Vector4f>* out);

// SE(3) exponential of a body twist (v, w) and its logarithm.
Eigen::Isometry3d expSE3(const Eigen::Matrix<double, 6, 1>& xi);
Eigen::Matrix<double, 6, 1> logSE3(const Eigen::Isometry3d& T);

}  // namespace odometry
}  // namespace robobim
