// The chassis kinematics of the thesis (ch. 4.2, with the standard words:
// wheelbase = front-to-rear axle, track = left-to-right wheels):
//   Eq. 4.1  V_R = v + omega track / 2,  V_L = v - omega track / 2,
//            Theta = atan(wheelbase omega / v)            (and the inverse)
//   Eq. 4.2  x' = v cos(phi),  y' = v sin(phi),  phi' = v tan(Theta) / wheelbase
// the command limiter (speed, acceleration, steering angle and rate limits
// of config/robot.yaml) and wheel odometry from the chassis' wheel
// displacements with the calibrated wheel intrinsics and a covariance.
// ROS-free.
#pragma once

#include "robobim/common/geometry.h"
#include "robobim/common/robot_model.h"

#include <Eigen/Core>
#include <string>

namespace robobim {
namespace chassis {

// Calibrated wheel intrinsics (calibration.yaml `wheel:`): true radius =
// nominal x scale, true track = nominal x track_scale.
struct WheelIntrinsics {
  double left_radius_scale = 1, right_radius_scale = 1, track_scale = 1;
};

struct WheelSpeeds {
  double left = 0, right = 0;  // [m/s] rear wheels
};
struct BodyTwist {
  double v = 0, omega = 0;     // [m/s], [rad/s] of base_link
};

class Kinematics {
 public:
  Kinematics(const ChassisParams& params, const WheelIntrinsics& wheels = WheelIntrinsics());
  double wheelbase() const { return p_.wheelbase; }
  double track() const { return track_; }  // calibrated
  const ChassisParams& params() const { return p_; }
  const WheelIntrinsics& wheels() const { return w_; }

  // Eq. 4.1, right: rear wheel speeds for a body twist.
  WheelSpeeds wheelSpeeds(const BodyTwist& t) const;
  // Eq. 4.1, left: body twist from the rear wheel speeds.
  BodyTwist twist(const WheelSpeeds& s) const;
  // Eq. 4.1: steering angle Theta = atan(wheelbase omega / v), in
  // (-pi/2, pi/2]; 0 when v = omega = 0, +-pi/2 when turning on the spot.
  double steeringAngle(const BodyTwist& t) const;
  // omega for a speed and a steering angle (Eq. 4.2's phi').
  double yawRate(double v, double steering) const;
  // Eq. 4.2 integrated exactly over dt at constant v and steering.
  Pose2 integrate(const Pose2& pose, double v, double steering, double dt) const;

 private:
  ChassisParams p_;
  WheelIntrinsics w_;
  double track_;
};

// The limits a command is held to (initialised from robot.yaml; lower
// values can be set at run time, never higher ones).
struct CommandLimits {
  double max_speed = 0, max_reverse_speed = 0;           // [m/s]
  double max_acceleration = 0, max_deceleration = 0;     // [m/s^2]
  double max_steering_angle = 0, max_steering_rate = 0;  // [rad], [rad/s]
  static CommandLimits fromParams(const ChassisParams& p);
  // From any struct with these six fields by name (ChassisParams, the
  // dynamic_reconfigure ChassisConfig): the one list of the limits.
  template <class Fields>
  static CommandLimits fromFields(const Fields& f) {
    CommandLimits l;
    l.max_speed = f.max_speed;
    l.max_reverse_speed = f.max_reverse_speed;
    l.max_acceleration = f.max_acceleration;
    l.max_deceleration = f.max_deceleration;
    l.max_steering_angle = f.max_steering_angle;
    l.max_steering_rate = f.max_steering_rate;
    return l;
  }
  // Each limit the smaller of this and `ceiling`; "" or what is invalid.
  CommandLimits clampedTo(const CommandLimits& ceiling) const;
  std::string check() const;
};

struct LimitFlags {
  bool speed = false, acceleration = false, steering = false, steering_rate = false;
  bool any() const { return speed || acceleration || steering || steering_rate; }
};

// Shapes a (v, omega) target into what is sent: speed within
// [-max_reverse_speed, max_speed], |steering| <= max_steering_angle (the
// Ackermann chassis cannot turn on the spot: omega = 0 at v = 0), speed
// changes within the acceleration (growing |v|) or deceleration (shrinking
// |v|) limit, steering within max_steering_rate; the sign of v changes only
// through 0.
class CommandLimiter {
 public:
  CommandLimiter(double wheelbase, const CommandLimits& limits);
  void setLimits(const CommandLimits& limits) { limits_ = limits; }
  const CommandLimits& limits() const { return limits_; }
  // One control period of length dt [s] towards the target.
  BodyTwist step(const BodyTwist& target, double dt, LimitFlags* flags = nullptr);
  // Output to zero at once (watchdog, e-stop, disable).
  void stop();
  BodyTwist output() const { return {v_, v_ * std::tan(steering_) / wheelbase_}; }
  double steering() const { return steering_; }

 private:
  double wheelbase_;
  CommandLimits limits_;
  double v_ = 0, steering_ = 0;
};

// Odometry of base_link in the odom frame from the chassis' integrated wheel
// displacements (as the chassis counts them with its nominal wheel size),
// corrected by the calibrated intrinsics, integrated with Eq. 4.2's arcs.
// Covariance: each wheel's displacement error variance grows with the
// distance it rolled (k |d|, Siegwart & Nourbakhsh ch. 5.2.4), propagated
// through the pose Jacobians.
class WheelOdometry {
 public:
  WheelOdometry(const Kinematics& kinematics, double wheel_error_coefficient);
  // Cumulative displacements [m]. The first reading after construction or
  // rebase() is the baseline. A step longer than `max_step` [m] (a counter
  // reset or a corrupt value) is refused with a reason and re-baselines.
  bool update(double left, double right, std::string* why, double max_step = 1.0);
  // Starts again from the next reading (reconnect, integrator reset); the
  // pose is kept.
  void rebase() { have_last_ = false; }
  void reset();
  const Pose2& pose() const { return pose_; }
  const Eigen::Matrix3d& covariance() const { return cov_; }  // x, y, yaw
  double distance() const { return distance_; }
  // Displacement of the last update (calibrated) [m].
  double lastStep() const { return last_ds_; }
  double lastYawStep() const { return last_dyaw_; }

 private:
  Kinematics k_;
  double coeff_;
  bool have_last_ = false;
  double last_left_ = 0, last_right_ = 0;
  Pose2 pose_;
  Eigen::Matrix3d cov_ = Eigen::Matrix3d::Zero();
  double distance_ = 0, last_ds_ = 0, last_dyaw_ = 0;
};

}  // namespace chassis
}  // namespace robobim
