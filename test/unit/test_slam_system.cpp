// The SLAM facade on synthetic drives: a corridor loop closed against the
// start, a symmetric corridor whose plausible wrong loops are refused, state
// save -> load -> the same map, localisation on a loaded state, standing
// still, and bad input refused without changing anything.
#include "robobim/common/file_io.h"
#include "robobim/slam/slam.h"
#include "slam_test_util.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <unistd.h>

using namespace robobim;
using namespace robobim::slam;
using namespace robobim::slam::test;

namespace {

const Pose2 kLaser(0.3, 0.05, 0.0);

Eigen::Isometry3d laserMount() {
  return poseFromPlanar(Eigen::Vector3d(kLaser.x, kLaser.y, kLaser.yaw));
}

SlamConfig testConfig() {
  SlamConfig c;
  c.background_optimization = false;
  c.use_imu = false;
  c.max_range = 12.0;
  return c;
}

// A 24 x 14 m ring corridor 3 m wide with a few distinct features.
World2D ringCorridor() {
  World2D w;
  w.box(0, 0, 24, 14);
  w.box(3, 3, 21, 11);
  w.box(7, 0, 7.6, 0.5);        // pilaster on the south wall
  w.box(23.4, 6, 24, 7.5);      // east recess... a cabinet
  w.box(12, 13.2, 14, 14);      // north cabinet
  w.wall(0, 9, 1.0, 10.5);      // slanted board in the west leg
  w.box(16, 2.6, 16.4, 3.0);    // pillar on the inner wall
  // Door jambs and radiators at irregular spacing on both corridor walls.
  const double south[] = {2.2, 4.9, 10.3, 13.1, 18.8};
  for (double x : south) w.box(x, 0, x + 0.15, 0.25);
  const double north[] = {3.5, 8.8, 11.4, 17.2, 20.1};
  for (double x : north) w.box(x, 13.7, x + 0.3, 14);
  const double west[] = {3.1, 6.4, 11.8};
  for (double y : west) w.box(0, y, 0.2, y + 0.4);
  const double east[] = {2.5, 4.2, 9.6};
  for (double y : east) w.box(23.8, y, 24, y + 0.25);
  const double inner[] = {5.0, 12.5, 19.0};
  for (double x : inner) w.box(x, 10.95, x + 0.2, 11.2);
  return w;
}

struct Drive {
  std::vector<Pose2> truth, odo;
  std::vector<double> t;
};

Drive makeDrive(const std::vector<Eigen::Vector2d>& path, double step, double yaw_scale, double length_scale) {
  Drive d;
  d.truth = samplePath(roundCorners(path, 1.0), step);
  d.odo = driftingOdometry(d.truth, yaw_scale, 0.0, length_scale);
  for (size_t k = 0; k < d.truth.size(); ++k) d.t.push_back(10.0 + 0.1 * k);
  return d;
}

// Map frame = the first truth pose.
Pose2 truthInMap(const Drive& d, size_t k) { return relative(d.truth.front(), d.truth[k]); }

void run(Slam& slam, const World2D& w, const Drive& d, size_t from, size_t to, std::mt19937* rng) {
  for (size_t k = from; k < to; ++k) {
    ASSERT_EQ(slam.addOdometry(d.t[k], d.odo[k]), "");
    const ScanResult r = slam.addScan(makeScan(w, d.truth[k], kLaser, d.t[k], 720, 12.0, 0.01, rng));
    ASSERT_TRUE(r.ok) << r.message;
    if (std::getenv("SLAM_DEBUG")) {
      const Pose2 e = relative(relative(d.truth.front(), d.truth[k]), r.pose);
      fprintf(stderr, "scan %zu score %.3f ins %d node %d err %.3f %.3f %.4f %s\n", k, r.match_score, r.inserted, r.node_id, e.x, e.y, e.yaw, r.message.c_str());
    }
  }
}

// Truth pose of each node: nodes carry their stamp.
Pose2 truthAt(const Drive& d, double stamp) {
  const size_t k = static_cast<size_t>(std::lround((stamp - 10.0) / 0.1));
  return truthInMap(d, k);
}

std::string tempPath(const std::string& name) {
  return "/tmp/robobim_test_slam_" + std::to_string(getpid()) + "_" + name;
}

}  // namespace

TEST(SlamSystem, ClosesARingCorridorAndRemovesTheDrift) {
  const World2D w = ringCorridor();
  // 1.3 laps, the odometry with a 3 % track error (11 deg per lap) and 1 % scale error.
  const Drive d = makeDrive({{8, 1.5}, {22.5, 1.5}, {22.5, 12.5}, {1.5, 12.5}, {1.5, 1.5}, {22.5, 1.5}, {22.5, 7}},
                            0.1, 0.03, 1.01);
  size_t lap = 0;
  for (size_t k = 1; k < d.truth.size(); ++k)
    if (lap == 0 && k > 300 && std::hypot(d.truth[k].x - d.truth[0].x, d.truth[k].y - d.truth[0].y) < 0.06) lap = k;
  ASSERT_GT(lap, 0u);
  const Pose2 odo_err = relative(truthInMap(d, lap), d.odo[lap]);
  ASSERT_GT(std::hypot(odo_err.x, odo_err.y), 1.0);  // the loop is worth closing
  ASSERT_GT(std::abs(odo_err.yaw), 10 * M_PI / 180);

  Slam slam(testConfig(), laserMount());
  std::vector<LoopClosureEvent> events;
  slam.setLoopClosureCallback([&](const LoopClosureEvent& e) { events.push_back(e); });
  std::mt19937 rng(3);
  run(slam, w, d, 0, d.truth.size(), &rng);
  slam.optimizeNow();
  const SlamStats st = slam.stats();
  ASSERT_GE(st.loops_accepted, 1u);
  ASSERT_EQ(events.size(), st.loops_accepted);
  // Every accepted closure is true to 20 cm / 1 deg.
  const std::vector<NodeInfo> nodes = slam.nodes();
  for (const auto& e : events) {
    const Pose2 truth_rel = relative(truthAt(d, nodes[e.submap_node_id].stamp), truthAt(d, nodes[e.node_id].stamp));
    const Pose2 err = relative(truth_rel, e.relative);
    EXPECT_LT(std::hypot(err.x, err.y), 0.2) << "closure node " << e.node_id << " submap " << e.submap_id;
    EXPECT_LT(std::abs(err.yaw), M_PI / 180);
    EXPECT_GE(e.score, slam.config().loop_min_score);
  }
  EXPECT_TRUE(std::any_of(events.begin(), events.end(), [](const LoopClosureEvent& e) { return e.near_earlier_pose; }));
  // The optimised trajectory: within a few centimetres everywhere.
  double sum2 = 0, worst = 0, worst_yaw = 0;
  for (const auto& n : nodes) {
    const Pose2 e = relative(truthAt(d, n.stamp), n.pose);
    const double t = std::hypot(e.x, e.y);
    sum2 += t * t;
    worst = std::max(worst, t);
    worst_yaw = std::max(worst_yaw, std::abs(e.yaw));
    if (std::getenv("SLAM_DEBUG") && n.id % 10 == 0) fprintf(stderr, "node %d err %.3f %.3f %.4f\n", n.id, e.x, e.y, e.yaw);
  }
  if (std::getenv("SLAM_DEBUG"))
    for (const auto& e : events) fprintf(stderr, "event node %d submap %d score %.3f corr %.3f %.3f %.4f\n", e.node_id, e.submap_id, e.score, e.correction.x, e.correction.y, e.correction.yaw);
  // (Grid matching on 5 cm cells of a world whose walls lie on cell
  // boundaries: the local SLAM carries up to half a cell of bias here.)
  const double rms = std::sqrt(sum2 / nodes.size());
  EXPECT_LT(rms, 0.06);
  EXPECT_LT(worst, 0.12);
  EXPECT_LT(worst_yaw, 0.5 * M_PI / 180);
  // map -> odom takes the drifting odometry to the map.
  const Pose2 m2o = slam.mapToOdom();
  const Pose2 base = compose(m2o, d.odo.back());
  const Pose2 e = relative(truthInMap(d, d.truth.size() - 1), base);
  EXPECT_LT(std::hypot(e.x, e.y), 0.08);
}

TEST(SlamSystem, RefusesThePlausibleWrongLoopsOfASymmetricCorridor) {
  // A corridor with a door recess every 3 m on both sides, longer than the
  // range: every 3 m it looks the same. Driven 36 m east and back.
  World2D w;
  for (int k = -10; k < 30; ++k) {
    const double x = 3.0 * k;
    for (double side : {-1.0, 1.0}) {
      w.wall(x, 1.2 * side, x + 2.0, 1.2 * side);
      w.wall(x + 2.0, 1.2 * side, x + 2.0, 1.6 * side);
      w.wall(x + 2.0, 1.6 * side, x + 3.0, 1.6 * side);
      w.wall(x + 3.0, 1.6 * side, x + 3.0, 1.2 * side);
    }
  }
  Drive d;
  d.truth = samplePath({{0, 0}, {36, 0}}, 0.1);
  for (int k = 1; k <= 30; ++k) d.truth.emplace_back(36.0, 0.0, k * M_PI / 30);  // turn on the spot
  std::vector<Pose2> back = samplePath({{36, 0}, {0, 0}}, 0.1);
  d.truth.insert(d.truth.end(), back.begin(), back.end());
  d.odo = driftingOdometry(d.truth, 0.0, 0.0, 1.03);  // 3 % long: 2 m off at the turn
  for (size_t k = 0; k < d.truth.size(); ++k) d.t.push_back(10.0 + 0.1 * k);
  SlamConfig c = testConfig();
  c.max_range = 6.0;
  Slam slam(c, laserMount());
  std::vector<LoopClosureEvent> events;
  slam.setLoopClosureCallback([&](const LoopClosureEvent& e) { events.push_back(e); });
  std::mt19937 rng(5);
  for (size_t k = 0; k < d.truth.size(); ++k) {
    ASSERT_EQ(slam.addOdometry(d.t[k], d.odo[k]), "");
    const ScanResult r = slam.addScan(makeScan(w, d.truth[k], kLaser, d.t[k], 720, 6.0, 0.01, &rng));
    ASSERT_TRUE(r.ok) << r.message;
  }
  slam.optimizeNow();
  const SlamStats st = slam.stats();
  EXPECT_GT(st.loop_candidates, 0u);  // the search found plausible matches...
  EXPECT_GT(st.loops_rejected, 0u);   // ...and refused them
  const std::vector<NodeInfo> nodes = slam.nodes();
  for (const auto& e : events) {
    const Pose2 truth_rel = relative(truthAt(d, nodes[e.submap_node_id].stamp), truthAt(d, nodes[e.node_id].stamp));
    const Pose2 err = relative(truth_rel, e.relative);
    EXPECT_LT(std::hypot(err.x, err.y), 0.2) << "a wrong loop was accepted: node " << e.node_id;
  }
}

class SlamStateTest : public ::testing::Test {
 protected:
  void SetUp() override {
    w_ = ringCorridor();
    d_ = makeDrive({{8, 1.5}, {22.5, 1.5}, {22.5, 12.5}, {1.5, 12.5}, {1.5, 1.5}, {14, 1.5}}, 0.1, 0.02, 1.0);
  }
  World2D w_;
  Drive d_;
};

TEST_F(SlamStateTest, SaveLoadGivesTheSameMapAndABadFileChangesNothing) {
  Slam a(testConfig(), laserMount());
  std::mt19937 rng(1);
  run(a, w_, d_, 0, d_.truth.size(), &rng);
  a.optimizeNow();
  ASSERT_GT(a.stats().loops_accepted, 0u);
  const std::string path = tempPath("state.bin");
  a.save(path);
  Slam b(testConfig(), laserMount());
  b.load(path);
  const OccupancyGrid2D ma = a.exportMap(), mb = b.exportMap();
  EXPECT_EQ(ma.width, mb.width);
  EXPECT_EQ(ma.height, mb.height);
  EXPECT_EQ(ma.origin.x, mb.origin.x);
  EXPECT_EQ(ma.origin.y, mb.origin.y);
  EXPECT_TRUE(ma.data == mb.data);
  EXPECT_GT(ma.countOccupied(), 1000u);
  EXPECT_EQ(a.nodeCount(), b.nodeCount());
  EXPECT_EQ(a.loopClosures().size(), b.loopClosures().size());
  Pose2 pa, pb;
  ASSERT_TRUE(a.nodePose(a.nodeCount() - 1, &pa));
  ASSERT_TRUE(b.nodePose(b.nodeCount() - 1, &pb));
  EXPECT_EQ(pa.x, pb.x);
  EXPECT_EQ(pa.yaw, pb.yaw);
  // A truncated or foreign file throws, naming the problem, and b keeps its state.
  const std::string bytes = readFile(path);
  writeFileAtomic(path + ".cut", bytes.substr(0, bytes.size() / 2));
  writeFileAtomic(path + ".foreign", "P5\n2 2\n255\n....");
  try {
    b.load(path + ".cut");
    FAIL() << "a truncated state loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  EXPECT_THROW(b.load(path + ".foreign"), std::runtime_error);
  EXPECT_TRUE(b.exportMap().data == ma.data);
  EXPECT_EQ(b.nodeCount(), a.nodeCount());
  std::remove(path.c_str());
  std::remove((path + ".cut").c_str());
  std::remove((path + ".foreign").c_str());
}

TEST_F(SlamStateTest, LocalisationOnALoadedStateTracksWithoutGrowing) {
  Slam a(testConfig(), laserMount());
  std::mt19937 rng(2);
  run(a, w_, d_, 0, d_.truth.size(), &rng);
  a.optimizeNow();
  const std::string path = tempPath("loc.bin");
  a.save(path);
  Slam b(testConfig(), laserMount());
  b.load(path);
  // Start 0.6 m and 8 deg off the true start; drive the first leg again with new odometry.
  b.setLocalizationOnly(true, Pose2(0.4, -0.45, 0.14));
  const int nodes = b.nodeCount();
  const size_t mem0 = b.stats().memory_bytes;
  Drive d2 = makeDrive({{8, 1.5}, {22.5, 1.5}, {22.5, 8}}, 0.1, 0.05, 1.02);
  for (auto& t : d2.t) t += 1000.0;
  double worst = 0;
  for (size_t k = 0; k < d2.truth.size(); ++k) {
    ASSERT_EQ(b.addOdometry(d2.t[k], d2.odo[k]), "");
    const ScanResult r = b.addScan(makeScan(w_, d2.truth[k], kLaser, d2.t[k], 720, 12.0, 0.01, &rng));
    ASSERT_TRUE(r.ok) << r.message;
    if (k < 3) continue;  // the first scan relocalises
    EXPECT_TRUE(r.localized) << k << ": " << r.message;
    const Pose2 e = relative(truthInMap(d2, k), r.pose);
    worst = std::max(worst, std::hypot(e.x, e.y));
  }
  EXPECT_LT(worst, 0.1);
  EXPECT_EQ(b.nodeCount(), nodes);
  EXPECT_EQ(b.stats().memory_bytes, mem0);
  std::remove(path.c_str());
}

TEST(SlamSystem, StandingStillAddsNothingAndNeverOptimises) {
  const World2D w = ringCorridor();
  Slam slam(testConfig(), laserMount());
  std::mt19937 rng(4);
  const Pose2 p(8, 1.5, 0.0);
  for (int k = 0; k < 300; ++k) {
    const double t = 10.0 + 0.1 * k;
    ASSERT_EQ(slam.addOdometry(t, Pose2()), "");
    ASSERT_TRUE(slam.addScan(makeScan(w, p, kLaser, t, 720, 12.0, 0.01, &rng)).ok);
    if (k == 10) {
      ASSERT_EQ(slam.nodeCount(), 1);
    }
  }
  EXPECT_EQ(slam.nodeCount(), 1);
  EXPECT_EQ(slam.stats().optimizations, 0u);
  EXPECT_EQ(slam.stats().loop_searches, 0u);
  const Pose2 c = slam.currentPose();
  EXPECT_LT(std::hypot(c.x, c.y), 0.01);
}

TEST(SlamSystem, BadInputIsRefusedWithAMessageAndChangesNothing) {
  const World2D w = ringCorridor();
  Slam slam(testConfig(), laserMount());
  std::mt19937 rng(6);
  const Drive d = makeDrive({{8, 1.5}, {20, 1.5}}, 0.1, 0.0, 1.0);
  run(slam, w, d, 0, 40, &rng);
  const int nodes = slam.nodeCount();
  const OccupancyGrid2D map = slam.exportMap();
  const Pose2 pose = slam.currentPose();
  auto unchanged = [&](const std::string& what) {
    SCOPED_TRACE(what);
    EXPECT_EQ(slam.nodeCount(), nodes);
    EXPECT_TRUE(slam.exportMap().data == map.data);
    EXPECT_EQ(slam.currentPose().x, pose.x);
  };
  auto refused = [&](const LaserScan2D& s, const std::string& word) {
    const ScanResult r = slam.addScan(s);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.message.find(word), std::string::npos) << r.message;
    unchanged(word);
  };
  ASSERT_EQ(slam.addOdometry(d.t[40], d.odo[40]), "");
  LaserScan2D good = makeScan(w, d.truth[40], kLaser, d.t[40], 720, 12.0, 0.01, &rng);
  LaserScan2D nan = good;
  for (auto& r : nan.ranges) r = std::nanf("");
  refused(nan, "NaN");
  LaserScan2D inf = good;
  for (auto& r : inf.ranges) r = std::numeric_limits<float>::infinity();
  refused(inf, "usable returns");
  LaserScan2D beams = good;
  beams.ranges.resize(360);
  refused(beams, "beams");
  LaserScan2D old = good;
  old.stamp = d.t[20];
  refused(old, "backwards");
  LaserScan2D header = good;
  header.angle_increment = std::numeric_limits<double>::quiet_NaN();
  refused(header, "non-finite");
  LaserScan2D future = good;
  future.stamp = d.t[40] + 5.0;  // no odometry there
  refused(future, "odometry");
  EXPECT_NE(slam.addOdometry(d.t[10], d.odo[10]), "");  // odometry backwards
  unchanged("odometry backwards");
  // A few NaN beams among good ones are ignored, and the good scan still goes in.
  LaserScan2D some = good;
  for (int i = 0; i < 20; ++i) some.ranges[i * 30] = std::nanf("");
  const ScanResult r = slam.addScan(some);
  EXPECT_TRUE(r.ok) << r.message;
  EXPECT_EQ(slam.stats().refused, 7u);  // six scans and the odometry sample
}
