#include "robobim/gimbal/gimbal_link.h"

#include <cmath>
#include <sstream>

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

namespace robobim {
namespace gimbal {

const char* toString(LinkState s) {
  switch (s) {
    case LinkState::Closed: return "closed";
    case LinkState::Handshake: return "handshake";
    case LinkState::Configuring: return "configuring";
    case LinkState::Running: return "running";
    case LinkState::VersionMismatch: return "version mismatch";
  }
  return "?";
}

static double steadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

GimbalLink::GimbalLink(const LinkOptions& options, Clock clock)
    : opt_(options),
      clock_(clock ? clock : Clock(steadySeconds)),
      clock_sync_(options.clock),
      gains_(options) {
  gp_framer_init(&framer_);
}

GimbalLink::~GimbalLink() { stop(); }

void GimbalLink::start() {
  if (running_.exchange(true)) return;
  wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  thread_ = std::thread(&GimbalLink::run, this);
}

void GimbalLink::stop() {
  if (!running_.exchange(false)) return;
  if (wake_fd_ >= 0) {
    const uint64_t one = 1;
    (void)!::write(wake_fd_, &one, sizeof(one));
  }
  if (thread_.joinable()) thread_.join();
  port_.close();
  if (wake_fd_ >= 0) ::close(wake_fd_);
  wake_fd_ = -1;
}

LinkStats GimbalLink::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

McuInfo GimbalLink::info() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return info_;
}

void GimbalLink::error(const std::string& what) {
  if (on_error) on_error(what);
}

// ----------------------------------------------------------- commands in

static void wake(int fd) {
  if (fd < 0) return;
  const uint64_t one = 1;
  (void)!::write(fd, &one, sizeof(one));
}

void GimbalLink::enqueue(const gp_msg& m) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    commands_.push_back({m, clock_()});
  }
  wake(wake_fd_);
}

void GimbalLink::sendMode(uint8_t mode, float angle, float velocity, float lo, float hi,
                          float rate, bool arm) {
  enqueue(makeMode(mode, angle, velocity, lo, hi, rate, arm));
}

void GimbalLink::sendArm() { enqueue(makeArm()); }

static gp_msg makeGains(const LinkOptions& o) {
  gp_msg m;
  gp_msg_init(&m, GP_MSG_GAINS, 0);
  m.pos_kp = o.pos_kp;
  m.pos_ki = o.pos_ki;
  m.pos_kd = o.pos_kd;
  m.vel_kp = o.vel_kp;
  m.vel_ki = o.vel_ki;
  m.vel_kd = o.vel_kd;
  m.present |= (1ull << GP_F_PP) | (1ull << GP_F_PI) | (1ull << GP_F_PD) | (1ull << GP_F_VP) |
               (1ull << GP_F_VI) | (1ull << GP_F_VD);
  return m;
}

void GimbalLink::setGains(float pp, float pi, float pd, float vp, float vi, float vd) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    gains_.send_gains = true;
    gains_.pos_kp = pp;
    gains_.pos_ki = pi;
    gains_.pos_kd = pd;
    gains_.vel_kp = vp;
    gains_.vel_ki = vi;
    gains_.vel_kd = vd;
    gains_changed_ = true;
  }
  wake(wake_fd_);
}

void GimbalLink::sendDisarm() { enqueue(makeDisarm()); }

void GimbalLink::takeCommands(double now) {
  const LinkState st = state_.load();
  if (st == LinkState::Running) {
    LinkOptions gains;
    bool changed;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      changed = gains_changed_;
      gains_changed_ = false;
      gains = gains_;
    }
    if (changed) queueTx(makeGains(gains));  // acknowledged replies are only counted
  }
  std::deque<Queued> cmds;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (st == LinkState::Handshake || st == LinkState::Configuring) {
      // the link is coming up: keep fresh commands for when it runs
      while (!commands_.empty() && now - commands_.front().queued_at > opt_.command_max_age) {
        cmds.push_back(commands_.front());
        commands_.pop_front();
      }
    } else {
      cmds.swap(commands_);
    }
  }
  for (Queued& q : cmds) {
    if (st != LinkState::Running) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        stats_.commands_dropped++;
      }
      error(std::string("command ") + gp_msg_type_name(q.msg.type) + " dropped: link " +
            toString(st));
      continue;
    }
    // the newest command wins: an unacknowledged older one is not retried
    pending_.active = true;
    pending_.msg = q.msg;
    pending_.tries = 1;
    pending_.sent = now;
    pending_.seq = queueTx(q.msg);
  }
}

// ----------------------------------------------------------------- tx

uint32_t GimbalLink::queueTx(gp_msg msg) {
  msg.seq = ++seq_;
  const std::string line = encode(msg);
  if (line.empty()) {
    error(std::string("cannot encode ") + gp_msg_type_name(msg.type));
    return msg.seq;
  }
  tx_ += line;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.tx_lines++;
  }
  return msg.seq;
}

void GimbalLink::flushTx() {
  while (!tx_.empty() && port_.isOpen()) {
    size_t n = 0;
    const SerialPort::Io io = port_.write(tx_.data(), tx_.size(), &n);
    if (io == SerialPort::Io::Closed) {
      closePort("write failed: device gone");
      return;
    }
    tx_.erase(0, n);
    if (io == SerialPort::Io::WouldBlock || n == 0) break;
  }
  // a device that takes nothing for long is caught by the link timeout; do
  // not let the queue grow without bound meanwhile
  if (tx_.size() > 64 * 1024) tx_.clear();
}

// ------------------------------------------------------------- state

void GimbalLink::setState(LinkState s, const std::string& why) {
  const LinkState old = state_.exchange(s);
  if (old != s && on_state) on_state(s, why);
}

void GimbalLink::openPort(double now) {
  std::string err;
  if (!port_.open(opt_.port, opt_.baud, opt_.exclusive, &err)) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.open_failures++;
    }
    if (err != last_open_error_) error(err);  // once per distinct reason
    last_open_error_ = err;
    next_open_ = now + opt_.reopen_interval;
    return;
  }
  last_open_error_.clear();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.opens++;
  }
  gp_framer_init(&framer_);
  line_start_ = -1;
  tx_.clear();
  clock_sync_.reset();
  last_status_us_ = 0;
  last_stamp_ = 0;
  last_rx_ = now;
  hello_attempts_ = 0;
  startHandshake(now);
}

void GimbalLink::closePort(const std::string& why) {
  if (!port_.isOpen()) return;
  port_.close();
  tx_.clear();
  pending_.active = false;
  config_seqs_.clear();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.link_losses++;
    info_.valid = false;
  }
  next_open_ = clock_() + std::min(0.2, opt_.reopen_interval);
  setState(LinkState::Closed, why);
}

void GimbalLink::startHandshake(double now) {
  setState(LinkState::Handshake, "port " + opt_.port + " open, sending hello");
  hello_seq_ = queueTx(makeHello());
  hello_attempts_++;
  hello_deadline_ = now + opt_.handshake_timeout;
}

void GimbalLink::startConfiguration(double now) {
  setState(LinkState::Configuring, "handshake done, configuring");
  config_seqs_.clear();
  {
    gp_msg m;
    gp_msg_init(&m, GP_MSG_CFG, 0);
    m.telemetry_hz = opt_.telemetry_hz;
    m.timeout_ms = opt_.mcu_timeout_ms;
    m.hold_ms = opt_.mcu_hold_ms;
    GP_SET(&m, GP_F_RATE);
    GP_SET(&m, GP_F_TMO);
    GP_SET(&m, GP_F_HOLD);
    config_seqs_.push_back(queueTx(m));
  }
  if (opt_.send_limits) {
    // refused (state) while the MCU is armed, e.g. after a driver restart:
    // then the MCU keeps the limits it has
    gp_msg m;
    gp_msg_init(&m, GP_MSG_CFG, 0);
    m.soft_limit = opt_.soft_limit;
    m.hard_limit = opt_.hard_limit;
    m.max_velocity = opt_.max_velocity;
    m.max_acceleration = opt_.max_acceleration;
    m.zero_offset = opt_.zero_offset;
    GP_SET(&m, GP_F_SOFT);
    GP_SET(&m, GP_F_HARD);
    GP_SET(&m, GP_F_VMAX);
    GP_SET(&m, GP_F_AMAX);
    GP_SET(&m, GP_F_ZERO);
    config_seqs_.push_back(queueTx(m));
  }
  {
    LinkOptions gains;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      gains = gains_;
      gains_changed_ = false;
    }
    if (gains.send_gains) config_seqs_.push_back(queueTx(makeGains(gains)));
  }
  config_deadline_ = now + 1.0;
}

// ----------------------------------------------------------------- rx

void GimbalLink::onBytes(const char* data, size_t n, double t) {
  size_t pos = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.rx_bytes += n;
  }
  // arrival of a line = the read that brought its first byte (the first
  // byte left the MCU closest to the sample time)
  if (line_start_ < 0) line_start_ = t;
  while (pos < n) {
    size_t used = 0, len = 0;
    const char* line = nullptr;
    const gp_frame_event ev = gp_framer_push(&framer_, data + pos, n - pos, &used, &line, &len);
    pos += used;
    if (ev == GP_FRAME_NONE) break;
    const double start = line_start_;
    line_start_ = (pos < n) ? t : -1;
    if (ev == GP_FRAME_LINE) {
      onLine(line, len, start);
    } else {
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.rx_overflow++;
    }
  }
}

void GimbalLink::onLine(const char* line, size_t len, double arrival) {
  gp_msg m;
  const gp_result r = gp_decode_line(line, len, &m);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.rx_lines++;
    if (r.code != GP_OK) stats_.rx_invalid++;
  }
  if (r.code != GP_OK) {
    error(std::string("invalid line from the MCU (") + gp_error_name(r.code) + ": " + r.why + ")");
    return;
  }
  last_rx_ = clock_();
  switch (m.type) {
    case GP_MSG_STATUS:
      onStatus(m, arrival);
      break;
    case GP_MSG_ACK:
    case GP_MSG_ERR:
      onReply(m, last_rx_);
      break;
    case GP_MSG_BOOT:
      onInfo(m);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        stats_.mcu_resets++;
      }
      clock_sync_.reset();
      last_status_us_ = 0;
      last_stamp_ = 0;
      if (state_.load() == LinkState::Running || state_.load() == LinkState::Configuring) {
        error(std::string("MCU restarted (reset cause ") +
              gp_reset_cause_name(static_cast<gp_reset_cause>(m.reset_cause)) +
              "): configuring again; it is disarmed");
        pending_.active = false;
        startConfiguration(last_rx_);
      }
      break;
    default:
      error(std::string("unexpected message from the MCU: ") + gp_msg_type_name(m.type));
  }
}

void GimbalLink::onInfo(const gp_msg& m) {
  McuInfo info;
  info.valid = true;
  info.proto = m.proto;
  info.fw = m.fw;
  info.hw = gp_hw_name(static_cast<gp_hw>(m.hw));
  info.reset_cause = gp_reset_cause_name(static_cast<gp_reset_cause>(m.reset_cause));
  info.clock = gp_clock_name(static_cast<gp_clock_source>(m.clock));
  info.inner_hz = m.inner_hz;
  info.outer_hz = m.outer_hz;
  info.faults = m.faults;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    info_ = info;
  }
  if (on_info) on_info(info);
}

void GimbalLink::onReply(const gp_msg& m, double now) {
  const bool is_err = m.type == GP_MSG_ERR;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (is_err && m.code < GP_ERR_COUNT) stats_.mcu_errors[m.code]++;
    if (!is_err) stats_.acks++;
  }
  if (is_err) {
    std::string what = std::string("MCU error ") + gp_error_name(static_cast<gp_error_code>(m.code));
    if (GP_HAS(&m, GP_F_RE)) what += " for seq " + std::to_string(m.reply_to);
    if (m.why[0]) what += ": " + std::string(m.why);
    error(what);
  }
  const bool has_re = GP_HAS(&m, GP_F_RE);
  // handshake
  if (state_.load() == LinkState::Handshake || state_.load() == LinkState::VersionMismatch) {
    if (has_re && m.reply_to == hello_seq_) {
      if (!is_err && m.cmd == GP_MSG_HELLO && m.proto == GP_PROTOCOL_VERSION) {
        onInfo(m);
        startConfiguration(now);
      } else if (!is_err) {
        setState(LinkState::VersionMismatch,
                 "MCU speaks protocol " + std::to_string(m.proto) + ", driver " +
                     std::to_string(GP_PROTOCOL_VERSION));
      } else if (m.code == GP_ERR_VERSION) {
        setState(LinkState::VersionMismatch,
                 "MCU refused protocol " + std::to_string(GP_PROTOCOL_VERSION) + " (speaks " +
                     std::to_string(m.proto) + ")");
        hello_deadline_ = now + 5.0;
      }
    }
    return;
  }
  if (state_.load() == LinkState::Configuring && has_re) {
    auto it = std::find(config_seqs_.begin(), config_seqs_.end(), m.reply_to);
    if (it != config_seqs_.end()) config_seqs_.erase(it);
    if (config_seqs_.empty()) setState(LinkState::Running, "configured");
    return;
  }
  if (pending_.active) {
    if (has_re && m.reply_to == pending_.seq) {
      pending_.active = false;  // acknowledged, or refused with a reason (reported above)
    } else if (is_err && !has_re && m.code == GP_ERR_CRC) {
      // our line was corrupted on the way: send it again now
      pending_.sent = -1e9;
    }
  }
}

void GimbalLink::onStatus(const gp_msg& m, double arrival) {
  StatusSample s;
  if (!clock_sync_.add(m.time_us, arrival)) {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.clock_drift = 0;
  }
  s.mcu_us = m.time_us;
  s.stamp = clock_sync_.toHost(m.time_us);
  // Physical bounds the estimate may briefly violate while it adapts (an
  // MCU clock whose rate changes, as under an emulator): a sample was taken
  // before it arrived, and after the previous sample (buffers downstream
  // reject stamps that go back). On a real link both are rare and small.
  if (s.stamp > arrival - opt_.clock.link_latency) {
    s.stamp = arrival - opt_.clock.link_latency;
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.stamps_clamped++;
  }
  if (m.time_us > last_status_us_ && s.stamp <= last_stamp_) {
    s.stamp = last_stamp_ + 1e-6;
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.stamps_held++;
  }
  last_status_us_ = m.time_us;
  last_stamp_ = s.stamp;
  s.arrival = arrival;
  s.mode = m.mode;
  s.armed = m.arm != 0;
  s.angle = m.angle;
  s.velocity = m.velocity;
  s.angle_setpoint = m.angle_setpoint;
  s.velocity_setpoint = m.velocity_setpoint;
  s.motor_command = m.motor_command;
  s.faults = m.faults;
  s.reset_cause = gp_reset_cause_name(static_cast<gp_reset_cause>(m.reset_cause));
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.status++;
    stats_.clock_drift = clock_sync_.drift();
    stats_.clock_points = clock_sync_.points();
    stats_.last_excess_latency = clock_sync_.lastExcessLatency();
  }
  if (on_status) on_status(s);
}

// -------------------------------------------------------------- timers

void GimbalLink::timers(double now) {
  const LinkState st = state_.load();
  if (st == LinkState::Handshake || st == LinkState::VersionMismatch) {
    if (now >= hello_deadline_) {
      if (st == LinkState::Handshake && hello_attempts_ >= opt_.handshake_attempts) {
        closePort("no answer to " + std::to_string(hello_attempts_) +
                  " hello messages (wrong device or baud rate?)");
        return;
      }
      hello_seq_ = queueTx(makeHello());
      hello_attempts_++;
      hello_deadline_ = now + (st == LinkState::VersionMismatch ? 5.0 : opt_.handshake_timeout);
    }
  }
  if (st == LinkState::Configuring && now >= config_deadline_) {
    config_seqs_.clear();
    setState(LinkState::Running, "configuration partly unanswered");
  }
  if (st == LinkState::Running || st == LinkState::Configuring) {
    if (now - last_rx_ > opt_.link_timeout) {
      closePort("no data for " + std::to_string(now - last_rx_).substr(0, 4) + " s");
      return;
    }
    if (keepalive_.load() && now >= next_keepalive_) {
      queueTx(makeKeepalive());
      next_keepalive_ = now + opt_.keepalive_period;
    }
  }
  if (pending_.active && now - pending_.sent > opt_.ack_timeout) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.ack_timeouts++;
    }
    if (pending_.tries > opt_.command_retries) {
      pending_.active = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        stats_.commands_failed++;
      }
      error(std::string("command ") + gp_msg_type_name(pending_.msg.type) + " not acknowledged after " +
            std::to_string(pending_.tries) + " tries");
    } else {
      pending_.tries++;
      pending_.sent = now;
      pending_.seq = queueTx(pending_.msg);
    }
  }
}

// ---------------------------------------------------------------- loop

void GimbalLink::run() {
  char buf[4096];
  while (running_.load()) {
    double now = clock_();
    if (!port_.isOpen()) {
      if (now >= next_open_) openPort(now);
      if (!port_.isOpen()) {
        takeCommands(now);  // drops them, with a message
        pollfd p{wake_fd_, POLLIN, 0};
        poll(&p, 1, 50);
        uint64_t v;
        (void)!::read(wake_fd_, &v, sizeof(v));
        continue;
      }
    }
    pollfd fds[2];
    fds[0] = {port_.fd(), static_cast<short>(POLLIN | (tx_.empty() ? 0 : POLLOUT)), 0};
    fds[1] = {wake_fd_, POLLIN, 0};
    const int r = poll(fds, 2, 5);
    now = clock_();
    if (r > 0 && (fds[1].revents & POLLIN)) {
      uint64_t v;
      (void)!::read(wake_fd_, &v, sizeof(v));
    }
    if (r > 0 && (fds[0].revents & (POLLIN | POLLHUP | POLLERR | POLLNVAL))) {
      for (;;) {
        size_t n = 0;
        const SerialPort::Io io = port_.read(buf, sizeof(buf), &n);
        if (io == SerialPort::Io::Ok) {
          onBytes(buf, n, now);
          if (n < sizeof(buf)) break;
          continue;
        }
        if (io == SerialPort::Io::Closed) {
          closePort("device closed (unplugged?)");
        }
        break;
      }
      if (!port_.isOpen()) continue;
    }
    takeCommands(now);
    timers(now);
    if (port_.isOpen()) flushTx();
  }
}

std::vector<std::pair<std::string, std::string>> linkReport(const LinkStats& s, const McuInfo& info) {
  auto n = [](double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  };
  std::vector<std::pair<std::string, std::string>> r = {
      {"lines received", n(s.rx_lines)},
      {"invalid lines from MCU", n(s.rx_invalid)},
      {"MCU crc errors", n(s.mcu_errors[GP_ERR_CRC])},
      {"MCU parse errors", n(s.mcu_errors[GP_ERR_PARSE])},
      {"MCU range errors", n(s.mcu_errors[GP_ERR_RANGE])},
      {"MCU state errors", n(s.mcu_errors[GP_ERR_STATE])},
      {"MCU version errors", n(s.mcu_errors[GP_ERR_VERSION])},
      {"MCU timeout events", n(s.mcu_errors[GP_ERR_TIMEOUT])},
      {"acks", n(s.acks)},
      {"ack timeouts", n(s.ack_timeouts)},
      {"commands failed", n(s.commands_failed)},
      {"commands dropped", n(s.commands_dropped)},
      {"link losses", n(s.link_losses)},
      {"MCU resets seen", n(s.mcu_resets)},
      {"clock drift [ppm]", n(s.clock_drift * 1e6)},
      {"clock sync points", n(s.clock_points)},
      {"stamps held monotonic", n(s.stamps_held)},
      {"stamps clamped to arrival", n(s.stamps_clamped)}};
  if (info.valid) {
    r.emplace_back("firmware", info.fw + " (" + info.hw + ")");
    r.emplace_back("reset cause", info.reset_cause);
    r.emplace_back("MCU clock", info.clock);
    r.emplace_back("loop rates [Hz]", std::to_string(info.inner_hz) + " / " + std::to_string(info.outer_hz));
  }
  return r;
}

std::vector<std::pair<std::string, std::string>> controllerReport(const StatusSample& s) {
  auto n = [](double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  };
  static const char* const modes[] = {"DISABLED", "HOLD", "ANGLE", "VELOCITY", "SWEEP"};
  return {{"mode", s.mode < 5 ? modes[s.mode] : "?"},
          {"armed", s.armed ? "True" : "False"},
          {"angle [deg]", n(s.angle * 180.0 / M_PI)},
          {"angle setpoint [deg]", n(s.angle_setpoint * 180.0 / M_PI)},
          {"velocity [deg/s]", n(s.velocity * 180.0 / M_PI)},
          {"motor command", n(s.motor_command)},
          {"faults", faultNames(s.faults)},
          {"fault bits", n(s.faults)},
          {"reset cause", s.reset_cause}};
}

std::string DriverConfig::validate() const {
  if (telemetry_rate < 1 || telemetry_rate > 1000) return "telemetry_rate must be in [1, 1000] Hz";
  if (!(keepalive_rate > 0)) return "keepalive_rate must be > 0";
  if (!(command_timeout >= 0.01 && command_timeout <= 60)) return "command_timeout must be in [0.01, 60] s";
  if (!(hold_timeout >= 0 && hold_timeout <= 60)) return "hold_timeout must be in [0, 60] s";
  if (command_timeout < 2.5 / keepalive_rate)
    return "command_timeout must exceed 2.5 keepalive periods (keepalive_rate)";
  if (!(link_down_status_rate > 0)) return "link_down_status_rate must be > 0";
  return "";
}

LinkOptions DriverConfig::toLinkOptions() const {
  LinkOptions o;
  o.port = port;
  o.baud = baud;
  o.exclusive = exclusive;
  o.telemetry_hz = static_cast<uint32_t>(telemetry_rate);
  o.keepalive_period = 1.0 / keepalive_rate;
  o.mcu_timeout_ms = static_cast<uint32_t>(std::lround(command_timeout * 1000));
  o.mcu_hold_ms = static_cast<uint32_t>(std::lround(hold_timeout * 1000));
  o.link_timeout = link_timeout;
  o.reopen_interval = reopen_interval;
  o.ack_timeout = ack_timeout;
  o.clock.window = clock_window;
  o.clock.link_latency = link_latency;
  o.clock.max_drift = clock_max_drift;
  o.max_acceleration = static_cast<float>(max_acceleration);
  o.zero_offset = static_cast<float>(zero_offset);
  return o;
}

}  // namespace gimbal
}  // namespace robobim
