// The calibration manoeuvre (robobim/CalibrationDrive's core): route
// geometry, speed and gimbal schedule, and a closed-loop run on a kinematic
// robot that must turn both ways and stop at the duration.
#include "robobim/calibration/manoeuvre.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

using namespace robobim;
using namespace robobim::calibration;

TEST(CalibrationManoeuvre, FigureEightFromStartPoseMatchesTheWorldFigure) {
  // calibration_bay: start (7, 5) heading +y, the simulated drive's figure.
  sim::Pose2D start;
  start.x = 7;
  start.y = 5;
  start.yaw = M_PI / 2;
  const auto a = figureEight(7, 5, 2.0, 2), b = figureEightFrom(start, 2.0, 2);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_LT((a[i] - b[i]).norm(), 1e-12) << i;
  // Heading +x from the origin: the first loop is to the right (y < 0).
  const auto c = figureEightFrom(sim::Pose2D(), 2.0, 1);
  EXPECT_LT(c[c.size() / 8].y(), -1.0);
  EXPECT_GT(c[c.size() / 2 + c.size() / 8].y(), 1.0);
  // Every loop point on one of the two circles.
  for (size_t i = 0; i + 3 < c.size(); ++i) {
    const double d = std::min((c[i] - Eigen::Vector2d(0, -2)).norm(), (c[i] - Eigen::Vector2d(0, 2)).norm());
    EXPECT_NEAR(d, 2.0, 1e-9) << i;
  }
}

TEST(CalibrationManoeuvre, ScheduleOfSpeedAndGimbalHolds) {
  ManoeuvreConfig c;
  c.hold_time = 12;
  c.gimbal_angles = {0.0, -0.35, 0.35};
  EXPECT_EQ(gimbalHold(c, 0.0), 0u);
  EXPECT_EQ(gimbalHold(c, 11.99), 0u);
  EXPECT_EQ(gimbalHold(c, 12.0), 1u);
  EXPECT_EQ(gimbalHold(c, 30.0), 2u);
  EXPECT_EQ(gimbalHold(c, 36.5), 0u);
  EXPECT_NEAR(speedScale(c, 0.0), 1.0, 1e-12);
  EXPECT_NEAR(speedScale(c, c.speed_period / 4), 1.0 + c.speed_variation, 1e-12);
  EXPECT_NEAR(speedScale(c, 3 * c.speed_period / 4), 1.0 - c.speed_variation, 1e-12);
  // The route outlasts the duration at the fastest speed.
  const double lap = 8 * M_PI * c.radius;
  EXPECT_GT(figureEightLaps(c) * lap, c.duration * c.speed * (1 + c.speed_variation));
}

TEST(CalibrationManoeuvre, RejectsBadConfigurations) {
  ManoeuvreConfig c;
  c.gimbal_angles.clear();
  EXPECT_THROW(validate(c), std::invalid_argument);
  c = ManoeuvreConfig();
  c.duration = 0;
  EXPECT_THROW(CalibrationManoeuvre m(c), std::invalid_argument);
  c = ManoeuvreConfig();
  c.speed_variation = 1.0;
  EXPECT_THROW(validate(c), std::invalid_argument);
}

// Unicycle integration at 50 Hz, commands at 20 Hz: the manoeuvre turns both
// ways about equally, stays on the figure, follows the hold schedule and
// stops at the duration.
TEST(CalibrationManoeuvre, ClosedLoopDriveTurnsBothWaysAndStops) {
  ManoeuvreConfig c;
  c.duration = 60;
  CalibrationManoeuvre m(c);
  sim::Pose2D p;
  p.x = 3;
  p.y = -1;
  p.yaw = 0.4;
  const Eigen::Vector2d o(p.x, p.y);
  const Eigen::Vector2d right = o + 2.0 * Eigen::Vector2d(std::sin(p.yaw), -std::cos(p.yaw));
  const Eigen::Vector2d left = o - 2.0 * Eigen::Vector2d(std::sin(p.yaw), -std::cos(p.yaw));
  ManoeuvreCommand cmd;
  double t = 0, worst_off = 0, vmin = 1e9, vmax = 0;
  bool stopped = false;
  const double dt = 0.02;
  for (int k = 0; k < 4000; ++k, t += dt) {
    if (k % 2 == 0 || k == 0) {  // ~25 Hz commands
      cmd = m.update(t, p);
      if (cmd.done) {
        stopped = true;
        break;
      }
      EXPECT_EQ(cmd.hold, gimbalHold(c, t));
      if (t > 5) {
        vmin = std::min(vmin, cmd.v);
        vmax = std::max(vmax, cmd.v);
      }
    }
    p.x += cmd.v * std::cos(p.yaw) * dt;
    p.y += cmd.v * std::sin(p.yaw) * dt;
    p.yaw += cmd.omega * dt;
    if (t > 3) {
      const Eigen::Vector2d q(p.x, p.y);
      worst_off = std::max(worst_off, std::min(std::abs((q - right).norm() - 2.0), std::abs((q - left).norm() - 2.0)));
    }
  }
  ASSERT_TRUE(stopped);
  EXPECT_NEAR(t, c.duration, 0.05);
  const ManoeuvreProgress& pr = m.progress();
  EXPECT_NEAR(pr.distance, c.speed * c.duration, 0.1 * c.speed * c.duration);
  // 60 s at 0.5 m/s is 1.2 figure-eights (25.1 m each): > 300 deg each way.
  EXPECT_GT(pr.turned_left, 300 * M_PI / 180);
  EXPECT_GT(pr.turned_right, 300 * M_PI / 180);
  EXPECT_LT(worst_off, 0.25);
  EXPECT_LT(vmin, c.speed * (1 - 0.8 * c.speed_variation));
  EXPECT_GT(vmax, c.speed * (1 + 0.8 * c.speed_variation));
  EXPECT_TRUE(m.update(t + 1, p).done);
}

// The arc-length figure is sim_drive.cpp's figure (same circles, same order).
TEST(CalibrationManoeuvre, ArcFigureIsTheSimDriveFigure) {
  sim::Pose2D start;
  start.x = 7;
  start.y = 5;
  start.yaw = M_PI / 2;
  const double r = 2.0;
  const auto w = figureEight(7, 5, r, 1);
  const int n = static_cast<int>(std::ceil(2 * M_PI * r / 0.2));
  const double step = 2 * M_PI * r / n;
  for (int i = 0; i < 2 * n; ++i)
    EXPECT_LT((figureEightPoint(start, r, (i + 1) * step) - w[i]).norm(), 1e-9) << i;
}

// Why the manoeuvre follows one loop segment at a time: a pure-pursuit
// follower given the whole multi-lap figure (as sim_drive.cpp does) projects
// the robot onto the exit leg / a later pass at the crossing and ends the
// drive early. (Since the follower prefers a leg a lap earlier when it is
// about as near, issue 13's loop routes, it gets about half way instead of
// ending within the first figure-eight; still far short.)
TEST(CalibrationManoeuvre, WholeFigureFollowerCutsTheFigureShort) {
  sim::RouteFollower f(figureEight(0, 0, 2.0, 4), sim::RouteFollowerParams());
  sim::Pose2D p;
  p.yaw = M_PI / 2;
  double dist = 0;
  const double dt = 0.02;
  for (int k = 0; k < 10000; ++k) {
    const sim::RouteCommand c = f.update(p);
    if (c.done) break;
    p.x += c.v * std::cos(p.yaw) * dt;
    p.y += c.v * std::sin(p.yaw) * dt;
    p.yaw += c.omega * dt;
    dist += c.v * dt;
  }
  // 4 figure-eights are 201 m; the whole-route follower stops far short.
  EXPECT_LT(dist, 0.6 * 4 * 8 * M_PI * 2.0);
  std::printf("whole-figure follower: done after %.1f m of %.1f m\n", dist, 4 * 8 * M_PI * 2.0);
}
