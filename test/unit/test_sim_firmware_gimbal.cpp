// The simulator's gimbal axis on the real firmware control code
// (FirmwareGimbalAxis): the firmware host tests' figures reproduced inside
// the simulator's time stepping, the mode/arm/fault mapping, the command
// path through the driver's checks and the protocol, the timeout sequence,
// the plant's URDF mechanics, step-size independence and determinism, and
// the Simulator using it by default.
#include "robobim/common/robot_model.h"
#include "robobim/sim/firmware_gimbal_axis.h"
#include "robobim/sim/simulator.h"

#include "sim_test_util.h"

#include <gtest/gtest.h>

// The firmware's pure-C controller and plant, for the bit-for-bit reference
// run of the firmware host tests' rig.
#include "gimbal_control.h"
#include "plant.h"

#include <cmath>
#include <cstdio>
#include <functional>

using namespace robobim;
using namespace robobim::sim;

namespace {

constexpr double kDeg = M_PI / 180.0;
// GC_EV_* of firmware/stm32_gimbal/control/gimbal_control.h
constexpr uint32_t kEvTimeoutHold = 0x01, kEvTimeoutTrip = 0x02, kEvAligned = 0x08;

FirmwareGimbalParams robotParams() {
  return firmwareGimbalParamsFromRobot(RobotModel::loadDefault(test::root()));
}

// Aligned before t0 and kept alive by the link: the conditions of the
// firmware host tests' figures.
FirmwareGimbalParams benchParams() {
  FirmwareGimbalParams p = robotParams();
  p.pre_aligned = true;
  p.command_timeout = 0;
  return p;
}

GimbalCommandData angle(double a, bool arm = false, double rate = 0) {
  return test::angleCommand(a, rate, arm);
}

GimbalCommandData sweep(double lo, double hi, double rate, bool arm = false) {
  return test::sweepCommand(lo, hi, rate, arm);
}

// Steps the axis as the simulator does (fixed step, default 0.5 ms).
struct Runner {
  FirmwareGimbalAxis axis;
  double t = 1.0, dt;
  explicit Runner(const FirmwareGimbalParams& p, double step = 0.0005, double initial = 0.0)
      : axis(p, initial), dt(step) {}
  void run(double seconds, const std::function<void()>& each = nullptr) {
    const double end = t + seconds;
    while (t < end - 1e-12) {
      axis.step(t, dt);
      t += dt;
      if (each) each();
    }
  }
  const GimbalAxisState& s() const { return axis.state(); }
};

}  // namespace

TEST(SimFirmwareGimbal, PlantMechanicsComeFromTheUrdf) {
  const FirmwareGimbalParams p = robotParams();
  EXPECT_NEAR(p.mass, 1.175, 1e-9);  // L-arm 0.25 kg + VLP-32C 0.925 kg
  EXPECT_GT(p.inertia, 1e-3);
  EXPECT_LT(p.inertia, 1e-2);
  EXPECT_DOUBLE_EQ(p.viscous_damping, 0.01);
  EXPECT_DOUBLE_EQ(p.coulomb_friction, 0.02);
  EXPECT_NEAR(p.soft_limit, 1.5708, 1e-9);  // robot.yaml
  EXPECT_NEAR(p.hard_limit, 1.6581, 1e-9);
  EXPECT_NEAR(p.max_velocity, 3.0, 1e-9);
  // The VLP-32C's spin axis is its z, vertical with the gimbal at 0; the
  // rotor turns clockwise seen from above.
  EXPECT_NEAR(p.spin_axis.z(), -1.0, 1e-9);
  EXPECT_GT(p.rotor_inertia, 0);
}

// The adapter is the firmware host code path, not a re-implementation: the
// rig of firmware/stm32_gimbal/tests/test_control.c (gc_init with the
// compiled-in defaults, gc_tick -> gplant_step -> gc_host_alive every 100 us
// tick, commands by gc_arm + gc_set_command between ticks) and the
// FirmwareGimbalAxis configured with the same firmware and plant defaults
// (no load torques: the adapter computes gravity from the URDF in double)
// give bit-identical plant and controller traces through the electrical
// alignment, an ANGLE step, a SWEEP and a HOLD, although the adapter gets
// its commands through the driver's checks and the wire protocol and is
// stepped in the simulator's 0.5 ms steps.
TEST(SimFirmwareGimbal, BitIdenticalToTheFirmwareHostRig) {
  gc_params cp;
  gc_default_params(&cp);
  gplant_params pp;
  gplant_default_params(&pp);
  pp.gravity_torque = 0.0f;
  pp.spin_momentum = 0.0f;

  FirmwareGimbalParams p = robotParams();
  p.pre_aligned = false;  // both run the firmware's alignment on the first arm
  p.command_timeout = 0;  // kept alive by the link, as the rig's host_alive
  p.inner_hz = static_cast<int>(cp.inner_hz);
  p.outer_divider = static_cast<int>(cp.outer_divider);
  p.soft_limit = cp.soft_limit;
  p.hard_limit = cp.hard_limit;
  p.max_velocity = cp.max_velocity;
  p.max_acceleration = cp.max_acceleration;
  p.controller_zero_offset = cp.zero_offset;
  p.inertia = pp.inertia;
  p.viscous_damping = pp.viscous;
  p.coulomb_friction = pp.coulomb;
  p.encoder_zero_offset = pp.encoder_offset;
  p.plant_substeps = static_cast<int>(pp.substeps);
  p.mass = 0;           // gravity: the plant's own term is off on both sides
  p.rotor_inertia = 0;  // no gyroscopic load
  Runner r(p);

  gc_controller c;
  ASSERT_EQ(gc_init(&c, &cp), GC_OK);
  gplant g;
  gplant_init(&g, &pp, 0.0f);
  gc_output out;
  auto refCommand = [&](uint8_t mode, float a, float lo, float hi, float rate, bool arm) {
    const gc_command cmd = {mode, a, 0.0f, lo, hi, rate};
    const char* why = nullptr;
    if (arm) {
      ASSERT_EQ(gc_arm(&c, &why), GC_OK) << (why ? why : "");
    }
    ASSERT_EQ(gc_set_command(&c, &cmd, &why), GC_OK) << (why ? why : "");
  };
  auto refTick = [&] {
    gc_tick(&c, gplant_encoder_count(&g), &out);
    gc_host_alive(&c);
  };
  const int per_step = static_cast<int>(std::lround(r.dt * cp.inner_hz));
  ASSERT_EQ(per_step, 5);
  long steps = 0, compared = 0;
  bool first = true;
  // One simulator step: the adapter ticks at the step's end, so the
  // reference ticks once at t0 and then (plant over one tick, tick) x 5.
  auto runBoth = [&](double seconds) {
    const long n = std::lround(seconds / r.dt);
    for (long k = 0; k < n; ++k) {
      r.run(r.dt);
      if (first) refTick();
      first = false;
      for (int i = 0; i < per_step; ++i) {
        gplant_step(&g, out.duty, out.enable, c.dt_inner);
        refTick();
      }
      ++steps;
      gc_state s;
      gc_get_state(&c, &s);
      const GimbalAxisState& a = r.s();
      const bool same = a.angle == static_cast<double>(g.theta) - static_cast<double>(g.theta_c) &&
                        a.velocity == static_cast<double>(g.omega) &&
                        a.torque == static_cast<double>(g.torque_motor) &&
                        a.measured_angle == static_cast<double>(s.angle) &&
                        a.angle_setpoint == static_cast<double>(s.angle_setpoint) &&
                        a.velocity_setpoint == static_cast<double>(s.velocity_setpoint) &&
                        a.motor_command == static_cast<double>(s.motor_command) && a.mode == s.mode &&
                        a.armed == (s.armed != 0) && a.faults == s.faults && a.mcu_time_us == s.time_us &&
                        r.axis.ticks() == c.ticks;
      ASSERT_TRUE(same) << "traces differ after " << steps << " steps: angle " << a.angle << " vs "
                        << g.theta << ", measured " << a.measured_angle << " vs " << s.angle << ", ticks "
                        << r.axis.ticks() << " vs " << c.ticks;
      ++compared;
    }
  };
  ASSERT_EQ(r.axis.command(angle(0.5, true), r.t), "");
  refCommand(GC_MODE_ANGLE, 0.5f, 0, 0, 0, true);
  runBoth(3.0);  // 1.5 s alignment, then the step to 0.5 rad
  EXPECT_NEAR(r.s().angle, 0.5, 2e-3);
  ASSERT_EQ(r.axis.command(sweep(-1.0, 1.0, 0.5), r.t), "");
  refCommand(GC_MODE_SWEEP, 0, -1.0f, 1.0f, 0.5f, false);
  runBoth(6.0);
  GimbalCommandData hold;
  hold.mode = GimbalCommandData::HOLD;
  ASSERT_EQ(r.axis.command(hold, r.t), "");
  refCommand(GC_MODE_HOLD, 0, 0, 0, 0, false);
  runBoth(1.0);
  EXPECT_EQ(compared, 20000);
  EXPECT_EQ(r.s().mode, GimbalCommandData::HOLD);
  EXPECT_EQ(r.s().faults, 0u);
  EXPECT_GT(c.ticks, 99999u);
}

// Holding still at 0.5 rad, the motor carries exactly the modelled loads:
// gravity of the URDF's centre of mass, and with the robot yawing the
// rotor's gyroscopic torque h * yaw_rate * sin(q) (plus cogging, the same in
// both runs).
TEST(SimFirmwareGimbal, MotorCarriesGravityAndTheGyroscopicLoad) {
  const FirmwareGimbalParams p = benchParams();
  auto holdTorque = [&](double yaw_rate) {
    Runner r(p);
    r.axis.setBaseYawRate(yaw_rate);
    EXPECT_EQ(r.axis.command(angle(0.5, true), r.t), "");
    double sum = 0;
    int n = 0;
    r.run(3.0, [&] {
      if (r.t > 3.0) {
        sum += r.s().torque;
        ++n;
      }
    });
    EXPECT_NEAR(r.s().angle, 0.5, 2e-3);
    return sum / n;
  };
  const double still = holdTorque(0), yawing = holdTorque(1.0);
  // m g d sin(q) with the centre of mass below the axis: ~0.30 N m x sin 0.5.
  const double d = -p.com.z();
  EXPECT_NEAR(still, p.mass * 9.80665 * d * std::sin(0.5), 0.005);
  const double h = p.rotor_inertia * 2 * M_PI * p.lidar_rpm / 60;
  // The rotor pushes with +h yaw sin(q) (clockwise rotor); the motor cancels it.
  EXPECT_NEAR(yawing - still, -h * 1.0 * std::sin(0.5), 1e-3);
}

// Firmware host test step_30deg: settles to +-0.1 deg within 150 ms with at
// most 2 % overshoot (there with the firmware's 2 pi rad/s limit; robot.yaml's
// 3 rad/s makes the profile itself take ~0.2 s).
TEST(SimFirmwareGimbal, ThirtyDegreeStepSettlesLikeTheFirmwareHostTest) {
  FirmwareGimbalParams p = benchParams();
  p.max_velocity = 2 * M_PI;
  Runner r(p);
  ASSERT_EQ(r.axis.command(angle(0.0, true), r.t), "");
  r.run(1.0);
  const double target = 30 * kDeg, t0 = r.t;
  ASSERT_EQ(r.axis.command(angle(target), r.t), "");
  double settle = 0, overshoot = 0;
  r.run(0.6, [&] {
    if (std::abs(r.s().angle - target) > 0.1 * kDeg) settle = r.t - t0;
    overshoot = std::max(overshoot, (r.s().angle - target) / target * 100);
  });
  EXPECT_LE(settle, 0.150) << "settle " << settle * 1e3 << " ms";
  EXPECT_GT(settle, 0.08);  // the profile needs ~0.12 s: the axis is not teleported
  EXPECT_LE(overshoot, 2.0);
  EXPECT_EQ(r.s().faults, 0u);
  EXPECT_EQ(r.s().mode, GimbalCommandData::ANGLE);
}

// Firmware host test sweep_30dps: +-60 deg at 30 deg/s tracked with <= 0.2
// deg RMS error, 30 deg/s +- 2 % between the reversals, reversals within 0.2
// deg of the commanded limits; plus the same at the simulator's level: the
// joint reading and the setpoints it reports.
TEST(SimFirmwareGimbal, SweepIsTrackedLikeTheFirmwareHostTest) {
  Runner r(benchParams());
  const double lo = -60 * kDeg, hi = 60 * kDeg, rate = 30 * kDeg;
  ASSERT_EQ(r.axis.command(angle(0.0, true), r.t), "");
  r.run(1.0);
  ASSERT_EQ(r.axis.command(sweep(lo, hi, rate), r.t), "");
  r.run(5.0);
  double se = 0, rate_sum = 0, reached_lo = 1e9, reached_hi = -1e9, max_meas_err = 0;
  long n = 0, nrate = 0, reversals = 0;
  double prev_sp_v = r.s().velocity_setpoint;
  r.run(16.0, [&] {
    const GimbalAxisState& s = r.s();
    const double e = s.angle - s.angle_setpoint;
    se += e * e;
    ++n;
    reached_lo = std::min(reached_lo, s.angle);
    reached_hi = std::max(reached_hi, s.angle);
    if (std::abs(s.angle) < 0.2 * (hi - lo) / 2) {
      rate_sum += std::abs(s.velocity);
      ++nrate;
    }
    if (prev_sp_v * s.velocity_setpoint < 0) ++reversals;
    prev_sp_v = s.velocity_setpoint;
    max_meas_err = std::max(max_meas_err, std::abs(s.measured_angle - s.angle));
  });
  std::printf("  sweep +-60 deg at 30 deg/s in the simulator: rms %.4f deg, mid rate %.3f deg/s, reversals at "
              "%.3f / %.3f deg\n",
              std::sqrt(se / n) / kDeg, rate_sum / nrate / kDeg, reached_lo / kDeg, reached_hi / kDeg);
  EXPECT_LE(std::sqrt(se / n), 0.2 * kDeg);
  EXPECT_NEAR(rate_sum / nrate, rate, 0.02 * rate);
  EXPECT_NEAR(reached_lo, lo, 0.2 * kDeg);
  EXPECT_NEAR(reached_hi, hi, 0.2 * kDeg);
  EXPECT_GE(reversals, 3);  // 16 s at an ~8.4 s period
  // The reported joint angle is the firmware's observer on the 8192-count encoder.
  EXPECT_LT(max_meas_err, 2 * r.axis.encoderResolution());
  EXPECT_EQ(r.s().mode, GimbalCommandData::SWEEP);
  EXPECT_EQ(r.s().faults, 0u);
}

// The firmware's timeout sequence: no command for `command_timeout` -> HOLD
// (timeout event, no fault yet); hold_before_disable more -> DISABLED with
// FAULT_COMMAND_TIMEOUT latched and the axis disarmed; commands without arm
// are refused and change nothing; arm recovers.
TEST(SimFirmwareGimbal, TimeoutHoldsThenDisablesLatchedUntilRearmed) {
  FirmwareGimbalParams p = robotParams();
  p.pre_aligned = true;
  p.command_timeout = 0.25;  // the firmware's defaults
  p.hold_before_disable = 1.0;
  Runner r(p);
  ASSERT_EQ(r.axis.command(sweep(-1, 1, 0.5, true), r.t), "");
  r.run(0.2);
  EXPECT_EQ(r.s().mode, GimbalCommandData::SWEEP);
  EXPECT_EQ(r.axis.takeEvents(), 0u);
  r.run(0.1);  // 0.3 s without a command
  EXPECT_EQ(r.s().mode, GimbalCommandData::HOLD);
  EXPECT_TRUE(r.s().armed);
  EXPECT_EQ(r.s().faults, 0u);
  EXPECT_EQ(r.axis.takeEvents(), kEvTimeoutHold);
  r.run(0.9);  // 1.2 s
  EXPECT_EQ(r.s().mode, GimbalCommandData::HOLD);
  r.run(0.1);  // 1.3 s
  EXPECT_EQ(r.s().mode, GimbalCommandData::DISABLED);
  EXPECT_FALSE(r.s().armed);
  EXPECT_EQ(r.s().faults, static_cast<uint32_t>(kFaultCommandTimeout));
  EXPECT_TRUE(r.axis.takeEvents() & kEvTimeoutTrip);
  EXPECT_EQ(r.s().motor_command, 0.0f);
  // Latched: refused without arm, nothing moves.
  const std::string err = r.axis.command(angle(0.3), r.t);
  EXPECT_NE(err.find("state: faulted: arm to clear"), std::string::npos) << err;
  EXPECT_NE(err.find("command_timeout"), std::string::npos) << err;
  r.run(0.3);
  EXPECT_EQ(r.s().mode, GimbalCommandData::DISABLED);
  EXPECT_FALSE(r.s().armed);
  // Re-arm: fault cleared, the axis goes to the target (no second alignment).
  ASSERT_EQ(r.axis.command(angle(0.3, true), r.t), "");
  EXPECT_EQ(r.s().faults, 0u);
  EXPECT_TRUE(r.s().armed);
  for (int i = 0; i < 10; ++i) {
    r.run(0.1);
    ASSERT_EQ(r.axis.command(angle(0.3), r.t), "");
  }
  EXPECT_NEAR(r.s().angle, 0.3, 2e-3);
  EXPECT_EQ(r.s().mode, GimbalCommandData::ANGLE);
}

TEST(SimFirmwareGimbal, CommandDuringTheHoldPhaseResumes) {
  FirmwareGimbalParams p = robotParams();
  p.pre_aligned = true;
  p.command_timeout = 0.25;
  Runner r(p);
  ASSERT_EQ(r.axis.command(angle(0.2, true), r.t), "");
  r.run(0.5);
  ASSERT_EQ(r.s().mode, GimbalCommandData::HOLD);
  ASSERT_EQ(r.axis.command(angle(-0.2), r.t), "");
  EXPECT_EQ(r.s().mode, GimbalCommandData::ANGLE);
  r.run(1.0);
  EXPECT_EQ(r.s().faults, 0u);
  EXPECT_NEAR(r.s().angle, -0.2, 2e-3);
}

// Without pre-alignment the first arm runs the firmware's electrical
// alignment (1.5 s; the rotor is pulled to electrical angles 0 and 90 deg,
// a few degrees of arm motion); the command waits and then runs.
TEST(SimFirmwareGimbal, FirstArmRunsTheElectricalAlignment) {
  FirmwareGimbalParams p = robotParams();
  EXPECT_TRUE(p.pre_aligned);  // the simulator's default
  p.pre_aligned = false;
  p.command_timeout = 0;
  Runner r(p);
  EXPECT_FALSE(r.s().armed);
  EXPECT_EQ(r.s().mode, GimbalCommandData::DISABLED);
  const std::string refused = r.axis.command(angle(0.3), r.t);
  EXPECT_NE(refused.find("state: not armed"), std::string::npos) << refused;
  ASSERT_EQ(r.axis.command(angle(0.3, true), r.t), "");
  double excursion = 0;
  r.run(1.4, [&] { excursion = std::max(excursion, std::abs(r.s().angle)); });
  EXPECT_EQ(r.s().mode, GimbalCommandData::HOLD);  // aligning; the ANGLE command is pending
  EXPECT_GT(excursion, 1 * kDeg);
  EXPECT_LT(excursion, 16 * kDeg);  // at most half an electrical turn (11 pole pairs)
  EXPECT_EQ(r.axis.takeEvents() & kEvAligned, 0u);
  r.run(1.6);
  EXPECT_TRUE(r.axis.takeEvents() & kEvAligned);
  EXPECT_EQ(r.s().mode, GimbalCommandData::ANGLE);
  EXPECT_NEAR(r.s().angle, 0.3, 2e-3);
  EXPECT_EQ(r.s().faults, 0u);
}

// Modes 1:1: VELOCITY stops on the soft limit, HOLD stops where braking
// ends, DISABLED disarms and the axis hangs back under gravity.
TEST(SimFirmwareGimbal, ModesMapOneToOne) {
  Runner r(benchParams());
  GimbalCommandData v;
  v.mode = GimbalCommandData::VELOCITY;
  v.velocity = 1.0;
  v.arm = true;
  ASSERT_EQ(r.axis.command(v, r.t), "");
  EXPECT_EQ(r.s().mode, GimbalCommandData::VELOCITY);
  double peak = -1;
  r.run(2.5, [&] { peak = std::max(peak, r.s().angle); });
  const double soft = r.axis.params().soft_limit;
  EXPECT_LT(peak, soft + 0.2 * kDeg);
  EXPECT_NEAR(r.s().angle, soft, 0.2 * kDeg);
  EXPECT_EQ(r.s().faults, 0u);

  v.velocity = -1.0;
  ASSERT_EQ(r.axis.command(v, r.t), "");
  r.run(1.0);  // moving down at 1 rad/s
  EXPECT_NEAR(r.s().velocity, -1.0, 0.02);
  GimbalCommandData hold;
  hold.mode = GimbalCommandData::HOLD;
  ASSERT_EQ(r.axis.command(hold, r.t), "");
  const double stop_from = r.s().angle;
  r.run(0.25);
  // Then it holds: over the next 0.25 s the axis stays within one encoder
  // count (the firmware hunts by a fraction of a count on the quantised
  // encoder, ~0.03 rad/s peaks at ~10 Hz) and does not creep.
  const double hold_from = r.s().angle;
  double lo = hold_from, hi = hold_from;
  r.run(0.25, [&] {
    lo = std::min(lo, r.s().angle);
    hi = std::max(hi, r.s().angle);
  });
  EXPECT_EQ(r.s().mode, GimbalCommandData::HOLD);
  EXPECT_LT(hi - lo, r.axis.encoderResolution());
  EXPECT_LT(std::abs(r.s().angle - hold_from) / 0.25, 0.005);
  EXPECT_NEAR(r.s().velocity, 0.0, 0.1);
  // Braking at the profile's 150 rad/s^2 from 1 rad/s takes ~3.3 mrad.
  EXPECT_LT(stop_from - r.s().angle, 0.02);
  EXPECT_GT(stop_from - r.s().angle, 0.0);

  GimbalCommandData off;
  off.mode = GimbalCommandData::DISABLED;
  off.arm = true;  // ignored for DISABLED, as in the firmware
  ASSERT_EQ(r.axis.command(off, r.t), "");
  EXPECT_EQ(r.s().mode, GimbalCommandData::DISABLED);
  EXPECT_FALSE(r.s().armed);
  const double released = r.s().angle;
  r.run(4.0);
  EXPECT_EQ(r.s().torque, 0.0);
  // Released at ~0.55 rad the payload swings back towards 0 (Coulomb
  // friction stops it within ~0.07 rad of the bottom).
  EXPECT_GT(released, 0.4);
  EXPECT_LT(std::abs(r.s().angle), 0.08);
}

// Bad commands get the reason of the stage that refuses them (driver,
// protocol, firmware) and change nothing.
TEST(SimFirmwareGimbal, BadCommandsAreRefusedWhereTheRealStackRefusesThem) {
  Runner r(benchParams());
  r.run(0.1);
  const uint64_t ticks = r.axis.ticks();
  GimbalCommandData c;
  c.mode = 9;
  EXPECT_NE(r.axis.command(c, r.t).find("driver: unknown mode 9"), std::string::npos);
  c = angle(std::nan(""), true);
  EXPECT_NE(r.axis.command(c, r.t).find("non-finite"), std::string::npos);
  c = sweep(0.5, 0.5, 0.3, true);
  EXPECT_NE(r.axis.command(c, r.t).find("sweep_min < sweep_max"), std::string::npos);
  c = sweep(-0.5, 0.5, 0, true);
  EXPECT_NE(r.axis.command(c, r.t).find("sweep_rate > 0"), std::string::npos);
  // Beyond what the protocol carries (|lo| <= 2 pi): never decoded by the MCU.
  c = sweep(-7.0, 0.5, 0.3, true);
  const std::string wire = r.axis.command(c, r.t);
  EXPECT_TRUE(wire.find("range") != std::string::npos || wire.find("not encodable") != std::string::npos) << wire;
  // Not armed: the firmware's state error.
  c = angle(0.2);
  EXPECT_NE(r.axis.command(c, r.t).find("state: not armed"), std::string::npos);
  EXPECT_EQ(r.s().mode, GimbalCommandData::DISABLED);
  EXPECT_FALSE(r.s().armed);
  EXPECT_EQ(r.axis.ticks(), ticks);
  r.run(0.2);
  EXPECT_NEAR(r.s().angle, 0.0, 1e-3);
  // ANGLE with a negative slew limit: the driver omits it (= the default).
  c = angle(0.2, true, -1.0);
  EXPECT_EQ(r.axis.command(c, r.t), "");
}

// Setpoints pass the 6-decimal wire format: what the firmware gets is what
// a real MCU would get.
TEST(SimFirmwareGimbal, SetpointsTakeTheWireFormat) {
  Runner r(benchParams());
  ASSERT_EQ(r.axis.command(angle(0.123456789, true), r.t), "");
  r.run(1.5);
  EXPECT_NEAR(r.s().angle_setpoint, 0.123457, 1e-7);
}

TEST(SimFirmwareGimbal, HardLimit) {
  // A reading beyond the hard limit: the firmware refuses to arm.
  FirmwareGimbalParams p = benchParams();
  p.pre_aligned = false;
  p.encoder_zero_offset = 1.7;
  Runner beyond(p);
  beyond.run(0.01);
  const std::string err = beyond.axis.command(angle(0.0, true), beyond.t);
  EXPECT_NE(err.find("state: beyond hard limit"), std::string::npos) << err;
  EXPECT_FALSE(beyond.s().armed);
  // Pushed past the limit (a load the 0.7 N m motor cannot hold): trips,
  // FAULT_HARD_LIMIT latched, bridge off; the end stop catches the arm.
  Runner r(benchParams());
  ASSERT_EQ(r.axis.command(angle(1.4, true), r.t), "");
  r.run(1.5);
  r.axis.setDisturbanceTorque(1.5);
  double peak = 0;
  r.run(1.0, [&] { peak = std::max(peak, r.s().angle); });
  EXPECT_TRUE(r.s().faults & kFaultHardLimit);
  EXPECT_EQ(r.s().mode, GimbalCommandData::DISABLED);
  EXPECT_FALSE(r.s().armed);
  EXPECT_GT(peak, r.axis.params().hard_limit);
  EXPECT_LT(peak, 1.75 + 0.1);  // the plant's end stop at ~100 deg
}

TEST(SimFirmwareGimbal, ZeroOffsets) {
  // The encoder reads truth + the true offset; the controller servoes the reading.
  FirmwareGimbalParams p = benchParams();
  p.encoder_zero_offset = 0.01;
  Runner r(p);
  ASSERT_EQ(r.axis.command(angle(0.5, true), r.t), "");
  r.run(1.5);
  const double q = r.axis.encoderResolution();
  EXPECT_NEAR(r.s().measured_angle, 0.5, q);
  EXPECT_NEAR(r.s().angle, 0.49, 1.5 * q);
  // A calibrated firmware (config/gimbal.yaml zero_offset) removes it.
  p.controller_zero_offset = 0.01;
  Runner c(p);
  ASSERT_EQ(c.axis.command(angle(0.5, true), c.t), "");
  c.run(1.5);
  EXPECT_NEAR(c.s().angle, 0.5, 1.5 * q);
}

// The MCU clock is the firmware's tick count: exactly 1e6 us per sim second,
// whatever the simulator's step; ticks fall at fixed times, so a step that
// is not a multiple of the 100 us tick gives the same motion.
TEST(SimFirmwareGimbal, FixedTickScheduleWhateverTheSimulatorStep) {
  auto run = [](double dt) {
    Runner r(benchParams(), dt);
    EXPECT_EQ(r.axis.command(sweep(-0.5, 0.5, 0.5, true), r.t), "");
    const uint64_t us0 = r.s().mcu_time_us;
    std::vector<std::pair<double, double>> trace;
    r.run(3.0, [&] { trace.emplace_back(r.t, r.s().angle); });
    EXPECT_NEAR(static_cast<double>(r.s().mcu_time_us - us0), 3.0e6, 100.0 + 1e6 * dt);
    return trace;
  };
  const auto a = run(0.0005), b = run(0.0003);
  // Compare at common times (multiples of 1.5 ms).
  double max_diff = 0;
  size_t j = 0;
  for (const auto& pa : a) {
    while (j < b.size() && b[j].first < pa.first - 1e-9) ++j;
    if (j < b.size() && std::abs(b[j].first - pa.first) < 1e-9) max_diff = std::max(max_diff, std::abs(b[j].second - pa.second));
  }
  EXPECT_LT(max_diff, 1e-4);
  EXPECT_GT(a.size(), 5000u);
}

TEST(SimFirmwareGimbal, Deterministic) {
  auto run = [] {
    FirmwareGimbalParams p = robotParams();
    p.command_timeout = 0;
    Runner r(p);
    r.axis.setBaseYawRate(0.3);
    EXPECT_EQ(r.axis.command(sweep(-1.0, 1.0, 0.5, true), r.t), "");
    r.run(4.0);
    return r.s();
  };
  const GimbalAxisState a = run(), b = run();
  EXPECT_EQ(a.angle, b.angle);
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_EQ(a.measured_angle, b.measured_angle);
  EXPECT_EQ(a.mcu_time_us, b.mcu_time_us);
}

TEST(SimFirmwareGimbal, ParametersByNameAndRefusedOnes) {
  FirmwareGimbalParams p = robotParams();
  setFirmwareGimbalParam(p, "command_timeout", 0.5);
  setFirmwareGimbalParam(p, "pre_aligned", 1);
  setFirmwareGimbalParam(p, "inner_hz", 2000);
  EXPECT_EQ(p.command_timeout, 0.5);
  EXPECT_TRUE(p.pre_aligned);
  EXPECT_EQ(p.inner_hz, 2000);
  try {
    setFirmwareGimbalParam(p, "position_kp", 1);
    FAIL() << "unknown name accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'position_kp' is unknown for the firmware axis"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("pos_kp"), std::string::npos);  // the known names are listed
  }
  EXPECT_THROW(setFirmwareGimbalParam(p, "inner_hz", 2.5), std::runtime_error);
  // The firmware's own parameter checks.
  FirmwareGimbalParams bad = robotParams();
  bad.inner_hz = 3000;  // must divide 1e6
  EXPECT_THROW(FirmwareGimbalAxis{bad}, std::runtime_error);
  bad = robotParams();
  bad.hard_limit = 1.0;  // below the soft limit
  try {
    FirmwareGimbalAxis axis(bad);
    FAIL() << "bad limits accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("soft_limit < hard_limit"), std::string::npos) << e.what();
  }
  bad = robotParams();
  bad.command_timeout = 0.001;
  EXPECT_THROW(FirmwareGimbalAxis{bad}, std::runtime_error);
  // config/gimbal.yaml: the driver's settings.
  FirmwareGimbalParams g = robotParams();
  applyGimbalDriverConfig(g, "baud: 921600\nmax_acceleration: 120.0\nzero_offset: 0.002\npos_kp: 70\n", "g.yaml");
  EXPECT_EQ(g.max_acceleration, 120.0);
  EXPECT_EQ(g.controller_zero_offset, 0.002);
  EXPECT_EQ(g.pos_kp, 70.0);
  EXPECT_TRUE(std::isnan(g.vel_kp));  // not in the file: the firmware's default
  try {
    applyGimbalDriverConfig(g, "pos_kp: 80\nvel_kp: fast\n", "g.yaml");
    FAIL() << "non-numeric gain accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("g.yaml:2: vel_kp is not a number"), std::string::npos) << e.what();
  }
}

// SimConfig::gimbal_initial is the axis' state at t0: armed for it even
// without `arm` (callers written for the simple model set none); later
// commands then need no arm either, as on an armed MCU.
TEST(SimFirmwareGimbal, InitialCommandIsAppliedArmed) {
  SimConfig c = test::baseConfig(test::hallWorld());
  c.gimbal_initial_command = true;
  c.gimbal_initial = angle(0.3);
  ASSERT_FALSE(c.gimbal_initial.arm);
  Simulator sim(c);
  EXPECT_TRUE(sim.gimbal().state().armed);
  EXPECT_EQ(sim.gimbal().state().mode, GimbalCommandData::ANGLE);
  sim.runUntil(sim.time() + 1.0);
  EXPECT_NEAR(sim.gimbal().state().angle, 0.3, 2e-3);
  ASSERT_EQ(sim.commandGimbal(angle(-0.2)), "");
  sim.runUntil(sim.time() + 1.0);
  EXPECT_NEAR(sim.gimbal().state().angle, -0.2, 2e-3);
  EXPECT_EQ(sim.gimbal().state().faults, 0u);
}

// The simulator uses the firmware axis by default, with the driver's
// settings from config/gimbal.yaml; "simple" selects the old model.
TEST(SimFirmwareGimbal, SimulatorRunsTheFirmwareAxisByDefault) {
  SimConfig c = test::baseConfig(test::hallWorld());
  EXPECT_EQ(c.gimbal_model, "firmware");
  {
    Simulator sim(c);
    ASSERT_NE(dynamic_cast<const FirmwareGimbalAxis*>(&sim.gimbal()), nullptr);
    std::vector<GimbalSample> samples;
    SimOutputs o;
    o.gimbal_status = [&](const GimbalSample& s) { samples.push_back(s); };
    sim.setOutputs(o);
    EXPECT_NE(sim.commandGimbal(angle(0.4)).find("not armed"), std::string::npos);
    ASSERT_EQ(sim.commandGimbal(angle(0.4, true)), "");
    sim.runUntil(sim.time() + 1.5);
    ASSERT_GT(samples.size(), 50u);
    EXPECT_NEAR(samples.back().state.angle, 0.4, 2e-3);
    EXPECT_NEAR(sim.gimbal().state().angle, 0.4, 2e-3);
    // MCU time runs with sim time (status every 20 ms).
    const GimbalSample& a = samples[samples.size() - 2];
    const GimbalSample& b = samples.back();
    EXPECT_NEAR(static_cast<double>(b.state.mcu_time_us - a.state.mcu_time_us), (b.true_time - a.true_time) * 1e6,
                1.0);
  }
  c.gimbal_model = "simple";
  c.gimbal_overrides = {{"command_timeout", 0.0}};
  {
    Simulator sim(c);
    EXPECT_NE(dynamic_cast<const GimbalAxisModel*>(&sim.gimbal()), nullptr);
    EXPECT_EQ(sim.commandGimbal(angle(0.4)), "");  // the simple model starts armed
  }
  c.gimbal_model = "firmware";
  c.gimbal_overrides = {{"position_kp", 1.0}};
  try {
    Simulator sim(c);
    FAIL() << "a simple-model name accepted for the firmware axis";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown for the firmware axis"), std::string::npos) << e.what();
  }
  c.gimbal_overrides.clear();
  c.gimbal_model = "odrive";
  try {
    Simulator sim(c);
    FAIL() << "unknown gimbal model accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("gimbal_model 'odrive' is not one of firmware, simple"), std::string::npos);
  }
}
