// The simulator's gimbal axis running the real firmware control code: an
// adapter (FirmwareGimbalAxis) behind the GimbalAxis interface that steps
// the STM32 firmware's pure-C controller (firmware/stm32_gimbal/control/,
// library robobim_gimbal_control) at its real rates (inner velocity loop
// 10 kHz, outer position loop 1 kHz) on the firmware's plant model
// (firmware/stm32_gimbal/sim/plant.c: BLDC dq electrics, voltage-source
// bridge, cogging, quantising incremental encoder, end stops), whose
// mechanics come from the URDF: inertia, damping and friction of the joint,
// gravity of the payload's centre of mass (with the true gimbal_base mount),
// and the LiDAR rotor's gyroscopic torque when the robot yaws.
//
// Commands take the host driver's path to the MCU: the driver's checks
// (robobim/GimbalDriver), the protocol's encoder and decoder (6-decimal
// floats, range checks), then the firmware application's handling (a
// decoded line is a sign of life; `arm` arms first; gc_set_command). Modes,
// arming, alignment, limits, timeouts and fault bits are therefore the
// firmware's own, bit for bit (fault bits = robobim/GimbalStatus FAULT_*).
// ROS-free; the firmware's C headers stay in the .cpp.
#pragma once

#include "robobim/sim/gimbal_axis.h"

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace robobim {
namespace sim {

struct FirmwareGimbalParams {
  // --- Plant: mechanics from the URDF (firmwareGimbalParamsFromRobot) -----
  double inertia = 0;            // [kg m^2] about the joint axis
  double viscous_damping = 0;    // [N m s/rad] URDF <dynamics damping>
  double coulomb_friction = 0;   // [N m] URDF <dynamics friction>
  double mass = 0;               // [kg] on the joint (gravity torque)
  Eigen::Vector3d com = Eigen::Vector3d::Zero();    // [m] joint frame at angle 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();  // unit, joint frame
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.80665);  // joint frame [m/s^2]
  // LiDAR rotor: gyroscopic torque a . (H x Omega_base) when the robot yaws.
  // spin_axis: direction of the rotor's angular momentum in the joint frame
  // at angle 0 (the VLP-32C turns clockwise seen from above: -z of
  // `velodyne`); magnitude rotor_inertia x 2 pi rpm / 60.
  Eigen::Vector3d spin_axis = -Eigen::Vector3d::UnitZ();
  double rotor_inertia = 3.2e-4;  // [kg m^2] VLP-32C rotor, ~0.4 kg at 40 mm (estimate)
  double lidar_rpm = 600;         // 0 = rotor still
  // Encoder: reading at joint angle 0 (true_mounts gimbal_zero_offset).
  double encoder_zero_offset = 0;  // [rad]
  // Motor, cogging, encoder resolution and end stops stay the firmware
  // plant's (gplant_default_params: GM4108-class motor, 8192 counts/rev).
  int plant_substeps = 1;          // plant integration steps per inner tick

  // --- Firmware configuration, as the host driver sends it --------------
  // Loop rates compiled into the firmware (10 kHz / every 10th tick).
  int inner_hz = 10000;
  int outer_divider = 10;
  // Joint limits (robot.yaml gimbal: soft, hard, max_velocity) and
  // config/gimbal.yaml's max_acceleration and zero_offset: the `cfg` message.
  double soft_limit = 1.5708, hard_limit = 1.6581, max_velocity = 3.0;
  double max_acceleration = 150;
  double controller_zero_offset = 0;  // [rad] encoder reading the firmware calls joint angle 0
  // Gains (config/gimbal.yaml, the `gains` message); NaN = firmware default.
  double pos_kp = NAN, pos_ki = NAN, pos_kd = NAN, vel_kp = NAN, vel_ki = NAN, vel_kd = NAN;
  // Command timeout in the simulator's terms: no GimbalCommand for
  // command_timeout -> HOLD (firmware timeout event), hold_before_disable
  // more -> DISABLED with FAULT_COMMAND_TIMEOUT latched. 0 = off: like the
  // real driver with command_watchdog 0, whose keepalives keep the MCU
  // alive for as long as the link runs.
  double command_timeout = 0.25;     // [s] firmware default
  double hold_before_disable = 1.0;  // [s]
  // true (the simulator's default): the MCU was armed and aligned before
  // the simulation starts (then disarmed with the axis at rest at the
  // initial angle), so the first arm + command moves at once. false: the
  // first arm runs the firmware's 1.5 s electrical alignment (the arm moves
  // a few degrees) before the command, as after a real power-up.
  bool pre_aligned = true;
};

// Mechanics from the robot model (as gimbalAxisParamsFromRobot),
// limits from robot.yaml, the rotor's spin axis from `lidar_link` (when it
// is on the gimbal), everything else the firmware's defaults.
FirmwareGimbalParams firmwareGimbalParamsFromRobot(const RobotModel& model,
                                                   const std::string& lidar_link = "velodyne");
// Reads the driver settings the MCU receives from config/gimbal.yaml
// (max_acceleration, zero_offset, pos_kp ... vel_kd; link settings are
// ignored). Throws naming the file and key on a non-numeric value.
void applyGimbalDriverConfig(FirmwareGimbalParams& p, const std::string& yaml_text,
                             const std::string& source);
// Sets a parameter by name (the names of the fields above; booleans as
// 0/1). Throws with the list of known names for an unknown one.
void setFirmwareGimbalParam(FirmwareGimbalParams& p, const std::string& name, double value);
std::vector<std::string> firmwareGimbalParamNames();

class FirmwareGimbalAxis : public GimbalAxis {
 public:
  // Throws std::runtime_error with the firmware's reason for parameters it
  // refuses (gc_check_params, gc_set_limits) or a failed pre-alignment.
  explicit FirmwareGimbalAxis(const FirmwareGimbalParams& params, double initial_angle = 0.0);
  ~FirmwareGimbalAxis() override;
  FirmwareGimbalAxis(const FirmwareGimbalAxis&) = delete;
  FirmwareGimbalAxis& operator=(const FirmwareGimbalAxis&) = delete;

  // "" when the firmware accepted it, otherwise "<code>: <why>" with the
  // protocol's error code (range, state) and the firmware's reason.
  std::string command(const GimbalCommandData& cmd, double t) override;
  void step(double t, double dt) override;
  void setBaseYawRate(double yaw_rate) override { yaw_rate_ = yaw_rate; }
  const GimbalAxisState& state() const override { return state_; }

  const FirmwareGimbalParams& params() const { return p_; }
  // Inner-loop ticks run so far (the MCU clock is ticks / inner_hz).
  uint64_t ticks() const;
  // Resolution of the encoder reading [rad] (one count).
  double encoderResolution() const;
  // A torque disturbance on the axis [N m] (tests), on top of the modelled loads.
  void setDisturbanceTorque(double torque) { disturbance_ = torque; }
  // Firmware events (GC_EV_* bits) raised since the last call.
  uint32_t takeEvents();

 private:
  struct Impl;
  void tick();
  void advancePlant(double dt);
  void refreshState();

  FirmwareGimbalParams p_;
  std::unique_ptr<Impl> impl_;
  GimbalAxisState state_;
  double yaw_rate_ = 0, disturbance_ = 0;
  // Gravity and gyroscopic torque: tau = cos(q) a + sin(q) b (per unit yaw rate for gyro).
  double gravity_cos_ = 0, gravity_sin_ = 0, gyro_cos_ = 0, gyro_sin_ = 0;
  bool started_ = false;
  double origin_ = 0;        // [s] sim time of tick 0
  double plant_time_ = 0;    // [s] sim time the plant has reached
  uint64_t next_tick_ = 0;   // index of the next inner tick since origin_
  uint32_t seq_ = 0;         // of the protocol lines the "driver" sends
};

}  // namespace sim
}  // namespace robobim
