#include "robobim/calibration/manoeuvre.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace robobim {
namespace calibration {

void validate(const ManoeuvreConfig& c) {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("calibration manoeuvre: " + what);
  };
  need(c.duration > 0, "duration must be > 0");
  need(c.radius > 0, "radius must be > 0");
  need(c.speed > 0, "speed must be > 0");
  need(c.speed_variation >= 0 && c.speed_variation < 1, "speed_variation must be in [0, 1)");
  need(c.speed_period > 0, "speed_period must be > 0");
  need(!c.gimbal_angles.empty(), "gimbal_angles must not be empty");
  for (double a : c.gimbal_angles) need(std::isfinite(a), "gimbal_angles must be finite");
  need(c.hold_time > 0, "hold_time must be > 0");
}

std::vector<Eigen::Vector2d> figureEight(double cx, double cy, double r, int laps) {
  std::vector<Eigen::Vector2d> w;
  const int n = static_cast<int>(std::ceil(2 * M_PI * r / 0.2));
  for (int lap = 0; lap < laps; ++lap) {
    for (int i = 1; i <= n; ++i) {
      const double th = M_PI - 2 * M_PI * i / n;
      w.emplace_back(cx + r + r * std::cos(th), cy + r * std::sin(th));
    }
    for (int i = 1; i <= n; ++i) {
      const double th = 2 * M_PI * i / n;
      w.emplace_back(cx - r + r * std::cos(th), cy + r * std::sin(th));
    }
  }
  // The route must not end on the loops (the follower is done as soon as it
  // comes within its goal tolerance of the last waypoint): a short exit leg
  // straight on from the crossing, 0.5 m clear of both circles.
  for (double dy : {0.5, 1.0, 1.5}) w.emplace_back(cx, cy + dy);
  return w;
}

std::vector<Eigen::Vector2d> figureEightFrom(const sim::Pose2D& start, double r, int laps) {
  // figureEight() heads +y from its centre: rotate by yaw - pi/2 about it.
  const double a = start.yaw - M_PI / 2, c = std::cos(a), s = std::sin(a);
  std::vector<Eigen::Vector2d> w = figureEight(0, 0, r, laps);
  for (auto& p : w) p = Eigen::Vector2d(start.x + c * p.x() - s * p.y(), start.y + s * p.x() + c * p.y());
  return w;
}

int figureEightLaps(const ManoeuvreConfig& c) {
  const double lap = 8 * M_PI * c.radius;
  return static_cast<int>(std::ceil(c.duration * c.speed * (1 + c.speed_variation) / lap)) + 1;
}

double speedScale(const ManoeuvreConfig& c, double t) {
  return 1.0 + c.speed_variation * std::sin(2 * M_PI * t / c.speed_period);
}

size_t gimbalHold(const ManoeuvreConfig& c, double t) {
  if (!(t > 0)) return 0;
  return static_cast<size_t>(std::floor(t / c.hold_time)) % c.gimbal_angles.size();
}

Eigen::Vector2d figureEightPoint(const sim::Pose2D& start, double r, double s) {
  const double L = 2 * M_PI * r;
  const double k = std::floor(s / L);
  const double th = (s - k * L) / r;
  // Canonical figure: crossing at the origin heading +y; even loops clockwise
  // about (r, 0) (the right loop), odd loops counter-clockwise about (-r, 0).
  Eigen::Vector2d q;
  if (static_cast<long>(k) % 2 == 0) q = Eigen::Vector2d(r + r * std::cos(M_PI - th), r * std::sin(M_PI - th));
  else q = Eigen::Vector2d(-r + r * std::cos(th), r * std::sin(th));
  const double a = start.yaw - M_PI / 2, c = std::cos(a), sn = std::sin(a);
  return Eigen::Vector2d(start.x + c * q.x() - sn * q.y(), start.y + sn * q.x() + c * q.y());
}

std::vector<Eigen::Vector2d> figureEightArc(const sim::Pose2D& start, double r, double s0, double s1,
                                            double step) {
  std::vector<Eigen::Vector2d> w;
  const int n = std::max(1, static_cast<int>(std::ceil((s1 - s0) / step)));
  for (int i = 0; i <= n; ++i) w.push_back(figureEightPoint(start, r, s0 + (s1 - s0) * i / n));
  return w;
}

namespace {

// Segment k of the drive: from `kAhead` before crossing k (0 for the first)
// to `kEnd` before crossing k + 1, so that no segment passes the crossing
// twice (the follower's projection would take the shortcut across it); the
// next segment takes over while `kSwitch` m remain, before the follower
// slows down for the end.
constexpr double kEnd = 1.2, kSwitch = 0.8, kAhead = kEnd + kSwitch - 0.2;

}  // namespace

CalibrationManoeuvre::CalibrationManoeuvre(const ManoeuvreConfig& config, const sim::RouteFollowerParams& follower)
    : config_(config), follower_params_(follower) {
  validate(config_);
  if (config_.radius * 2 * M_PI < 2 * (kAhead + kEnd))
    throw std::invalid_argument("calibration manoeuvre: radius too small for the loop segments");
  follower_params_.speed = config_.speed;
  progress_.laps_planned = figureEightLaps(config_);
}

void CalibrationManoeuvre::startSegment(int k) {
  const double L = 2 * M_PI * config_.radius;
  const double s0 = k == 0 ? 0.0 : k * L - kAhead, s1 = (k + 1) * L - kEnd;
  follower_.reset(new sim::RouteFollower(figureEightArc(origin_, config_.radius, s0, s1), follower_params_));
  segment_ = k;
}

ManoeuvreCommand CalibrationManoeuvre::update(double t, const sim::Pose2D& pose) {
  ManoeuvreCommand cmd;
  if (!started_) {
    origin_ = pose;
    startSegment(0);
    started_ = true;
    last_ = pose;
  }
  // Progress from the poses (odometry on the robot).
  progress_.distance += std::hypot(pose.x - last_.x, pose.y - last_.y);
  const double dyaw = std::remainder(pose.yaw - last_.yaw, 2 * M_PI);
  if (dyaw > 0) progress_.turned_left += dyaw;
  else progress_.turned_right -= dyaw;
  last_ = pose;
  progress_.elapsed = std::max(progress_.elapsed, t);
  progress_.loops = segment_;

  cmd.hold = gimbalHold(config_, t);
  cmd.gimbal_angle = config_.gimbal_angles[cmd.hold];
  if (done_ || t >= config_.duration) {
    done_ = true;
    cmd.done = true;
    return cmd;
  }
  sim::RouteCommand r = follower_->update(pose);
  if (r.done || r.remaining < kSwitch) {
    startSegment(segment_ + 1);
    r = follower_->update(pose);
  }
  const double k = speedScale(config_, t);
  cmd.v = r.v * k;
  cmd.omega = r.omega * k;
  return cmd;
}

}  // namespace calibration
}  // namespace robobim
