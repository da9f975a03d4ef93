// Host side of the gimbal link, ROS-free: owns the serial port and an I/O
// thread that opens (and re-opens) the device, handshakes the protocol
// version, configures the MCU, keeps it alive, sends commands with
// acknowledgement and retry, and turns telemetry into samples stamped in
// host time (ClockSync). Nothing here blocks the caller: commands are queued
// and the thread does all I/O. Callbacks run on the I/O thread.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <utility>
#include <vector>
#include <thread>

#include "robobim/gimbal/clock_sync.h"
#include "robobim/gimbal/protocol.h"
#include "robobim/gimbal/serial_port.h"

namespace robobim {
namespace gimbal {

struct LinkOptions {
  std::string port = "/dev/ttyACM0";
  int baud = 921600;
  bool exclusive = true;            // TIOCEXCL on the port
  uint32_t telemetry_hz = 500;      // requested status rate (the MCU may cap it)
  double keepalive_period = 0.05;   // [s]
  double handshake_timeout = 0.5;   // [s] per hello
  int handshake_attempts = 6;       // then the port is re-opened
  double link_timeout = 0.5;        // [s] without a valid line: link lost, re-open
  double reopen_interval = 1.0;     // [s] between open attempts
  double ack_timeout = 0.2;         // [s] before a command is sent again
  int command_retries = 3;
  double command_max_age = 1.0;     // [s] a queued command older than this is dropped
  uint32_t mcu_timeout_ms = 250;    // MCU command timeout -> HOLD
  uint32_t mcu_hold_ms = 1000;      // then DISABLED + fault
  // Joint limits for the MCU (from the robot model), sent while it is disarmed.
  bool send_limits = false;
  float soft_limit = 0, hard_limit = 0, max_velocity = 0, max_acceleration = 0, zero_offset = 0;
  // Controller gains, sent when set.
  bool send_gains = false;
  float pos_kp = 0, pos_ki = 0, pos_kd = 0, vel_kp = 0, vel_ki = 0, vel_kd = 0;
  ClockSync::Options clock;
};

// The driver's parameters (config/gimbal.yaml, robobim/GimbalDriver) in the
// units people set them in; toLinkOptions() turns them into LinkOptions.
struct DriverConfig {
  std::string port = "/dev/ttyACM0";
  int baud = 921600;
  bool exclusive = true;
  int telemetry_rate = 500;          // [Hz]
  double keepalive_rate = 20.0;      // [Hz]
  double command_timeout = 0.25;     // [s] MCU: no command -> HOLD
  double hold_timeout = 1.0;         // [s] MCU: then DISABLED + fault
  double link_timeout = 0.5;         // [s]
  double reopen_interval = 1.0;      // [s]
  double ack_timeout = 0.2;          // [s]
  double command_watchdog = 0.0;     // [s] > 0: keepalives stop without /gimbal/command
  double status_rate = 100.0;        // [Hz] /gimbal/status
  double link_down_status_rate = 2.0;  // [Hz]
  double clock_window = 10.0;        // [s]
  double clock_max_drift = 0.02;
  double link_latency = 0.0;         // [s]
  double max_acceleration = 150.0;   // [rad/s^2]
  double zero_offset = 0.0;          // [rad] encoder reading at joint angle 0
  // "" or what is out of range.
  std::string validate() const;
  LinkOptions toLinkOptions() const;
};

template <class Visit>
void forEachParameter(DriverConfig& c, Visit&& v) {
  v("port", c.port);
  v("baud", c.baud);
  v("exclusive", c.exclusive);
  v("telemetry_rate", c.telemetry_rate);
  v("keepalive_rate", c.keepalive_rate);
  v("command_timeout", c.command_timeout);
  v("hold_timeout", c.hold_timeout);
  v("link_timeout", c.link_timeout);
  v("reopen_interval", c.reopen_interval);
  v("ack_timeout", c.ack_timeout);
  v("command_watchdog", c.command_watchdog);
  v("status_rate", c.status_rate);
  v("link_down_status_rate", c.link_down_status_rate);
  v("clock_window", c.clock_window);
  v("clock_max_drift", c.clock_max_drift);
  v("link_latency", c.link_latency);
  v("max_acceleration", c.max_acceleration);
  v("zero_offset", c.zero_offset);
}

enum class LinkState {
  Closed,           // port not open (absent, unplugged): retrying
  Handshake,        // waiting for the hello acknowledgement
  Configuring,      // sending rate, timeouts, limits, gains
  Running,          // commands accepted
  VersionMismatch,  // the MCU speaks another protocol version
};
const char* toString(LinkState s);

struct StatusSample {
  uint64_t mcu_us = 0;      // MCU sample time
  double stamp = 0;         // the same instant in host time (ClockSync)
  double arrival = 0;       // host time the line arrived (for diagnostics only)
  uint8_t mode = 0;
  bool armed = false;
  float angle = 0, velocity = 0, angle_setpoint = 0, velocity_setpoint = 0, motor_command = 0;
  uint32_t faults = 0;
  std::string reset_cause;
};

struct McuInfo {
  bool valid = false;
  uint32_t proto = 0;
  std::string fw, hw, reset_cause, clock;
  uint32_t inner_hz = 0, outer_hz = 0, faults = 0;
};

struct LinkStats {
  uint64_t rx_bytes = 0, rx_lines = 0;
  uint64_t rx_invalid = 0;      // lines from the MCU that failed CRC/parse
  uint64_t rx_overflow = 0;     // over-long lines from the MCU
  uint64_t status = 0;          // telemetry samples
  uint64_t tx_lines = 0, acks = 0;
  std::array<uint64_t, GP_ERR_COUNT> mcu_errors{};  // error replies by code
  uint64_t ack_timeouts = 0, commands_failed = 0, commands_dropped = 0;
  uint64_t opens = 0, open_failures = 0, link_losses = 0, mcu_resets = 0;
  uint64_t stamps_held = 0;     // stamps moved forward to stay monotonic
  uint64_t stamps_clamped = 0;  // stamps moved back to the arrival time
  double clock_drift = 0;       // ClockSync drift (e.g. 2e-5 = 20 ppm)
  size_t clock_points = 0;
  double last_excess_latency = 0;
};

// The link's counters and the MCU's identity as (name, value) lines for
// diagnostics.
std::vector<std::pair<std::string, std::string>> linkReport(const LinkStats& stats, const McuInfo& info);
// The controller's last state as (name, value) lines: mode, angles [deg], faults.
std::vector<std::pair<std::string, std::string>> controllerReport(const StatusSample& s);

class GimbalLink {
 public:
  using Clock = std::function<double()>;  // host time now [s]

  // clock: the host time base for stamps (default: steady clock seconds).
  explicit GimbalLink(const LinkOptions& options, Clock clock = Clock());
  ~GimbalLink();
  GimbalLink(const GimbalLink&) = delete;
  GimbalLink& operator=(const GimbalLink&) = delete;

  // Set the callbacks before start().
  std::function<void(const StatusSample&)> on_status;
  std::function<void(LinkState, const std::string& why)> on_state;
  std::function<void(const McuInfo&)> on_info;
  // Every error reply from the MCU and every command the link gave up on.
  std::function<void(const std::string& what)> on_error;

  void start();
  void stop();

  // Thread-safe, non-blocking. A newer mode command replaces one not yet
  // acknowledged. Commands wait while the link is coming up (handshake,
  // configuration) for up to command_max_age; while it is closed they are
  // dropped (with on_error): nothing stale runs after a reconnect.
  void sendMode(uint8_t mode, float angle, float velocity, float sweep_lo, float sweep_hi,
                float sweep_rate, bool arm);
  void sendArm();
  void sendDisarm();
  // Gains: used for every (re)configuration of the MCU from now on, and sent
  // at once when the link runs.
  void setGains(float pos_kp, float pos_ki, float pos_kd, float vel_kp, float vel_ki,
                float vel_kd);
  // Keepalives on/off (off: the MCU's command timeout takes over).
  void setKeepalive(bool enabled) { keepalive_.store(enabled); }

  LinkState state() const { return state_.load(); }
  LinkStats stats() const;
  McuInfo info() const;

 private:
  struct Pending {
    bool active = false;
    gp_msg msg;
    uint32_t seq = 0;
    double sent = 0;
    int tries = 0;
  };
  void run();
  void setState(LinkState s, const std::string& why);
  void openPort(double now);
  void closePort(const std::string& why);
  void startHandshake(double now);
  void startConfiguration(double now);
  uint32_t queueTx(gp_msg msg);
  void flushTx();
  void onBytes(const char* data, size_t n, double t);
  void onLine(const char* line, size_t len, double t);
  void onReply(const gp_msg& m, double now);
  void onStatus(const gp_msg& m, double arrival);
  void onInfo(const gp_msg& m);
  void timers(double now);
  void takeCommands(double now);
  void error(const std::string& what);

  LinkOptions opt_;
  Clock clock_;
  SerialPort port_;
  int wake_fd_ = -1;
  std::thread thread_;
  std::atomic<bool> running_{false};
  std::atomic<bool> keepalive_{true};
  std::atomic<LinkState> state_{LinkState::Closed};

  // I/O thread state
  gp_framer framer_;
  double line_start_ = -1;  // arrival of the first byte of the line being framed
  std::string tx_;
  uint32_t seq_ = 0;
  double next_open_ = 0, last_rx_ = 0, next_keepalive_ = 0, hello_deadline_ = 0;
  double config_deadline_ = 0;
  int hello_attempts_ = 0;
  uint32_t hello_seq_ = 0;
  std::deque<uint32_t> config_seqs_;
  Pending pending_;
  ClockSync clock_sync_;
  uint64_t last_status_us_ = 0;
  double last_stamp_ = 0;
  std::string last_open_error_;

  // shared with callers
  mutable std::mutex mutex_;
  struct Queued {
    gp_msg msg;
    double queued_at;
  };
  std::deque<Queued> commands_;
  void enqueue(const gp_msg& m);
  LinkStats stats_;
  McuInfo info_;
  LinkOptions gains_;  // only the gain fields are used
  bool gains_changed_ = false;
};

}  // namespace gimbal
}  // namespace robobim
