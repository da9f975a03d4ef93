// Footprint collision checking: exact distance transform, the footprint
// from the URDF, circle cover, exact polygon-versus-cells test against a
// brute-force reference, certified continuous checks along curves.
#include <gtest/gtest.h>

#include <random>

#include "planning_test_util.h"
#include "robobim/planning/collision.h"
#include "robobim/planning/steering.h"

using namespace robobim;
using namespace robobim::planning;
using namespace planning_test;

TEST(DistanceFieldTest, MatchesBruteForceIncludingTheBorder) {
  std::mt19937 rng(3);
  const int w = 37, h = 23;
  std::vector<uint8_t> obs(w * h, 0);
  for (auto& o : obs) o = (rng() % 100) < 7;
  const double res = 0.05;
  const DistanceField f(w, h, res, obs);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      // Outside the grid counts as obstacle: the nearest border cell is one
      // step beyond the edge.
      double best = std::min({i + 1.0, j + 1.0, double(w - i), double(h - j)});
      for (int q = 0; q < h; ++q)
        for (int p = 0; p < w; ++p)
          if (obs[q * w + p]) best = std::min(best, std::hypot(p - i, q - j));
      ASSERT_NEAR(f.distance(i, j), best * res, 1e-5) << i << "," << j;
      const Eigen::Vector2i n = f.nearestObstacle(i, j);
      ASSERT_NEAR(std::hypot(n.x() - i, n.y() - j) * res, best * res, 1e-5);
      const bool outside = n.x() < 0 || n.y() < 0 || n.x() >= w || n.y() >= h;
      ASSERT_TRUE(outside || obs[n.y() * w + n.x()]) << "nearest is not an obstacle";
    }
  EXPECT_EQ(f.distance(-1, 0), 0.f);
}

TEST(FootprintTest, ComesFromTheUrdfCollisionBoxes) {
  const auto model = robot();
  const Footprint fp = Footprint::fromRobotModel(model);
  // The hull of the footprint boxes, not a circle and not centred on base_link.
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (const auto& b : model.footprintBoxes()) {
    xmin = std::min(xmin, b.center.x() - b.half_extent.x());
    xmax = std::max(xmax, b.center.x() + b.half_extent.x());
    ymin = std::min(ymin, b.center.y() - b.half_extent.y());
    ymax = std::max(ymax, b.center.y() + b.half_extent.y());
  }
  ASSERT_EQ(fp.polygon().size(), 4u);
  for (const auto& p : fp.polygon()) {
    EXPECT_TRUE(std::abs(p.x() - xmin) < 1e-9 || std::abs(p.x() - xmax) < 1e-9);
    EXPECT_TRUE(std::abs(p.y() - ymin) < 1e-9 || std::abs(p.y() - ymax) < 1e-9);
  }
  EXPECT_GT(xmax, -xmin + 0.3) << "base_link (rear axle) is not at the footprint centre";
  EXPECT_NEAR(fp.maxRadius(), std::hypot(xmax, std::max(-ymin, ymax)), 1e-9);
  EXPECT_NEAR(fp.inscribedCircle().radius, 0.5 * (ymax - ymin), 1e-9);
}

TEST(FootprintTest, CircleCoverContainsPolygonAndInflationContainsMinkowskiSum) {
  const Footprint fp = Footprint::fromRobotModel(robot());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  auto inside = [](const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
    for (size_t k = 0; k < poly.size(); ++k) {
      const Eigen::Vector2d e = poly[(k + 1) % poly.size()] - poly[k];
      if (e.x() * (p.y() - poly[k].y()) - e.y() * (p.x() - poly[k].x()) < -1e-12) return false;
    }
    return true;
  };
  auto distToPoly = [](const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
    double d = 1e9;
    for (size_t k = 0; k < poly.size(); ++k) {
      const Eigen::Vector2d a = poly[k], b = poly[(k + 1) % poly.size()];
      const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      d = std::min(d, (a + t * (b - a) - p).norm());
    }
    return d;
  };
  const Footprint inflated = fp.inflated(0.05);
  int in = 0;
  for (int k = 0; k < 20000; ++k) {
    const Eigen::Vector2d p(u(rng), u(rng));
    if (inside(fp.polygon(), p)) {
      ++in;
      bool covered = false;
      for (const auto& c : fp.coverCircles()) covered |= (p - c.center).norm() <= c.radius + 1e-12;
      ASSERT_TRUE(covered) << p.transpose();
    } else if (distToPoly(fp.polygon(), p) <= 0.05) {
      ASSERT_TRUE(inside(inflated.polygon(), p)) << p.transpose();
    }
  }
  EXPECT_GT(in, 1000);
  for (const auto& c : fp.coverCircles())
    EXPECT_LE(c.radius, fp.inscribedCircle().radius + 0.016) << "cover sticks out too far";
}

TEST(CollisionTest, AgreesWithBruteForceOnRandomGridsAndPoses) {
  const Footprint fp = Footprint::fromRobotModel(robot());
  std::mt19937 rng(11);
  for (int trial = 0; trial < 4; ++trial) {
    OccupancyGrid2D g = makeGrid(80, 60);
    for (int k = 0; k < 25; ++k) {
      const int i = rng() % 80, j = rng() % 60;
      g.at(i, j) = (k % 5 == 0) ? -1 : 100;
    }
    CollisionOptions opt;
    opt.margin = 0.02;
    const CollisionChecker cc(g, fp, opt);
    const auto inflated = cc.inflatedFootprint().polygon();
    std::uniform_real_distribution<double> ux(0.3, 3.7), uy(0.3, 2.7), ua(-M_PI, M_PI);
    int hits = 0, misses = 0;
    for (int k = 0; k < 1500; ++k) {
      const Pose2 p(ux(rng), uy(rng), ua(rng));
      const bool ref = bruteForceHits(g, inflated, p);
      ASSERT_EQ(!cc.isFree(p), ref) << "pose " << p.x << " " << p.y << " " << p.yaw;
      ASSERT_EQ(!cc.isFreeExact(p, false), bruteForceHits(g, fp.polygon(), p));
      (ref ? hits : misses)++;
      // The lower bound never claims clearance the footprint does not have.
      if (cc.clearanceLowerBound(p) > 0) {
        ASSERT_FALSE(bruteForceHits(g, fp.polygon(), p));
      }
    }
    EXPECT_GT(hits, 100);
    EXPECT_GT(misses, 100);
  }
}

TEST(CollisionTest, OrientedFootprintIsNotCentredOnBaseLink) {
  const Footprint fp = Footprint::fromRobotModel(robot());
  OccupancyGrid2D g = makeGrid(100, 100);
  // One obstacle cell 0.55 m ahead of base_link at (2.5, 2.5): inside the
  // footprint when facing it (front overhang 0.75 m), clear when facing away
  // (rear overhang 0.15 m + margin).
  fillRect(g, 3.01, 2.46, 3.09, 2.54);  // cells [3.0, 3.1] x [2.45, 2.55]
  const CollisionChecker cc(g, fp);
  EXPECT_FALSE(cc.isFree(Pose2(2.5, 2.5, 0.0)));
  EXPECT_TRUE(cc.isFree(Pose2(2.5, 2.5, M_PI)));
  EXPECT_TRUE(cc.isFree(Pose2(2.5, 2.5, M_PI / 2)));  // sideways: 0.31 m half width
  EXPECT_GT(cc.clearance(Pose2(2.5, 2.5, M_PI)), 0.3);
  EXPECT_EQ(cc.clearance(Pose2(2.5, 2.5, 0.0)), 0.0);
}

TEST(CollisionTest, UnknownCellsAndThresholdFollowOptions) {
  const Footprint fp = Footprint::fromRobotModel(robot());
  OccupancyGrid2D g = makeGrid(80, 80);
  fillRect(g, 1.0, 1.0, 2.0, 2.0, -1);
  fillRect(g, 0.0, 2.5, 3.0, 3.0, 40);
  CollisionOptions o;
  const Pose2 on_unknown(1.3, 1.5, 0.0), on_forty(1.3, 2.7, 0.0);
  EXPECT_FALSE(CollisionChecker(g, fp, o).isFree(on_unknown));
  EXPECT_TRUE(CollisionChecker(g, fp, o).isFree(on_forty));
  o.unknown_is_obstacle = false;
  EXPECT_TRUE(CollisionChecker(g, fp, o).isFree(on_unknown));
  o.occupied_threshold = 40;
  EXPECT_FALSE(CollisionChecker(g, fp, o).isFree(on_forty));
}

TEST(CollisionTest, RotatedGridOrigin) {
  const Footprint fp = Footprint::fromRobotModel(robot());
  // Grid frame rotated by +90 deg and shifted: the grid's x axis is the map's y axis.
  OccupancyGrid2D g = makeGrid(80, 80, 0.05, 0, Pose2(10.0, 0.0, M_PI / 2));
  fillRect(g, 1.9, 1.9, 2.1, 2.1);  // grid (2, 2) = map (8, 2)
  const CollisionChecker cc(g, fp);
  const Pose2 in_grid(2.0, 2.0, 0.0);
  const Pose2 m = cc.toMap(in_grid);
  EXPECT_NEAR(m.x, 8.0, 1e-9);
  EXPECT_NEAR(m.y, 2.0, 1e-9);
  EXPECT_FALSE(cc.isFree(Pose2(8.0, 1.8, M_PI / 2)));  // footprint over the obstacle
  EXPECT_TRUE(cc.isFree(Pose2(8.0, 2.4, M_PI / 2)));   // obstacle 0.4 m behind base_link
  EXPECT_FALSE(cc.isFree(Pose2(20.0, 2.0, 0.0)));      // outside the grid
}

TEST(CollisionTest, CurveCheckCatchesObstaclesBetweenSparseSamples) {
  const Footprint fp = Footprint::fromRobotModel(robot());
  OccupancyGrid2D g = makeGrid(120, 60);
  // A single obstacle cell that only the middle of a 3 m drive clips with
  // the front-left corner.
  fillRect(g, 3.26, 1.81, 3.29, 1.84);
  const CollisionChecker cc(g, fp);
  SteeringFunction steer(1.2, true);
  const SteeringPath c = steer.connect(Pose2(1.0, 1.5, 0.0), Pose2(4.0, 1.5, 0.0));
  ASSERT_NEAR(c.length(), 3.0, 1e-9);
  EXPECT_TRUE(cc.isFree(c.at(0)));
  EXPECT_TRUE(cc.isFree(c.at(3.0)));
  EXPECT_FALSE(cc.isCurveFree([&](double s) { return c.at(s); }, c.length(), 1 / 1.2));
  const double free = cc.freeLength([&](double s) { return c.at(s); }, c.length(), 1 / 1.2);
  EXPECT_GT(free, 1.0);
  EXPECT_LT(free, 2.6);  // stops before the corner (x = base + 0.77) reaches the cell
}

TEST(CollisionTest, CertifiedCurvesNeverTouchObstaclesWhenSampledDensely) {
  const Footprint fp = Footprint::fromRobotModel(robot());
  std::mt19937 rng(17);
  OccupancyGrid2D g = makeGrid(120, 120);
  for (int k = 0; k < 20; ++k) g.at(rng() % 120, rng() % 120) = 100;
  const CollisionChecker cc(g, fp);
  SteeringFunction steer(1.14, true);
  std::uniform_real_distribution<double> u(1.0, 5.0), ua(-M_PI, M_PI);
  int certified = 0;
  for (int k = 0; k < 400; ++k) {
    const Pose2 a(u(rng), u(rng), ua(rng)), b(u(rng), u(rng), ua(rng));
    const SteeringPath c = steer.connect(a, b);
    if (!cc.isCurveFree([&](double s) { return c.at(s); }, c.length(), 1 / 1.14)) continue;
    ++certified;
    for (double s = 0; s <= c.length(); s += 0.002)
      ASSERT_FALSE(bruteForceHits(g, fp.polygon(), c.at(s))) << "certified curve collides at s=" << s;
  }
  EXPECT_GT(certified, 20);
}

TEST(CollisionTest, FreeSpaceAndErrors) {
  const Footprint fp = Footprint::fromRobotModel(robot());
  EXPECT_FALSE(CollisionChecker(makeGrid(50, 50, 0.05, 100), fp).hasFreeSpace());
  OccupancyGrid2D pocket = makeGrid(50, 50, 0.05, 100);
  fillRect(pocket, 1.0, 1.0, 1.4, 1.4, 0);  // 0.4 m pocket: smaller than the 0.62 m footprint
  EXPECT_FALSE(CollisionChecker(pocket, fp).hasFreeSpace());
  EXPECT_TRUE(CollisionChecker(makeGrid(50, 50), fp).hasFreeSpace());
  CollisionOptions bad;
  bad.margin = 0;
  EXPECT_THROW(CollisionChecker(makeGrid(10, 10), fp, bad), std::invalid_argument);
  OccupancyGrid2D broken = makeGrid(10, 10);
  broken.data.pop_back();
  EXPECT_THROW(CollisionChecker(broken, fp), std::invalid_argument);
}
