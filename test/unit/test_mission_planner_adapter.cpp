// The mission with RoboBIM's own planner (RRT* + lattice, Ackermann
// kinematics): the robot radius from the URDF footprint, status codes, and
// the wall follower into a dead end and out again, reversing, with real
// kinematic plans.
#include <gtest/gtest.h>

#include "mission_test_util.h"
#include "robobim/common/robot_model.h"
#include "robobim/mission/planner_adapter.h"
#include "robobim/planning/planner.h"

#include <sstream>

using namespace mission_test;

namespace {
std::shared_ptr<robobim::planning::PathPlanner> makePlanner() {
  const robobim::RobotModel model = robobim::RobotModel::loadDefault(ROBOBIM_SOURCE_DIR);
  robobim::planning::PlannerOptions o;
  o.rrt.seed = 3;
  return std::make_shared<robobim::planning::PathPlanner>(model, o);
}
}  // namespace

TEST(MissionPlannerAdapter, RobotRadiusFromTheFootprint) {
  const robobim::RobotModel model = robobim::RobotModel::loadDefault(ROBOBIM_SOURCE_DIR);
  const double r = robotRadiusFromFootprint(model.footprintPolygon(), 0.05);
  // RoboBIM is 0.62 m wide (docs/sim.md): 0.31 + 0.05.
  EXPECT_NEAR(r, kRobotRadius, 0.02);
}

TEST(MissionPlannerAdapter, StatusCodesOfTheRealPlanner) {
  OccupancyGrid2D g = makeGrid(8, 4);
  room(g, 0.5, 0.5, 7.5, 3.5);
  fillRect(g, 3.9, 0.5, 4.1, 3.5);  // two sealed rooms
  PathPlannerAdapter planner(makePlanner(), 1.0);
  planner.setMap(g);
  EXPECT_TRUE(planner.isFree(Pose2(2, 2, 0)));
  EXPECT_FALSE(planner.isFree(Pose2(4, 2, 0)));
  const PlanAttempt ok = planner.plan(Pose2(1.5, 2, 0), Pose2(3.0, 2, 0));
  EXPECT_TRUE(ok.ok) << ok.status << ": " << ok.message;
  EXPECT_GT(ok.length, 1.4);
  EXPECT_TRUE(ok.native);
  const PlanAttempt unreachable = planner.plan(Pose2(1.5, 2, 0), Pose2(6.0, 2, 0));
  EXPECT_FALSE(unreachable.ok);
  EXPECT_EQ(unreachable.status, "unreachable") << unreachable.message;
  const PlanAttempt in_wall = planner.plan(Pose2(1.5, 2, 0), Pose2(4.0, 2, 0));
  EXPECT_FALSE(in_wall.ok);
  EXPECT_EQ(in_wall.status, "goal_in_collision");
  OccupancyGrid2D bad = g;
  bad.data.pop_back();
  EXPECT_THROW(planner.setMap(bad), std::invalid_argument);
}

// The dead end of test_mission_explore, now with Ackermann plans: the robot
// drives into the 1.3 m alcove forwards and comes out reversing. The goal at
// the end of the alcove is the grid analysis' (a disk of the footprint's half
// width); the chassis reaches 0.75 m ahead of base_link, so the follower moves
// it back until the planner's footprint check passes (propose's pose_free).
TEST(MissionPlannerAdapter, DeadEndWithTheRealPlanner) {
  OccupancyGrid2D g = makeGrid(10, 8);
  room(g, 0.5, 0.5, 9.5, 4.5);
  fillRect(g, 4.0, 4.45, 5.3, 4.75, OccupancyGrid2D::kFree);
  fillRect(g, 3.8, 4.5, 4.0, 7.7);
  fillRect(g, 5.3, 4.5, 5.5, 7.7);
  fillRect(g, 3.8, 7.5, 5.5, 7.7);
  fillRect(g, 4.0, 4.5, 5.3, 7.5, OccupancyGrid2D::kFree);
  PathPlannerAdapter planner(makePlanner(), 0.8);
  planner.setMap(g);
  GridAnalysis a(g, kRobotRadius);
  WallFollower f(WallFollowerConfig(), kRobotRadius);
  Pose2 pose(7.5, 3.3, M_PI);
  bool deep = false, reversed_out = false, continued = false;
  int plans = 0;
  std::ostringstream trace;  // every plan, for the failure messages
  for (int step = 0; step < 16 && !continued; ++step) {
    const FollowProposal p = f.propose(a, pose, [&planner](const Pose2& q) { return planner.isFree(q); });
    ASSERT_EQ(p.status, FollowStatus::Goal);
    bool moved = false;
    for (const GoalCandidate& c : p.candidates) {
      ++plans;
      const PlanAttempt r = planner.plan(pose, c.pose);
      trace << "(" << pose.x << ", " << pose.y << ", " << pose.yaw << ") -> (" << c.pose.x << ", " << c.pose.y
            << ", " << c.pose.yaw << ") " << c.reason << ": " << r.status << " " << r.message << "\n";
      if (!r.ok) continue;
      f.accept(c);
      deep |= c.dead_end && c.pose.y > 6.0;
      if (deep && c.reversing) {
        reversed_out = true;
        EXPECT_GE(r.cusps, 0);
      }
      continued |= reversed_out && c.pose.x < 3.8 && c.pose.y < 4.2;
      pose = c.pose;
      moved = true;
      break;
    }
    if (!moved) f.reject("planner");
  }
  EXPECT_TRUE(deep) << "never reached the end of the dead end:\n" << trace.str();
  EXPECT_TRUE(reversed_out) << "never backed out:\n" << trace.str();
  EXPECT_TRUE(continued) << "did not continue along the wall after the dead end (" << plans << " plans):\n"
                         << trace.str();
}
