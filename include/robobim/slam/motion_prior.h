// Motion prior of the 2D SLAM: wheel odometry (base_link in odom), fused
// with the IMU's yaw rate when it is given. Each odometry increment keeps
// its travelled chord length; with gyro data covering the increment its yaw
// change is the integrated, bias-corrected yaw rate about base_link's z
// (the chord turns by half of it), so a track-width error of the wheels does
// not bend the prior. The gyro bias is re-estimated whenever the wheels
// report standing still. Timestamps must increase. ROS-free.
#pragma once

#include "robobim/common/geometry.h"

#include <Eigen/Geometry>
#include <deque>
#include <string>

namespace robobim {
namespace slam {

class MotionPrior {
 public:
  // imu_in_base: the IMU mount (imu_link in base_link); use_imu false
  // ignores addImu(). buffer: seconds of history kept.
  MotionPrior(const Eigen::Isometry3d& imu_in_base = Eigen::Isometry3d::Identity(), bool use_imu = true,
              double buffer = 30.0);

  // "" or why the sample was refused (non-finite, time not increasing);
  // a refused sample changes nothing.
  std::string addOdometry(double t, const Pose2& odom_pose);
  std::string addImu(double t, const Eigen::Vector3d& angular_velocity_imu);

  // Fused pose at t in the prior's own frame (interpolated; up to
  // max_extrapolation past the last sample with its last velocity).
  bool poseAt(double t, Pose2* pose, double max_extrapolation = 0.0) const;
  // The raw wheel-odometry pose at t (what odom -> base_link says).
  bool odometryAt(double t, Pose2* pose, double max_extrapolation = 0.0) const;
  bool empty() const { return samples_.empty(); }
  double oldestTime() const;
  double latestTime() const;
  double gyroBias() const { return bias_; }
  bool imuActive() const { return !gyro_.empty(); }
  void clear();

 private:
  struct Sample {
    double t;
    Pose2 raw, fused;
  };
  struct Gyro {
    double t, rate, yaw;  // yaw = integral of (rate - bias) since the first sample
  };
  bool interpolate(double t, bool fused, Pose2* pose, double max_extrapolation) const;
  bool gyroYaw(double t, double* yaw) const;

  Eigen::Matrix3d imu_rotation_;
  bool use_imu_;
  double buffer_;
  std::deque<Sample> samples_;
  std::deque<Gyro> gyro_;
  double bias_ = 0;
  double still_since_ = -1;  // start of the current stand-still, -1 when moving
  double still_sum_ = 0;
  int still_n_ = 0;
};

}  // namespace slam
}  // namespace robobim
