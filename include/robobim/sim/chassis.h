// Ackermann-like chassis kinematics (DESIGN.md / docs/hardware.md), wheel
// encoders with radius, track and slip errors, wheel odometry from the
// ticks, and Bullet collision of the URDF chassis boxes with the world.
// ROS-free.
#pragma once

#include "robobim/common/calibration_file.h"
#include "robobim/common/robot_model.h"
#include "robobim/sim/mesh.h"
#include "robobim/sim/robot_geometry.h"
#include "robobim/sim/world.h"

#include <cstdint>
#include <memory>
#include <random>
#include <string>

namespace robobim {
namespace sim {

// Motion of base_link (rear-axle midpoint) on the floor.
struct ChassisState {
  Pose2D pose;            // world frame
  double v = 0;           // [m/s] forward speed of base_link
  double steering = 0;    // [rad] front axle angle
  double yaw_rate = 0;    // [rad/s] = v tan(steering) / wheelbase
  double accel = 0;       // [m/s^2] dv/dt over the last step
  double yaw_accel = 0;   // [rad/s^2] over the last step
  double step_arc = 0;        // [m] arc length travelled in the last step
  double step_curvature = 0;  // [1/m] curvature of that arc
};

// Arc of length s with curvature k from pose p (exact for constant k).
Pose2D integrateArc(const Pose2D& p, double s, double curvature);

class ChassisModel {
 public:
  ChassisModel(const ChassisParams& params, const Pose2D& start);

  // A /cmd_vel command (v [m/s], omega [rad/s]) received at time t. Rejects
  // non-finite values with a reason ("" when accepted). The steering angle
  // it needs is clamped to the limit (counted, see steeringClamps()); the
  // speed to [-max_reverse_speed, max_speed]. With |v| ~ 0 the steering
  // target is kept (an Ackermann chassis cannot turn on the spot).
  std::string setCommand(double v, double omega, double t);

  // Motion over [t, t + dt]: speed towards the command within the
  // acceleration limits (zero after cmd_vel_timeout without command),
  // steering towards its target within max_steering_rate. Returns the state
  // at t + dt without committing it; `fraction` of the step (for collision
  // bisection) scales the travelled arc.
  ChassisState predict(double t, double dt) const;
  static Pose2D partialPose(const ChassisState& from, const ChassisState& to, double fraction);
  void commit(const ChassisState& s) { state_ = s; }
  // Blocked by a collision: keep the pose reached, zero speed.
  void stopAt(const Pose2D& pose, double dt);

  const ChassisState& state() const { return state_; }
  const ChassisParams& params() const { return params_; }
  bool commandTimedOut(double t) const;
  uint64_t steeringClamps() const { return steering_clamps_; }
  uint64_t speedClamps() const { return speed_clamps_; }
  // Steering the last command asked for before the clamp [rad].
  double lastRequestedSteering() const { return requested_steering_; }
  double commandedSpeed() const { return cmd_v_; }

 private:
  ChassisParams params_;
  ChassisState state_;
  double cmd_v_ = 0, cmd_steering_ = 0, cmd_time_ = -1e9;
  bool have_command_ = false;
  double requested_steering_ = 0;
  uint64_t steering_clamps_ = 0, speed_clamps_ = 0;
};

// True wheel intrinsics (docs/interfaces.md): true radius = nominal x scale,
// true track = nominal x track_scale.
struct WheelErrors {
  double left_radius_scale = 1, right_radius_scale = 1, track_scale = 1;
  double slip_sigma = 0.0;             // relative slip, std dev (Gauss-Markov)
  double slip_correlation_time = 0.5;  // [s]
};

// The wheel scales of a calibration file (the simulator's true mounts); no slip.
WheelErrors wheelErrorsFrom(const CalibrationFile& file);

// Rear-wheel encoders: ticks from the true wheel motion (true radii and
// track, slip), as the RMP's encoders would count them.
class WheelEncoders {
 public:
  WheelEncoders(const ChassisParams& nominal, const WheelErrors& errors, uint64_t seed);
  // base_link moved by arc length ds and heading change dyaw over dt.
  void advance(double ds, double dyaw, double dt, bool noise);
  int64_t leftTicks() const;
  int64_t rightTicks() const;
  double leftAngle() const { return left_angle_; }    // [rad] true wheel rotation
  double rightAngle() const { return right_angle_; }

 private:
  ChassisParams nominal_;
  WheelErrors e_;
  std::mt19937_64 rng_;
  double left_angle_ = 0, right_angle_ = 0;
  double slip_left_ = 0, slip_right_ = 0;
};

// Dead reckoning from encoder ticks with the NOMINAL radius and track
// (what the robot believes), in the odom frame (= base_link at start).
class WheelOdometry {
 public:
  explicit WheelOdometry(const ChassisParams& nominal);
  void update(int64_t left_ticks, int64_t right_ticks, double dt);
  const Pose2D& pose() const { return pose_; }
  double v() const { return v_; }
  double omega() const { return omega_; }
  double distance() const { return distance_; }

 private:
  ChassisParams p_;
  Pose2D pose_;
  int64_t last_left_ = 0, last_right_ = 0;
  bool first_ = true;
  double v_ = 0, omega_ = 0, distance_ = 0;
};

// Bullet collision of the robot's body shapes (chassisCollisionShapes())
// against the world mesh.
class ChassisCollider {
 public:
  ChassisCollider(const TriangleMesh& world, const std::vector<BodyShape>& shapes);
  ~ChassisCollider();
  ChassisCollider(const ChassisCollider&) = delete;
  ChassisCollider& operator=(const ChassisCollider&) = delete;
  // True when a body shape at base_link pose `pose` penetrates the world
  // deeper than `tolerance` [m].
  bool collides(const Pose2D& pose, double tolerance = 1e-4) const;
  // Radius of a circle around base_link that contains every body shape in
  // plan view (for a cheap distance pre-check).
  double boundingRadius() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sim
}  // namespace robobim
