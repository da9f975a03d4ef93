#include "robobim/chassis/chassis_sim.h"

#include "robobim/chassis/slcan.h"
#include "robobim/common/geometry.h"
#include "robobim/common/raw_pty.h"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace robobim {
namespace chassis {

double ChassisSim::steadyNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

ChassisSim::ChassisSim(const ProtocolProfile& profile, const ChassisParams& params, const ChassisSimOptions& options)
    : codec_(profile), params_(params), opt_(options) {
  if (!(opt_.status_rate > 0 && opt_.status_rate <= 1000)) throw std::runtime_error("ChassisSim: status_rate must be in (0, 1000] Hz");
  if (!(opt_.physics_rate >= opt_.status_rate)) throw std::runtime_error("ChassisSim: physics_rate must be >= status_rate");
  model_.reset(new sim::ChassisModel(params_, sim::Pose2D()));
  encoders_.reset(new sim::WheelEncoders(params_, opt_.wheel_errors, opt_.seed));
}

ChassisSim::~ChassisSim() { stop(); }

bool ChassisSim::openPty(std::string* error) {
  RawPty pty;
  if (!openRawPty(&pty, error)) return false;
  // Our copy of the slave stays open (never read): the master then sees
  // no hang-up while the driver reconnects, as a USB adapter stays plugged.
  slave_copy_ = pty.slave;
  master_ = pty.master;
  slave_path_ = pty.slave_path;
  if (!opt_.link.empty()) {
    const std::string tmp = opt_.link + ".tmp";
    ::unlink(tmp.c_str());
    if (::symlink(slave_path_.c_str(), tmp.c_str()) != 0 || ::rename(tmp.c_str(), opt_.link.c_str()) != 0) {
      *error = "cannot link " + opt_.link + " -> " + slave_path_ + ": " + std::strerror(errno);
      closePty();
      return false;
    }
  }
  rx_.clear();
  tx_.clear();
  st_.plugged = true;
  st_.channel_open = false;
  return true;
}

void ChassisSim::closePty() {
  if (master_ >= 0) ::close(master_);
  if (slave_copy_ >= 0) ::close(slave_copy_);
  master_ = slave_copy_ = -1;
  if (!opt_.link.empty()) ::unlink(opt_.link.c_str());
  st_.plugged = false;
  st_.channel_open = false;
  rx_.clear();
  tx_.clear();
}

bool ChassisSim::start(std::string* error) {
  stop();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!openPty(error)) return false;
    t0_ = last_step_ = steadyNow();
  }
  running_ = true;
  thread_ = std::thread(&ChassisSim::run, this);
  return true;
}

void ChassisSim::stop() {
  if (running_.exchange(false) && thread_.joinable()) thread_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  closePty();
}

std::string ChassisSim::path() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return opt_.link.empty() ? slave_path_ : opt_.link;
}

void ChassisSim::unplug() {
  std::lock_guard<std::mutex> lock(mutex_);
  closePty();
}

bool ChassisSim::replug(std::string* error) {
  std::lock_guard<std::mutex> lock(mutex_);
  closePty();
  return openPty(error);
}

void ChassisSim::setStatusPaused(bool paused) {
  std::lock_guard<std::mutex> lock(mutex_);
  paused_ = paused;
}

void ChassisSim::setBaseEstop(bool pressed) {
  std::lock_guard<std::mutex> lock(mutex_);
  base_estop_ = pressed;
  st_.motors_enabled = !pressed;
}

void ChassisSim::injectRaw(const std::string& bytes) {
  std::lock_guard<std::mutex> lock(mutex_);
  tx_ += bytes;
}

void ChassisSim::injectFrame(const CanFrame& frame) {
  std::lock_guard<std::mutex> lock(mutex_);
  tx_ += slcan::encode(frame);
}

void ChassisSim::feedOdometry(const sim::Pose2D& pose, double v, double omega) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (have_feed_) {
    // The arc between the two odometry poses, split onto the wheels with
    // the nominal track (the simulator's odometry used the nominal
    // intrinsics, so this gives back what its encoders counted).
    const Pose2 rel = relative(Pose2(last_feed_.x, last_feed_.y, last_feed_.yaw), Pose2(pose.x, pose.y, pose.yaw));
    const double dyaw = rel.yaw, chord = std::hypot(rel.x, rel.y) * (rel.x < 0 ? -1 : 1);
    const double ds = chord / sinc(0.5 * dyaw);
    left_ += ds - 0.5 * dyaw * params_.track;
    right_ += ds + 0.5 * dyaw * params_.track;
    yaw_ += dyaw;
    forward_ += ds;
    st_.distance += std::abs(ds);
  }
  have_feed_ = true;
  last_feed_ = pose;
  st_.truth = pose;
  st_.v = v;
  st_.omega = omega;
  wheel_left_speed_ = v - 0.5 * omega * params_.track;
  wheel_right_speed_ = v + 0.5 * omega * params_.track;
}

ChassisSimState ChassisSim::state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return st_;
}

void ChassisSim::writeOut(const std::string& s) {
  if (master_ < 0) return;
  if (tx_.size() + s.size() > 65536) return;  // nobody reads: the bus drops it
  tx_ += s;
}

void ChassisSim::handleLine(const std::string& line, double now) {
  if (line.empty()) {
    writeOut("\r");
    return;
  }
  const char c = line[0];
  if (c == 'C' && line.size() == 1) {
    st_.channel_open = false;
    writeOut("\r");
  } else if (c == 'O' && line.size() == 1) {
    st_.channel_open = true;
    writeOut("\r");
  } else if (c == 'S' && line.size() == 2 && line[1] >= '0' && line[1] <= '8') {
    writeOut(line[1] - '0' == slcan::bitrateCode(codec_.profile().bitrate) ? "\r" : "\a");
  } else if (c == 'F' && line.size() == 1) {
    writeOut("F00\r");
  } else if (c == 'V' && line.size() == 1) {
    writeOut("V1013\r");
  } else if (c == 't' || c == 'T' || c == 'r' || c == 'R') {
    const slcan::Line l = slcan::parse(line);
    if (l.kind != slcan::Line::Kind::Frame || !st_.channel_open) {
      ++st_.bad_lines;
      writeOut("\a");
      return;
    }
    writeOut(l.frame.extended ? "Z\r" : "z\r");
    DecodedFrame d;
    std::string why;
    const DecodeResult r = codec_.decode(l.frame, &d, &why, true);
    if (r != DecodeResult::Ok || !d.is_command) {
      if (r != DecodeResult::Unknown) ++st_.rejected_frames;
      return;
    }
    if (on_command_frame) on_command_frame(d, l.frame, now);
    if (d.spec != &codec_.profile().motion()) return;  // shutdown and others: not simulated
    const FieldSpec* cfg = d.spec->field(Signal::ConfigCommand);
    if (cfg && d.has(Signal::ConfigCommand) && d.get(Signal::ConfigCommand) != 0) {
      ++st_.config_frames;
      const std::string name = cfg->valueName(static_cast<int64_t>(d.get(Signal::ConfigCommand)));
      const int64_t value = static_cast<int64_t>(d.get(Signal::ConfigValue));
      if (name == "operational_mode") {
        st_.operational_mode = value;
      } else if (name == "reset_integrators") {
        // every integrator (the bits of the value are not documented publicly)
        left_zero_ = left_;
        right_zero_ = right_;
        yaw_zero_ = yaw_;
        fwd_zero_ = forward_;
      }
    }
    ++st_.command_frames;
    st_.cmd_v = d.get(Signal::Velocity);
    st_.cmd_omega = d.get(Signal::YawRate);
    st_.last_command_time = now;
    const bool drive = codec_.profile().isDriveMode(st_.operational_mode) && !base_estop_;
    const double v = drive ? st_.cmd_v : 0.0, w = drive ? st_.cmd_omega : 0.0;
    if (opt_.own_model) {
      model_->setCommand(v, w, now - t0_);
    } else if (on_command) {
      on_command(v, w);
    }
  } else {
    ++st_.bad_lines;
    writeOut("\a");
  }
}

void ChassisSim::step(double now) {
  const double dt = std::min(0.05, now - last_step_);
  last_step_ = now;
  if (!opt_.own_model || dt <= 0) return;
  const sim::ChassisState s = model_->predict(now - t0_, dt);
  model_->commit(s);
  const double dyaw = s.step_arc * s.step_curvature;
  encoders_->advance(s.step_arc, dyaw, dt, opt_.noise);
  const double per_tick = M_PI * params_.wheel_diameter / params_.encoder_ticks_per_rev;
  left_ = static_cast<double>(encoders_->leftTicks()) * per_tick;
  right_ = static_cast<double>(encoders_->rightTicks()) * per_tick;
  yaw_ += dyaw;
  forward_ += s.step_arc;
  st_.truth = s.pose;
  st_.v = s.v;
  st_.omega = s.yaw_rate;
  st_.steering = s.steering;
  st_.distance += std::abs(s.step_arc);
  const double track = params_.track * opt_.wheel_errors.track_scale;
  wheel_left_speed_ = (s.v - 0.5 * s.yaw_rate * track) / opt_.wheel_errors.left_radius_scale;
  wheel_right_speed_ = (s.v + 0.5 * s.yaw_rate * track) / opt_.wheel_errors.right_radius_scale;
}

void ChassisSim::sendStatusCycle(double now) {
  ++st_.status_cycles;
  const double t = now - t0_;
  for (const FrameSpec& spec : codec_.profile().status) {
    std::vector<std::pair<Signal, double>> v;
    for (const FieldSpec& f : spec.fields) {
      double x = 0;
      switch (f.signal) {
        case Signal::LeftWheelSpeed: x = wheel_left_speed_; break;
        case Signal::RightWheelSpeed: x = wheel_right_speed_; break;
        case Signal::YawRate: x = st_.omega; break;
        case Signal::LeftWheelDisplacement: x = left_ - left_zero_; break;
        case Signal::RightWheelDisplacement: x = right_ - right_zero_; break;
        case Signal::ForwardDisplacement: x = forward_ - fwd_zero_; break;
        case Signal::YawDisplacement: x = yaw_ - yaw_zero_; break;
        case Signal::UiBatteryVoltage: x = opt_.ui_battery; break;
        case Signal::BaseBatteryVoltage: x = opt_.base_battery; break;
        case Signal::OperationalMode: x = static_cast<double>(st_.operational_mode); break;
        case Signal::FrameCounter: x = std::fmod(t, f.rawMax() / std::abs(f.scale)); break;
        case Signal::CommandedVelocity: x = st_.cmd_v; break;
        case Signal::CommandedYawRate: x = st_.cmd_omega; break;
        case Signal::MotorsEnabled: x = base_estop_ ? 0 : 1; break;
        default: x = 0; break;
      }
      v.push_back({f.signal, x});
    }
    const CanFrame frame = codec_.encode(spec, v);
    writeOut(slcan::encode(frame));
    if (on_status_frame) on_status_frame(frame, now);
  }
}

void ChassisSim::run() {
  const double status_period = 1.0 / opt_.status_rate, step_period = 1.0 / opt_.physics_rate;
  double next_status = steadyNow() + status_period, next_step = steadyNow() + step_period;
  char buf[4096];
  while (running_.load()) {
    int fd;
    bool want_out;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fd = master_;
      want_out = !tx_.empty();
    }
    const double now0 = steadyNow();
    const double wait = std::max(0.0, std::min(next_status, next_step) - now0);
    pollfd p = {fd, static_cast<short>(POLLIN | (want_out ? POLLOUT : 0)), 0};
    timespec ts;
    ts.tv_sec = static_cast<time_t>(wait);
    ts.tv_nsec = static_cast<long>((wait - static_cast<double>(ts.tv_sec)) * 1e9);
    if (fd >= 0) {
      ppoll(&p, 1, &ts, nullptr);
    } else {
      nanosleep(&ts, nullptr);
    }
    std::lock_guard<std::mutex> lock(mutex_);
    const double now = steadyNow();
    if (master_ >= 0) {
      for (;;) {
        const ssize_t n = ::read(master_, buf, sizeof(buf));
        if (n <= 0) break;
        for (ssize_t i = 0; i < n; ++i) {
          const char c = buf[i];
          if (c == '\r') {
            handleLine(rx_, now);
            rx_.clear();
          } else if (c != '\n') {
            rx_ += c;
            if (rx_.size() > 256) {
              ++st_.bad_lines;
              rx_.clear();
            }
          }
        }
      }
    }
    if (now >= next_step) {
      step(now);
      next_step += step_period;
      if (next_step < now) next_step = now + step_period;
    }
    if (now >= next_status) {
      if (master_ >= 0 && st_.channel_open && !paused_) sendStatusCycle(now);
      next_status += status_period;
      if (next_status < now) next_status = now + status_period;
    }
    while (master_ >= 0 && !tx_.empty()) {
      const ssize_t n = ::write(master_, tx_.data(), tx_.size());
      if (n <= 0) break;
      tx_.erase(0, static_cast<size_t>(n));
    }
  }
}

}  // namespace chassis
}  // namespace robobim
