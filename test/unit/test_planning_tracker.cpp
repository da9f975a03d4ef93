// Tracker in closed loop with a simulated chassis (bicycle model with
// actuator lag and pose noise): reaches the goal within tolerance through
// cusps, keeps the footprint clear, and stops when the error grows too big.
#include <gtest/gtest.h>

#include <random>

#include "planning_test_util.h"
#include "robobim/planning/planner.h"
#include "robobim/planning/tracker.h"

using namespace robobim;
using namespace robobim::planning;
using namespace planning_test;

namespace {

struct SimResult {
  TrackerState state = TrackerState::Idle;
  std::string message;
  Pose2 final_pose;
  double max_cross_track = 0;
  bool collided = false;
  double time = 0;
};

// 100 Hz bicycle model, 20 Hz control, first-order speed and steering lag.
SimResult simulate(TrajectoryTracker& tracker, Pose2 pose, const CollisionChecker* cc,
                   double max_time = 120.0, double teleport_at = -1) {
  const auto chassis = robot().chassis();
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 0.005);
  SimResult r;
  double v = 0, steer = 0, t = 0;
  TrackerCommand cmd;
  for (int step = 0; t < max_time; ++step, t += 0.01) {
    if (teleport_at > 0 && t >= teleport_at) {
      pose.x -= 0.5 * std::sin(pose.yaw);
      pose.y += 0.5 * std::cos(pose.yaw);
      teleport_at = -1;
    }
    if (step % 5 == 0) {
      cmd = tracker.update(Pose2(pose.x + noise(rng), pose.y + noise(rng), pose.yaw + noise(rng)), t);
      r.max_cross_track = std::max(r.max_cross_track, std::abs(cmd.cross_track_error));
      if (cmd.state != TrackerState::Tracking) {
        r.state = cmd.state;
        r.message = cmd.message;
        EXPECT_EQ(cmd.v, 0.0);
        break;
      }
    }
    // Actuators: the chassis turns (v, omega) into a steering angle.
    const double target_steer =
        std::abs(cmd.v) > 1e-6 ? std::atan(chassis.wheelbase * cmd.omega / cmd.v) : steer;
    v += (cmd.v - v) * std::min(1.0, 0.01 / 0.15);
    steer += std::clamp(target_steer - steer, -chassis.max_steering_rate * 0.01,
                        chassis.max_steering_rate * 0.01);
    steer = std::clamp(steer, -chassis.max_steering_angle, chassis.max_steering_angle);
    pose.x += v * std::cos(pose.yaw) * 0.01;
    pose.y += v * std::sin(pose.yaw) * 0.01;
    pose.yaw = wrapAngle(pose.yaw + v * std::tan(steer) / chassis.wheelbase * 0.01);
    if (cc && !cc->isFreeExact(pose, false)) r.collided = true;
  }
  r.final_pose = pose;
  r.time = t;
  return r;
}

PlanResult planOn(PathPlanner& planner, const OccupancyGrid2D& g, const Pose2& s, const Pose2& goal) {
  planner.setMap(g);
  PlanRequest req;
  req.start = s;
  req.goal = goal;
  req.budget = 5.0;
  return planner.plan(req);
}

}  // namespace

TEST(TrackerTest, DrivesAThreePointTurnToTheGoal) {
  PlannerOptions o;
  o.rrt.seed = 3;
  PathPlanner planner(robot(), o);
  const OccupancyGrid2D g = loadMapServerMap(kSrc + "/bench/maps/culdesac.yaml");
  const Pose2 start(12.0, 4.0, 0.0), goal(10.0, 4.0, M_PI);
  PlanResult plan = planOn(planner, g, start, goal);
  ASSERT_EQ(plan.status, PlanStatus::Success) << plan.message;
  ASSERT_GE(plan.cusps, 2);
  TrajectoryTracker tracker(robot().chassis());
  // As robobim/Planner does: when the robot stops outside the goal
  // tolerance (steering lag on a short final arc), plan again from there.
  Pose2 pose = start;
  SimResult r;
  int replans = 0;
  double max_cross_track = 0;
  for (; replans <= 2; ++replans) {
    tracker.setTrajectory(plan.trajectory);
    EXPECT_EQ(tracker.state(), TrackerState::Tracking);
    r = simulate(tracker, pose, planner.checker().get());
    max_cross_track = std::max(max_cross_track, r.max_cross_track);
    EXPECT_FALSE(r.collided);
    if (r.state != TrackerState::Failed) break;
    EXPECT_NE(r.message.find("from the goal"), std::string::npos) << r.message;
    pose = r.final_pose;
    plan = planOn(planner, g, pose, goal);
    ASSERT_EQ(plan.status, PlanStatus::Success) << plan.message;
  }
  EXPECT_EQ(r.state, TrackerState::GoalReached) << r.message;
  EXPECT_LE(replans, 1);
  EXPECT_LT(std::hypot(r.final_pose.x - goal.x, r.final_pose.y - goal.y),
            tracker.options().goal_position_tolerance + 0.02);
  EXPECT_LT(std::abs(wrapAngle(r.final_pose.yaw - goal.yaw)), tracker.options().goal_yaw_tolerance + 0.03);
  EXPECT_LT(max_cross_track, 0.1);
}

TEST(TrackerTest, FollowsACurvedForwardPath) {
  PlannerOptions o;
  o.rrt.seed = 5;
  PathPlanner planner(robot(), o);
  OccupancyGrid2D g = makeGrid(200, 160);
  fillRect(g, 4.0, 0.0, 5.0, 5.0);
  const Pose2 start(1.5, 1.5, 0.0), goal(8.0, 2.0, -M_PI / 2);
  const PlanResult plan = planOn(planner, g, start, goal);
  ASSERT_EQ(plan.status, PlanStatus::Success) << plan.message;
  TrajectoryTracker tracker(robot().chassis());
  tracker.setTrajectory(plan.trajectory);
  const SimResult r = simulate(tracker, start, planner.checker().get());
  EXPECT_EQ(r.state, TrackerState::GoalReached) << r.message;
  EXPECT_FALSE(r.collided);
  // Roughly the planned duration (the profile, plus lag at the ends).
  EXPECT_LT(r.time, 2.0 * plan.trajectory.duration() + 5.0);
}

TEST(TrackerTest, StopsWhenTheTrackingErrorExceedsTheBound) {
  PathPlanner planner(robot());
  const Pose2 start(1.0, 2.0, 0.0), goal(8.0, 2.0, 0.0);
  const PlanResult plan = planOn(planner, makeGrid(200, 80), start, goal);
  ASSERT_EQ(plan.status, PlanStatus::Success) << plan.message;
  TrajectoryTracker tracker(robot().chassis());
  tracker.setTrajectory(plan.trajectory);
  const SimResult r = simulate(tracker, start, nullptr, 60.0, 3.0);
  EXPECT_EQ(r.state, TrackerState::Failed);
  EXPECT_NE(r.message.find("tracking error"), std::string::npos) << r.message;
  EXPECT_LT(r.time, 4.0);
  // After a failure the tracker stays stopped.
  EXPECT_EQ(tracker.update(r.final_pose, 10.0).v, 0.0);
}

TEST(TrackerTest, IdleWithoutTrajectory) {
  TrajectoryTracker tracker(robot().chassis());
  const TrackerCommand c = tracker.update(Pose2(0, 0, 0), 0.0);
  EXPECT_EQ(c.state, TrackerState::Idle);
  EXPECT_EQ(c.v, 0.0);
  EXPECT_EQ(c.omega, 0.0);
}
