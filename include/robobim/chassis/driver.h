// The chassis driver core: a CAN transport, the protocol profile, the state
// machine, the command limiter, the watchdog and the odometry, run by one
// I/O thread of its own. Every public call is thread-safe and never waits
// for I/O (the I/O thread is woken through a pipe), so a ROS callback that
// calls it never blocks its nodelet manager. ROS-free.
//
// Safety (docs/chassis.md):
//  - the motion frame is sent every 1/keepalive_rate s (>= 20 Hz) whatever
//    the mode; outside ENABLED it carries zero;
//  - cmd_vel_timeout after the last valid command the command goes to zero
//    at once (the I/O thread wakes at that deadline, not at the next
//    keep-alive);
//  - no valid status frame for status_timeout -> zero + FAULT (latched);
//  - estop() sends the profile's estop frames at once (and zero motion),
//    latched until reset(); an asserted e-stop input refuses the reset;
//  - malformed and out-of-range frames are counted, never acted on;
//  - a lost port or socket is reopened every reopen_interval.
#pragma once

#include "robobim/chassis/codec.h"
#include "robobim/chassis/kinematics.h"
#include "robobim/chassis/state_machine.h"
#include "robobim/chassis/transport.h"

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace robobim {
namespace chassis {

struct DriverConfig {
  double keepalive_rate = 50.0;    // [Hz] motion frames, >= 20
  double cmd_vel_timeout = 0.15;   // [s] command -> 0 after the last valid cmd_vel (<= 0.2)
  double status_timeout = 0.1;     // [s] status missing this long -> stop + FAULT
  double enable_timeout = 1.0;     // [s] the chassis must report a drive mode after enable
  double reopen_interval = 0.5;    // [s] between attempts to open a lost port
  double estop_repeat = 1.0;       // [s] the estop frames are repeated this often while latched
  double wheel_error = 1e-4;       // [m] odometry: variance of a wheel's displacement = k |d|
  double speed_sigma = 0.02;       // [m/s] odometry twist standard deviation
  double yaw_rate_sigma = 0.02;    // [rad/s]
  double max_odom_step = 0.5;      // [m] a larger wheel step per status cycle is refused
  bool reset_integrators = true;   // send the profile's reset_integrators after each (re)connect
  // "" or what is invalid.
  std::string check() const;
};

template <class V>
void forEachParameter(DriverConfig& c, V&& v) {
  v("keepalive_rate", c.keepalive_rate);
  v("cmd_vel_timeout", c.cmd_vel_timeout);
  v("status_timeout", c.status_timeout);
  v("enable_timeout", c.enable_timeout);
  v("reopen_interval", c.reopen_interval);
  v("estop_repeat", c.estop_repeat);
  v("wheel_error", c.wheel_error);
  v("speed_sigma", c.speed_sigma);
  v("yaw_rate_sigma", c.yaw_rate_sigma);
  v("max_odom_step", c.max_odom_step);
  v("reset_integrators", c.reset_integrators);
}

struct OdometrySample {
  double stamp = 0;       // stamp clock when the cycle's last frame was read
  double rx_steady = 0;   // steady clock of that read (latency figures)
  Pose2 pose;             // base_link in odom
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // x, y, yaw
  BodyTwist twist;        // from the wheel speeds (calibrated)
  double speed_sigma = 0, yaw_rate_sigma = 0;
  WheelSpeeds wheels;     // as reported [m/s]
  double distance = 0;    // [m] travelled
  double frame_counter = -1;  // the cycle's frame counter when the profile has one (-1: none)
};

struct DriverCounters {
  uint64_t keepalives = 0;          // motion frames sent
  uint64_t commands = 0, commands_rejected = 0;
  uint64_t watchdog_stops = 0;      // cmd_vel_timeout expiries while a command was active
  uint64_t status_timeouts = 0;
  uint64_t saturated = 0;           // command values clipped by the profile's field ranges
  uint64_t limited = 0;             // keep-alives whose command a limit changed
  uint64_t odom_cycles = 0, odom_rejected = 0;
  uint64_t estop_frames = 0;
  uint64_t send_failures = 0;
  uint64_t bus_events = 0;
};

struct DriverStatus {
  Mode mode = Mode::Disconnected;
  std::string reason;
  uint32_t faults = 0;
  bool link = false;                 // status frames fresh
  bool transport_open = false;
  std::string transport;             // "slcan:/dev/..."
  bool estop_input = false;          // the e-stop topic holds it asserted
  bool enable_confirmed = false;     // the chassis reports a drive mode
  ChassisReport report;
  std::string chassis_mode;          // operational mode name ("" = not reported)
  BodyTwist target, sent;            // last valid cmd_vel, last command on the bus
  LimitFlags limits_hit;
  CommandLimits limits;
  DecodeCounters decode;
  TransportStats transport_stats;
  DriverCounters counters;
  double status_age = -1;            // [s] since the last valid status frame (-1 = never)
  double command_age = -1;           // [s] since the last valid cmd_vel
  std::string last_error, last_bad_frame;
};

class ChassisDriver {
 public:
  ChassisDriver(const ProtocolProfile& profile, std::unique_ptr<CanTransport> transport, const Kinematics& kinematics,
                const CommandLimits& limits, const DriverConfig& config, std::function<double()> stamp_clock);
  ~ChassisDriver();
  ChassisDriver(const ChassisDriver&) = delete;
  ChassisDriver& operator=(const ChassisDriver&) = delete;

  // Callbacks run on the I/O thread; set them before start().
  std::function<void(const OdometrySample&)> on_odometry;
  std::function<void(const DriverStatus&)> on_cycle;  // each status cycle
  std::function<void(Mode from, Mode to, const std::string& why)> on_mode;
  std::function<void(const std::string&)> on_warning;
  std::function<void(const std::string&)> on_info;   // port opened, ...
  std::function<void(const CanFrame&, double steady)> on_sent;      // every frame put on the bus
  std::function<void(const CanFrame&, double steady)> on_received;  // every frame read

  void start();
  void stop();

  // All thread-safe and non-blocking. "" = accepted, else why not.
  std::string command(double v, double omega);
  std::string enable();
  std::string disable();
  std::string reset();
  void estop(const std::string& source);
  // A held e-stop input (topic): asserting latches the e-stop; releasing
  // only allows a reset.
  void setEstopInput(bool asserted, const std::string& source);
  // Lower limits (dynamic_reconfigure); clamped to the robot's; "" or why refused.
  std::string setLimits(const CommandLimits& limits);
  void resetOdometry();

  DriverStatus status() const;
  Mode mode() const;
  const ProtocolCodec& codec() const { return codec_; }
  static double steadyNow();

 private:
  void run();
  void wake();
  void openTransport(double now);
  void handleFrame(const CanFrame& f, double now, std::vector<std::function<void()>>* deferred);
  void sendFrame(const CanFrame& f, double now);
  void sendMotion(double now, bool force_zero);
  void sendAction(const std::string& action, double now);
  void linkLost(uint32_t fault, const std::string& why, double now);
  DriverStatus statusLocked(double now) const;

  ProtocolCodec codec_;
  std::unique_ptr<CanTransport> transport_;
  Kinematics kin_;
  CommandLimits robot_limits_;
  DriverConfig cfg_;
  std::function<double()> stamp_clock_;

  mutable std::mutex mutex_;
  StateMachine sm_;
  CommandLimiter limiter_;
  WheelOdometry odom_;
  ChassisReport report_;
  DecodeCounters decode_;
  DriverCounters counters_;
  BodyTwist target_, sent_;
  LimitFlags limits_hit_;
  double last_cmd_ = -1, last_status_ = -1, enable_time_ = -1, last_estop_sent_ = -1e9;
  bool command_active_ = false, enable_confirmed_ = false, estop_input_ = false;
  bool pending_estop_ = false, pending_enable_ = false, pending_disable_ = false, pending_integrators_ = false;
  bool pending_odom_reset_ = false;
  std::string last_error_, last_bad_frame_;
  double next_open_ = 0, next_keepalive_ = 0, last_keepalive_ = -1, last_warning_ = -1e9;
  double last_cycle_ = -1, speed_left_ = 0, speed_right_ = 0, integrators_settle_until_ = -1;
  bool has_cycle_end_ = false, in_link_lost_ = false;
  std::vector<std::string> pending_warnings_, pending_infos_;

  std::atomic<bool> running_{false};
  std::thread thread_;
  int wake_pipe_[2] = {-1, -1};
};

}  // namespace chassis
}  // namespace robobim
