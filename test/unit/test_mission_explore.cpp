// Step 1 of the mission: the grid analysis, the right-hand wall follower on
// hand-made grids (corner, dead end, passable and impassable slit, island),
// the wall-distance adaptation, the mixed loop closure, frontiers and their
// blacklist, and whole explorations with a teleporting robot.
#include <gtest/gtest.h>

#include "mission_test_util.h"

#include <random>

using namespace mission_test;

namespace {

// Steps the follower with the goal accepted and the robot teleported to it.
std::vector<GoalCandidate> follow(WallFollower& f, const OccupancyGrid2D& g, Pose2 pose, int steps,
                                  GridPlanner* planner = nullptr) {
  GridAnalysis a(g, kRobotRadius);
  std::vector<GoalCandidate> out;
  for (int k = 0; k < steps; ++k) {
    const FollowProposal p = f.propose(a, pose);
    if (p.status != FollowStatus::Goal) break;
    bool done = false;
    for (const GoalCandidate& c : p.candidates) {
      if (planner && !planner->plan(pose, c.pose).ok) continue;
      f.accept(c);
      out.push_back(c);
      pose = c.pose;
      done = true;
      break;
    }
    if (!done) f.reject("test planner refused");
  }
  return out;
}

double nearestWallDistance(const GridAnalysis& a, const Pose2& p) {
  Cell c;
  EXPECT_TRUE(a.cellOf({p.x, p.y}, &c));
  return a.clearance(c);
}

}  // namespace

TEST(MissionGrid, DistanceTransformMatchesBruteForce) {
  std::mt19937 rng(3);
  OccupancyGrid2D g = makeGrid(3.0, 2.0);
  for (auto& v : g.data) v = (rng() % 17 == 0) ? 100 : ((rng() % 29 == 0) ? -1 : 0);
  GridAnalysis a(g, 0.2);
  for (int j = 0; j < g.height; ++j)
    for (int i = 0; i < g.width; ++i) {
      double best = 1e9;
      for (int jj = -1; jj <= g.height; ++jj)
        for (int ii = -1; ii <= g.width; ++ii)
          if (a.isBlocked(ii, jj)) best = std::min(best, std::hypot(ii - i, jj - j) * g.resolution);
      ASSERT_NEAR(a.clearance(i, j), std::max(0.0, best - 0.5 * g.resolution), 1e-5) << i << "," << j;
      const Cell n = a.nearestBlocked(i, j);
      ASSERT_TRUE(a.isBlocked(n.x(), n.y()));
      ASSERT_NEAR(std::hypot(n.x() - i, n.y() - j) * g.resolution, best, 1e-5);
    }
}

TEST(MissionGrid, ClassifiesValuesAndReachability) {
  OccupancyGrid2D g = makeGrid(4, 2);
  room(g, 0.2, 0.2, 3.8, 1.8, 0.2);
  fillRect(g, 1.95, 0.0, 2.05, 2.0);  // a wall splits the room in two
  g.at(5, 5) = 30;                    // between the thresholds: unknown
  GridAnalysis a(g, kRobotRadius);
  EXPECT_TRUE(a.isUnknown(5, 5));
  EXPECT_TRUE(a.isBlocked(5, 5));
  EXPECT_TRUE(a.isBlocked(-1, 3));  // outside
  Cell left, right;
  ASSERT_TRUE(a.cellOf({1.0, 1.0}, &left));
  ASSERT_TRUE(a.cellOf({3.0, 1.0}, &right));
  const auto reach = a.reachable(left);
  ASSERT_FALSE(reach.empty());
  EXPECT_TRUE(reach[a.idx(left.x(), left.y())]);
  EXPECT_FALSE(reach[a.idx(right.x(), right.y())]);
}

// A 6 x 4 m room: the follower goes round it counter-clockwise (wall on the
// right), at the wall distance, turning left at every corner.
TEST(MissionFollower, FollowsTheRightWallRoundCorners) {
  OccupancyGrid2D g = makeGrid(7, 5);
  room(g, 0.5, 0.5, 6.5, 4.5);
  WallFollowerConfig cfg;
  cfg.wall_distance = 1.0;
  WallFollower f(cfg, kRobotRadius);
  GridAnalysis a(g, kRobotRadius);
  const auto goals = follow(f, g, Pose2(3.5, 1.0, 0.0), 30);
  ASSERT_GE(goals.size(), 12u);
  // The first goal is at the nearest wall (south, y = 0.5), heading east (wall on the right).
  EXPECT_NEAR(goals[0].pose.y, 0.5 + 1.0, 0.1);
  EXPECT_NEAR(wrapAngle(goals[0].pose.yaw), 0.0, 0.2);
  // Goals visit every wall's side and turn only left overall (counter-clockwise).
  bool east = false, north = false, west = false;
  double turned = 0;
  for (size_t k = 0; k < goals.size(); ++k) {
    const Pose2& p = goals[k].pose;
    east |= p.x > 5.0 && p.y > 1.8 && p.y < 3.2;
    north |= p.y > 3.0 && p.x > 2.5 && p.x < 4.5;
    west |= p.x < 2.0 && p.y > 1.8 && p.y < 3.2;
    // Wall distance kept (1 m, corners excepted: the clearance there is to two walls).
    const double clr = nearestWallDistance(a, p);
    EXPECT_GT(clr, 0.8) << "goal " << k;
    EXPECT_LT(clr, 1.15) << "goal " << k;
    if (k) turned += wrapAngle(p.yaw - goals[k - 1].pose.yaw);
  }
  EXPECT_TRUE(east && north && west);
  EXPECT_GT(turned, 1.5 * M_PI);  // more than one and a half left turns in total, no right turns
}

// Wall distance adaptation: each rejection changes the variant (smaller,
// then larger distance, then a shorter / longer look-ahead); acceptance
// resets it; after every variant the follower skips that stretch.
TEST(MissionFollower, AdaptsTheWallDistanceOnFailureAndResetsOnSuccess) {
  OccupancyGrid2D g = makeGrid(7, 5);
  room(g, 0.5, 0.5, 6.5, 4.5);
  WallFollowerConfig cfg;
  WallFollower f(cfg, kRobotRadius);
  GridAnalysis a(g, kRobotRadius);
  const Pose2 pose(3.5, 1.0, 0.0);
  FollowProposal p0 = f.propose(a, pose);
  ASSERT_EQ(p0.status, FollowStatus::Goal);
  EXPECT_NEAR(f.wallDistance(), 1.0, 1e-9);
  f.reject("unreachable");
  FollowProposal p1 = f.propose(a, pose);
  EXPECT_NEAR(f.wallDistance(), 0.8, 1e-9);
  EXPECT_NEAR(p1.candidates[0].wall_distance, 0.8, 1e-9);
  EXPECT_LT(nearestWallDistance(a, p1.candidates[0].pose), nearestWallDistance(a, p0.candidates[0].pose) - 0.1);
  for (int k = 0; k < 3; ++k) f.reject("unreachable");
  EXPECT_NEAR(f.wallDistance(), kRobotRadius, 1e-9);  // down to the robot radius
  f.reject("unreachable");
  EXPECT_GT(f.wallDistance(), 1.0);  // then further out
  f.accept(f.propose(a, pose).candidates[0]);
  EXPECT_NEAR(f.wallDistance(), 1.0, 1e-9);
  EXPECT_EQ(f.consecutiveFailures(), 0);
  const int n = f.variantCount();
  for (int k = 0; k < n; ++k) f.reject("unreachable");
  const FollowProposal skip = f.propose(a, pose);
  EXPECT_TRUE(skip.skipped);
  EXPECT_EQ(f.skips(), 1);
  EXPECT_EQ(f.skippedPoints().size(), 1u);
}

// A dead end (1.2 m wide, 3 m deep alcove off a room): the follower drives
// to its end, backs out with the heading kept, and continues along the room.
TEST(MissionFollower, EntersADeadEndAndBacksOut) {
  OccupancyGrid2D g = makeGrid(9, 8);
  room(g, 0.5, 0.5, 8.5, 4.5);
  fillRect(g, 4.0, 4.45, 5.2, 4.75, OccupancyGrid2D::kFree);  // mouth in the north wall, x 4.0 .. 5.2
  fillRect(g, 3.8, 4.5, 4.0, 7.7);                            // alcove walls
  fillRect(g, 5.2, 4.5, 5.4, 7.7);
  fillRect(g, 3.8, 7.5, 5.4, 7.7);
  fillRect(g, 4.0, 4.5, 5.2, 7.5, OccupancyGrid2D::kFree);
  WallFollowerConfig cfg;
  WallFollower f(cfg, kRobotRadius);
  GridPlanner planner;  // refuses to turn round in the alcove
  planner.setMap(g);
  // Start on the north side heading west: the alcove is ahead on the right.
  const auto goals = follow(f, g, Pose2(7.0, 3.5, M_PI), 25, &planner);
  ASSERT_GE(goals.size(), 8u);
  int deep = -1, back = -1, after = -1;
  for (size_t k = 0; k < goals.size(); ++k) {
    const Pose2& p = goals[k].pose;
    if (deep < 0 && goals[k].dead_end && p.y > 6.3) deep = static_cast<int>(k);
    if (deep >= 0 && back < 0 && goals[k].reversing) back = static_cast<int>(k);
    if (back >= 0 && after < 0 && p.y < 4.0 && p.x < 3.8) after = static_cast<int>(k);
  }
  ASSERT_GE(deep, 0) << "no goal at the end of the dead end";
  EXPECT_NEAR(goals[deep].pose.yaw, M_PI / 2, 0.3);  // drove in forwards (north)
  ASSERT_GE(back, 0) << "never backed out";
  EXPECT_NEAR(wrapAngle(goals[back].pose.yaw - M_PI / 2), 0.0, 0.4);  // still facing north: reversing
  EXPECT_LT(goals[back].pose.y, goals[deep].pose.y);
  ASSERT_GE(after, 0) << "did not continue along the room after the dead end";
}

// The same dead end with a chassis that reaches 0.75 m ahead of base_link
// (the grid analysis' disk is only its half width): the footprint check
// refuses the goal at the end of the alcove, the follower moves it back
// along its heading to the first pose the check passes — as deep as the
// chassis fits, not short of it — and leaves goals that pass as they are.
TEST(MissionFollower, MovesAGoalTheFootprintCheckRefusesBackAlongItsHeading) {
  OccupancyGrid2D g = makeGrid(9, 8);
  room(g, 0.5, 0.5, 8.5, 4.5);
  fillRect(g, 4.0, 4.45, 5.2, 4.75, OccupancyGrid2D::kFree);
  fillRect(g, 3.8, 4.5, 4.0, 7.7);
  fillRect(g, 5.2, 4.5, 5.4, 7.7);
  fillRect(g, 3.8, 7.5, 5.4, 7.7);
  fillRect(g, 4.0, 4.5, 5.2, 7.5, OccupancyGrid2D::kFree);
  const GridAnalysis a(g, kRobotRadius);
  const double nose = 0.75 + 0.05 - kRobotRadius;  // disk centres from base_link to the nose
  auto chassis_free = [&](const Pose2& q) {
    for (double t = 0; t <= nose + 1e-9; t += 0.05) {
      Cell c;
      if (!a.cellOf({q.x + t * std::cos(q.yaw), q.y + t * std::sin(q.yaw)}, &c) || !a.fits(c)) return false;
    }
    return true;
  };
  int checks = 0;
  auto counting = [&](const Pose2& q) { return ++checks, chassis_free(q); };
  WallFollower f(WallFollowerConfig(), kRobotRadius), plain(WallFollowerConfig(), kRobotRadius);
  Pose2 pose(7.0, 3.5, M_PI);
  bool deep = false;
  for (int step = 0; step < 12 && !deep; ++step) {
    const FollowProposal p = f.propose(a, pose, counting);
    const FollowProposal q = plain.propose(a, pose);
    ASSERT_EQ(p.status, FollowStatus::Goal);
    ASSERT_EQ(p.candidates.size(), q.candidates.size());
    const GoalCandidate& c = p.candidates.front();
    const GoalCandidate& d = q.candidates.front();
    if (chassis_free(d.pose)) {
      EXPECT_EQ(c.pose.x, d.pose.x);  // a goal that passes is not moved
      EXPECT_EQ(c.pose.y, d.pose.y);
    } else {
      ASSERT_TRUE(chassis_free(c.pose)) << c.reason;
      EXPECT_NEAR(c.pose.yaw, d.pose.yaw, 1e-12);
      // Moved back along the heading (forwards: towards the robot), not sideways.
      const double along =
          (d.pose.x - c.pose.x) * std::cos(d.pose.yaw) + (d.pose.y - c.pose.y) * std::sin(d.pose.yaw);
      EXPECT_GT(along, 0) << c.reason;
      EXPECT_NEAR(std::hypot(d.pose.x - c.pose.x, d.pose.y - c.pose.y), along, 1e-9);
      // The first pose that passes: 2.5 cm less is refused.
      EXPECT_FALSE(chassis_free(
          Pose2(c.pose.x + 0.025 * std::cos(c.pose.yaw), c.pose.y + 0.025 * std::sin(c.pose.yaw), c.pose.yaw)));
    }
    if (c.dead_end && c.pose.y > 6.0) {
      deep = true;
      EXPECT_FALSE(chassis_free(d.pose)) << "the unmoved goal at the end of the alcove should collide";
      // The nose 5 cm from the end wall's cells at most (grid rounding).
      EXPECT_GT(c.pose.y + 0.75, 7.5 - 0.05 - 0.1);
    }
    f.accept(c);
    plain.accept(d);
    pose = c.pose;
  }
  EXPECT_TRUE(deep) << "never drove to the end of the dead end";
  EXPECT_GT(checks, 0);
}

// Two rooms side by side; the wall between has a slit. 0.9 m: the footprint
// (0.62 m + 2 x 0.05 m) passes with margin -> the follower goes through.
// 0.45 m: treated as wall -> it stays in its room.
class SlitTest : public ::testing::TestWithParam<std::pair<double, bool>> {};

TEST_P(SlitTest, GoesThroughOnlyWhenTheFootprintPasses) {
  const double width = GetParam().first;
  const bool passable = GetParam().second;
  OccupancyGrid2D g = makeGrid(11, 5);
  room(g, 0.5, 0.5, 10.5, 4.5);
  fillRect(g, 5.4, 0.3, 5.6, 4.7);
  fillRect(g, 5.3, 2.5 - width / 2, 5.7, 2.5 + width / 2, OccupancyGrid2D::kFree);
  WallFollowerConfig cfg;
  WallFollower f(cfg, kRobotRadius);
  GridPlanner planner;
  planner.setMap(g);
  const auto goals = follow(f, g, Pose2(2.5, 1.2, 0.0), 45, &planner);
  ASSERT_GE(goals.size(), 10u);
  bool other_room = false, in_slit = false;
  for (const auto& c : goals) {
    other_room |= c.pose.x > 5.7;
    in_slit |= std::abs(c.pose.x - 5.5) < 0.6 && std::abs(c.pose.y - 2.5) < width / 2;
  }
  EXPECT_EQ(other_room, passable) << "slit " << width << " m";
  if (passable) {
    EXPECT_TRUE(in_slit);
  }
}

INSTANTIATE_TEST_SUITE_P(Slits, SlitTest,
                         ::testing::Values(std::make_pair(0.9, true), std::make_pair(0.45, false)));

// A column in the middle of the room: the follower keeps to the walls
// (the boundary that reaches the grid's edge), never circles the island.
TEST(MissionFollower, KeepsToTheWallsNotTheIsland) {
  OccupancyGrid2D g = makeGrid(9, 7);
  room(g, 0.5, 0.5, 8.5, 6.5);
  fillRect(g, 4.2, 3.2, 4.8, 3.8);  // column
  WallFollowerConfig cfg;
  WallFollower f(cfg, kRobotRadius);
  // Start nearer the column than any wall.
  const auto goals = follow(f, g, Pose2(4.5, 2.6, 0.0), 30);
  ASSERT_GE(goals.size(), 15u);
  for (const auto& c : goals) {
    const double to_column = std::hypot(std::max(0.0, std::abs(c.pose.x - 4.5) - 0.3),
                                        std::max(0.0, std::abs(c.pose.y - 3.5) - 0.3));
    EXPECT_GT(to_column, 1.5) << "goal at (" << c.pose.x << ", " << c.pose.y << ") follows the column";
  }
}

TEST(MissionFollower, NoFreeSpaceIsAClearStatus) {
  OccupancyGrid2D g = makeGrid(3, 3, OccupancyGrid2D::kOccupied);
  WallFollower f(WallFollowerConfig(), kRobotRadius);
  GridAnalysis a(g, kRobotRadius);
  const FollowProposal p = f.propose(a, Pose2(1.5, 1.5, 0));
  EXPECT_EQ(p.status, FollowStatus::NoFreeSpace);
  EXPECT_NE(p.message.find("fits nowhere"), std::string::npos);
  OccupancyGrid2D open = makeGrid(3, 3);
  // Free everywhere but the grid's edge counts as blocked: a boundary exists.
  GridAnalysis b(open, kRobotRadius);
  EXPECT_EQ(f.propose(b, Pose2(1.5, 1.5, 0)).status, FollowStatus::Goal);
}

// --- the end condition -----------------------------------------------------

namespace {
// A square loop of 4 x 4 m driven at 0.1 m steps, `laps` times.
template <class F>
void driveSquare(double laps, F&& at) {
  double odo = 0, t = 0;
  const double side = 4.0;
  const int n = static_cast<int>(laps * 4 * side / 0.1);
  for (int k = 0; k <= n; ++k) {
    const double s = std::fmod(k * 0.1, 4 * side);
    const int e = static_cast<int>(s / side);
    const double u = s - e * side;
    Pose2 p;
    if (e == 0) p = Pose2(u, 0, 0);
    else if (e == 1) p = Pose2(side, u, M_PI / 2);
    else if (e == 2) p = Pose2(side - u, side, M_PI);
    else p = Pose2(0, side - u, -M_PI / 2);
    at(t, p, odo);
    odo += 0.1;
    t += 0.2;
  }
}
}  // namespace

TEST(MissionEndCondition, NeedsBothTheLoopClosureAndThePose) {
  EndConditionConfig cfg;
  cfg.lap_fallback = 0;
  {  // pose back at the start, no SLAM loop closure: not closed
    MixedLoopClosure m(cfg);
    driveSquare(1.3, [&](double t, const Pose2& p, double o) { m.recordBoundaryPose(t, p, o), m.update(t, p, o); });
    EXPECT_FALSE(m.closed());
    EXPECT_GE(m.matchedIndex(), 0);
  }
  {  // a SLAM loop closure half-way round (no earlier pose there): not closed
    MixedLoopClosure m(cfg);
    bool sent = false;
    driveSquare(0.9, [&](double t, const Pose2& p, double o) {
      m.recordBoundaryPose(t, p, o);
      m.update(t, p, o);
      if (!sent && o > 8.0) {
        LoopClosureEvent e;
        e.stamp = t;
        e.pose = p;
        m.onLoopClosure(e);
        sent = true;
      }
    });
    EXPECT_TRUE(sent);
    EXPECT_FALSE(m.closed());
  }
  {  // the loop closure as the robot comes back: closed, within tolerance of the start
    MixedLoopClosure m(cfg);
    double closed_at = -1;
    driveSquare(1.2, [&](double t, const Pose2& p, double o) {
      m.recordBoundaryPose(t, p, o);
      if (o > 16.05 && o < 16.15) {
        LoopClosureEvent e;
        e.stamp = t;
        e.pose = p;
        m.onLoopClosure(e);
      }
      if (m.update(t, p, o) && closed_at < 0) closed_at = o;
    });
    ASSERT_TRUE(m.closed());
    EXPECT_NEAR(closed_at, 16.1, 0.35);
    EXPECT_NE(m.reason().find("mixed loop closure"), std::string::npos);
  }
}

TEST(MissionEndCondition, HeadingAndDistanceTolerances) {
  EndConditionConfig cfg;
  cfg.lap_fallback = 0;
  MixedLoopClosure m(cfg);
  for (int k = 0; k <= 100; ++k) m.recordBoundaryPose(k, Pose2(0.1 * k, 0, 0), 0.1 * k);  // 10 m straight
  LoopClosureEvent e;
  e.stamp = 200;
  e.pose = Pose2(0.2, 0.25, 0.15);  // 0.25 m, 8.6 deg off the pose at x = 0.2
  // Opposite heading / too far / too soon: not the boundary pose.
  MixedLoopClosure m2 = m, m3 = m, m4 = m;
  LoopClosureEvent bad = e;
  bad.pose.yaw = M_PI;
  m2.onLoopClosure(bad);
  EXPECT_FALSE(m2.closed());
  bad = e;
  bad.pose.y = 0.35;
  m3.onLoopClosure(bad);
  EXPECT_FALSE(m3.closed());
  bad = e;
  bad.pose.x = 9.0;  // matches the pose at x = 9, recorded only 1 m of travel earlier
  bad.pose.y = 0;
  m4.onLoopClosure(bad);
  EXPECT_FALSE(m4.closed());
  m.onLoopClosure(e);
  EXPECT_TRUE(m.closed()) << m.reason();
}

TEST(MissionEndCondition, EndsWithoutSlamAfterAnotherStretch) {
  EndConditionConfig cfg;  // lap_fallback 1: one more min_loop_length after the first return
  MixedLoopClosure m(cfg);
  double closed_at = -1;
  driveSquare(2.0, [&](double t, const Pose2& p, double o) {
    m.recordBoundaryPose(t, p, o);
    if (m.update(t, p, o) && closed_at < 0) closed_at = o;
  });
  ASSERT_TRUE(m.closed());
  EXPECT_GT(closed_at, 16.0 + cfg.min_loop_length - 0.5);
  EXPECT_NE(m.reason().find("without SLAM"), std::string::npos);
}

// --- frontiers ---------------------------------------------------------------

TEST(MissionFrontier, ExtractsGroupsAndApproaches) {
  OccupancyGrid2D g = makeGrid(8, 4, OccupancyGrid2D::kUnknown);
  fillRect(g, 0.5, 0.5, 4.0, 3.5, OccupancyGrid2D::kFree);  // known free part, unknown east of x = 4
  fillRect(g, 0.3, 0.3, 4.0, 0.5);
  fillRect(g, 0.3, 3.5, 4.0, 3.7);
  fillRect(g, 0.3, 0.3, 0.5, 3.7);
  GridAnalysis a(g, kRobotRadius);
  FrontierConfig c;
  auto fs = extractFrontiers(a, c);
  ASSERT_EQ(fs.size(), 1u);
  EXPECT_NEAR(fs[0].centroid.x(), 4.0, 0.1);
  EXPECT_NEAR(fs[0].centroid.y(), 2.0, 0.1);
  EXPECT_NEAR(fs[0].size, 3.0, 0.2);
  findApproaches(a, Pose2(1.5, 2.0, 0), c, &fs);
  ASSERT_TRUE(fs[0].approachable) << fs[0].reason;
  EXPECT_LT(std::hypot(fs[0].approach.x - 4.0, fs[0].approach.y - 2.0), c.approach_range);
  EXPECT_NEAR(fs[0].approach.yaw, 0.0, 0.3);  // facing the frontier (east)
}

TEST(MissionFrontier, FrontierBehindANarrowSlitIsNotApproachable) {
  OccupancyGrid2D g = makeGrid(10, 4);
  room(g, 0.5, 0.5, 9.5, 3.5);
  fillRect(g, 4.9, 0.3, 5.1, 3.7);
  fillRect(g, 4.8, 1.8, 5.2, 2.2, OccupancyGrid2D::kFree);  // 0.4 m slit
  fillRect(g, 8.0, 0.5, 9.5, 3.5, OccupancyGrid2D::kUnknown);  // unknown far part, 3 m behind the slit
  GridAnalysis a(g, kRobotRadius);
  FrontierConfig c;
  auto fs = extractFrontiers(a, c);
  ASSERT_FALSE(fs.empty());
  findApproaches(a, Pose2(2.0, 2.0, 0), c, &fs);
  for (const auto& f : fs) {
    if (f.centroid.x() < 7.5) continue;
    EXPECT_FALSE(f.approachable);
    EXPECT_NE(f.reason.find("no approach reachable"), std::string::npos) << f.reason;
  }
}

TEST(MissionFrontier, BlacklistMatchesTheSameFrontierAfterTheMapGrew) {
  OccupancyGrid2D g = makeGrid(6, 4, OccupancyGrid2D::kUnknown);
  fillRect(g, 0.5, 0.5, 3.0, 3.5, OccupancyGrid2D::kFree);
  GridAnalysis a(g, kRobotRadius);
  FrontierConfig c;
  auto fs = extractFrontiers(a, c);
  ASSERT_EQ(fs.size(), 1u);
  FrontierBlacklist bl(c.match_distance);
  bl.add(fs[0], "unreachable", 1.0);
  EXPECT_NE(bl.match(fs[0], a), nullptr);
  // The free part grows by 0.2 m: the frontier moved a little, still the same.
  fillRect(g, 3.0, 0.5, 3.2, 3.5, OccupancyGrid2D::kFree);
  GridAnalysis a2(g, kRobotRadius);
  auto fs2 = extractFrontiers(a2, c);
  ASSERT_FALSE(fs2.empty());
  const BlacklistEntry* e = bl.match(fs2[0], a2);
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->reason, "unreachable");
  // A frontier elsewhere is not.
  OccupancyGrid2D g3 = makeGrid(12, 4, OccupancyGrid2D::kUnknown);
  fillRect(g3, 8.0, 0.5, 11.5, 3.5, OccupancyGrid2D::kFree);
  GridAnalysis a3(g3, kRobotRadius);
  auto fs3 = extractFrontiers(a3, c);
  ASSERT_FALSE(fs3.empty());
  EXPECT_EQ(bl.match(fs3[0], a3), nullptr);
}

// --- whole explorations --------------------------------------------------------

namespace {
ExplorerConfig explorerConfig() {
  ExplorerConfig c;
  c.robot_radius = kRobotRadius;
  return c;
}

// A hall with a free-standing room (island, door on its far side), a room off
// the loop behind a door, a dead-end alcove, and a 0.45 m slit to a sealed room.
OccupancyGrid2D building() {
  OccupancyGrid2D g = makeGrid(20, 12);
  room(g, 0.5, 0.5, 14.5, 8.5);
  // Island room in the hall: x 5..9, y 3..6, door on the north side.
  room(g, 5.0, 3.0, 9.0, 6.0);
  fillRect(g, 6.5, 5.95, 7.5, 6.25, OccupancyGrid2D::kFree);
  // Room off the loop: east, x 14.7..19, y 4..8, door at y 6..7.
  room(g, 14.7, 3.0, 19.3, 8.0);
  fillRect(g, 14.4, 6.0, 14.8, 7.0, OccupancyGrid2D::kFree);
  // Sealed room south behind a 0.45 m slit: x 2..6, y 8.7..11.5.
  room(g, 2.0, 8.7, 6.0, 11.5);
  fillRect(g, 3.8, 8.45, 4.25, 8.75, OccupancyGrid2D::kFree);
  return g;
}
}  // namespace

TEST(MissionExplorer, ExploresIslandsAndRoomsOffTheLoop) {
  const OccupancyGrid2D truth = building();
  const Pose2 start(2.0, 2.0, 0.0);
  TeleportRun run(truth, start, 6.0);
  Explorer ex(explorerConfig());
  GridPlanner planner;
  run.explore(ex, planner, 600);
  EXPECT_EQ(ex.outcome(), ExploreOutcome::Explored) << ex.summary();
  EXPECT_FALSE(ex.loopReason().empty()) << "the wall-following loop never closed";
  EXPECT_GE(run.exploredShare(start), 0.99) << ex.summary();
  // The island room's inside and the east room were visited.
  GridAnalysis a(run.live, kRobotRadius);
  Cell c;
  ASSERT_TRUE(a.cellOf({7.0, 4.5}, &c));
  EXPECT_TRUE(a.isFree(c.x(), c.y()));
  ASSERT_TRUE(a.cellOf({17.0, 5.5}, &c));
  EXPECT_TRUE(a.isFree(c.x(), c.y()));
  // The sealed room behind the slit is what is left: blacklisted with a reason.
  bool slit = false;
  for (const auto& e : ex.blacklist().entries()) slit |= e.centroid.y() > 8.4 && !e.reason.empty();
  EXPECT_TRUE(slit) << ex.summary();
}

TEST(MissionExplorer, BudgetsEndTheExplorationAndSayWhatIsLeft) {
  const OccupancyGrid2D truth = building();
  const Pose2 start(2.0, 2.0, 0.0);
  {
    TeleportRun run(truth, start);
    ExplorerConfig c = explorerConfig();
    c.budget.max_distance = 15.0;
    Explorer ex(c);
    GridPlanner planner;
    run.explore(ex, planner);
    EXPECT_EQ(ex.outcome(), ExploreOutcome::BudgetDistance);
    EXPECT_LT(run.odometer, 15.0 + 8.0);  // stops at the first goal after the budget
    EXPECT_NE(ex.summary().find("left:"), std::string::npos) << ex.summary();
    EXPECT_NE(ex.summary().find("open ("), std::string::npos) << ex.summary();  // lists the open frontiers
  }
  {
    TeleportRun run(truth, start);
    ExplorerConfig c = explorerConfig();
    c.budget.max_time = 20.0;
    Explorer ex(c);
    GridPlanner planner;
    run.explore(ex, planner);
    EXPECT_EQ(ex.outcome(), ExploreOutcome::BudgetTime);
    EXPECT_NE(ex.summary().find("time budget"), std::string::npos);
  }
}

TEST(MissionExplorer, NoFreeSpaceAtTheStartIsAClearOutcome) {
  OccupancyGrid2D g = makeGrid(4, 4);
  room(g, 0.5, 0.5, 3.5, 3.5);
  fillRect(g, 0.5, 0.5, 3.5, 3.5);  // filled in
  Explorer ex(explorerConfig());
  GridPlanner planner;
  ex.setMap(g);
  planner.setMap(g);
  const ExploreStep s = ex.next(0, Pose2(2, 2, 0), 0, planner);
  EXPECT_EQ(s.kind, ExploreStep::Done);
  EXPECT_EQ(ex.outcome(), ExploreOutcome::NoFreeSpace);
  EXPECT_NE(ex.summary().find("fits nowhere"), std::string::npos);
}

// A planner that refuses everything: the explorer skips, gives up following,
// blacklists every frontier with the planner's reason and ends - never hangs.
class RefusingPlanner : public GoalPlanner {
 public:
  void setMap(const OccupancyGrid2D&) override {}
  bool isFree(const Pose2&) const override { return true; }
  PlanAttempt plan(const Pose2&, const Pose2&) override {
    ++calls;
    PlanAttempt r;
    r.status = "no_path_found";
    r.message = "refused by the test";
    return r;
  }
  int calls = 0;
};

TEST(MissionExplorer, AnUnreachableEverythingEndsWithReasons) {
  OccupancyGrid2D truth = makeGrid(8, 6);
  room(truth, 0.5, 0.5, 7.5, 5.5);
  TeleportRun run(truth, Pose2(2, 2, 0), 3.0);  // a short range leaves frontiers
  Explorer ex(explorerConfig());
  RefusingPlanner planner;
  ex.setMap(run.live);
  int steps = 0;
  for (; steps < 500; ++steps) {
    const ExploreStep s = ex.next(run.t, run.pose, 0, planner);
    ASSERT_NE(s.kind, ExploreStep::Drive);
    if (s.kind == ExploreStep::Done) break;
    run.t += 1;
  }
  EXPECT_LT(steps, 500) << "never ended";
  EXPECT_EQ(ex.outcome(), ExploreOutcome::Explored);
  ASSERT_FALSE(ex.blacklist().entries().empty());
  for (const auto& e : ex.blacklist().entries()) EXPECT_NE(e.reason.find("no_path_found"), std::string::npos);
  EXPECT_NE(ex.summary().find("blacklisted"), std::string::npos);
}

// The map changes under the mission (a new obstacle on the boundary ahead,
// the room grows): the follower re-anchors and keeps proposing valid goals.
TEST(MissionExplorer, MapChangingUnderTheFollower) {
  OccupancyGrid2D g = makeGrid(10, 6);
  room(g, 0.5, 0.5, 9.5, 5.5);
  WallFollower f(WallFollowerConfig(), kRobotRadius);
  Pose2 pose(2.0, 1.5, 0.0);
  {
    GridAnalysis a(g, kRobotRadius);
    const FollowProposal p = f.propose(a, pose);
    ASSERT_EQ(p.status, FollowStatus::Goal);
    f.accept(p.candidates[0]);
    pose = p.candidates[0].pose;
  }
  // A crate appears right on the anchor's boundary.
  const Eigen::Vector2d anchor = GridAnalysis(g, kRobotRadius).center(f.anchor());
  fillRect(g, anchor.x() - 0.3, 0.5, anchor.x() + 0.6, anchor.y() + 0.3);
  GridAnalysis a(g, kRobotRadius);
  const FollowProposal p = f.propose(a, pose);
  ASSERT_EQ(p.status, FollowStatus::Goal) << p.message;
  Cell c;
  ASSERT_TRUE(a.cellOf({p.candidates[0].pose.x, p.candidates[0].pose.y}, &c));
  EXPECT_TRUE(a.fits(c));
}
