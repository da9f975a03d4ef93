#include "robobim/chassis/driver.h"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace robobim {
namespace chassis {

std::string DriverConfig::check() const {
  if (!(keepalive_rate >= 20 && keepalive_rate <= 1000)) return "keepalive_rate must be in [20, 1000] Hz";
  if (!(cmd_vel_timeout > 0 && cmd_vel_timeout <= 0.2))
    return "cmd_vel_timeout must be in (0, 0.2] s (the command must be zero 200 ms after the last cmd_vel)";
  if (!(status_timeout >= 2.0 / keepalive_rate && status_timeout <= 1.0)) return "status_timeout must be in [2/keepalive_rate, 1] s";
  if (!(enable_timeout > 0)) return "enable_timeout must be > 0";
  if (!(reopen_interval > 0)) return "reopen_interval must be > 0";
  if (!(estop_repeat > 0)) return "estop_repeat must be > 0";
  if (!(wheel_error >= 0) || !(speed_sigma >= 0) || !(yaw_rate_sigma >= 0)) return "odometry sigmas must be >= 0";
  if (!(max_odom_step > 0)) return "max_odom_step must be > 0";
  return "";
}

double ChassisDriver::steadyNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

ChassisDriver::ChassisDriver(const ProtocolProfile& profile, std::unique_ptr<CanTransport> transport,
                             const Kinematics& kinematics, const CommandLimits& limits, const DriverConfig& config,
                             std::function<double()> stamp_clock)
    : codec_(profile),
      transport_(std::move(transport)),
      kin_(kinematics),
      robot_limits_(limits),
      cfg_(config),
      stamp_clock_(std::move(stamp_clock)),
      limiter_(kinematics.wheelbase(), limits),
      odom_(kinematics, config.wheel_error) {
  if (!transport_) throw std::runtime_error("ChassisDriver: no transport");
  std::string bad = cfg_.check();
  if (bad.empty()) bad = limits.check();
  if (!bad.empty()) throw std::runtime_error("chassis driver: " + bad);
  if (!stamp_clock_) stamp_clock_ = &ChassisDriver::steadyNow;
}

ChassisDriver::~ChassisDriver() { stop(); }

void ChassisDriver::start() {
  if (running_.exchange(true)) return;
  if (pipe2(wake_pipe_, O_NONBLOCK | O_CLOEXEC) != 0) {
    running_ = false;
    throw std::runtime_error("ChassisDriver: pipe2 failed");
  }
  next_open_ = next_keepalive_ = steadyNow();
  thread_ = std::thread(&ChassisDriver::run, this);
}

void ChassisDriver::stop() {
  if (!running_.exchange(false)) return;
  wake();
  if (thread_.joinable()) thread_.join();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (transport_->isOpen()) {
      // Leave the base stopped: zero motion and, when enabled, disable.
      const double now = steadyNow();
      limiter_.stop();
      sendMotion(now, true);
      if (sm_.mode() == Mode::Enabled) sendAction("disable", now);
      std::string err;
      transport_->flush(&err);
      transport_->close();
    }
  }
  for (int& fd : wake_pipe_) {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
}

void ChassisDriver::wake() {
  if (wake_pipe_[1] >= 0) {
    const char c = 1;
    if (::write(wake_pipe_[1], &c, 1) < 0) {
      // full pipe: the thread is awake anyway
    }
  }
}

// ------------------------------------------------------------------ API --

std::string ChassisDriver::command(double v, double omega) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!std::isfinite(v) || !std::isfinite(omega)) {
    ++counters_.commands_rejected;
    char b[96];
    std::snprintf(b, sizeof(b), "non-finite command (v %g, omega %g)", v, omega);
    return b;
  }
  ++counters_.commands;
  target_ = {v, omega};
  last_cmd_ = steadyNow();
  command_active_ = true;
  return "";
}

std::string ChassisDriver::enable() {
  std::string r;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const Mode before = sm_.mode();
    r = sm_.requestEnable();
    if (r.empty() && before == Mode::Disabled) {
      pending_enable_ = true;
      enable_time_ = steadyNow();
      enable_confirmed_ = false;
      limiter_.stop();
      target_ = {0, 0};
      command_active_ = false;
    }
  }
  wake();
  return r;
}

std::string ChassisDriver::disable() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (sm_.mode() == Mode::Enabled) {
      sm_.requestDisable();
      pending_disable_ = true;
      limiter_.stop();
    }
  }
  wake();
  return "";
}

std::string ChassisDriver::reset() {
  std::string r;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    r = sm_.requestReset(estop_input_);
    if (r.empty()) {
      limiter_.stop();
      target_ = {0, 0};
      command_active_ = false;
    }
  }
  wake();
  return r;
}

void ChassisDriver::estop(const std::string& source) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    sm_.estop(source);
    pending_estop_ = true;
    limiter_.stop();
    target_ = {0, 0};
    command_active_ = false;
  }
  wake();
}

void ChassisDriver::setEstopInput(bool asserted, const std::string& source) {
  bool latch;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    latch = asserted && !estop_input_;
    estop_input_ = asserted;
  }
  if (latch) estop(source);
}

std::string ChassisDriver::setLimits(const CommandLimits& l) {
  const CommandLimits c = l.clampedTo(robot_limits_);
  const std::string bad = c.check();
  if (!bad.empty()) return bad;
  std::lock_guard<std::mutex> lock(mutex_);
  limiter_.setLimits(c);
  return "";
}

void ChassisDriver::resetOdometry() {
  std::lock_guard<std::mutex> lock(mutex_);
  odom_.reset();
}

Mode ChassisDriver::mode() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return sm_.mode();
}

DriverStatus ChassisDriver::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return statusLocked(steadyNow());
}

DriverStatus ChassisDriver::statusLocked(double now) const {
  DriverStatus s;
  s.mode = sm_.mode();
  s.reason = sm_.reason();
  s.faults = sm_.faults();
  s.link = sm_.linkHealthy();
  s.transport_open = transport_->isOpen();
  s.transport = transport_->name();
  s.estop_input = estop_input_;
  s.enable_confirmed = enable_confirmed_;
  s.report = report_;
  if (const FrameSpec* f = codec_.profile().statusWith(Signal::OperationalMode))
    if (report_.has(Signal::OperationalMode)) {
      const int64_t raw = report_.rawOf(Signal::OperationalMode);
      s.chassis_mode = f->field(Signal::OperationalMode)->valueName(raw);
      if (s.chassis_mode.empty()) s.chassis_mode = std::to_string(raw);
    }
  s.target = target_;
  s.sent = sent_;
  s.limits_hit = limits_hit_;
  s.limits = limiter_.limits();
  s.decode = decode_;
  s.transport_stats = transport_->stats();
  s.counters = counters_;
  s.status_age = last_status_ < 0 ? -1 : now - last_status_;
  s.command_age = last_cmd_ < 0 ? -1 : now - last_cmd_;
  s.last_error = last_error_;
  s.last_bad_frame = last_bad_frame_;
  return s;
}

// ------------------------------------------------------------ I/O thread --

void ChassisDriver::openTransport(double now) {
  transport_->setReceiveFilter(codec_.profile().statusIds());
  std::string err;
  if (!transport_->open(&err)) {
    next_open_ = now + cfg_.reopen_interval;
    last_error_ = err;
    if (now - last_warning_ > 5.0) {
      last_warning_ = now;
      const std::string msg = "cannot open " + transport_->name() + ": " + err + " (retrying every " +
                              std::to_string(cfg_.reopen_interval).substr(0, 4) + " s)";
      pending_warnings_.push_back(msg);
    }
    return;
  }
  odom_.rebase();
  last_status_ = -1;
  next_keepalive_ = now;
  if (cfg_.reset_integrators && codec_.hasAction("reset_integrators")) pending_integrators_ = true;
  pending_infos_.push_back("opened " + transport_->name());
}

void ChassisDriver::sendFrame(const CanFrame& f, double now) {
  (void)now;
  if (!transport_->isOpen()) return;
  std::string err;
  if (!transport_->send(f, &err)) {
    ++counters_.send_failures;
    linkLost(kFaultTransport, err, steadyNow());
    next_open_ = steadyNow() + cfg_.reopen_interval;
    return;
  }
  if (on_sent) on_sent(f, steadyNow());
}

void ChassisDriver::sendMotion(double now, bool force_zero) {
  BodyTwist out{0, 0};
  const bool drive = !force_zero && sm_.mode() == Mode::Enabled && enable_confirmed_;
  if (drive) {
    const double period = 1.0 / cfg_.keepalive_rate;
    const double dt = last_keepalive_ < 0 ? period : std::min(2 * period, std::max(0.0, now - last_keepalive_));
    LimitFlags flags;
    out = limiter_.step(command_active_ ? target_ : BodyTwist{0, 0}, dt, &flags);
    limits_hit_ = flags;
    if (flags.any()) ++counters_.limited;
  } else {
    limiter_.stop();
  }
  last_keepalive_ = now;
  int sat = 0;
  const CanFrame f = codec_.encodeMotion(out.v, out.omega, &sat);
  counters_.saturated += static_cast<uint64_t>(sat);
  sent_ = out;
  ++counters_.keepalives;
  sendFrame(f, now);
}

void ChassisDriver::sendAction(const std::string& action, double now) {
  for (const CanFrame& f : codec_.encodeAction(action)) {
    if (action == "estop") ++counters_.estop_frames;
    sendFrame(f, now);
  }
}

void ChassisDriver::linkLost(uint32_t fault, const std::string& why, double now) {
  const bool was_enabled = sm_.mode() == Mode::Enabled;
  sm_.onLinkLost(fault, why);
  limiter_.stop();
  target_ = {0, 0};
  command_active_ = false;
  last_error_ = why;
  if (transport_->isOpen()) {
    // Best effort on a link that still takes output (a silent chassis).
    if (!in_link_lost_) {
      in_link_lost_ = true;
      sendMotion(now, true);
      if (was_enabled) sendAction("disable", now);
      in_link_lost_ = false;
    }
  }
}

void ChassisDriver::handleFrame(const CanFrame& f, double now, std::vector<std::function<void()>>* deferred) {
  if (on_received) on_received(f, now);
  DecodedFrame d;
  std::string why;
  const DecodeResult r = codec_.decode(f, &d, &why);
  decode_.count(r);
  if (r == DecodeResult::Unknown) return;  // other traffic on the bus
  if (r != DecodeResult::Ok) {
    last_bad_frame_ = why;
    return;  // counted, never acted on
  }
  last_status_ = now;
  if (!sm_.linkHealthy()) sm_.onLinkUp();
  report_.apply(d);
  const ProtocolProfile& p = codec_.profile();
  // Enable confirmation / chassis leaving its drive mode.
  if (d.has(Signal::OperationalMode) || d.has(Signal::MotorsEnabled)) {
    const bool mode_ok = !p.hasStatus(Signal::OperationalMode) ||
                         (report_.has(Signal::OperationalMode) && p.isDriveMode(report_.rawOf(Signal::OperationalMode)));
    const bool motors_ok = !p.hasStatus(Signal::MotorsEnabled) ||
                           (report_.has(Signal::MotorsEnabled) && report_.get(Signal::MotorsEnabled) != 0);
    if (sm_.mode() == Mode::Enabled) {
      if (!enable_confirmed_ && mode_ok && motors_ok) {
        enable_confirmed_ = true;
      } else if (enable_confirmed_ && !(mode_ok && motors_ok)) {
        const std::string what = !motors_ok ? "the chassis reports its motors off (e-stop on the base?)"
                                            : "the chassis left its drive mode";
        sm_.onChassisFault(kFaultChassis, what);
        limiter_.stop();
        target_ = {0, 0};
        command_active_ = false;
        last_error_ = what;
      }
    }
  }
  // Odometry at the end of each status cycle.
  const bool cycle_end = d.spec->cycle_end || (!has_cycle_end_ && (d.has(Signal::LeftWheelDisplacement) ||
                                                                    d.has(Signal::LeftWheelSpeed)));
  if (!cycle_end) return;
  const bool have_disp = report_.has(Signal::LeftWheelDisplacement) && report_.has(Signal::RightWheelDisplacement);
  const bool have_speed = report_.has(Signal::LeftWheelSpeed) && report_.has(Signal::RightWheelSpeed);
  WheelSpeeds ws;
  if (have_speed) ws = {report_.get(Signal::LeftWheelSpeed), report_.get(Signal::RightWheelSpeed)};
  double left, right;
  if (p.hasStatus(Signal::LeftWheelDisplacement)) {
    if (!have_disp) return;
    left = report_.get(Signal::LeftWheelDisplacement);
    right = report_.get(Signal::RightWheelDisplacement);
  } else {
    // speeds only: integrate them between cycles
    const double dt = last_cycle_ < 0 ? 0.0 : std::min(0.5, now - last_cycle_);
    speed_left_ += ws.left * dt;
    speed_right_ += ws.right * dt;
    left = speed_left_;
    right = speed_right_;
  }
  last_cycle_ = now;
  if (now < integrators_settle_until_) {
    odom_.rebase();
  } else if (!odom_.update(left, right, &why, cfg_.max_odom_step)) {
    ++counters_.odom_rejected;
    last_bad_frame_ = why;
  }
  ++counters_.odom_cycles;
  OdometrySample s;
  s.stamp = stamp_clock_();
  s.rx_steady = now;
  s.pose = odom_.pose();
  s.covariance = odom_.covariance();
  s.twist = kin_.twist(ws);
  s.speed_sigma = cfg_.speed_sigma;
  s.yaw_rate_sigma = cfg_.yaw_rate_sigma;
  s.wheels = ws;
  s.distance = odom_.distance();
  s.frame_counter = report_.get(Signal::FrameCounter, -1);
  if (on_odometry) deferred->push_back([this, s] { on_odometry(s); });
  if (on_cycle) {
    const DriverStatus st = statusLocked(now);
    deferred->push_back([this, st] { on_cycle(st); });
  }
}

void ChassisDriver::run() {
  std::vector<CanFrame> frames;
  std::vector<BusEvent> events;
  Mode reported = Mode::Disconnected;
  for (const auto& f : codec_.profile().status) has_cycle_end_ = has_cycle_end_ || f.cycle_end;
  while (running_.load()) {
    double now = steadyNow(), deadline;
    int fd;
    bool want_out;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!transport_->isOpen() && now >= next_open_) openTransport(now);
      deadline = next_keepalive_;
      if (!transport_->isOpen()) deadline = std::min(deadline, next_open_);
      if (command_active_) deadline = std::min(deadline, last_cmd_ + cfg_.cmd_vel_timeout);
      if (sm_.linkHealthy() && last_status_ >= 0) deadline = std::min(deadline, last_status_ + cfg_.status_timeout);
      if (sm_.mode() == Mode::Enabled && !enable_confirmed_)
        deadline = std::min(deadline, enable_time_ + cfg_.enable_timeout);
      fd = transport_->fd();
      want_out = transport_->pendingOutput();
    }
    pollfd pfd[2];
    pfd[0] = {wake_pipe_[0], POLLIN, 0};
    pfd[1] = {fd, static_cast<short>(POLLIN | (want_out ? POLLOUT : 0)), 0};
    const double wait = std::max(0.0, deadline - now);
    timespec ts;
    ts.tv_sec = static_cast<time_t>(wait);
    ts.tv_nsec = static_cast<long>((wait - static_cast<double>(ts.tv_sec)) * 1e9);
    ppoll(pfd, fd >= 0 ? 2 : 1, &ts, nullptr);
    if (pfd[0].revents & POLLIN) {
      char buf[64];
      while (::read(wake_pipe_[0], buf, sizeof(buf)) > 0) {
      }
    }
    std::vector<std::function<void()>> deferred;
    std::vector<std::string> warnings, infos;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      now = steadyNow();
      if (transport_->isOpen() && fd >= 0 && pfd[1].revents) {
        frames.clear();
        events.clear();
        std::string err;
        const bool ok = transport_->receive(&frames, &events, &err);
        for (const CanFrame& f : frames) handleFrame(f, now, &deferred);
        for (const BusEvent& e : events) {
          ++counters_.bus_events;
          pending_warnings_.push_back(transport_->name() + ": " + toString(e.type) + " (" + e.text + ")");
        }
        if (!ok) {
          bool bus_off = false;
          for (const BusEvent& e : events) bus_off = bus_off || e.type == BusEvent::Type::BusOff;
          linkLost(bus_off ? kFaultBusOff : kFaultTransport, err, now);
          next_open_ = now + cfg_.reopen_interval;
          pending_warnings_.push_back(err + "; reopening every " + std::to_string(cfg_.reopen_interval).substr(0, 4) +
                                      " s");
        }
      }
      if (pending_estop_) {
        pending_estop_ = false;
        limiter_.stop();
        sendAction("estop", now);
        sendMotion(now, true);
        last_estop_sent_ = now;
      }
      if (pending_disable_) {
        pending_disable_ = false;
        sendMotion(now, true);
        sendAction("disable", now);
      }
      if (pending_enable_) {
        pending_enable_ = false;
        if (sm_.mode() == Mode::Enabled) sendAction("enable", now);
      }
      if (pending_integrators_ && transport_->isOpen()) {
        pending_integrators_ = false;
        sendAction("reset_integrators", now);
        integrators_settle_until_ = now + 0.5;
      }
      // Watchdog: zero at the deadline, not at the next keep-alive.
      if (command_active_ && now - last_cmd_ >= cfg_.cmd_vel_timeout) {
        command_active_ = false;
        target_ = {0, 0};
        if (sm_.mode() == Mode::Enabled) {
          ++counters_.watchdog_stops;
          limiter_.stop();
          sendMotion(now, true);
          next_keepalive_ = now + 1.0 / cfg_.keepalive_rate;
        }
      }
      if (sm_.linkHealthy() && last_status_ >= 0 && now - last_status_ > cfg_.status_timeout) {
        ++counters_.status_timeouts;
        char b[96];
        std::snprintf(b, sizeof(b), "no valid status frame for %.0f ms", (now - last_status_) * 1e3);
        linkLost(kFaultStatusTimeout, b, now);
      }
      if (sm_.mode() == Mode::Enabled && !enable_confirmed_ && now - enable_time_ > cfg_.enable_timeout) {
        sm_.onChassisFault(kFaultEnableTimeout, "the chassis did not report a drive mode within " +
                                                    std::to_string(cfg_.enable_timeout).substr(0, 4) + " s of enable");
        limiter_.stop();
        sendMotion(now, true);
        sendAction("disable", now);
      }
      if (sm_.mode() == Mode::Estop && now - last_estop_sent_ >= cfg_.estop_repeat) {
        last_estop_sent_ = now;
        sendAction("estop", now);
      }
      if (now >= next_keepalive_) {
        sendMotion(now, false);
        next_keepalive_ += 1.0 / cfg_.keepalive_rate;
        if (next_keepalive_ < now) next_keepalive_ = now + 1.0 / cfg_.keepalive_rate;
      }
      if (transport_->isOpen()) {
        transport_->poll(now);
        std::string err;
        if (transport_->pendingOutput() && !transport_->flush(&err)) {
          linkLost(kFaultTransport, err, now);
          next_open_ = now + cfg_.reopen_interval;
        }
      }
      if (sm_.mode() != reported) {
        const Mode from = reported, to = sm_.mode();
        reported = to;
        const std::string why = sm_.reason();
        if (on_mode) deferred.push_back([this, from, to, why] { on_mode(from, to, why); });
      }
      warnings.swap(pending_warnings_);
      infos.swap(pending_infos_);
    }
    if (on_warning)
      for (const auto& w : warnings) on_warning(w);
    if (on_info)
      for (const auto& w : infos) on_info(w);
    for (auto& d : deferred) d();
  }
}

}  // namespace chassis
}  // namespace robobim
