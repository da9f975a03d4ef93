#include "robobim/chassis/kinematics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace robobim {
namespace chassis {

Kinematics::Kinematics(const ChassisParams& params, const WheelIntrinsics& wheels)
    : p_(params), w_(wheels), track_(params.track * wheels.track_scale) {
  if (!(p_.wheelbase > 0) || !(p_.track > 0))
    throw std::runtime_error("chassis kinematics: wheelbase and track must be > 0 (config/robot.yaml)");
  if (!(w_.left_radius_scale > 0) || !(w_.right_radius_scale > 0) || !(w_.track_scale > 0))
    throw std::runtime_error("chassis kinematics: wheel radius and track scales must be > 0 (calibration file)");
}

WheelSpeeds Kinematics::wheelSpeeds(const BodyTwist& t) const {
  // Eq. 4.1 gives the true wheel speeds; the chassis counts them with its
  // nominal radius, so a wheel that is larger than nominal reads less.
  WheelSpeeds s;
  s.right = (t.v + 0.5 * t.omega * track_) / w_.right_radius_scale;
  s.left = (t.v - 0.5 * t.omega * track_) / w_.left_radius_scale;
  return s;
}

BodyTwist Kinematics::twist(const WheelSpeeds& s) const {
  const double vr = s.right * w_.right_radius_scale, vl = s.left * w_.left_radius_scale;
  return {0.5 * (vr + vl), (vr - vl) / track_};
}

double Kinematics::steeringAngle(const BodyTwist& t) const {
  if (t.v == 0) return t.omega == 0 ? 0.0 : std::copysign(M_PI / 2, t.omega);
  return std::atan(p_.wheelbase * t.omega / t.v);
}

double Kinematics::yawRate(double v, double steering) const { return v * std::tan(steering) / p_.wheelbase; }

Pose2 Kinematics::integrate(const Pose2& p, double v, double steering, double dt) const {
  const double ds = v * dt, dyaw = ds * std::tan(steering) / p_.wheelbase;
  const double mid = p.yaw + 0.5 * dyaw, chord = ds * sinc(0.5 * dyaw);
  return Pose2(p.x + chord * std::cos(mid), p.y + chord * std::sin(mid), wrapAngle(p.yaw + dyaw));
}

// ------------------------------------------------------------- CommandLimits --

CommandLimits CommandLimits::fromParams(const ChassisParams& p) { return fromFields(p); }

CommandLimits CommandLimits::clampedTo(const CommandLimits& c) const {
  CommandLimits l;
  l.max_speed = std::min(max_speed, c.max_speed);
  l.max_reverse_speed = std::min(max_reverse_speed, c.max_reverse_speed);
  l.max_acceleration = std::min(max_acceleration, c.max_acceleration);
  l.max_deceleration = std::min(max_deceleration, c.max_deceleration);
  l.max_steering_angle = std::min(max_steering_angle, c.max_steering_angle);
  l.max_steering_rate = std::min(max_steering_rate, c.max_steering_rate);
  return l;
}

std::string CommandLimits::check() const {
  if (!(max_speed >= 0) || !(max_reverse_speed >= 0)) return "max_speed and max_reverse_speed must be >= 0";
  if (!(max_acceleration > 0) || !(max_deceleration > 0)) return "max_acceleration and max_deceleration must be > 0";
  if (!(max_steering_angle > 0 && max_steering_angle < M_PI / 2))
    return "max_steering_angle must be in (0, pi/2)";
  if (!(max_steering_rate > 0)) return "max_steering_rate must be > 0";
  return "";
}

// ------------------------------------------------------------ CommandLimiter --

CommandLimiter::CommandLimiter(double wheelbase, const CommandLimits& limits) : wheelbase_(wheelbase), limits_(limits) {
  if (!(wheelbase_ > 0)) throw std::runtime_error("CommandLimiter: wheelbase must be > 0");
}

void CommandLimiter::stop() { v_ = 0; }

BodyTwist CommandLimiter::step(const BodyTwist& target, double dt, LimitFlags* flags) {
  LimitFlags f;
  const CommandLimits& L = limits_;
  double vt = target.v;
  if (vt > L.max_speed || vt < -L.max_reverse_speed) {
    vt = std::max(-L.max_reverse_speed, std::min(L.max_speed, vt));
    f.speed = true;
  }
  // Steering the target needs (Eq. 4.1), from the requested v: a slower
  // speed does not tighten the curve.
  double st = steering_;
  if (std::abs(target.v) > 1e-6) {
    st = std::atan(wheelbase_ * target.omega / target.v);
  } else if (target.omega != 0) {
    f.steering = true;  // turning on the spot: not possible, keep the steering
  }
  if (std::abs(st) > L.max_steering_angle) {
    st = std::copysign(L.max_steering_angle, st);
    f.steering = true;
  }
  // Speed within the acceleration limits, through zero before reversing.
  const double v0 = v_;
  const bool speeding_up = v0 == 0 ? vt != 0 : (v0 > 0 ? vt > v0 : vt < v0);
  const double lim = (speeding_up ? L.max_acceleration : L.max_deceleration) * dt;
  double dv = vt - v0;
  if (std::abs(dv) > lim + 1e-12) {
    dv = std::copysign(lim, dv);
    f.acceleration = true;
  }
  double v1 = v0 + dv;
  if (v0 * v1 < 0) v1 = 0;
  const double smax = L.max_steering_rate * dt;
  double ds = st - steering_;
  if (std::abs(ds) > smax + 1e-12) {
    ds = std::copysign(smax, ds);
    f.steering_rate = true;
  }
  v_ = v1;
  steering_ += ds;
  if (flags) *flags = f;
  return output();
}

// ------------------------------------------------------------- WheelOdometry --

WheelOdometry::WheelOdometry(const Kinematics& k, double coeff) : k_(k), coeff_(coeff) {
  if (!(coeff_ >= 0)) throw std::runtime_error("WheelOdometry: the wheel error coefficient must be >= 0");
}

void WheelOdometry::reset() {
  have_last_ = false;
  pose_ = Pose2();
  cov_.setZero();
  distance_ = 0;
}

bool WheelOdometry::update(double left, double right, std::string* why, double max_step) {
  if (!std::isfinite(left) || !std::isfinite(right)) {
    if (why) *why = "non-finite wheel displacement";
    return false;
  }
  if (!have_last_) {
    last_left_ = left;
    last_right_ = right;
    have_last_ = true;
    last_ds_ = last_dyaw_ = 0;
    return true;
  }
  const double dl = (left - last_left_) * k_.wheels().left_radius_scale;
  const double dr = (right - last_right_) * k_.wheels().right_radius_scale;
  last_left_ = left;
  last_right_ = right;
  if (std::abs(dl) > max_step || std::abs(dr) > max_step) {
    if (why) *why = "wheel displacement jumped by " + std::to_string(std::max(std::abs(dl), std::abs(dr))) +
                    " m in one status cycle (counter reset?): step ignored";
    last_ds_ = last_dyaw_ = 0;
    return false;
  }
  const double D = k_.track();
  const double ds = 0.5 * (dl + dr), dyaw = (dr - dl) / D;
  const double th = pose_.yaw, mid = th + 0.5 * dyaw;
  const double c = std::cos(mid), s = std::sin(mid), chord = ds * sinc(0.5 * dyaw);
  // Jacobians of (x, y, yaw) after the step: F w.r.t. the pose before, G
  // w.r.t. (dl, dr) (chord ~ ds for the derivatives).
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
  F(0, 2) = -chord * s;
  F(1, 2) = chord * c;
  Eigen::Matrix<double, 3, 2> G;
  G(0, 0) = 0.5 * c + ds * s / (2 * D);
  G(0, 1) = 0.5 * c - ds * s / (2 * D);
  G(1, 0) = 0.5 * s - ds * c / (2 * D);
  G(1, 1) = 0.5 * s + ds * c / (2 * D);
  G(2, 0) = -1.0 / D;
  G(2, 1) = 1.0 / D;
  Eigen::Matrix2d Q = Eigen::Matrix2d::Zero();
  Q(0, 0) = coeff_ * std::abs(dl);
  Q(1, 1) = coeff_ * std::abs(dr);
  cov_ = F * cov_ * F.transpose() + G * Q * G.transpose();
  pose_.x += chord * c;
  pose_.y += chord * s;
  pose_.yaw = wrapAngle(th + dyaw);
  distance_ += std::abs(ds);
  last_ds_ = ds;
  last_dyaw_ = dyaw;
  return true;
}

}  // namespace chassis
}  // namespace robobim
