// Geometry shared by every core: URDF roll-pitch-yaw, angle wrapping, SO(3)
// exponential and logarithm, planar poses. Eigen only; the one definition of
// each (consolidation issue 12). Twists are ordered (translation, rotation);
// perturbations act on the right: T * Exp(xi).
#pragma once

#include <Eigen/Geometry>

#include <cmath>

namespace urdf {
class Pose;
}  // namespace urdf

namespace robobim {

// Angle in (-pi, pi].
double wrapAngle(double a);

// sin(x) / x, with its Taylor series near 0.
inline double sinc(double x) { return std::abs(x) < 1e-4 ? 1.0 - x * x / 6.0 : std::sin(x) / x; }

// URDF fixed-axis roll, pitch, yaw: R = Rz(yaw) * Ry(pitch) * Rx(roll).
Eigen::Matrix3d rotationFromRpy(const Eigen::Vector3d& rpy);
// Inverse of rotationFromRpy, the formulas of urdf::Rotation::getRPY
// (pitch in [-pi/2, pi/2]).
Eigen::Vector3d rpyFromRotation(const Eigen::Matrix3d& R);
Eigen::Isometry3d poseFromXyzRpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy);
// A URDF joint or visual origin as an isometry (urdfdom's quaternion).
Eigen::Isometry3d poseFromUrdf(const urdf::Pose& pose);

// SO(3) exponential / logarithm (rotation vector).
Eigen::Matrix3d skew(const Eigen::Vector3d& v);
Eigen::Matrix3d expSO3(const Eigen::Vector3d& w);
Eigen::Vector3d logSO3(const Eigen::Matrix3d& R);
// Adjoint of an SE(3) pose for twists (translation, rotation):
// T * Exp(xi) * T^-1 = Exp(Ad(T) * xi).
Eigen::Matrix<double, 6, 6> adjoint(const Eigen::Isometry3d& T);

// A pose on the ground plane: x, y [m], yaw [rad] (of base_link, a scan, a
// grid origin, ...).
struct Pose2 {
  double x = 0, y = 0, yaw = 0;
  Pose2() = default;
  Pose2(double x_, double y_, double yaw_) : x(x_), y(y_), yaw(yaw_) {}
};

// Pose composition a * b (b expressed in a's frame); yaw wrapped.
inline Pose2 compose(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  return {a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, wrapAngle(a.yaw + b.yaw)};
}

// a^-1 * b; yaw wrapped.
inline Pose2 relative(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  const double dx = b.x - a.x, dy = b.y - a.y;
  return {c * dx + s * dy, -s * dx + c * dy, wrapAngle(b.yaw - a.yaw)};
}

// Planar pose as a vector (x, y, yaw) <-> SE(3) with z = roll = pitch = 0.
// These compose without wrapping the yaw (the calibration's and odometry's
// convention: a yaw integrated over a drive may exceed pi).
Eigen::Vector3d planarFromPose(const Eigen::Isometry3d& T);
Eigen::Isometry3d poseFromPlanar(const Eigen::Vector3d& xyyaw);
Eigen::Vector3d composePlanar(const Eigen::Vector3d& a, const Eigen::Vector3d& b);
Eigen::Vector3d inversePlanar(const Eigen::Vector3d& a);
// SE(2) adjoint for twists (x, y, yaw).
Eigen::Matrix3d adjointPlanar(const Eigen::Vector3d& a);

}  // namespace robobim
