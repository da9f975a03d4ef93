// Step 2 of the mission: the scan-parameter table, wall segments and island
// contours, waypoint offsets at the optimal distance, the closest feasible
// distance where it cannot be kept (with its cost), static points for what
// no pass reaches, the tour order, planning the legs.
#include <gtest/gtest.h>

#include "mission_test_util.h"
#include "robobim/mission/scan_plan.h"

#include <algorithm>
#include <random>

using namespace mission_test;

namespace {

// Optimum at 1.5 m: density falls with distance, uniformity peaks at 1.5 m.
ScanParameterTable table() {
  ScanParameterTable t;
  const double ds[] = {0.5, 1.0, 1.5, 2.0, 3.0};
  const double us[] = {0.70, 0.85, 0.95, 0.90, 0.80};
  for (int k = 0; k < 5; ++k) {
    ScanParameterEntry e;
    e.wall_distance = ds[k];
    e.speed = 0.2 + 0.1 * k;
    e.gimbal_rate = 0.5;
    e.sweep_min = -1.0;
    e.sweep_max = 1.0;
    e.density = 40000 / (ds[k] * ds[k]);
    e.uniformity = us[k];
    e.coverage = 1.0;
    e.feasible = true;
    t.add(e);
  }
  return t;
}

ScanPlanConfig config() {
  ScanPlanConfig c;
  c.robot_radius = kRobotRadius;
  return c;
}

// The face segment nearest to a point and parallel to a direction.
const WallSegment* findSegment(const ScanPlan& p, const Eigen::Vector2d& on, double tol = 0.15) {
  for (const auto& s : p.segments) {
    const Eigen::Vector2d ab = s.b - s.a;
    const double t = std::clamp((on - s.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    if ((s.a + t * ab - on).norm() < tol) return &s;
  }
  return nullptr;
}

}  // namespace

TEST(MissionScanTable, OptimumInterpolationAndYamlRoundTrip) {
  const ScanParameterTable t = table();
  EXPECT_NEAR(t.optimum().wall_distance, 1.5, 1e-12);
  const ScanParameterEntry e = t.at(1.25);
  EXPECT_NEAR(e.uniformity, 0.90, 1e-9);
  EXPECT_NEAR(e.density, 0.5 * (40000 / 1.0 + 40000 / 2.25), 1e-6);
  EXPECT_NEAR(t.at(6.0).density, 40000 / 9.0 * (3.0 / 6.0) * (3.0 / 6.0), 1e-6);
  const ScanParameterTable u = ScanParameterTable::fromYaml(t.toYaml());
  ASSERT_EQ(u.entries().size(), t.entries().size());
  for (size_t k = 0; k < u.entries().size(); ++k) {
    EXPECT_NEAR(u.entries()[k].wall_distance, t.entries()[k].wall_distance, 1e-9);
    EXPECT_NEAR(u.entries()[k].density, t.entries()[k].density, 1e-3);
  }
  // An infeasible best loses to a feasible one.
  ScanParameterTable v = t;
  ScanParameterEntry best = t.optimum();
  best.wall_distance = 1.7;
  best.uniformity = 0.99;
  best.feasible = false;
  v.add(best);
  EXPECT_NEAR(v.optimum().wall_distance, 1.5, 1e-12);
  // Bad files name the entry.
  try {
    ScanParameterTable::fromYaml("entries:\n  - {wall_distance: 1.0, speed: 0.3, gimbal_rate: 0, density: 1, uniformity: 1, colour: red}\n",
                                 "t.yaml");
    FAIL();
  } catch (const std::exception& ex) {
    EXPECT_NE(std::string(ex.what()).find("t.yaml:2"), std::string::npos) << ex.what();
    EXPECT_NE(std::string(ex.what()).find("colour"), std::string::npos) << ex.what();
  }
  EXPECT_THROW(ScanParameterTable::fromYaml("entries:\n  - {wall_distance: 1.0, gimbal_rate: 0, density: 1, uniformity: 1}\n"),
               std::runtime_error);
}

TEST(MissionScanPlan, SegmentsOfARoomAndTheIslandContour) {
  OccupancyGrid2D g = makeGrid(9, 7);
  room(g, 0.5, 0.5, 8.5, 6.5);
  fillRect(g, 4.0, 3.0, 5.0, 4.0);  // a 1 m square column
  GridAnalysis a(g, kRobotRadius);
  double ignored = 0;
  const auto segs = extractWallSegments(a, Pose2(2, 2, 0), config(), &ignored);
  double outer = 0, island = 0;
  int n_island = 0;
  for (const auto& s : segs) {
    (s.island ? island : outer) += s.length;
    n_island += s.island;
    // The normal points into free space.
    Cell c;
    ASSERT_TRUE(a.cellOf(0.5 * (s.a + s.b) + 0.2 * s.normal, &c));
    EXPECT_TRUE(a.isFree(c.x(), c.y()));
  }
  EXPECT_NEAR(outer, 2 * (8.0 + 6.0), 0.6);
  EXPECT_NEAR(island, 4 * 1.0, 0.4);
  EXPECT_GE(n_island, 4);
  EXPECT_LT(ignored, 0.5);
}

// Waypoints at the optimal distance from each wall, heading along it.
TEST(MissionScanPlan, WaypointsAtTheOptimalOffset) {
  OccupancyGrid2D g = makeGrid(9, 7);
  room(g, 0.5, 0.5, 8.5, 6.5);
  GridAnalysis a(g, kRobotRadius);
  const ScanPlan p = planScan(a, Pose2(2, 2, 0), table(), config());
  ASSERT_FALSE(p.waypoints.empty());
  const WallSegment* south = findSegment(p, {4.5, 0.5});
  ASSERT_NE(south, nullptr);
  int on_south = 0;
  for (const auto& w : p.waypoints) {
    const WallSegment& s = p.segments[w.segment];
    if (&s != south) continue;
    ++on_south;
    EXPECT_NEAR(w.pose.y, 0.5 + 1.5, 0.06);
    EXPECT_NEAR(w.wall_distance, 1.5, 1e-9);
    EXPECT_EQ(w.note, "optimum");
    EXPECT_NEAR(std::abs(wrapAngle(w.pose.yaw)), 0.0, 0.05);  // along the wall
    EXPECT_NEAR(w.speed, table().optimum().speed, 1e-9);
    EXPECT_NEAR(w.gimbal_rate, 0.5, 1e-9);
  }
  EXPECT_GE(on_south, 9);  // 8 m wall less the corners, where the east / west passes are too close
  EXPECT_GT(p.optimum_kept, 0.9);
  EXPECT_GT(p.predicted_coverage, 0.97);
  EXPECT_TRUE(p.unscanned.empty());
}

// A 1.4 m corridor: 1.5 m from one wall cannot be kept; the closest feasible
// distance (1.4 - robot radius) is used and its cost recorded.
TEST(MissionScanPlan, FallbackToTheClosestFeasibleDistanceInANarrowCorridor) {
  OccupancyGrid2D g = makeGrid(12, 8);
  room(g, 0.5, 0.5, 6.0, 7.5);           // a room
  fillRect(g, 6.0, 3.0, 11.5, 3.2);      // corridor east: y 3.2 .. 4.6, x 6 .. 11.5
  fillRect(g, 6.0, 4.6, 11.5, 4.8);
  fillRect(g, 11.5, 3.0, 11.7, 4.8);
  fillRect(g, 5.9, 3.2, 6.3, 4.6, OccupancyGrid2D::kFree);
  fillRect(g, 6.0, 0.3, 11.9, 3.0, OccupancyGrid2D::kUnknown);
  fillRect(g, 6.0, 4.8, 11.9, 7.7, OccupancyGrid2D::kUnknown);
  GridAnalysis a(g, kRobotRadius);
  const ScanPlan p = planScan(a, Pose2(2, 2, 0), table(), config());
  const WallSegment* corridor_south = findSegment(p, {9.0, 3.2});
  ASSERT_NE(corridor_south, nullptr);
  int n = 0;
  for (const auto& w : p.waypoints) {
    if (&p.segments[w.segment] != corridor_south || w.static_point) continue;
    if (w.along < 1.0) continue;  // near the corridor's mouth the room is wide
    ++n;
    EXPECT_LT(w.wall_distance, 1.4 - kRobotRadius + 0.06);
    EXPECT_GT(w.wall_distance, 1.4 - kRobotRadius - 0.15);
    EXPECT_GT(w.uniformity_loss, 0.0);  // closer than the optimum: denser but less uniform
    EXPECT_NE(w.note.find("closest feasible distance"), std::string::npos) << w.note;
    // Predicted figures are the table's at the distance used.
    EXPECT_NEAR(w.predicted_density, table().at(w.wall_distance).density, 1e-6);
  }
  EXPECT_GE(n, 5);
  EXPECT_LT(p.optimum_kept, 1.0);
}

// Every segment's length is scanned by a pass, seen from a static point, or
// listed as unscannable: nothing visible is dropped silently.
void expectEverySurfaceAccountedFor(const ScanPlan& p) {
  for (size_t si = 0; si < p.segments.size(); ++si) {
    std::vector<std::pair<double, double>> iv;
    for (const auto& w : p.waypoints)
      if (w.segment == static_cast<int>(si)) iv.push_back({w.covers_from, w.covers_to});
    const WallSegment& s = p.segments[si];
    const Eigen::Vector2d u = (s.b - s.a) / s.length;
    for (const auto& us : p.unscanned)
      if (us.segment == static_cast<int>(si)) iv.push_back({(us.from - s.a).dot(u), (us.to - s.a).dot(u)});
    std::sort(iv.begin(), iv.end());
    double reach = 0;
    for (const auto& x : iv)
      if (x.first <= reach + 1e-6) reach = std::max(reach, x.second);
    EXPECT_GE(reach, s.length - 1e-6) << "segment " << si << " (" << s.a.transpose() << ") -> (" << s.b.transpose()
                                      << ") unaccounted from " << reach << " m";
  }
}

// A niche 0.4 m wide and 1 m deep in a wall: no pass enters it; its side
// walls are seen from static scan points (or listed as unscannable).
TEST(MissionScanPlan, ANicheIsNeverSkippedSilently) {
  OccupancyGrid2D g = makeGrid(9, 7);
  room(g, 0.5, 0.5, 8.5, 5.5);
  fillRect(g, 4.3, 5.4, 4.7, 6.5, OccupancyGrid2D::kFree);  // niche x 4.3..4.7, y 5.5..6.5
  fillRect(g, 4.1, 6.5, 4.9, 6.7);
  fillRect(g, 4.1, 5.5, 4.3, 6.7);
  fillRect(g, 4.7, 5.5, 4.9, 6.7);
  GridAnalysis a(g, kRobotRadius);
  const ScanPlan p = planScan(a, Pose2(2, 2, 0), table(), config());
  const WallSegment* back = findSegment(p, {4.5, 6.5}, 0.12);
  const WallSegment* side = findSegment(p, {4.3, 6.1}, 0.12);
  ASSERT_NE(back, nullptr) << "the niche's back wall is not a segment";
  ASSERT_NE(side, nullptr) << "the niche's side wall is not a segment";
  const int side_index = static_cast<int>(side - p.segments.data());
  bool statically = false, reported = false;
  for (const auto& w : p.waypoints)
    if (w.segment == side_index && w.static_point) {
      statically = true;
      EXPECT_GT(w.dwell, 0.0);
      EXPECT_EQ(w.speed, 0.0);
      EXPECT_NE(w.note.find("static view"), std::string::npos);
    }
  for (const auto& u : p.unscanned) reported |= u.segment == side_index;
  EXPECT_TRUE(statically || reported);
  expectEverySurfaceAccountedFor(p);
}

TEST(MissionScanPlan, EverySurfaceAccountedForInAClutteredFloor) {
  OccupancyGrid2D g = makeGrid(12, 9);
  room(g, 0.5, 0.5, 11.5, 8.5);
  fillRect(g, 3.0, 3.0, 3.4, 3.4);    // column
  fillRect(g, 6.0, 0.5, 6.2, 5.0);    // partition with a 1.2 m dead end beside it
  fillRect(g, 7.4, 0.5, 7.6, 5.0);
  fillRect(g, 9.0, 6.0, 10.5, 6.6);   // table
  GridAnalysis a(g, kRobotRadius);
  const ScanPlan p = planScan(a, Pose2(2, 2, 0), table(), config());
  EXPECT_GT(p.predicted_coverage, 0.8) << p.summary();
  expectEverySurfaceAccountedFor(p);
}

// The tour heuristic: never worse than nearest neighbour alone, optimal on a
// small problem checked by brute force, and the room's walls in contour order
// without a reversal.
TEST(MissionTour, HeuristicMatchesBruteForceOnSmallProblems) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(0, 10), Y(-M_PI, M_PI);
  for (int trial = 0; trial < 20; ++trial) {
    TourProblem p;
    const int n = 5;
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2d a(U(rng), U(rng));
      const double yaw = Y(rng);
      const Eigen::Vector2d b = a + 1.5 * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
      p.first.push_back(a);
      p.last.push_back(b);
      p.first_yaw.push_back(yaw);
      p.last_yaw.push_back(yaw);
      p.internal_length.push_back(1.5);
    }
    const std::vector<TourStop> t = solveTour(p);
    ASSERT_EQ(t.size(), static_cast<size_t>(n));
    // Brute force over orders and orientations.
    std::vector<int> perm(n);
    for (int k = 0; k < n; ++k) perm[k] = k;
    double best = 1e300;
    do {
      for (int mask = 0; mask < (1 << n); ++mask) {
        std::vector<TourStop> bt;
        for (int k = 0; k < n; ++k) bt.push_back({perm[k], ((mask >> k) & 1) != 0});
        best = std::min(best, tourCost(p, bt));
      }
    } while (std::next_permutation(perm.begin(), perm.end()));
    EXPECT_LE(tourCost(p, t), best * 1.05 + 1e-9) << "trial " << trial;
  }
}

TEST(MissionTour, RoomWallsInContourOrderWithoutReversals) {
  OccupancyGrid2D g = makeGrid(9, 7);
  room(g, 0.5, 0.5, 8.5, 6.5);
  GridAnalysis a(g, kRobotRadius);
  const ScanPlan p = planScan(a, Pose2(2, 2, 0), table(), config());
  ASSERT_EQ(p.tour.size(), p.runs.size());
  EXPECT_EQ(p.reversals, 0) << p.summary();
  // One lap of the offset rectangle (8 - 3) x (6 - 3) plus the way there: about 16 m + a little.
  EXPECT_LT(p.tour_length, 2 * (5.0 + 3.0) + 3.0) << p.summary();
  // Headings along the tour turn one way only (one lap, no back and forth).
  const auto w = p.orderedWaypoints();
  double turned = 0;
  for (size_t k = 1; k < w.size(); ++k) turned += wrapAngle(w[k].pose.yaw - w[k - 1].pose.yaw);
  EXPECT_NEAR(std::abs(turned), 1.5 * M_PI, 0.6);  // 3 turns of 90 deg between the 4 walls
  const std::string yaml = p.toYaml();
  EXPECT_NE(yaml.find("waypoints:"), std::string::npos);
  EXPECT_NE(yaml.find("predicted_coverage:"), std::string::npos);
}

// Legs are planned; an unreachable waypoint is dropped with the reason.
TEST(MissionTour, PlanningTheLegsDropsUnreachableWaypointsWithTheReason) {
  OccupancyGrid2D g = makeGrid(9, 7);
  room(g, 0.5, 0.5, 8.5, 6.5);
  GridAnalysis a(g, kRobotRadius);
  ScanPlan p = planScan(a, Pose2(2, 2, 0), table(), config());
  const size_t before = p.orderedWaypoints().size();
  // The map changes: a crate where some waypoints are.
  OccupancyGrid2D g2 = g;
  fillRect(g2, 3.5, 1.5, 5.5, 2.5);
  GridPlanner planner;
  planner.setMap(g2);
  const double len = planTourLegs(&p, planner);
  EXPECT_GT(len, 10.0);
  const size_t after = p.orderedWaypoints().size();
  EXPECT_LT(after, before);
  bool reason = false;
  for (const auto& w : p.warnings) reason |= w.find("dropped: goal_in_collision") != std::string::npos;
  EXPECT_TRUE(reason);
}

TEST(MissionScanPlan, BadInput) {
  OccupancyGrid2D g = makeGrid(3, 3, OccupancyGrid2D::kOccupied);
  GridAnalysis a(g, kRobotRadius);
  const ScanPlan p = planScan(a, Pose2(1.5, 1.5, 0), table(), config());
  EXPECT_TRUE(p.waypoints.empty());
  ASSERT_FALSE(p.warnings.empty());
  EXPECT_NE(p.warnings[0].find("fits nowhere"), std::string::npos);
  EXPECT_THROW(planScan(a, Pose2(1.5, 1.5, 0), ScanParameterTable(), config()), std::invalid_argument);
}
