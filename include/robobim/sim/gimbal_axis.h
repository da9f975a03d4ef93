// The simulated LiDAR gimbal axis: a small C++ interface (GimbalAxis) with
// the simulator's own model behind it (GimbalAxisModel: rigid body on a
// revolute joint with inertia, viscous and Coulomb friction, gravity, a
// torque limit, a quantising encoder, and the firmware's cascaded
// position/velocity controller with its mode machine). The STM32 firmware's
// pure-C control module runs behind the same interface in
// FirmwareGimbalAxis (firmware_gimbal_axis.h), the simulator's default;
// this model stays selectable (SimConfig::gimbal_model "simple"). ROS-free.
//
// Modes are identical to robobim/GimbalCommand: DISABLED, HOLD, ANGLE,
// VELOCITY, SWEEP; faults use GimbalStatus's bit values.
#pragma once

#include "robobim/common/robot_model.h"

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>

namespace robobim {
namespace sim {

struct GimbalCommandData {
  enum Mode : uint8_t { DISABLED = 0, HOLD = 1, ANGLE = 2, VELOCITY = 3, SWEEP = 4 };
  uint8_t mode = DISABLED;
  double angle = 0;       // [rad] ANGLE target
  double velocity = 0;    // [rad/s] VELOCITY rate; ANGLE max slew (0 = default)
  double sweep_min = 0;   // [rad]
  double sweep_max = 0;   // [rad]
  double sweep_rate = 0;  // [rad/s] > 0
  bool arm = false;       // clear latched faults and re-arm first
};
const char* gimbalModeName(uint8_t mode);
// "" when the command is well-formed, otherwise what is wrong (unknown mode,
// non-finite value, sweep_min >= sweep_max, sweep_rate <= 0, negative
// velocity limit in ANGLE).
std::string validateGimbalCommand(const GimbalCommandData& cmd);

// Fault bits (same values as robobim/GimbalStatus).
enum GimbalFault : uint32_t {
  kFaultCommandTimeout = 1,
  kFaultHardLimit = 2,
};

struct GimbalAxisState {
  double angle = 0;              // [rad] true joint angle
  double velocity = 0;           // [rad/s] true joint rate
  double measured_angle = 0;     // [rad] encoder reading (quantised, zero offset included)
  double measured_velocity = 0;  // [rad/s] filtered derivative of the reading
  double angle_setpoint = 0;     // [rad] outer-loop setpoint (reading coordinates)
  double velocity_setpoint = 0;  // [rad/s] inner-loop setpoint
  double torque = 0;             // [N m] motor torque
  float motor_command = 0;       // [-1, 1] torque / torque limit
  uint8_t mode = GimbalCommandData::DISABLED;
  bool armed = true;
  uint32_t faults = 0;
  uint64_t mcu_time_us = 0;      // [us] controller clock (firmware axis; 0 in the simple model)
};

class GimbalAxis {
 public:
  virtual ~GimbalAxis() = default;
  // Applies a command received at sim time t [s]. Returns "" when applied,
  // otherwise why it was rejected (malformed, or a latched fault without
  // `arm`); a rejected command changes nothing but still counts as a sign of
  // life for the command timeout only when it is well-formed.
  virtual std::string command(const GimbalCommandData& cmd, double t) = 0;
  // Advances the axis from t to t + dt.
  virtual void step(double t, double dt) = 0;
  // Yaw rate of the robot [rad/s] (about the world's vertical) for the
  // LiDAR rotor's gyroscopic load; models without that load ignore it.
  virtual void setBaseYawRate(double /*yaw_rate*/) {}
  virtual const GimbalAxisState& state() const = 0;
};

struct GimbalAxisParams {
  // Plant (from the URDF: links on the gimbal joint, joint dynamics, limits).
  double inertia = 0.0027;          // [kg m^2] about the joint axis
  double viscous_damping = 0.01;    // [N m s/rad] URDF <dynamics damping>
  double coulomb_friction = 0.02;   // [N m] URDF <dynamics friction>
  double torque_limit = 3.0;        // [N m] URDF <limit effort>
  double mass = 0;                  // [kg] of everything on the joint
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // [m] in the joint's child frame at angle 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();    // unit, joint frame
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.80665);  // in the joint frame [m/s^2]
  // Encoder.
  int encoder_counts = 16384;       // per revolution (14-bit magnetic encoder class)
  double zero_offset = 0;           // [rad] reading - truth (true_mounts gimbal_zero_offset)
  double velocity_filter_tau = 0.002;  // [s] first-order filter of the measured rate
  // Controller (thesis Fig. 3.4: outer position PID, inner velocity loop).
  double control_rate = 1000;       // [Hz]
  double position_kp = 30, position_ki = 40, position_kd = 0;
  double velocity_kp = 0.35, velocity_ki = 6, velocity_kd = 0;
  double acceleration_feedforward = 1;  // x inertia x setpoint acceleration
  // Limits and setpoint generation (config/robot.yaml gimbal:).
  double soft_limit = 1.5708;       // [rad] setpoints clamped to +/- this
  double hard_limit = 1.6581;       // [rad] |reading| beyond trips a latched fault
  double max_velocity = 3.0;        // [rad/s]
  double max_acceleration = 4.0;    // [rad/s^2] of the setpoint profile (smooth reversals)
  double default_slew_rate = 1.0;   // [rad/s] ANGLE/HOLD when no rate is given
  // Command timeout: no command for this long -> HOLD (bit set); for
  // timeout + hold_before_disable -> DISABLED, latched until re-armed.
  double command_timeout = 1.0;     // [s] 0 = off
  double hold_before_disable = 2.0; // [s]
  // Simulated integration step of the plant (sub-steps of the control tick).
  double plant_step = 1e-4;         // [s]
};

// Plant parameters and limits from the robot model (URDF inertials of the
// links on the gimbal joint, joint dynamics and limits, config/robot.yaml
// gimbal limits), all from RobotModel. Gravity is resolved in the joint
// frame for a robot standing level with the given gimbal_base mount.
GimbalAxisParams gimbalAxisParamsFromRobot(const RobotModel& model);

class GimbalAxisModel : public GimbalAxis {
 public:
  explicit GimbalAxisModel(const GimbalAxisParams& params, double initial_angle = 0.0);
  std::string command(const GimbalCommandData& cmd, double t) override;
  void step(double t, double dt) override;
  const GimbalAxisState& state() const override { return state_; }
  const GimbalAxisParams& params() const { return p_; }

 private:
  void controlTick(double t, double dt);
  void enterMode(const GimbalCommandData& cmd);
  void profileTo(double target, double rate, double dt);
  double gravityTorque(double angle) const;
  double quantise(double angle) const;

  GimbalAxisParams p_;
  GimbalAxisState state_;
  GimbalCommandData active_;
  double last_command_time_ = 0;
  bool have_command_ = false;
  double control_accumulator_ = 0;
  double hold_angle_ = 0;
  double sweep_target_ = 0;
  double profile_velocity_ = 0;       // [rad/s] of the setpoint profile
  double setpoint_acceleration_ = 0;
  double position_integral_ = 0, velocity_integral_ = 0;
  double last_velocity_error_ = 0, last_position_error_ = 0;
  double last_reading_ = 0;
};

}  // namespace sim
}  // namespace robobim
