// Time parametrisation: speed, acceleration, lateral acceleration and
// steering-rate limits, standstill at cusps and at the ends.
#include <gtest/gtest.h>

#include "planning_test_util.h"
#include "robobim/planning/steering.h"
#include "robobim/planning/trajectory.h"

using namespace robobim;
using namespace robobim::planning;

namespace {

TrajectoryLimits limits() {
  return TrajectoryLimits::fromChassis(planning_test::robot().chassis());
}

Path sampled(const SteeringPath& c, double step = 0.05) {
  Path p;
  c.sample(step, p);
  return p;
}

}  // namespace

TEST(TrajectoryTest, LimitsComeFromTheChassis) {
  const auto& c = planning_test::robot().chassis();
  const TrajectoryLimits l = limits();
  EXPECT_EQ(l.max_speed, c.max_speed);
  EXPECT_EQ(l.max_reverse_speed, c.max_reverse_speed);
  EXPECT_EQ(l.max_acceleration, c.max_acceleration);
  EXPECT_EQ(l.max_deceleration, c.max_deceleration);
  EXPECT_EQ(l.wheelbase, c.wheelbase);
}

TEST(TrajectoryTest, StraightLineIsATrapezoid) {
  const TrajectoryLimits l = limits();
  SteeringPath c;
  c.segments.push_back({SegmentType::Straight, 10.0});
  const Trajectory t = timeParametrize(sampled(c, 0.02), l);
  const TrajectoryViolations v = checkTrajectory(t, l, 1.0);
  EXPECT_LT(v.max_speed_excess, 1e-9) << v.describe();
  EXPECT_LT(v.max_accel_excess, 1e-6) << v.describe();
  EXPECT_TRUE(v.ends_at_rest);
  double vmax = 0;
  for (const auto& p : t.points) vmax = std::max(vmax, p.v);
  EXPECT_NEAR(vmax, l.max_speed, 1e-9);
  // Accelerate, cruise, brake: t = d/v + v/(2a) + v/(2b).
  const double expected = 10.0 / l.max_speed + l.max_speed / (2 * l.max_acceleration) +
                          l.max_speed / (2 * l.max_deceleration);
  EXPECT_NEAR(t.duration(), expected, 0.01 * expected);
}

TEST(TrajectoryTest, CurvesSlowDownForLateralAccelerationAndSteering) {
  TrajectoryLimits l = limits();
  SteeringPath c;
  c.radius = 1.2;
  c.segments = {{SegmentType::Straight, 4.0}, {SegmentType::Left, 3.0}, {SegmentType::Straight, 4.0}};
  const Trajectory t = timeParametrize(sampled(c), l);
  const TrajectoryViolations v = checkTrajectory(t, l, 1.0 / 1.2);
  EXPECT_LT(v.max_lateral_accel_excess, 1e-9) << v.describe();
  EXPECT_LT(v.max_curvature_excess, 1e-12);
  const double dd = std::atan(l.wheelbase / 1.2);
  const double v_step = l.max_steering_rate * l.steering_transition / dd;
  for (const auto& p : t.points) {
    if (std::abs(p.curvature) > 0) {
      EXPECT_LE(p.v * p.v / 1.2, l.max_lateral_acceleration + 1e-9);
    }
    if (std::abs(p.s - 4.0) < 0.5 * l.steering_transition - 1e-6 ||
        std::abs(p.s - 7.0) < 0.5 * l.steering_transition - 1e-6) {
      EXPECT_LE(std::abs(p.v), v_step + 1e-9) << "at s=" << p.s;
    }
  }
  // A straight of 4 m reaches well above the curve speed.
  double vmax = 0;
  for (const auto& p : t.points) vmax = std::max(vmax, p.v);
  EXPECT_GT(vmax, std::sqrt(l.max_lateral_acceleration * 1.2) + 0.3);
}

TEST(TrajectoryTest, StopsAtCuspsAndReversesSlowly) {
  const TrajectoryLimits l = limits();
  SteeringPath c;
  c.radius = 1.2;
  c.segments = {{SegmentType::Straight, 3.0}, {SegmentType::Right, -2.0}, {SegmentType::Straight, -2.0},
                {SegmentType::Straight, 2.5}};
  const Path p = sampled(c);
  ASSERT_EQ(countCusps(p), 2);
  const Trajectory t = timeParametrize(p, l);
  const TrajectoryViolations v = checkTrajectory(t, l, 1.0 / 1.2);
  EXPECT_EQ(v.moving_cusps, 0) << v.describe();
  EXPECT_LT(v.max_speed_excess, 1e-9);
  EXPECT_LT(v.max_accel_excess, 1e-6);
  bool reversed = false;
  for (size_t k = 1; k < t.points.size(); ++k) {
    if (t.points[k].direction != t.points[k - 1].direction) {
      EXPECT_EQ(t.points[k].v, 0.0);
    }
    if (t.points[k].direction < 0) {
      reversed = true;
      EXPECT_LE(t.points[k].v, 0.0);
      EXPECT_GE(t.points[k].v, -l.max_reverse_speed - 1e-12);
    }
    EXPECT_GE(t.points[k].t, t.points[k - 1].t);
  }
  EXPECT_TRUE(reversed);
}

TEST(TrajectoryTest, SampleAtTimeInterpolatesAlongThePath) {
  SteeringPath c;
  c.segments.push_back({SegmentType::Straight, 3.0});
  const Trajectory t = timeParametrize(sampled(c), limits());
  EXPECT_NEAR(t.at(-1).pose.x, 0.0, 1e-12);
  EXPECT_NEAR(t.at(1e6).pose.x, 3.0, 1e-12);
  double prev = -1;
  for (double tt = 0; tt <= t.duration(); tt += 0.05) {
    const TrajectoryPoint p = t.at(tt);
    EXPECT_GE(p.pose.x, prev - 1e-12);
    EXPECT_NEAR(p.pose.x, p.s, 1e-9);
    prev = p.pose.x;
  }
}

TEST(TrajectoryTest, CheckDetectsViolationsAndBadInputIsRejected) {
  const TrajectoryLimits l = limits();
  SteeringPath c;
  c.segments.push_back({SegmentType::Straight, 5.0});
  Trajectory t = timeParametrize(sampled(c), l);
  t.points[t.points.size() / 2].v = 3.0;
  EXPECT_GT(checkTrajectory(t, l, 1.0).max_speed_excess, 1.0);
  EXPECT_THROW(timeParametrize(Path(), l), std::invalid_argument);
  TrajectoryLimits bad = l;
  bad.max_acceleration = 0;
  EXPECT_THROW(timeParametrize(sampled(c), bad), std::invalid_argument);
}
