#include "robobim/sim/gimbal_axis.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace robobim {
namespace sim {

const char* gimbalModeName(uint8_t mode) {
  switch (mode) {
    case GimbalCommandData::DISABLED: return "DISABLED";
    case GimbalCommandData::HOLD: return "HOLD";
    case GimbalCommandData::ANGLE: return "ANGLE";
    case GimbalCommandData::VELOCITY: return "VELOCITY";
    case GimbalCommandData::SWEEP: return "SWEEP";
  }
  return "UNKNOWN";
}

std::string validateGimbalCommand(const GimbalCommandData& c) {
  if (c.mode > GimbalCommandData::SWEEP)
    return "unknown mode " + std::to_string(static_cast<int>(c.mode)) +
           " (DISABLED=0 HOLD=1 ANGLE=2 VELOCITY=3 SWEEP=4)";
  const std::pair<const char*, double> fields[] = {{"angle", c.angle},
                                                    {"velocity", c.velocity},
                                                    {"sweep_min", c.sweep_min},
                                                    {"sweep_max", c.sweep_max},
                                                    {"sweep_rate", c.sweep_rate}};
  for (const auto& f : fields)
    if (!std::isfinite(f.second)) return std::string(f.first) + " is not finite";
  if (c.mode == GimbalCommandData::SWEEP) {
    if (!(c.sweep_max > c.sweep_min))
      return "SWEEP needs sweep_min < sweep_max (got " + std::to_string(c.sweep_min) + " >= " +
             std::to_string(c.sweep_max) + ")";
    if (!(c.sweep_rate > 0)) return "SWEEP needs sweep_rate > 0 (got " + std::to_string(c.sweep_rate) + ")";
  }
  if (c.mode == GimbalCommandData::ANGLE && c.velocity < 0)
    return "ANGLE needs velocity >= 0 (0 = default slew rate)";
  return "";
}

GimbalAxisParams gimbalAxisParamsFromRobot(const RobotModel& model) {
  GimbalAxisParams p;
  const GimbalParams& g = model.gimbal();
  // URDF <dynamics> (RobotModel gives 0 when the joint has none) and <limit effort>.
  p.viscous_damping = g.damping;
  p.coulomb_friction = g.friction;
  if (g.effort_limit > 0) p.torque_limit = g.effort_limit;
  p.axis = g.axis;
  // Mass properties of everything downstream of the joint, in the child frame
  // at angle 0 (which is the joint frame).
  const Eigen::Isometry3d base_T_child = model.linkPose(g.child_link, 0.0);
  double mass = 0, inertia = 0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (const std::string& link : model.links()) {
    const LinkInertial* in = model.inertial(link);
    if (!model.isOnGimbal(link) || !in) continue;
    const Eigen::Isometry3d child_T_link = base_T_child.inverse() * model.linkPose(link, 0.0);
    const Eigen::Isometry3d child_T_com = child_T_link * in->origin;
    const double m = in->mass;
    const Eigen::Matrix3d r = child_T_com.linear();
    const Eigen::Vector3d c = child_T_com.translation();
    inertia += p.axis.dot(r * in->inertia * r.transpose() * p.axis) +
               m * (c.squaredNorm() - std::pow(p.axis.dot(c), 2));  // parallel axis
    mass += m;
    moment += m * c;
  }
  if (mass <= 0 || inertia <= 0)
    throw std::runtime_error("gimbal: the links on joint '" + g.joint + "' have no inertia in the URDF");
  p.mass = mass;
  p.com = moment / mass;
  p.inertia = inertia;
  p.gravity = base_T_child.linear().transpose() * Eigen::Vector3d(0, 0, -9.80665);
  p.soft_limit = g.soft_limit;
  p.hard_limit = g.hard_limit;
  p.max_velocity = g.max_velocity > 0 ? g.max_velocity : g.velocity_limit;
  return p;
}

GimbalAxisModel::GimbalAxisModel(const GimbalAxisParams& params, double initial_angle) : p_(params) {
  if (!(p_.inertia > 0) || !(p_.torque_limit > 0) || !(p_.control_rate > 0) ||
      !(p_.plant_step > 0) || p_.encoder_counts <= 0 || !(p_.max_velocity > 0) ||
      !(p_.max_acceleration > 0) || !(p_.soft_limit > 0) || p_.hard_limit < p_.soft_limit)
    throw std::runtime_error("GimbalAxisModel: invalid parameters (inertia, torque_limit, "
                             "control_rate, plant_step, encoder_counts, max_velocity, "
                             "max_acceleration, soft_limit must be > 0, hard_limit >= soft_limit)");
  state_.angle = initial_angle;
  state_.measured_angle = quantise(initial_angle + p_.zero_offset);
  state_.angle_setpoint = state_.measured_angle;
  last_reading_ = state_.measured_angle;
  hold_angle_ = state_.measured_angle;
}

double GimbalAxisModel::quantise(double a) const {
  const double q = 2 * M_PI / p_.encoder_counts;
  return std::round(a / q) * q;
}

double GimbalAxisModel::gravityTorque(double angle) const {
  if (p_.mass <= 0) return 0;
  const Eigen::Vector3d r = Eigen::AngleAxisd(angle, p_.axis) * p_.com;
  return p_.axis.dot(r.cross(p_.mass * p_.gravity));
}

std::string GimbalAxisModel::command(const GimbalCommandData& cmd, double t) {
  const std::string bad = validateGimbalCommand(cmd);
  if (!bad.empty()) return bad;
  last_command_time_ = t;
  have_command_ = true;
  if (cmd.arm) {
    state_.faults = 0;
    state_.armed = true;
  } else if (!state_.armed) {
    std::ostringstream s;
    s << "latched fault (faults 0x" << std::hex << state_.faults
      << "): command ignored; send arm: true to re-arm";
    return s.str();
  }
  // A command within the hold phase of a timeout ends it.
  state_.faults &= ~static_cast<uint32_t>(kFaultCommandTimeout);
  if (cmd.mode == GimbalCommandData::SWEEP) {
    const double lo = std::max(cmd.sweep_min, -p_.soft_limit), hi = std::min(cmd.sweep_max, p_.soft_limit);
    if (!(hi > lo)) return "SWEEP range lies outside the soft limits +/-" + std::to_string(p_.soft_limit);
  }
  enterMode(cmd);
  return "";
}

void GimbalAxisModel::enterMode(const GimbalCommandData& cmd) {
  const uint8_t previous = state_.mode;
  active_ = cmd;
  state_.mode = cmd.mode;
  if (previous == GimbalCommandData::DISABLED && cmd.mode != GimbalCommandData::DISABLED) {
    // Take over from a free axis: start the profile where the axis is.
    state_.angle_setpoint = state_.measured_angle;
    profile_velocity_ = state_.measured_velocity;
    position_integral_ = velocity_integral_ = 0;
  }
  const double a = p_.max_acceleration;
  switch (cmd.mode) {
    case GimbalCommandData::HOLD:
      // Stop where a smooth deceleration ends.
      hold_angle_ = std::max(-p_.soft_limit, std::min(p_.soft_limit,
          state_.angle_setpoint + profile_velocity_ * std::abs(profile_velocity_) / (2 * a)));
      break;
    case GimbalCommandData::SWEEP: {
      active_.sweep_min = std::max(cmd.sweep_min, -p_.soft_limit);
      active_.sweep_max = std::min(cmd.sweep_max, p_.soft_limit);
      const double sp = state_.angle_setpoint;
      if (sp >= active_.sweep_max) sweep_target_ = active_.sweep_min;
      else if (sp <= active_.sweep_min) sweep_target_ = active_.sweep_max;
      else sweep_target_ = profile_velocity_ >= 0 ? active_.sweep_max : active_.sweep_min;
      break;
    }
    default:
      break;
  }
}

// Time-optimal approach of (setpoint, profile velocity) to `target` with the
// rate and acceleration limits; arrives with zero velocity.
void GimbalAxisModel::profileTo(double target, double rate, double dt) {
  const double a = p_.max_acceleration;
  double& sp = state_.angle_setpoint;
  double& v = profile_velocity_;
  const double d = target - sp;
  const double v_stop = std::copysign(std::sqrt(2 * a * std::abs(d)), d);
  const double v_des = std::max(-rate, std::min(rate, v_stop));
  const double v_old = v;
  v += std::max(-a * dt, std::min(a * dt, v_des - v));
  sp += 0.5 * (v_old + v) * dt;
  if ((target - sp) * d <= 0 && std::abs(v) <= 2 * a * dt) {
    sp = target;
    v = 0;
  }
}

void GimbalAxisModel::controlTick(double t, double dt) {
  GimbalAxisState& s = state_;
  // Encoder.
  const double reading = quantise(s.angle + p_.zero_offset);
  const double raw_rate = (reading - last_reading_) / dt;
  last_reading_ = reading;
  s.measured_angle = reading;
  s.measured_velocity += dt / (p_.velocity_filter_tau + dt) * (raw_rate - s.measured_velocity);

  // Protection.
  if (std::abs(reading) > p_.hard_limit && s.mode != GimbalCommandData::DISABLED) {
    s.faults |= kFaultHardLimit;
    s.armed = false;
    s.mode = GimbalCommandData::DISABLED;
  }
  if (s.mode != GimbalCommandData::DISABLED && p_.command_timeout > 0 && have_command_) {
    const double silent = t - last_command_time_;
    if (silent > p_.command_timeout + p_.hold_before_disable) {
      s.mode = GimbalCommandData::DISABLED;
      s.armed = false;  // latched until re-armed
      s.faults |= kFaultCommandTimeout;
    } else if (silent > p_.command_timeout && !(s.faults & kFaultCommandTimeout)) {
      s.faults |= kFaultCommandTimeout;
      GimbalCommandData hold;
      hold.mode = GimbalCommandData::HOLD;
      enterMode(hold);
    }
  }

  if (s.mode == GimbalCommandData::DISABLED) {
    s.angle_setpoint = reading;
    profile_velocity_ = 0;
    setpoint_acceleration_ = 0;
    s.velocity_setpoint = 0;
    s.torque = 0;
    s.motor_command = 0;
    position_integral_ = velocity_integral_ = 0;
    return;
  }

  // Setpoint generator.
  const double v_before = profile_velocity_;
  switch (s.mode) {
    case GimbalCommandData::HOLD:
      profileTo(hold_angle_, p_.default_slew_rate, dt);
      break;
    case GimbalCommandData::ANGLE: {
      const double target = std::max(-p_.soft_limit, std::min(p_.soft_limit, active_.angle));
      const double rate = active_.velocity > 0 ? std::min(active_.velocity, p_.max_velocity)
                                               : p_.default_slew_rate;
      profileTo(target, rate, dt);
      break;
    }
    case GimbalCommandData::VELOCITY: {
      const double a = p_.max_acceleration;
      double v_des = std::max(-p_.max_velocity, std::min(p_.max_velocity, active_.velocity));
      // Brake so as to stop at the soft limit.
      const double room = v_des > 0 ? p_.soft_limit - s.angle_setpoint : s.angle_setpoint + p_.soft_limit;
      const double v_room = std::sqrt(2 * a * std::max(0.0, room));
      v_des = std::copysign(std::min(std::abs(v_des), v_room), v_des);
      const double v_old = profile_velocity_;
      profile_velocity_ += std::max(-a * dt, std::min(a * dt, v_des - profile_velocity_));
      s.angle_setpoint += 0.5 * (v_old + profile_velocity_) * dt;
      if (std::abs(s.angle_setpoint) >= p_.soft_limit) {
        s.angle_setpoint = std::copysign(p_.soft_limit, s.angle_setpoint);
        profile_velocity_ = 0;
      }
      break;
    }
    case GimbalCommandData::SWEEP: {
      const double rate = std::min(active_.sweep_rate, p_.max_velocity);
      profileTo(sweep_target_, rate, dt);
      if (s.angle_setpoint == sweep_target_ && profile_velocity_ == 0)
        sweep_target_ = sweep_target_ == active_.sweep_max ? active_.sweep_min : active_.sweep_max;
      break;
    }
    default:
      break;
  }
  setpoint_acceleration_ = (profile_velocity_ - v_before) / dt;

  // Outer loop: position PID -> velocity setpoint (with the profile's rate as feedforward).
  const double e = s.angle_setpoint - reading;
  const double de = (e - last_position_error_) / dt;
  last_position_error_ = e;
  double v_cmd = profile_velocity_ + p_.position_kp * e + p_.position_ki * position_integral_ +
                 p_.position_kd * de;
  const double v_cmd_limited = std::max(-p_.max_velocity, std::min(p_.max_velocity, v_cmd));
  if (v_cmd == v_cmd_limited) position_integral_ += e * dt;  // anti-windup
  s.velocity_setpoint = v_cmd_limited;

  // Inner loop: velocity PI(D) -> torque (+ inertia x setpoint acceleration).
  const double ev = s.velocity_setpoint - s.measured_velocity;
  const double dev = (ev - last_velocity_error_) / dt;
  last_velocity_error_ = ev;
  const double tau = p_.velocity_kp * ev + p_.velocity_ki * velocity_integral_ + p_.velocity_kd * dev +
                     p_.acceleration_feedforward * p_.inertia * setpoint_acceleration_;
  const double tau_limited = std::max(-p_.torque_limit, std::min(p_.torque_limit, tau));
  if (tau == tau_limited) velocity_integral_ += ev * dt;
  s.torque = tau_limited;
  s.motor_command = static_cast<float>(tau_limited / p_.torque_limit);
}

void GimbalAxisModel::step(double t, double dt) {
  const double tick = 1.0 / p_.control_rate;
  double now = t, remaining = dt;
  while (remaining > 1e-12) {
    if (control_accumulator_ <= 1e-12) {
      controlTick(now, tick);
      control_accumulator_ += tick;
    }
    const double h = std::min(remaining, std::min(control_accumulator_, p_.plant_step));
    // Plant: semi-implicit Euler; Coulomb friction smoothed over 0.01 rad/s.
    const double friction = p_.coulomb_friction * std::tanh(state_.velocity / 0.01);
    const double acc = (state_.torque - p_.viscous_damping * state_.velocity - friction +
                        gravityTorque(state_.angle)) / p_.inertia;
    state_.velocity += acc * h;
    state_.angle += state_.velocity * h;
    now += h;
    remaining -= h;
    control_accumulator_ -= h;
  }
}

}  // namespace sim
}  // namespace robobim
