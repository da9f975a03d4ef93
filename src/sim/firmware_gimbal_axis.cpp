#include "robobim/sim/firmware_gimbal_axis.h"

#include "robobim/gimbal/protocol.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

extern "C" {
#include "gimbal_control.h"
#include "plant.h"
}

namespace robobim {
namespace sim {

// ----------------------------------------------------------- parameters --

FirmwareGimbalParams firmwareGimbalParamsFromRobot(const RobotModel& model, const std::string& lidar_link) {
  const GimbalAxisParams m = gimbalAxisParamsFromRobot(model);
  FirmwareGimbalParams p;
  p.inertia = m.inertia;
  p.viscous_damping = m.viscous_damping;
  p.coulomb_friction = m.coulomb_friction;
  p.mass = m.mass;
  p.com = m.com;
  p.axis = m.axis;
  p.gravity = m.gravity;
  p.soft_limit = m.soft_limit;
  p.hard_limit = m.hard_limit;
  p.max_velocity = m.max_velocity;
  // The LiDAR's spin axis (z of the sensor frame) in the joint frame at 0;
  // the rotor turns clockwise seen from above, so its momentum points along -z.
  if (model.hasLink(lidar_link) && model.isOnGimbal(lidar_link)) {
    const Eigen::Isometry3d child = model.linkPose(model.gimbal().child_link, 0.0);
    const Eigen::Isometry3d sensor = model.linkPose(lidar_link, 0.0);
    p.spin_axis = -(child.linear().transpose() * sensor.linear()).col(2);
  } else {
    p.rotor_inertia = 0;  // no spinning LiDAR on the axis
  }
  return p;
}

namespace {

struct NamedField {
  const char* name;
  double FirmwareGimbalParams::*field;
};
const NamedField kDoubleFields[] = {
    {"inertia", &FirmwareGimbalParams::inertia},
    {"viscous_damping", &FirmwareGimbalParams::viscous_damping},
    {"coulomb_friction", &FirmwareGimbalParams::coulomb_friction},
    {"mass", &FirmwareGimbalParams::mass},
    {"rotor_inertia", &FirmwareGimbalParams::rotor_inertia},
    {"lidar_rpm", &FirmwareGimbalParams::lidar_rpm},
    {"encoder_zero_offset", &FirmwareGimbalParams::encoder_zero_offset},
    {"soft_limit", &FirmwareGimbalParams::soft_limit},
    {"hard_limit", &FirmwareGimbalParams::hard_limit},
    {"max_velocity", &FirmwareGimbalParams::max_velocity},
    {"max_acceleration", &FirmwareGimbalParams::max_acceleration},
    {"controller_zero_offset", &FirmwareGimbalParams::controller_zero_offset},
    {"pos_kp", &FirmwareGimbalParams::pos_kp},
    {"pos_ki", &FirmwareGimbalParams::pos_ki},
    {"pos_kd", &FirmwareGimbalParams::pos_kd},
    {"vel_kp", &FirmwareGimbalParams::vel_kp},
    {"vel_ki", &FirmwareGimbalParams::vel_ki},
    {"vel_kd", &FirmwareGimbalParams::vel_kd},
    {"command_timeout", &FirmwareGimbalParams::command_timeout},
    {"hold_before_disable", &FirmwareGimbalParams::hold_before_disable},
};

}  // namespace

std::vector<std::string> firmwareGimbalParamNames() {
  std::vector<std::string> names;
  for (const auto& f : kDoubleFields) names.push_back(f.name);
  for (const char* n : {"inner_hz", "outer_divider", "plant_substeps", "pre_aligned"}) names.push_back(n);
  return names;
}

void setFirmwareGimbalParam(FirmwareGimbalParams& p, const std::string& name, double value) {
  for (const auto& f : kDoubleFields)
    if (name == f.name) {
      p.*f.field = value;
      return;
    }
  auto integer = [&](int* out) {
    if (!(value >= 0 && value <= 1e7) || value != std::floor(value))
      throw std::runtime_error("gimbal parameter '" + name + "' must be a non-negative integer");
    *out = static_cast<int>(value);
  };
  if (name == "inner_hz") return integer(&p.inner_hz);
  if (name == "outer_divider") return integer(&p.outer_divider);
  if (name == "plant_substeps") return integer(&p.plant_substeps);
  if (name == "pre_aligned") {
    if (value != 0 && value != 1) throw std::runtime_error("gimbal parameter 'pre_aligned' must be 0 or 1 (or a bool)");
    p.pre_aligned = value != 0;
    return;
  }
  std::string known;
  for (const auto& n : firmwareGimbalParamNames()) known += (known.empty() ? "" : ", ") + n;
  throw std::runtime_error("gimbal parameter '" + name + "' is unknown for the firmware axis (known: " + known + ")");
}

void applyGimbalDriverConfig(FirmwareGimbalParams& p, const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(source + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap()) throw std::runtime_error(source + ": expected a map of driver parameters");
  const std::pair<const char*, double FirmwareGimbalParams::*> keys[] = {
      {"max_acceleration", &FirmwareGimbalParams::max_acceleration},
      {"zero_offset", &FirmwareGimbalParams::controller_zero_offset},
      {"pos_kp", &FirmwareGimbalParams::pos_kp}, {"pos_ki", &FirmwareGimbalParams::pos_ki},
      {"pos_kd", &FirmwareGimbalParams::pos_kd}, {"vel_kp", &FirmwareGimbalParams::vel_kp},
      {"vel_ki", &FirmwareGimbalParams::vel_ki}, {"vel_kd", &FirmwareGimbalParams::vel_kd}};
  for (const auto& k : keys) {
    const YAML::Node n = root[k.first];
    if (!n) continue;
    try {
      p.*k.second = n.as<double>();
    } catch (const YAML::Exception&) {
      throw std::runtime_error(source + ":" + std::to_string(n.Mark().line + 1) + ": " + k.first +
                               " is not a number");
    }
  }
}

// -------------------------------------------------------------- adapter --

struct FirmwareGimbalAxis::Impl {
  gc_controller ctl;
  gplant plant;
  gc_output out;
  uint32_t events = 0;
  bool keepalive = false;  // command_timeout 0: the link keeps the MCU alive
};

namespace {

std::string firmwareError(gc_status st, const char* why, uint32_t faults) {
  std::string s = st == GC_ERR_STATE ? "state: " : "range: ";
  s += why ? why : "refused";
  if (faults & GC_FAULTS_TRIP) s += " (faults: " + gimbal::faultNames(faults & GC_FAULTS_TRIP) + ")";
  return s;
}

}  // namespace

FirmwareGimbalAxis::FirmwareGimbalAxis(const FirmwareGimbalParams& params, double initial_angle)
    : p_(params), impl_(new Impl) {
  const FirmwareGimbalParams& p = p_;
  if (!(p.inertia > 0) || !(p.viscous_damping >= 0) || !(p.coulomb_friction >= 0) || !(p.mass >= 0) ||
      !(p.rotor_inertia >= 0) || !(p.lidar_rpm >= 0) || p.plant_substeps < 1 ||
      !std::isfinite(p.encoder_zero_offset) || !(std::abs(p.axis.norm() - 1) < 1e-6))
    throw std::runtime_error("FirmwareGimbalAxis: invalid plant parameters (inertia > 0; damping, friction, "
                             "mass, rotor_inertia, lidar_rpm >= 0; plant_substeps >= 1; unit axis)");
  if (!(p.command_timeout == 0 || (p.command_timeout >= 0.01 && p.command_timeout <= 60)) ||
      !(p.hold_before_disable >= 0 && p.hold_before_disable <= 60))
    throw std::runtime_error("FirmwareGimbalAxis: command_timeout must be 0 (off) or in [0.01, 60] s and "
                             "hold_before_disable in [0, 60] s (the protocol's tmo and hold ranges)");

  // The firmware as flashed: compiled-in defaults and loop rates.
  gc_params cp;
  gc_default_params(&cp);
  cp.inner_hz = static_cast<uint32_t>(p.inner_hz);
  cp.outer_divider = static_cast<uint32_t>(p.outer_divider);
  if (const char* bad = gc_check_params(&cp))
    throw std::runtime_error(std::string("FirmwareGimbalAxis: firmware refuses inner_hz/outer_divider: ") + bad);
  gc_init(&impl_->ctl, &cp);
  gc_controller& c = impl_->ctl;

  // What the host driver sends at connect: cfg (limits, zero, timeouts), gains.
  const char* why = nullptr;
  if (gc_set_limits(&c, static_cast<float>(p.soft_limit), static_cast<float>(p.hard_limit),
                    static_cast<float>(p.max_velocity), static_cast<float>(p.max_acceleration),
                    static_cast<float>(p.controller_zero_offset), &why) != GC_OK)
    throw std::runtime_error(std::string("FirmwareGimbalAxis: firmware refuses the limits (soft_limit, hard_limit, "
                                         "max_velocity, max_acceleration, controller_zero_offset): ") +
                             (why ? why : ""));
  impl_->keepalive = p.command_timeout == 0;
  if (!impl_->keepalive)
    gc_set_timeouts(&c, static_cast<uint32_t>(std::lround(p.command_timeout * 1000)),
                    static_cast<uint32_t>(std::lround(p.hold_before_disable * 1000)));
  auto gain = [](double v, float dflt) { return std::isnan(v) ? dflt : static_cast<float>(v); };
  const float gains[6] = {gain(p.pos_kp, cp.pos_kp), gain(p.pos_ki, cp.pos_ki), gain(p.pos_kd, cp.pos_kd),
                          gain(p.vel_kp, cp.vel_kp), gain(p.vel_ki, cp.vel_ki), gain(p.vel_kd, cp.vel_kd)};
  for (float g : gains)
    if (!(g >= 0 && g <= 1e5f))
      throw std::runtime_error("FirmwareGimbalAxis: gains must be in [0, 1e5] (the protocol's range)");
  gc_set_gains(&c, gains[0], gains[1], gains[2], gains[3], gains[4], gains[5]);

  // The plant: the firmware's motor, cogging, encoder and end stops; the
  // URDF's mechanics. Gravity and the gyroscopic load are applied per tick
  // from the URDF geometry (the plant's own terms assume the nominal mount).
  gplant_params pp;
  gplant_default_params(&pp);
  pp.inertia = static_cast<float>(p.inertia);
  pp.viscous = static_cast<float>(p.viscous_damping);
  pp.coulomb = static_cast<float>(p.coulomb_friction);
  pp.gravity_torque = 0.0f;
  pp.spin_momentum = 0.0f;
  pp.encoder_offset = static_cast<float>(p.encoder_zero_offset);
  pp.substeps = static_cast<uint32_t>(p.plant_substeps);

  // tau = a . (R(q) v x F) = cos(q) a.(v x F) + sin(q) a.((a x v) x F): the
  // component of v along the axis does not contribute.
  const Eigen::Vector3d& a = p.axis;
  const Eigen::Vector3d weight = p.mass * p.gravity;
  gravity_cos_ = a.dot(p.com.cross(weight));
  gravity_sin_ = a.dot(a.cross(p.com).cross(weight));
  const Eigen::Vector3d up = p.gravity.norm() > 0 ? Eigen::Vector3d(-p.gravity.normalized()) : Eigen::Vector3d::UnitZ();
  const double h = p.rotor_inertia * 2 * M_PI * p.lidar_rpm / 60.0;
  const Eigen::Vector3d s0 = p.spin_axis.norm() > 0 ? Eigen::Vector3d(p.spin_axis.normalized()) : Eigen::Vector3d::Zero();
  gyro_cos_ = h * a.dot(s0.cross(up));
  gyro_sin_ = h * a.dot(a.cross(s0).cross(up));

  if (p.pre_aligned) {
    // Power-up, arm (electrical alignment), park at the initial angle,
    // disarm: on a scratch copy of the plant, before the simulation's t0.
    gplant_init(&impl_->plant, &pp, static_cast<float>(initial_angle));
    gc_status st = gc_arm(&c, &why);
    const gc_command park = {GC_MODE_ANGLE, static_cast<float>(initial_angle), 0, 0, 0, 0};
    if (st == GC_OK) st = gc_set_command(&c, &park, &why);
    if (st != GC_OK) throw std::runtime_error("FirmwareGimbalAxis: pre-alignment: " + firmwareError(st, why, c.faults));
    const long n = std::lround((cp.align_time + 1.0) * p.inner_hz);
    for (long i = 0; i < n; ++i) {
      tick();
      advancePlant(1.0 / p.inner_hz);
      gc_host_alive(&c);
    }
    if (!c.aligned)
      throw std::runtime_error("FirmwareGimbalAxis: pre-alignment failed (faults: " + gimbal::faultNames(c.faults) + ")");
    gc_disarm(&c);
    gc_take_events(&c);
    impl_->events = 0;
  }
  // The axis at rest at the initial angle at t0.
  gplant_init(&impl_->plant, &pp, static_cast<float>(initial_angle));
  impl_->out.duty[0] = impl_->out.duty[1] = impl_->out.duty[2] = 0.5f;
  impl_->out.enable = 0;
  refreshState();
}

FirmwareGimbalAxis::~FirmwareGimbalAxis() = default;

uint64_t FirmwareGimbalAxis::ticks() const { return impl_->ctl.ticks; }

double FirmwareGimbalAxis::encoderResolution() const { return 2 * M_PI / impl_->plant.p.encoder_cpr; }

uint32_t FirmwareGimbalAxis::takeEvents() {
  const uint32_t e = impl_->events;
  impl_->events = 0;
  return e;
}

std::string FirmwareGimbalAxis::command(const GimbalCommandData& cmd, double /*t*/) {
  // robobim/GimbalDriver's checks: these never reach the MCU.
  const double values[] = {cmd.angle, cmd.velocity, cmd.sweep_min, cmd.sweep_max, cmd.sweep_rate};
  for (double v : values)
    if (!std::isfinite(v)) return "driver: command with a non-finite value ignored";
  if (cmd.mode > GimbalCommandData::SWEEP)
    return "driver: unknown mode " + std::to_string(static_cast<int>(cmd.mode)) +
           " ignored (DISABLED=0 HOLD=1 ANGLE=2 VELOCITY=3 SWEEP=4)";
  if (cmd.mode == GimbalCommandData::SWEEP && !(cmd.sweep_rate > 0 && cmd.sweep_min < cmd.sweep_max))
    return "driver: SWEEP needs sweep_min < sweep_max and sweep_rate > 0";

  // The wire: the driver's message, encoded and decoded by the shared
  // protocol code (6-decimal floats, the MCU's range checks).
  gp_msg sent = gimbal::makeMode(cmd.mode, static_cast<float>(cmd.angle), static_cast<float>(cmd.velocity),
                                 static_cast<float>(cmd.sweep_min), static_cast<float>(cmd.sweep_max),
                                 static_cast<float>(cmd.sweep_rate), cmd.arm);
  sent.seq = ++seq_;
  const std::string line = gimbal::encode(sent);
  if (line.empty()) return "driver: the command is not encodable (a value outside the protocol's range)";
  gp_msg m;
  const gp_result r = gimbal::decode(line, &m);
  if (r.code != GP_OK) return std::string(gp_error_name(r.code)) + ": " + r.why;

  // The firmware application (app/gimbal_app.c, GP_MSG_MODE): every decoded
  // line is a sign of life; `arm` arms first; then the mode.
  gc_controller& c = impl_->ctl;
  gc_host_alive(&c);
  gc_command g;
  g.mode = m.mode;
  g.angle = m.angle;
  g.velocity = m.velocity;
  g.sweep_lo = m.sweep_lo;
  g.sweep_hi = m.sweep_hi;
  g.sweep_rate = m.sweep_rate;
  const char* why = nullptr;
  gc_status st = GC_OK;
  if (GP_HAS(&m, GP_F_ARM) && m.arm && m.mode != GC_MODE_DISABLED) st = gc_arm(&c, &why);
  if (st == GC_OK) st = gc_set_command(&c, &g, &why);
  refreshState();
  return st == GC_OK ? "" : firmwareError(st, why, c.faults);
}

void FirmwareGimbalAxis::advancePlant(double dt) {
  gplant& g = impl_->plant;
  const double q = static_cast<double>(g.theta) - static_cast<double>(g.theta_c);
  const double c = std::cos(q), s = std::sin(q);
  g.external_torque = static_cast<float>(gravity_cos_ * c + gravity_sin_ * s +
                                         yaw_rate_ * (gyro_cos_ * c + gyro_sin_ * s) + disturbance_);
  gplant_step(&g, impl_->out.duty, impl_->out.enable, static_cast<float>(dt));
}

void FirmwareGimbalAxis::tick() {
  gc_controller& c = impl_->ctl;
  gc_tick(&c, gplant_encoder_count(&impl_->plant), &impl_->out);
  if (impl_->keepalive) gc_host_alive(&c);
  impl_->events |= gc_take_events(&c);
}

void FirmwareGimbalAxis::step(double t, double dt) {
  if (!started_) {
    started_ = true;
    origin_ = plant_time_ = t;
  }
  const double h = 1.0 / p_.inner_hz;
  const double end = t + dt;
  // Ticks at origin_ + n h: the plant runs with the bridge's duties held
  // between them (zero-order hold, as the PWM does), up to `end`. Time
  // differences below kEps are the caller's clock rounding (t accumulated
  // in steps of 0.5 ms), not physics: a step ending that close to a tick
  // ends on the tick, so the plant takes whole ticks as on the MCU.
  constexpr double kEps = 1e-9;
  for (;;) {
    const double tick_time = origin_ + static_cast<double>(next_tick_) * h;
    if (tick_time > end + kEps) break;
    if (tick_time - plant_time_ > kEps) advancePlant(tick_time - plant_time_);
    plant_time_ = std::max(plant_time_, tick_time);
    tick();
    ++next_tick_;
  }
  if (end - plant_time_ > kEps) {
    advancePlant(end - plant_time_);
    plant_time_ = end;
  }
  refreshState();
}

void FirmwareGimbalAxis::refreshState() {
  gc_state s;
  gc_get_state(&impl_->ctl, &s);
  const gplant& g = impl_->plant;
  state_.angle = static_cast<double>(g.theta) - static_cast<double>(g.theta_c);  // Kahan-compensated sum
  state_.velocity = g.omega;
  state_.measured_angle = s.angle;
  state_.measured_velocity = s.velocity;
  state_.angle_setpoint = s.angle_setpoint;
  state_.velocity_setpoint = s.velocity_setpoint;
  state_.torque = g.torque_motor;
  state_.motor_command = s.motor_command;
  state_.mode = s.mode;
  state_.armed = s.armed != 0;
  state_.faults = s.faults;
  state_.mcu_time_us = s.time_us;
}

}  // namespace sim
}  // namespace robobim
