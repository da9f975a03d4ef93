// Steering curves: Reeds-Shepp and Dubins reach the goal exactly and never
// turn tighter than the turning radius.
#include <gtest/gtest.h>

#include <random>

#include "robobim/planning/steering.h"

using namespace robobim;
using namespace robobim::planning;

namespace {

// Largest |heading change| per metre driven between samples 1 mm apart,
// checking on the way that base_link moves along its heading (a car, not a
// crab): the displacement is parallel to the mean heading.
double maxSampledCurvature(const SteeringPath& c) {
  const double ds = 0.001;
  double k = 0;
  Pose2 prev = c.at(0);
  for (double s = ds; s <= c.length(); s += ds) {
    const Pose2 p = c.at(s);
    const double mid = prev.yaw + 0.5 * wrapAngle(p.yaw - prev.yaw);
    const double lateral = -(p.x - prev.x) * std::sin(mid) + (p.y - prev.y) * std::cos(mid);
    EXPECT_LT(std::abs(lateral), 1e-6) << "sideways motion at s=" << s;
    EXPECT_LE(std::hypot(p.x - prev.x, p.y - prev.y), ds + 1e-9);
    k = std::max(k, std::abs(wrapAngle(p.yaw - prev.yaw)) / ds);
    prev = p;
  }
  return k;
}

void expectPose(const Pose2& a, const Pose2& b, double tol = 1e-6) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(wrapAngle(a.yaw - b.yaw), 0.0, tol);
}

}  // namespace

TEST(SteeringTest, CurvesReachTheGoalWithinTheTurningRadius) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-4, 4), ua(-M_PI, M_PI);
  for (bool reverse : {true, false}) {
    const double R = 1.14;
    SteeringFunction steer(R, reverse);
    for (int k = 0; k < 200; ++k) {
      const Pose2 a(u(rng), u(rng), ua(rng)), b(u(rng), u(rng), ua(rng));
      const SteeringPath c = steer.connect(a, b);
      expectPose(c.at(0), a);
      expectPose(c.end(), b);
      EXPECT_LE(maxSampledCurvature(c), 1.0 / R + 1e-3);
      for (const auto& seg : c.segments) {
        if (!reverse) {
          EXPECT_GT(seg.length, 0.0) << "Dubins curve drives backwards";
        }
      }
      for (double s = 0; s < c.length(); s += 0.1)
        EXPECT_LE(std::abs(c.curvatureAt(s)), 1.0 / R + 1e-12);
      // Never shorter than the straight line or the arc needed to turn.
      EXPECT_GE(c.length() + 1e-9, std::hypot(b.x - a.x, b.y - a.y));
      EXPECT_GE(c.length() + 1e-9, R * std::abs(wrapAngle(b.yaw - a.yaw)));
    }
  }
}

TEST(SteeringTest, ReedsSheppIsNeverLongerThanDubins) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-3, 3), ua(-M_PI, M_PI);
  SteeringFunction rs(1.0, true), du(1.0, false);
  int shorter = 0;
  for (int k = 0; k < 300; ++k) {
    const Pose2 a(u(rng), u(rng), ua(rng)), b(u(rng), u(rng), ua(rng));
    const double lr = rs.distance(a, b), ld = du.distance(a, b);
    EXPECT_LE(lr, ld + 1e-9);
    shorter += lr < ld - 1e-6;
  }
  EXPECT_GT(shorter, 100) << "reversing should pay off often";
}

TEST(SteeringTest, TightTurnUsesTheMinimumRadius) {
  // A U-turn to the left of 2R lateral offset: a half circle of radius R.
  const double R = 1.3;
  SteeringFunction du(R, false);
  const SteeringPath c = du.connect(Pose2(0, 0, 0), Pose2(0, 2 * R, M_PI));
  EXPECT_NEAR(c.length(), M_PI * R, 1e-6);
  EXPECT_NEAR(maxSampledCurvature(c), 1.0 / R, 1e-3);
  EXPECT_EQ(c.cusps(), 0);
}

TEST(SteeringTest, BackwardReversedAndTruncatedCurves) {
  SteeringFunction steer(1.14, true);
  const Pose2 a(0, 0, 0.3), b(-2.0, 0.7, 0.1);
  const SteeringPath back = steer.connectBackward(a, b);
  expectPose(back.at(0), a);
  expectPose(back.end(), b);
  for (const auto& s : back.segments) EXPECT_LT(s.length, 0.0);
  EXPECT_EQ(back.directionAt(0.1), -1);

  const SteeringPath c = steer.connect(Pose2(1, 2, 0.5), Pose2(-1, 3, -2.0));
  const SteeringPath r = c.reversed();
  expectPose(r.at(0), c.end());
  expectPose(r.end(), c.at(0));
  EXPECT_NEAR(r.length(), c.length(), 1e-12);
  EXPECT_EQ(r.cusps(), c.cusps());
  const SteeringPath t = c.truncated(0.4 * c.length());
  expectPose(t.end(), c.at(0.4 * c.length()));
  EXPECT_NEAR(t.length(), 0.4 * c.length(), 1e-12);
}

TEST(SteeringTest, SamplingKeepsSpacingCurvatureAndDirection) {
  SteeringFunction steer(1.14, true);
  const SteeringPath c = steer.connect(Pose2(0, 0, 0), Pose2(0.3, 1.2, M_PI));
  ASSERT_GE(c.cusps(), 1) << "this maneuver needs a cusp";
  Path path;
  c.sample(0.05, path);
  ASSERT_GE(path.size(), 2u);
  expectPose(path.front().pose, c.at(0));
  expectPose(path.back().pose, c.end());
  EXPECT_EQ(countCusps(path), c.cusps());
  for (size_t k = 1; k < path.size(); ++k) {
    EXPECT_LE(path[k].s - path[k - 1].s, 0.05 + 1e-9);
    EXPECT_LE(std::hypot(path[k].pose.x - path[k - 1].pose.x, path[k].pose.y - path[k - 1].pose.y),
              0.05 + 1e-9);
  }
  EXPECT_NEAR(path.back().s, c.length(), 1e-9);
}

TEST(SteeringTest, RejectsBadRadius) {
  EXPECT_THROW(SteeringFunction(0.0, true), std::invalid_argument);
  EXPECT_THROW(SteeringFunction(-1.0, false), std::invalid_argument);
}
