// The simulated gimbal axis: plant from the URDF, modes, limits, timeout,
// latched faults, bad commands.
#include "robobim/common/robot_model.h"
#include "robobim/sim/gimbal_axis.h"

#include <gtest/gtest.h>

#include "sim_test_util.h"

#include <cmath>

using namespace robobim;
using namespace robobim::sim;

namespace {
const std::string kRoot = ROBOBIM_SOURCE_DIR;

GimbalAxisParams robotParams() {
  return gimbalAxisParamsFromRobot(RobotModel::loadDefault(kRoot));
}

GimbalCommandData sweep(double lo, double hi, double rate) { return test::sweepCommand(lo, hi, rate); }
GimbalCommandData angle(double a, double rate = 0) { return test::angleCommand(a, rate); }

struct Runner {
  GimbalAxisModel axis;
  double t = 0, dt = 0.0005;
  explicit Runner(const GimbalAxisParams& p) : axis(p) {}
  void run(double seconds, const std::function<void()>& each = nullptr) {
    const double end = t + seconds;
    while (t < end - 1e-12) {
      axis.step(t, dt);
      t += dt;
      if (each) each();
    }
  }
};
}  // namespace

TEST(SimGimbal, PlantFromUrdf) {
  const GimbalAxisParams p = robotParams();
  // L-arm 0.25 kg + VLP-32C 0.925 kg below the axis.
  EXPECT_NEAR(p.mass, 1.175, 1e-9);
  EXPECT_LT(p.com.z(), 0);
  EXPECT_GT(p.inertia, 1e-3);
  EXPECT_LT(p.inertia, 1e-2);
  EXPECT_DOUBLE_EQ(p.torque_limit, 3.0);
  EXPECT_DOUBLE_EQ(p.viscous_damping, 0.01);
  EXPECT_DOUBLE_EQ(p.coulomb_friction, 0.02);
  EXPECT_NEAR(p.soft_limit, 1.5708, 1e-9);
  EXPECT_NEAR(p.hard_limit, 1.6581, 1e-9);
}

TEST(SimGimbal, AngleModeReachesTheTargetAtTheSlewRate) {
  GimbalAxisParams p = robotParams();
  p.command_timeout = 0;
  Runner r(p);
  ASSERT_EQ(r.axis.command(angle(0.8, 0.5), r.t), "");
  double max_rate = 0;
  r.run(2.4, [&] { max_rate = std::max(max_rate, std::abs(r.axis.state().velocity)); });
  EXPECT_NEAR(r.axis.state().angle, 0.8, 2e-3);
  EXPECT_LT(max_rate, 0.5 * 1.05);
  EXPECT_GT(max_rate, 0.5 * 0.9);
  // Holding against gravity with the LiDAR tilted: no drift.
  r.run(1.0);
  EXPECT_NEAR(r.axis.state().angle, 0.8, 1e-3);
  EXPECT_NEAR(r.axis.state().velocity, 0, 0.01);
}

TEST(SimGimbal, SweepReversesSmoothlyAtItsLimits) {
  GimbalAxisParams p = robotParams();
  p.command_timeout = 0;
  Runner r(p);
  ASSERT_EQ(r.axis.command(sweep(-1.0472, 1.0472, 0.5236), r.t), "");
  double lo = 1e9, hi = -1e9, max_dv = 0, prev_v = 0;
  int reversals = 0;
  double prev_sp_v = 0;
  r.run(12.0, [&] {
    const auto& s = r.axis.state();
    if (r.t > 3) {
      lo = std::min(lo, s.angle);
      hi = std::max(hi, s.angle);
    }
    max_dv = std::max(max_dv, std::abs(s.velocity - prev_v));
    prev_v = s.velocity;
    if (prev_sp_v * s.velocity_setpoint < 0) ++reversals;
    prev_sp_v = s.velocity_setpoint;
  });
  EXPECT_NEAR(hi, 1.0472, 5e-3);
  EXPECT_NEAR(lo, -1.0472, 5e-3);
  EXPECT_GE(reversals, 4);
  // Smooth: the true rate never jumps (bounded by the profile's acceleration
  // plus the loop's tracking), far below an instantaneous 2 x 0.52 rad/s flip.
  EXPECT_LT(max_dv, 0.05);
}

TEST(SimGimbal, SweepRateBetweenReversalsIsTheCommandedRate) {
  GimbalAxisParams p = robotParams();
  p.command_timeout = 0;
  Runner r(p);
  ASSERT_EQ(r.axis.command(sweep(-1.0, 1.0, 0.5236), r.t), "");
  r.run(0.6);
  // Between the reversals, 30 deg/s.
  double sum = 0;
  int n = 0;
  r.run(1.0, [&] {
    if (std::abs(r.axis.state().angle) < 0.6) {
      sum += std::abs(r.axis.state().velocity);
      ++n;
    }
  });
  ASSERT_GT(n, 100);
  EXPECT_NEAR(sum / n, 0.5236, 0.005);
}

TEST(SimGimbal, VelocityModeStopsAtTheSoftLimit) {
  GimbalAxisParams p = robotParams();
  p.command_timeout = 0;
  Runner r(p);
  GimbalCommandData c;
  c.mode = GimbalCommandData::VELOCITY;
  c.velocity = 1.0;
  ASSERT_EQ(r.axis.command(c, r.t), "");
  double peak = -1;
  r.run(3.0, [&] { peak = std::max(peak, r.axis.state().angle); });
  EXPECT_LT(peak, p.soft_limit + 0.01);
  EXPECT_NEAR(r.axis.state().angle, p.soft_limit, 0.01);
  EXPECT_EQ(r.axis.state().faults, 0u);
}

TEST(SimGimbal, CommandTimeoutHoldsThenDisablesLatchedUntilRearmed) {
  GimbalAxisParams p = robotParams();
  p.command_timeout = 0.5;
  p.hold_before_disable = 1.0;
  Runner r(p);
  ASSERT_EQ(r.axis.command(sweep(-1, 1, 0.5), r.t), "");
  r.run(0.4);
  EXPECT_EQ(r.axis.state().mode, GimbalCommandData::SWEEP);
  r.run(0.3);  // 0.7 s without command
  EXPECT_EQ(r.axis.state().mode, GimbalCommandData::HOLD);
  EXPECT_TRUE(r.axis.state().faults & kFaultCommandTimeout);
  EXPECT_TRUE(r.axis.state().armed);
  r.run(1.0);  // 1.7 s
  EXPECT_EQ(r.axis.state().mode, GimbalCommandData::DISABLED);
  EXPECT_FALSE(r.axis.state().armed);
  // Latched: a command without arm is refused and changes nothing.
  const std::string err = r.axis.command(angle(0.3), r.t);
  EXPECT_NE(err.find("latched"), std::string::npos) << err;
  r.run(0.2);
  EXPECT_EQ(r.axis.state().mode, GimbalCommandData::DISABLED);
  // Re-arm recovers.
  GimbalCommandData a = angle(0.3);
  a.arm = true;
  EXPECT_EQ(r.axis.command(a, r.t), "");
  EXPECT_EQ(r.axis.state().faults, 0u);
  for (int i = 0; i < 10; ++i) {
    r.run(0.2);
    ASSERT_EQ(r.axis.command(angle(0.3), r.t), "");
  }
  EXPECT_NEAR(r.axis.state().angle, 0.3, 2e-3);
}

TEST(SimGimbal, CommandDuringTheHoldPhaseResumes) {
  GimbalAxisParams p = robotParams();
  p.command_timeout = 0.5;
  Runner r(p);
  ASSERT_EQ(r.axis.command(angle(0.2), r.t), "");
  r.run(0.8);
  ASSERT_EQ(r.axis.state().mode, GimbalCommandData::HOLD);
  ASSERT_EQ(r.axis.command(angle(-0.2), r.t), "");
  EXPECT_EQ(r.axis.state().faults, 0u);
  EXPECT_EQ(r.axis.state().mode, GimbalCommandData::ANGLE);
}

TEST(SimGimbal, DisabledAxisHangsUnderGravityAndHardLimitTrips) {
  GimbalAxisParams p = robotParams();
  p.command_timeout = 0;
  // Released at 0.6 rad: the LiDAR (centre of mass below the axis) swings
  // back towards 0 and settles there.
  GimbalAxisModel axis(p, 0.6);
  double t = 0;
  for (int i = 0; i < 20000; ++i, t += 0.0005) axis.step(t, 0.0005);
  EXPECT_NEAR(axis.state().angle, 0.0, 0.05);
  // A reading beyond the hard limit (here via a large zero offset) trips a latched fault.
  p.zero_offset = 1.7;
  GimbalAxisModel tripped(p, 0.0);
  ASSERT_EQ(tripped.command(angle(0.0), 0.0), "");
  tripped.step(0.0, 0.002);
  EXPECT_TRUE(tripped.state().faults & kFaultHardLimit);
  EXPECT_EQ(tripped.state().mode, GimbalCommandData::DISABLED);
  EXPECT_FALSE(tripped.state().armed);
}

TEST(SimGimbal, ZeroOffsetShiftsTheReadingNotTheTruth) {
  GimbalAxisParams p = robotParams();
  p.command_timeout = 0;
  p.zero_offset = 0.01;
  Runner r(p);
  ASSERT_EQ(r.axis.command(angle(0.5), r.t), "");
  r.run(2.5);
  // The controller servoes the reading to 0.5; the truth is reading - offset.
  EXPECT_NEAR(r.axis.state().measured_angle, 0.5, 1e-3);
  EXPECT_NEAR(r.axis.state().angle, 0.49, 1.5e-3);
}

TEST(SimGimbal, BadCommandsAreRejectedWithAReason) {
  Runner r(robotParams());
  GimbalCommandData c;
  c.mode = 9;
  EXPECT_NE(r.axis.command(c, 0).find("unknown mode 9"), std::string::npos);
  c = angle(std::nan(""));
  EXPECT_NE(r.axis.command(c, 0).find("angle is not finite"), std::string::npos);
  c = sweep(0.5, 0.5, 0.3);
  EXPECT_NE(r.axis.command(c, 0).find("sweep_min < sweep_max"), std::string::npos);
  c = sweep(-0.5, 0.5, 0);
  EXPECT_NE(r.axis.command(c, 0).find("sweep_rate > 0"), std::string::npos);
  c = sweep(1.6, 1.7, 0.3);
  EXPECT_NE(r.axis.command(c, 0).find("outside the soft limits"), std::string::npos);
  c = angle(0.2, -1);
  EXPECT_NE(r.axis.command(c, 0).find("velocity >= 0"), std::string::npos);
  // Nothing of the above changed the axis.
  EXPECT_EQ(r.axis.state().mode, GimbalCommandData::DISABLED);
}
