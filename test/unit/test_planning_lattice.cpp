// State lattice: primitives generated from the kinematic model end exactly
// on lattice states, respect the turning radius, and their swept cells are
// a sound collision test; the search finds collision-free paths.
#include <gtest/gtest.h>

#include <random>

#include "planning_test_util.h"
#include "robobim/planning/lattice.h"

using namespace robobim;
using namespace robobim::planning;
using namespace planning_test;

namespace {

LatticeOptions options(double res = 0.05, double radius = 1.14) {
  LatticeOptions o;
  o.resolution = res;
  o.turning_radius = radius;
  return o;
}

}  // namespace

TEST(LatticeTest, SixteenGridAlignedHeadings) {
  EXPECT_EQ(StateLattice::kHeadings, 16);
  EXPECT_NEAR(StateLattice::headingAngle(0), 0.0, 1e-12);
  EXPECT_NEAR(StateLattice::headingAngle(1), std::atan2(1, 2), 1e-12);
  EXPECT_NEAR(StateLattice::headingAngle(4), M_PI / 2, 1e-12);
  EXPECT_NEAR(StateLattice::headingAngle(8), M_PI, 1e-12);
  for (int h = 0; h < 16; ++h) {
    EXPECT_EQ(StateLattice::nearestHeading(StateLattice::headingAngle(h) + 0.05), h);
    EXPECT_EQ(StateLattice::headingAngle(h + 16), StateLattice::headingAngle(h));
  }
}

TEST(LatticeTest, PrimitivesEndOnLatticeStatesAndRespectTheRadius) {
  for (double res : {0.05, 0.1}) {
    for (double radius : {1.14, 2.0}) {
      const StateLattice lat(options(res, radius));
      for (int h = 0; h < StateLattice::kHeadings; ++h) {
        const auto& prims = lat.primitives(h);
        ASSERT_GE(prims.size(), 10u) << "heading " << h;
        int straight = 0, turns = 0, reverse = 0;
        for (const auto& p : prims) {
          EXPECT_EQ(p.start_heading, h);
          const Pose2 end = p.curve.end();
          EXPECT_NEAR(end.x, p.dx * res, 1e-6);
          EXPECT_NEAR(end.y, p.dy * res, 1e-6);
          EXPECT_NEAR(wrapAngle(end.yaw - StateLattice::headingAngle(p.end_heading)), 0.0, 1e-6);
          EXPECT_NEAR(wrapAngle(p.curve.start.yaw - StateLattice::headingAngle(h)), 0.0, 1e-12);
          EXPECT_LE(p.max_curvature, 1.0 / radius + 1e-12);
          for (const auto& seg : p.curve.segments) {
            EXPECT_EQ(seg.length < 0, p.reverse) << "a primitive drives in one direction";
          }
          const int dh = (p.end_heading - h + 16) % 16;
          EXPECT_TRUE(dh == 0 || dh == 1 || dh == 2 || dh == 14 || dh == 15);
          straight += dh == 0;
          turns += dh != 0;
          reverse += p.reverse;
        }
        EXPECT_GE(straight, 4);
        EXPECT_GE(turns, 8);
        EXPECT_EQ(reverse * 2, static_cast<int>(prims.size()));
      }
    }
  }
}

TEST(LatticeTest, PrimitivesFollowTheRobotParameters) {
  const StateLattice tight(options(0.05, 1.0)), wide(options(0.05, 2.0));
  auto turnLength = [](const StateLattice& l) {
    for (const auto& p : l.primitives(0))
      if (!p.reverse && p.end_heading == 2) return p.length;
    return 0.0;
  };
  EXPECT_GT(turnLength(wide), turnLength(tight) * 1.5);
  LatticeOptions fwd = options();
  fwd.allow_reverse = false;
  for (const auto& p : StateLattice(fwd).primitives(3)) EXPECT_FALSE(p.reverse);
}

TEST(LatticeTest, SweptCellsAreASoundCollisionTest) {
  const Footprint fp = Footprint::fromRobotModel(robot());
  std::mt19937 rng(9);
  OccupancyGrid2D g = makeGrid(140, 140);
  for (int k = 0; k < 30; ++k) g.at(rng() % 140, rng() % 140) = 100;
  auto cc = std::make_shared<CollisionChecker>(g, fp);
  auto lat = std::make_shared<StateLattice>(options());
  lat->bindFootprint(*cc);
  const LatticePlanner lp(cc, lat, LatticeSearchOptions());
  int free = 0, blocked = 0;
  for (int k = 0; k < 80; ++k) {
    const int i = 40 + rng() % 60, j = 40 + rng() % 60, h = rng() % 16;
    for (const auto& p : lat->primitives(h)) {
      const bool ok = lp.primitiveFree(p, i, j);
      (ok ? free : blocked)++;
      if (!ok) continue;
      const Pose2 origin((i + 0.5) * 0.05, (j + 0.5) * 0.05, 0);
      for (double s = 0; s <= p.length; s += 0.005) {
        const Pose2 q = p.curve.at(s);
        ASSERT_FALSE(bruteForceHits(g, fp.polygon(), Pose2(origin.x + q.x, origin.y + q.y, q.yaw)))
            << "primitive judged free collides";
      }
    }
  }
  EXPECT_GT(free, 80);
  EXPECT_GT(blocked, 80);
  EXPECT_THROW(StateLattice(options(0.1)).bindFootprint(*cc), std::invalid_argument);
}

TEST(LatticeTest, SearchFindsACollisionFreePathAroundACorner) {
  // L-shaped 1.6 m corridor: east along y in [0.2, 1.8], then north along x in [6.2, 7.8].
  OccupancyGrid2D g = makeGrid(170, 170, 0.05, 100);
  fillRect(g, 0.2, 0.2, 7.8, 1.8, 0);
  fillRect(g, 6.2, 0.2, 7.8, 8.3, 0);
  const Footprint fp = Footprint::fromRobotModel(robot());
  auto cc = std::make_shared<CollisionChecker>(g, fp);
  auto lat = std::make_shared<StateLattice>(options());
  lat->bindFootprint(*cc);
  LatticeSearchOptions so;
  so.corridor_radius = 3.0;
  const LatticePlanner lp(cc, lat, so);
  const Pose2 start(0.6, 1.0, 0.0), goal(7.0, 7.0, M_PI / 2);
  const std::vector<Pose2> guide = {start, Pose2(7.0, 1.0, M_PI / 4), goal};
  const auto r = lp.plan(start, goal, guide, std::chrono::steady_clock::now() + std::chrono::seconds(20));
  ASSERT_TRUE(r.found) << r.failure;
  ASSERT_GE(r.path.size(), 2u);
  EXPECT_NEAR(r.path.front().pose.x, start.x, 1e-6);
  EXPECT_NEAR(r.path.front().pose.yaw, start.yaw, 1e-6);
  EXPECT_NEAR(r.path.back().pose.x, goal.x, 1e-6);
  EXPECT_NEAR(r.path.back().pose.y, goal.y, 1e-6);
  EXPECT_NEAR(wrapAngle(r.path.back().pose.yaw - goal.yaw), 0.0, 1e-6);
  for (size_t k = 0; k < r.edges.size(); ++k)
    for (double s = 0; s <= r.edges[k].length(); s += 0.01)
      ASSERT_FALSE(bruteForceHits(g, fp.polygon(), r.edges[k].at(s)));
  double kmax = 0;
  for (const auto& p : r.path) kmax = std::max(kmax, std::abs(p.curvature));
  EXPECT_LE(kmax, 1.0 / 1.14 + 1e-9);
  EXPECT_LE(pathLength(r.path), 1.25 * (6.4 + 6.0));
}

TEST(LatticeTest, ShortcutStraightensAZigzag) {
  OccupancyGrid2D g = makeGrid(200, 100);
  const Footprint fp = Footprint::fromRobotModel(robot());
  const CollisionChecker cc(g, fp);
  SteeringFunction steer(1.14, true);
  std::vector<Pose2> keys;
  std::vector<SteeringPath> edges;
  for (int k = 0; k <= 6; ++k) keys.emplace_back(1.0 + k, 2.5 + ((k % 2) ? 0.3 : 0.0), 0.0);
  for (size_t k = 0; k + 1 < keys.size(); ++k) edges.push_back(steer.connectForward(keys[k], keys[k + 1]));
  double before = 0;
  for (const auto& e : edges) before += e.length();
  const auto sm = shortcutPath(keys, edges, steer, cc, 0.05,
                               std::chrono::steady_clock::now() + std::chrono::seconds(10));
  EXPECT_LT(sm.edges.size(), edges.size());
  EXPECT_LT(pathLength(sm.path), before - 0.1);
  EXPECT_NEAR(sm.path.back().pose.x, keys.back().x, 1e-9);
  EXPECT_EQ(countCusps(sm.path), 0);
}
