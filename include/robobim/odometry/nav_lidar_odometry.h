// 2D odometry of the navigation LiDAR (RPLiDAR S2 on /nav_scan), ROS-free.
//
// Per scan: points with their own sample times, deskewed to the scan's stamp
// (first sample) with the constant velocity of the last increments; a 5 cm
// voxel filter; a correlative search around the constant-velocity prediction
// on a likelihood grid of the submap (robust to a bad prediction), then a
// Ceres point-to-line refinement (Huber) against the submap (the points of
// the last keyframes, with normals). The pose is the nav_laser frame in the
// odometry's own fixed frame (its first scan), at the scan stamp; the
// covariance is that of the match (Gauss-Newton Hessian, scaled by the
// residual variance), for the increment since the previous scan.
#pragma once

#include "robobim/common/laser_scan.h"

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace robobim {
namespace odometry {

struct NavOdometryOptions {
  double min_range = 0.15;           // [m] closer returns are ignored (self, dust)
  double max_range = 25.0;           // [m]
  double voxel = 0.05;               // [m] scan downsampling
  bool deskew = true;                // constant-velocity deskew to the stamp
  // Correlative search around the prediction.
  double search_xy = 0.12;           // [m] half window
  double search_yaw = 0.05;          // [rad] half window
  double grid_resolution = 0.025;    // [m] likelihood grid and xy step
  double yaw_step = 0.0087;          // [rad] (0.5 deg)
  double likelihood_sigma = 0.05;    // [m]
  // Refinement.
  int max_iterations = 12;           // correspondence updates
  double max_correspondence = 0.25;  // [m] at the first iteration (shrinks to 1/3)
  double huber = 0.03;               // [m]
  // Uncertainty of the constant-velocity prediction: what the match falls
  // back on along directions the scan does not constrain.
  double prediction_sigma_xy = 0.2;  // [m]
  double prediction_sigma_yaw = 0.1; // [rad]
  // Submap.
  int submap_keyframes = 12;
  double keyframe_distance = 0.2;    // [m]
  double keyframe_angle = 0.1;       // [rad]
  int min_points = 30;               // fewer usable returns: the scan is rejected
};

template <class Visit>
void forEachParameter(NavOdometryOptions& o, Visit&& v) {
  v("min_range", o.min_range);
  v("max_range", o.max_range);
  v("voxel", o.voxel);
  v("deskew", o.deskew);
  v("search_xy", o.search_xy);
  v("search_yaw", o.search_yaw);
  v("grid_resolution", o.grid_resolution);
  v("yaw_step", o.yaw_step);
  v("likelihood_sigma", o.likelihood_sigma);
  v("max_iterations", o.max_iterations);
  v("max_correspondence", o.max_correspondence);
  v("huber", o.huber);
  v("prediction_sigma_xy", o.prediction_sigma_xy);
  v("prediction_sigma_yaw", o.prediction_sigma_yaw);
  v("submap_keyframes", o.submap_keyframes);
  v("keyframe_distance", o.keyframe_distance);
  v("keyframe_angle", o.keyframe_angle);
  v("min_points", o.min_points);
}

struct NavOdometryResult {
  bool ok = false;
  std::string message;               // why not ok
  double stamp = 0;
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();      // (x, y, yaw) of nav_laser in the odom frame
  // Of the increment from the previous scan, right perturbation (x, y, yaw in this scan's frame).
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // body (vx, vy, yaw rate)
  int points = 0;                    // used after downsampling
  double inlier_ratio = 0;
  double rms = 0;                    // [m] point-to-line residual
  bool keyframe = false;
};

// What is known from outside of the motion during a scan (a first pass of
// this odometry over the recording, or another sensor): the body twist at
// the scan stamp and its rate, so that the deskew needs no constant-velocity
// guess; optionally the increment since the previous processed scan, a
// prediction good enough to skip the correlative search.
struct ScanMotionHint {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // (vx, vy, w) at the stamp, sensor frame
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // its time derivative
  bool has_increment = false;
  Eigen::Vector3d increment = Eigen::Vector3d::Zero();     // (x, y, yaw) since the previous processed scan
};

class NavLidarOdometry {
 public:
  explicit NavLidarOdometry(const NavOdometryOptions& options = {});
  ~NavLidarOdometry();
  NavLidarOdometry(NavLidarOdometry&&) noexcept;
  NavLidarOdometry& operator=(NavLidarOdometry&&) noexcept;

  // A scan older than or as old as the previous one, or with too few
  // returns, gives ok = false and leaves the state as it was.
  NavOdometryResult process(const LaserScan2D& scan);
  // The same with the motion during the scan given (one deskew, one match).
  NavOdometryResult process(const LaserScan2D& scan, const ScanMotionHint& hint);
  void reset();
  const NavOdometryOptions& options() const;
  // The deskewed, downsampled points of the last processed scan (sensor frame).
  const std::vector<Eigen::Vector2d>& lastPoints() const;

 private:
  NavOdometryResult processScan(const LaserScan2D& scan, const ScanMotionHint* hint);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The scan's points (sensor frame) with their time after the stamp;
// deskew_velocity (vx, vy, w) moves each to the frame at the stamp.
std::vector<Eigen::Vector2d> scanToPoints(const LaserScan2D& scan, double min_range, double max_range,
                                          const Eigen::Vector3d& deskew_velocity, bool deskew);
// With a constant acceleration too: the sensor moves by Exp(v t + a t^2 / 2).
std::vector<Eigen::Vector2d> scanToPoints(const LaserScan2D& scan, double min_range, double max_range,
                                          const Eigen::Vector3d& deskew_velocity,
                                          const Eigen::Vector3d& deskew_acceleration, bool deskew);

// Planar SE(2) exponential of a body twist (vx, vy, w) * t.
Eigen::Vector3d expSE2(const Eigen::Vector3d& twist);
Eigen::Vector3d logSE2(const Eigen::Vector3d& pose);

}  // namespace odometry
}  // namespace robobim
