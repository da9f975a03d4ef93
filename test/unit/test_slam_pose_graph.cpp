// Sparse pose adjustment of the SLAM pose graph and the motion prior.
#include "robobim/slam/motion_prior.h"
#include "robobim/slam/pose_graph.h"
#include "slam_test_util.h"

#include <gtest/gtest.h>

#include <functional>

using namespace robobim;
using namespace robobim::slam;
using namespace robobim::slam::test;

TEST(SlamPoseGraph, RemovesAKnownDriftAtALoop) {
  // A 10 x 6 m rectangle driven once, nodes every 0.5 m; the odometry
  // constraints carry a yaw error of 2 % per radian turned (a track-width error).
  const std::vector<Pose2> truth = samplePath({{0, 0}, {10, 0}, {10, 6}, {0, 6}, {0, 0}}, 0.5);
  const std::vector<Pose2> odo = driftingOdometry(truth, 0.02, 0.0, 1.0);
  PoseGraph g;
  g.addSubmap(Pose2());  // the map frame, at the first node
  for (const auto& p : odo) g.addNode(p);
  Constraint anchor;
  anchor.type = Constraint::kIntraSubmap;
  anchor.from = 0;
  anchor.node = 0;
  anchor.relative = Pose2();
  g.addConstraint(anchor);
  for (size_t k = 1; k < odo.size(); ++k) {
    Constraint c;
    c.type = Constraint::kOdometry;
    c.from = static_cast<int>(k - 1);
    c.node = static_cast<int>(k);
    c.relative = relative(odo[k - 1], odo[k]);
    c.sigma_xy = 0.01;
    c.sigma_yaw = 0.01;
    g.addConstraint(c);
  }
  const int last = static_cast<int>(odo.size()) - 1;
  const double drift = std::hypot(odo[last].x - truth[last].x, odo[last].y - truth[last].y);
  ASSERT_GT(drift, 0.3);  // the loop is open by 30 cm and more before the closure
  // The loop closure: the last node seen from the map frame (where it truly is).
  Constraint loop;
  loop.type = Constraint::kLoopClosure;
  loop.from = 0;
  loop.node = last;
  loop.relative = truth[last];
  loop.sigma_xy = 0.01;
  loop.sigma_yaw = 0.002;
  g.addConstraint(loop);
  PoseGraph::Options o;
  o.huber_scale = 100;  // a trusted constraint: the quadratic part only
  const OptimizationResult r = g.optimize(o);
  ASSERT_TRUE(r.ran);
  EXPECT_LT(r.final_cost, r.initial_cost);
  EXPECT_NEAR(g.node(last).x, truth[last].x, 0.02);
  EXPECT_NEAR(g.node(last).y, truth[last].y, 0.02);
  EXPECT_NEAR(wrapAngle(g.node(last).yaw - truth[last].yaw), 0, 0.005);
  // The whole loop comes within a fraction of the drift.
  double worst = 0;
  for (int k = 0; k <= last; ++k) worst = std::max(worst, std::hypot(g.node(k).x - truth[k].x, g.node(k).y - truth[k].y));
  EXPECT_LT(worst, 0.3 * drift);
  EXPECT_LT(r.normalized_residuals.back(), 1.0);
  EXPECT_EQ(g.submap(0).x, 0.0);  // the map frame stays
}

TEST(SlamPoseGraph, HuberLossLimitsAWrongClosure) {
  const std::vector<Pose2> truth = samplePath({{0, 0}, {20, 0}}, 0.5);
  PoseGraph g;
  g.addSubmap(Pose2());
  for (const auto& p : truth) g.addNode(p);
  Constraint anchor;
  anchor.from = 0;
  anchor.node = 0;
  g.addConstraint(anchor);
  for (size_t k = 1; k < truth.size(); ++k) {
    Constraint c;
    c.type = Constraint::kOdometry;
    c.from = static_cast<int>(k - 1);
    c.node = static_cast<int>(k);
    c.relative = relative(truth[k - 1], truth[k]);
    g.addConstraint(c);
  }
  Constraint wrong;
  wrong.type = Constraint::kLoopClosure;
  wrong.from = 0;
  wrong.node = static_cast<int>(truth.size()) - 1;
  wrong.relative = Pose2(truth.back().x - 3.0, 0, 0);  // 3 m off (a corridor's period)
  g.addConstraint(wrong);
  const OptimizationResult r = g.optimize(PoseGraph::Options());
  // The wrong closure cannot be satisfied: its residual stays large, which is what rejects it.
  EXPECT_GT(g.normalizedResidual(wrong), 4.0);
  EXPECT_GT(r.normalized_residuals.back(), 4.0);
}

TEST(SlamMotionPrior, GyroYawReplacesTheWheelYawAndBiasIsLearntStandingStill) {
  MotionPrior m(Eigen::Isometry3d::Identity(), true);
  // Stand still 2 s with a gyro bias of 0.01 rad/s, then drive straight at
  // 1 m/s while the wheels claim a turn of 0.05 rad/s (a track error).
  const double bias = 0.01;
  // 400 Hz gyro and 50 Hz wheels, interleaved as they arrive.
  auto feed = [&](int from_ms, int to_ms, const std::function<Pose2(double)>& odo) {
    for (int ms = from_ms; ms <= to_ms; ms += 20) {
      for (int k = 0; k < 8; ++k) ASSERT_EQ(m.addImu(1e-3 * (ms - 20) + 0.0025 * (k + 1), Eigen::Vector3d(0, 0, bias)), "");
      ASSERT_EQ(m.addOdometry(1e-3 * ms, odo(1e-3 * ms)), "");
    }
  };
  feed(20, 2000, [](double) { return Pose2(); });
  EXPECT_NEAR(m.gyroBias(), bias, 1e-6);
  const double t0 = 2.0, w = 0.05;  // wheel yaw rate
  feed(2020, 7000, [&](double t) {
    const double dt = t - t0;
    return Pose2(std::sin(w * dt) / w, (1 - std::cos(w * dt)) / w, w * dt);
  });
  Pose2 a, b, ra, rb;
  ASSERT_TRUE(m.poseAt(t0, &a));
  ASSERT_TRUE(m.poseAt(t0 + 5.0, &b));
  const Pose2 d = relative(a, b);
  EXPECT_NEAR(d.yaw, 0.0, 1e-3);   // the gyro says straight
  EXPECT_NEAR(d.x, 5.0, 0.02);     // the chord length stays
  EXPECT_NEAR(d.y, 0.0, 0.01);
  ASSERT_TRUE(m.odometryAt(t0 + 5.0, &rb));
  EXPECT_NEAR(rb.yaw, 0.25, 1e-6);  // the raw odometry is kept as it came
  // Time going backwards is refused and changes nothing.
  EXPECT_NE(m.addOdometry(t0 + 1.0, Pose2()), "");
  ASSERT_TRUE(m.poseAt(t0 + 5.0, &ra));
  EXPECT_EQ(ra.x, b.x);
  EXPECT_NE(m.addImu(1.0, Eigen::Vector3d::Zero()), "");
  EXPECT_NE(m.addOdometry(t0 + 6.0, Pose2(std::nan(""), 0, 0)), "");
}
