#include "robobim/slam/motion_prior.h"

#include <cmath>
#include <sstream>

namespace robobim {
namespace slam {

namespace {
Pose2 lerp(const Pose2& a, const Pose2& b, double f) {
  return Pose2(a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), wrapAngle(a.yaw + f * wrapAngle(b.yaw - a.yaw)));
}
bool finitePose(const Pose2& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw); }
}  // namespace

MotionPrior::MotionPrior(const Eigen::Isometry3d& imu_in_base, bool use_imu, double buffer)
    : imu_rotation_(imu_in_base.linear()), use_imu_(use_imu), buffer_(buffer) {}

void MotionPrior::clear() {
  samples_.clear();
  gyro_.clear();
  still_since_ = -1;
  still_sum_ = 0;
  still_n_ = 0;
}

double MotionPrior::oldestTime() const { return samples_.empty() ? 0.0 : samples_.front().t; }
double MotionPrior::latestTime() const { return samples_.empty() ? 0.0 : samples_.back().t; }

std::string MotionPrior::addImu(double t, const Eigen::Vector3d& w) {
  if (!use_imu_) return "";
  if (!std::isfinite(t) || !w.allFinite()) return "IMU sample with a non-finite time or rate";
  if (!gyro_.empty() && t <= gyro_.back().t) {
    std::ostringstream s;
    s << "IMU time went backwards (" << t << " s after " << gyro_.back().t << " s)";
    return s.str();
  }
  const double rate = (imu_rotation_ * w).z();
  Gyro g{t, rate, 0.0};
  if (!gyro_.empty()) {
    const Gyro& p = gyro_.back();
    g.yaw = p.yaw + 0.5 * ((p.rate - bias_) + (rate - bias_)) * (t - p.t);
  }
  gyro_.push_back(g);
  if (still_since_ >= 0) {
    still_sum_ += rate;
    ++still_n_;
  }
  while (gyro_.size() > 2 && gyro_.front().t < t - buffer_) gyro_.pop_front();
  return "";
}

bool MotionPrior::gyroYaw(double t, double* yaw) const {
  if (gyro_.size() < 2 || t < gyro_.front().t || t > gyro_.back().t + 0.02) return false;
  if (t >= gyro_.back().t) {  // a sample or so late: the last rate goes on
    *yaw = gyro_.back().yaw + (gyro_.back().rate - bias_) * (t - gyro_.back().t);
    return true;
  }
  size_t lo = 0, hi = gyro_.size() - 1;
  while (hi - lo > 1) {
    const size_t mid = (lo + hi) / 2;
    (gyro_[mid].t <= t ? lo : hi) = mid;
  }
  const Gyro &a = gyro_[lo], &b = gyro_[hi];
  const double f = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0.0;
  *yaw = a.yaw + f * (b.yaw - a.yaw);
  return true;
}

std::string MotionPrior::addOdometry(double t, const Pose2& pose) {
  if (!std::isfinite(t) || !finitePose(pose)) return "wheel odometry with a non-finite time or pose";
  if (!samples_.empty() && t <= samples_.back().t) {
    std::ostringstream s;
    s << "wheel odometry time went backwards (" << t << " s after " << samples_.back().t << " s)";
    return s.str();
  }
  Sample s{t, pose, pose};
  if (!samples_.empty()) {
    const Sample& p = samples_.back();
    const Pose2 d = relative(p.raw, pose);
    double dyaw = d.yaw, ya, yb;
    if (use_imu_ && gyroYaw(p.t, &ya) && gyroYaw(t, &yb)) dyaw = yb - ya;
    // Keep the chord length and its side; turn it by half the fused yaw change.
    const double len = std::hypot(d.x, d.y) * (d.x < 0 ? -1.0 : 1.0);
    s.fused = compose(p.fused, Pose2(len * std::cos(0.5 * dyaw), len * std::sin(0.5 * dyaw), dyaw));
    // Stand-still: the wheels do not move; average the gyro for its bias.
    const bool still = std::hypot(d.x, d.y) < 1e-5 && std::abs(d.yaw) < 1e-5;
    if (still) {
      if (still_since_ < 0) still_since_ = p.t, still_sum_ = 0, still_n_ = 0;
      if (t - still_since_ > 1.0 && still_n_ > 50) bias_ = still_sum_ / still_n_;
    } else {
      still_since_ = -1;
    }
  } else {
    s.fused = Pose2();  // the fused frame starts at the first sample
    s.fused = pose;
  }
  samples_.push_back(s);
  while (samples_.size() > 2 && samples_.front().t < t - buffer_) samples_.pop_front();
  return "";
}

bool MotionPrior::interpolate(double t, bool fused, Pose2* pose, double max_extrapolation) const {
  if (samples_.empty()) return false;
  auto get = [&](const Sample& s) { return fused ? s.fused : s.raw; };
  if (t < samples_.front().t) return false;
  if (t >= samples_.back().t) {
    if (t - samples_.back().t > max_extrapolation) return false;
    if (samples_.size() < 2 || t == samples_.back().t) {
      *pose = get(samples_.back());
      return true;
    }
    const Sample &a = samples_[samples_.size() - 2], &b = samples_.back();
    const Pose2 d = relative(get(a), get(b));
    const double f = (t - b.t) / (b.t - a.t);
    *pose = compose(get(b), Pose2(f * d.x, f * d.y, f * d.yaw));
    return true;
  }
  size_t lo = 0, hi = samples_.size() - 1;
  while (hi - lo > 1) {
    const size_t mid = (lo + hi) / 2;
    (samples_[mid].t <= t ? lo : hi) = mid;
  }
  const Sample &a = samples_[lo], &b = samples_[hi];
  *pose = lerp(get(a), get(b), (t - a.t) / (b.t - a.t));
  return true;
}

bool MotionPrior::poseAt(double t, Pose2* pose, double max_extrapolation) const {
  return interpolate(t, true, pose, max_extrapolation);
}

bool MotionPrior::odometryAt(double t, Pose2* pose, double max_extrapolation) const {
  return interpolate(t, false, pose, max_extrapolation);
}

}  // namespace slam
}  // namespace robobim
