// The planner end to end: error codes, and paths that are collision-free
// (checked densely against a brute-force reference), drivable (curvature)
// and time-parametrised within the limits, on hand-made and benchmark maps.
#include <gtest/gtest.h>

#include "planning_test_util.h"
#include "robobim/planning/planner.h"

using namespace robobim;
using namespace robobim::planning;
using namespace planning_test;

namespace {

PlannerOptions quietOptions(unsigned seed = 7) {
  PlannerOptions o;
  o.rrt.seed = seed;
  return o;
}

// The path starts and ends where asked, samples are <= 5 cm apart, the bare
// footprint never touches an obstacle (every 1 cm along the path), the
// curvature stays within the chassis' minimum turning radius and the
// trajectory obeys the limits.
void expectDrivable(const PathPlanner& planner, const OccupancyGrid2D& g, const PlanRequest& req,
                    const PlanResult& r) {
  ASSERT_EQ(r.status, PlanStatus::Success) << r.message;
  ASSERT_GE(r.path.size(), 2u);
  EXPECT_NEAR(r.path.front().pose.x, req.start.x, 1e-6);
  EXPECT_NEAR(r.path.front().pose.y, req.start.y, 1e-6);
  EXPECT_NEAR(wrapAngle(r.path.front().pose.yaw - req.start.yaw), 0, 1e-6);
  EXPECT_NEAR(r.path.back().pose.x, req.goal.x, 1e-6);
  EXPECT_NEAR(r.path.back().pose.y, req.goal.y, 1e-6);
  EXPECT_NEAR(wrapAngle(r.path.back().pose.yaw - req.goal.yaw), 0, 1e-6);
  const auto& poly = planner.footprint().polygon();
  for (size_t k = 1; k < r.path.size(); ++k) {
    const Pose2 a = r.path[k - 1].pose, b = r.path[k].pose;
    const double d = std::hypot(b.x - a.x, b.y - a.y);
    ASSERT_LE(d, 0.05 + 1e-9);
    const int n = std::max(1, static_cast<int>(std::ceil(d / 0.01)));
    for (int s = 0; s <= n; ++s) {
      const double f = double(s) / n;
      const Pose2 p(a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), a.yaw + f * wrapAngle(b.yaw - a.yaw));
      ASSERT_FALSE(bruteForceHits(g, poly, p)) << "collision at path sample " << k;
    }
    if (d > 1e-6) {
      ASSERT_LE(std::abs(wrapAngle(b.yaw - a.yaw)) / d, 1.0 / planner.minTurningRadius() + 1e-6);
    }
  }
  EXPECT_GE(r.min_turning_radius, planner.minTurningRadius() - 1e-9);
  EXPECT_NEAR(r.length, pathLength(r.path), 1e-9);
  EXPECT_EQ(r.cusps, countCusps(r.path));
  const TrajectoryViolations v =
      checkTrajectory(r.trajectory, planner.trajectoryLimits(), 1.0 / planner.minTurningRadius());
  EXPECT_LT(v.max_speed_excess, 1e-9) << v.describe();
  EXPECT_LT(v.max_accel_excess, 1e-6) << v.describe();
  EXPECT_EQ(v.moving_cusps, 0) << v.describe();
  EXPECT_TRUE(v.ends_at_rest);
}

OccupancyGrid2D benchMap(const std::string& name) {
  return loadMapServerMap(kSrc + "/bench/maps/" + name + ".yaml");
}

}  // namespace

TEST(PlannerTest, ErrorCodes) {
  PathPlanner planner(robot(), quietOptions());
  PlanRequest req;
  req.start = Pose2(1.0, 1.0, 0.0);
  req.goal = Pose2(4.0, 1.0, 0.0);
  EXPECT_EQ(planner.plan(req).status, PlanStatus::InvalidRequest);  // no map yet

  OccupancyGrid2D g = makeGrid(120, 60);
  fillRect(g, 2.95, 0.0, 3.05, 3.0);  // a wall from floor to ceiling: two rooms
  fillRect(g, 0.0, 2.2, 0.9, 3.0);
  planner.setMap(g);
  PlanRequest bad = req;
  bad.goal.x = std::nan("");
  EXPECT_EQ(planner.plan(bad).status, PlanStatus::InvalidRequest);
  bad = req;
  bad.budget = 0;
  EXPECT_EQ(planner.plan(bad).status, PlanStatus::InvalidRequest);

  PlanRequest r = req;
  r.start = Pose2(0.5, 2.5, 0.0);  // on the block
  EXPECT_EQ(planner.plan(r).status, PlanStatus::StartInCollision);
  r.start = Pose2(-3.0, 1.0, 0.0);  // outside the map
  const PlanResult outside = planner.plan(r);
  EXPECT_EQ(outside.status, PlanStatus::StartInCollision);
  EXPECT_NE(outside.message.find("outside"), std::string::npos) << outside.message;
  r = req;
  r.goal = Pose2(2.5, 1.0, 0.0);  // nose in the wall
  EXPECT_EQ(planner.plan(r).status, PlanStatus::GoalInCollision);

  // Behind the wall: proven unreachable well within the budget.
  r = req;
  r.budget = 30.0;
  const PlanResult u = planner.plan(r);
  EXPECT_EQ(u.status, PlanStatus::Unreachable) << u.message;
  EXPECT_LT(u.planning_seconds, 10.0);

  planner.setMap(makeGrid(60, 60, 0.05, 100));
  EXPECT_EQ(planner.plan(req).status, PlanStatus::NoFreeSpace);
  OccupancyGrid2D unknown = makeGrid(60, 60, 0.05, -1);
  planner.setMap(unknown);
  EXPECT_EQ(planner.plan(req).status, PlanStatus::NoFreeSpace);
  EXPECT_STREQ(toString(PlanStatus::NoFreeSpace), "no_free_space");
  EXPECT_STREQ(toString(PlanStatus::Unreachable), "unreachable");
}

TEST(PlannerTest, NoPathFoundWithinTheBudgetWhenTheRobotCannotTurn) {
  // A corridor the robot fits in, but only facing along it: the goal faces
  // the other way and there is no room to turn, reversing is not allowed.
  PathPlanner planner(robot(), quietOptions());
  OccupancyGrid2D g = makeGrid(200, 40, 0.05, 100);
  fillRect(g, 0.1, 0.6, 9.9, 1.4, 0);
  planner.setMap(g);
  PlanRequest req;
  req.start = Pose2(2.0, 1.0, 0.0);
  req.goal = Pose2(6.0, 1.0, M_PI);
  req.budget = 0.5;
  req.allow_reverse = false;
  const PlanResult r = planner.plan(req);
  EXPECT_EQ(r.status, PlanStatus::NoPathFound) << r.message;
  EXPECT_LT(r.planning_seconds, 5.0);
}

TEST(PlannerTest, KeepsThePreviousMapWhenANewOneIsMalformed) {
  PathPlanner planner(robot(), quietOptions());
  planner.setMap(makeGrid(100, 60));
  OccupancyGrid2D broken = makeGrid(100, 60);
  broken.resolution = -1;
  EXPECT_THROW(planner.setMap(broken), std::invalid_argument);
  PlanRequest req;
  req.start = Pose2(1.0, 1.5, 0.0);
  req.goal = Pose2(4.0, 1.5, 0.0);
  req.budget = 5.0;
  EXPECT_EQ(planner.plan(req).status, PlanStatus::Success);
}

TEST(PlannerTest, OpenRoomForwardAndWithoutReverse) {
  PathPlanner planner(robot(), quietOptions());
  OccupancyGrid2D g = makeGrid(160, 120);
  fillRect(g, 3.5, 0.0, 4.5, 3.8);  // a partition to drive around
  planner.setMap(g);
  PlanRequest req;
  req.start = Pose2(1.5, 1.5, 0.0);
  req.goal = Pose2(6.5, 1.5, -M_PI / 2);
  req.budget = 5.0;
  const PlanResult r = planner.plan(req);
  expectDrivable(planner, g, req, r);
  req.allow_reverse = false;
  const PlanResult f = planner.plan(req);
  expectDrivable(planner, g, req, f);
  for (const auto& p : f.path) EXPECT_EQ(p.direction, 1);
}

TEST(PlannerTest, AisleOfTheBenchmark) {
  PathPlanner planner(robot(), quietOptions());
  const OccupancyGrid2D g = benchMap("aisle");
  planner.setMap(g);
  PlanRequest req;
  req.start = Pose2(1.5, 5.0, 0.0);      // west cross aisle
  req.goal = Pose2(12.0, 5.25, 0.0);     // east cross aisle, through the middle 1.1 m aisle
  req.budget = 5.0;
  const PlanResult r = planner.plan(req);
  expectDrivable(planner, g, req, r);
  // Inside the aisle the robot must stay almost straight.
  for (const auto& p : r.path) {
    if (p.pose.x > 4.0 && p.pose.x < 10.0) {
      EXPECT_LT(std::abs(wrapAngle(p.pose.yaw)), 0.35);
    }
  }
}

TEST(PlannerTest, CulDeSacNeedsAThreePointTurn) {
  PathPlanner planner(robot(), quietOptions());
  const OccupancyGrid2D g = benchMap("culdesac");
  planner.setMap(g);
  PlanRequest req;
  req.start = Pose2(12.0, 4.0, 0.0);   // facing the dead end of the 2.2 m corridor
  req.goal = Pose2(10.0, 4.0, M_PI);   // facing out
  req.budget = 5.0;
  const PlanResult r = planner.plan(req);
  expectDrivable(planner, g, req, r);
  EXPECT_GE(r.cusps, 2) << "turning round in 2.2 m takes at least a three-point turn";
  req.allow_reverse = false;
  req.budget = 1.0;
  EXPECT_EQ(planner.plan(req).status, PlanStatus::NoPathFound);
}

TEST(PlannerTest, OptionsByName) {
  PlannerOptions o;
  setPlannerOption(o, "lattice.heuristic_weight", "2.5");
  setPlannerOption(o, "rrt.informed", "false");
  setPlannerOption(o, "rrt.max_near", "12");
  EXPECT_EQ(o.lattice_search.heuristic_weight, 2.5);
  EXPECT_FALSE(o.rrt.informed);
  EXPECT_EQ(o.rrt.max_near, 12);
  EXPECT_THROW(setPlannerOption(o, "rrt.nope", "1"), std::invalid_argument);
  EXPECT_THROW(setPlannerOption(o, "rrt.goal_bias", "abc"), std::invalid_argument);
  EXPECT_THROW(setPlannerOption(o, "rrt.informed", "maybe"), std::invalid_argument);
  EXPECT_GT(plannerOptionNames().size(), 20u);
}
