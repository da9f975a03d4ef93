// Kinematics against the thesis' Eq. 4.1 and 4.2, the command limits of
// config/robot.yaml, and the wheel odometry with calibrated intrinsics.
#include "robobim/chassis/kinematics.h"

#include <cmath>

#include "chassis_test_util.h"

using namespace robobim;
using namespace robobim::chassis;

namespace {
ChassisParams params() {
  ChassisParams p;
  p.wheelbase = 0.6;
  p.track = 0.52;
  p.wheel_diameter = 0.33;
  p.max_steering_angle = 30 * M_PI / 180;
  p.max_steering_rate = 1.0;
  p.max_speed = 1.5;
  p.max_reverse_speed = 0.5;
  p.max_acceleration = 1.0;
  p.max_deceleration = 1.5;
  p.cmd_vel_timeout = 0.5;
  p.encoder_ticks_per_rev = 4096;
  return p;
}
}  // namespace

TEST(ChassisKinematics, UsesRobotYaml) {
  const ChassisParams p = test::robotChassis();
  const Kinematics k(p);
  EXPECT_EQ(k.wheelbase(), p.wheelbase);
  EXPECT_EQ(k.track(), p.track);
  const CommandLimits l = CommandLimits::fromParams(p);
  EXPECT_EQ(l.max_speed, p.max_speed);
  EXPECT_EQ(l.max_steering_angle, p.max_steering_angle);
  EXPECT_EQ(l.check(), "");
}

// Eq. 4.1: V_R = v + omega D / 2, V_L = v - omega D / 2, Theta = atan(L omega / v).
TEST(ChassisKinematics, Eq41) {
  const Kinematics k(params());
  const WheelSpeeds s = k.wheelSpeeds({1.0, 0.5});
  EXPECT_NEAR(s.right, 1.0 + 0.5 * 0.52 / 2, 1e-12);
  EXPECT_NEAR(s.left, 1.0 - 0.5 * 0.52 / 2, 1e-12);
  const BodyTwist t = k.twist({0.87, 1.13});
  EXPECT_NEAR(t.v, 1.0, 1e-12);
  EXPECT_NEAR(t.omega, (1.13 - 0.87) / 0.52, 1e-12);
  EXPECT_NEAR(k.steeringAngle({1.0, 0.5}), std::atan(0.6 * 0.5 / 1.0), 1e-12);
  // reversing with a left turn needs the wheels steered right
  EXPECT_NEAR(k.steeringAngle({-1.0, 0.5}), -std::atan(0.3), 1e-12);
  EXPECT_EQ(k.steeringAngle({0, 0}), 0);
  EXPECT_NEAR(k.steeringAngle({0, 0.1}), M_PI / 2, 1e-12);
  EXPECT_NEAR(k.yawRate(1.0, k.steeringAngle({1.0, 0.5})), 0.5, 1e-12);
  // calibrated: the chassis counts a 1 % larger left wheel 1 % slow
  const Kinematics kc(params(), {1.01, 0.99, 1.02});
  EXPECT_NEAR(kc.track(), 0.52 * 1.02, 1e-12);
  const WheelSpeeds sc = kc.wheelSpeeds({1.0, 0.0});
  EXPECT_NEAR(sc.left, 1.0 / 1.01, 1e-12);
  EXPECT_NEAR(sc.right, 1.0 / 0.99, 1e-12);
  const BodyTwist tc = kc.twist(sc);
  EXPECT_NEAR(tc.v, 1.0, 1e-12);
  EXPECT_NEAR(tc.omega, 0.0, 1e-12);
}

// Eq. 4.2: x' = v cos(phi), y' = v sin(phi), phi' = v tan(Theta) / L.
TEST(ChassisKinematics, Eq42) {
  const Kinematics k(params());
  Pose2 p = k.integrate(Pose2(1, 2, M_PI / 2), 0.5, 0.0, 2.0);
  EXPECT_NEAR(p.x, 1, 1e-12);
  EXPECT_NEAR(p.y, 3, 1e-12);
  // constant steering: a circle of radius L / tan(Theta), closed after 2 pi R
  const double th = 0.3, R = 0.6 / std::tan(th);
  p = Pose2();
  for (int i = 0; i < 1000; ++i) p = k.integrate(p, 1.0, th, 2 * M_PI * R / 1000);
  EXPECT_NEAR(p.x, 0, 1e-9);
  EXPECT_NEAR(p.y, 0, 1e-9);
  EXPECT_NEAR(wrapAngle(p.yaw), 0, 1e-9);
  // a quarter circle in one exact step: (R, R, pi/2)
  p = k.integrate(Pose2(), 1.0, th, M_PI / 2 * R);
  EXPECT_NEAR(p.x, R, 1e-9);
  EXPECT_NEAR(p.y, R, 1e-9);
  EXPECT_NEAR(p.yaw, M_PI / 2, 1e-9);
}

TEST(CommandLimiter, SpeedAndAcceleration) {
  const CommandLimits L = CommandLimits::fromParams(params());
  CommandLimiter lim(0.6, L);
  LimitFlags f;
  BodyTwist out = lim.step({1.0, 0.0}, 0.02, &f);
  EXPECT_NEAR(out.v, 0.02, 1e-12);  // 1 m/s^2
  EXPECT_TRUE(f.acceleration);
  for (int i = 0; i < 200; ++i) out = lim.step({3.0, 0.0}, 0.02, &f);
  EXPECT_NEAR(out.v, 1.5, 1e-12);
  EXPECT_TRUE(f.speed);
  EXPECT_FALSE(f.acceleration);
  out = lim.step({0.0, 0.0}, 0.02, &f);
  EXPECT_NEAR(out.v, 1.5 - 0.03, 1e-12);  // decelerating at 1.5 m/s^2
  // reverse is limited to 0.5 m/s and passes through zero
  bool stood = false;
  for (int i = 0; i < 100; ++i) {
    const double before = lim.output().v;
    out = lim.step({-2.0, 0.0}, 0.02, &f);
    if (before > 0) EXPECT_GE(out.v, 0) << "crossed zero in one step";
    stood = stood || out.v == 0;
  }
  EXPECT_TRUE(stood);
  EXPECT_NEAR(out.v, -0.5, 1e-12);
  lim.stop();
  EXPECT_EQ(lim.output().v, 0);
}

TEST(CommandLimiter, SteeringAngleAndRate) {
  CommandLimits L = CommandLimits::fromParams(params());
  L.max_steering_rate = 100;  // rate out of the way first
  CommandLimiter lim(0.6, L);
  LimitFlags f;
  for (int i = 0; i < 200; ++i) lim.step({1.0, 0.2}, 0.02, &f);
  // within the limit: omega as asked (Eq. 4.1 steering atan(0.12))
  EXPECT_NEAR(lim.output().omega, 0.2, 1e-9);
  EXPECT_FALSE(f.steering);
  // omega 1.5 at 1 m/s needs atan(0.9) = 42 deg > 30 deg: omega = v tan(30 deg) / L
  lim.step({1.0, 1.5}, 0.02, &f);
  EXPECT_TRUE(f.steering);
  EXPECT_NEAR(lim.steering(), 30 * M_PI / 180, 1e-12);
  EXPECT_NEAR(lim.output().omega, std::tan(30 * M_PI / 180) / 0.6, 1e-9);
  // no turning on the spot: at v = 0, omega = 0
  CommandLimiter still(0.6, L);
  const BodyTwist o = still.step({0.0, 0.5}, 0.02, &f);
  EXPECT_EQ(o.v, 0);
  EXPECT_EQ(o.omega, 0);
  EXPECT_TRUE(f.steering);
  // the steering rate: 1 rad/s -> 0.02 rad per 20 ms step
  CommandLimiter slow(0.6, CommandLimits::fromParams(params()));
  for (int i = 0; i < 100; ++i) slow.step({1.0, 0.0}, 0.02, &f);
  slow.step({1.0, 1.5}, 0.02, &f);
  EXPECT_TRUE(f.steering_rate);
  EXPECT_NEAR(slow.steering(), 0.02, 1e-12);
}

TEST(CommandLimits, ClampedToTheRobot) {
  const CommandLimits robot = CommandLimits::fromParams(params());
  CommandLimits asked = robot;
  asked.max_speed = 3.0;
  asked.max_acceleration = 0.5;
  const CommandLimits c = asked.clampedTo(robot);
  EXPECT_EQ(c.max_speed, 1.5);
  EXPECT_EQ(c.max_acceleration, 0.5);
  asked.max_steering_angle = 0;
  EXPECT_NE(asked.clampedTo(robot).check(), "");
}

TEST(WheelOdometry, StraightArcAndCovariance) {
  const Kinematics k(params());
  WheelOdometry o(k, 1e-4);
  std::string why;
  ASSERT_TRUE(o.update(5.0, 5.0, &why));  // baseline: no motion
  EXPECT_EQ(o.pose().x, 0);
  for (int i = 1; i <= 100; ++i) ASSERT_TRUE(o.update(5.0 + 0.01 * i, 5.0 + 0.01 * i, &why));
  EXPECT_NEAR(o.pose().x, 1.0, 1e-12);
  EXPECT_NEAR(o.pose().y, 0.0, 1e-12);
  EXPECT_NEAR(o.distance(), 1.0, 1e-12);
  // straight: yaw variance = k (|dl| + |dr|) / D^2 summed
  EXPECT_NEAR(o.covariance()(2, 2), 1e-4 * 2.0 / (0.52 * 0.52), 1e-12);
  EXPECT_NEAR(o.covariance()(0, 0), 1e-4 * 0.5, 1e-9);  // (k|dl| + k|dr|) / 4
  EXPECT_GT(o.covariance()(1, 1), 0);
  // a turn on the spot (wheels opposite): yaw = (dr - dl) / D
  WheelOdometry spin(k, 0);
  spin.update(0, 0, &why);
  spin.update(-0.26 * M_PI / 2, 0.26 * M_PI / 2, &why);
  EXPECT_NEAR(spin.pose().yaw, M_PI / 2, 1e-12);
  EXPECT_NEAR(spin.pose().x, 0, 1e-12);
  // an arc: the exact chord (Eq. 4.2 at constant steering)
  WheelOdometry arc(k, 0);
  arc.update(0, 0, &why);
  const double R = 2.0, phi = M_PI / 2;
  arc.update((R - 0.26) * phi, (R + 0.26) * phi, &why, 10.0);
  EXPECT_NEAR(arc.pose().x, R, 1e-12);
  EXPECT_NEAR(arc.pose().y, R, 1e-12);
  EXPECT_NEAR(arc.pose().yaw, phi, 1e-12);
}

TEST(WheelOdometry, CalibratedIntrinsicsAndJumps) {
  // a 2 % larger right wheel: the chassis reports it 2 % short; calibrated
  // odometry drives straight again
  const Kinematics nominal(params()), calibrated(params(), {1.0, 1.02, 1.0});
  WheelOdometry on(nominal, 0), oc(calibrated, 0);
  std::string why;
  on.update(0, 0, &why);
  oc.update(0, 0, &why);
  for (int i = 1; i <= 100; ++i) {
    on.update(0.1 * i, 0.1 * i / 1.02, &why);
    oc.update(0.1 * i, 0.1 * i / 1.02, &why);
  }
  EXPECT_NEAR(oc.pose().yaw, 0, 1e-12);
  EXPECT_NEAR(oc.pose().x, 10, 1e-9);
  EXPECT_LT(on.pose().yaw, -0.3);  // uncalibrated: curves right
  // a counter jump is refused and the next reading is the new baseline
  EXPECT_FALSE(oc.update(1000, 1000, &why, 0.5));
  EXPECT_NE(why.find("jumped"), std::string::npos);
  const double x = oc.pose().x;
  EXPECT_TRUE(oc.update(1000.1, 1000.1 / 1.02 + (1000 - 1000 / 1.02), &why));
  EXPECT_NEAR(oc.pose().x - x, 0.1, 1e-6);
  EXPECT_FALSE(oc.update(NAN, 0, &why));
}
