// A simulated chassis that speaks a protocol profile over slcan on a
// pseudo-terminal: a stand-in for the RMP and its USB-CAN adapter in driver
// tests, the benchmark and `sim.launch chassis:=can`. It answers the slcan
// commands as an adapter does, decodes the command frames with the same
// profile as the driver, moves the simulator's chassis model
// (sim::ChassisModel: speed, acceleration and steering limits of robot.yaml;
// sim::WheelEncoders: true wheel radii and track, slip) and sends the status
// frames at its own rate (wall clock), as the real base does. With
// own_model = false the motion comes from outside (feedOdometry(): the
// simulator's wheel odometry) and decoded commands go out through
// on_command (the simulator's /cmd_vel). Unplugging closes the pty and
// removes the link; replugging makes a new pty behind the same link.
// Faults to inject: paused status, corrupt lines, frames of any length,
// the base's own e-stop. ROS-free.
#pragma once

#include "robobim/chassis/codec.h"
#include "robobim/common/robot_model.h"
#include "robobim/sim/chassis.h"

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace robobim {
namespace chassis {

struct ChassisSimOptions {
  double status_rate = 100.0;   // [Hz] status cycles (the legacy RMP: 0.01 s servo frames)
  double physics_rate = 200.0;  // [Hz] own model steps
  bool own_model = true;
  sim::WheelErrors wheel_errors;  // true wheel intrinsics and slip
  uint64_t seed = 1;
  bool noise = true;
  std::string link;             // symlink made to the pty ("" = none)
  double base_battery = 72.0;   // [V] reported
  double ui_battery = 12.0;     // [V]
};

struct ChassisSimState {
  sim::Pose2D truth;            // base_link, relative to the start pose
  double v = 0, omega = 0, steering = 0;   // true motion
  double distance = 0;          // [m] true path length
  int64_t operational_mode = 0; // raw, as reported
  bool motors_enabled = true;
  bool channel_open = false;    // the driver sent "O"
  bool plugged = false;
  double cmd_v = 0, cmd_omega = 0;         // last motion command decoded
  double last_command_time = -1;           // steady clock of its arrival
  uint64_t command_frames = 0, config_frames = 0, rejected_frames = 0, bad_lines = 0, status_cycles = 0;
};

class ChassisSim {
 public:
  ChassisSim(const ProtocolProfile& profile, const ChassisParams& params, const ChassisSimOptions& options);
  ~ChassisSim();
  ChassisSim(const ChassisSim&) = delete;
  ChassisSim& operator=(const ChassisSim&) = delete;

  // Callbacks run on the simulator's thread (set before start()).
  // A decoded command frame (motion or configuration) at its arrival.
  std::function<void(const DecodedFrame&, const CanFrame&, double steady)> on_command_frame;
  // Each motion command for an external model (own_model = false).
  std::function<void(double v, double omega)> on_command;
  // Each status frame written to the pty.
  std::function<void(const CanFrame&, double steady)> on_status_frame;

  bool start(std::string* error);
  void stop();
  // The pty slave's path (or the link when one is made).
  std::string path() const;

  void unplug();
  bool replug(std::string* error);
  void setStatusPaused(bool paused);
  // The base's own e-stop (motors_enabled = false while pressed).
  void setBaseEstop(bool pressed);
  // Raw bytes to the driver (corrupt lines, garbage); a frame of any length.
  void injectRaw(const std::string& bytes);
  void injectFrame(const CanFrame& frame);
  // External model: the (nominal) wheel odometry pose of base_link and its twist.
  void feedOdometry(const sim::Pose2D& odom_pose, double v, double omega);

  ChassisSimState state() const;
  const ChassisParams& params() const { return params_; }
  static double steadyNow();

 private:
  void run();
  bool openPty(std::string* error);
  void closePty();
  void handleLine(const std::string& line, double now);
  void sendStatusCycle(double now);
  void step(double now);
  void writeOut(const std::string& s);

  ProtocolCodec codec_;
  ChassisParams params_;
  ChassisSimOptions opt_;
  mutable std::mutex mutex_;
  std::unique_ptr<sim::ChassisModel> model_;
  std::unique_ptr<sim::WheelEncoders> encoders_;
  ChassisSimState st_;
  double t0_ = 0, last_step_ = 0;
  double left_ = 0, right_ = 0;          // [m] reported wheel displacements (nominal radius)
  double left_zero_ = 0, right_zero_ = 0, yaw_zero_ = 0, fwd_zero_ = 0;
  double wheel_left_speed_ = 0, wheel_right_speed_ = 0;
  double yaw_ = 0, forward_ = 0;         // integrated yaw [rad], forward displacement [m]
  bool have_feed_ = false;
  sim::Pose2D last_feed_;
  bool paused_ = false, base_estop_ = false;
  int master_ = -1, slave_copy_ = -1;
  std::string slave_path_;
  std::string rx_, tx_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace chassis
}  // namespace robobim
