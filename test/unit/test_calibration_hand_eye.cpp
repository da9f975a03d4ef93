// Closed-form initialisation: general and planar hand-eye, Censi's wheel +
// 2D sensor calibration, the time-offset cross-correlation, and the split of
// the gimbal chain with its gauge.
#include "robobim/calibration/geometry.h"
#include "robobim/calibration/hand_eye.h"
#include "robobim/calibration/synthetic.h"
#include "robobim/calibration/wheel_model.h"

#include <gtest/gtest.h>

#include <random>

using namespace robobim;
using namespace robobim::calibration;

namespace {

double rotationError(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return logSO3(a.transpose() * b).norm();
}

Eigen::Isometry3d someMount() {
  return poseFromXyzRpy(Eigen::Vector3d(0.42, -0.13, 1.21),
                        Eigen::Vector3d(0.035, -0.02, 0.6));
}

}  // namespace

TEST(HandEye, GeneralMotionRecoversTheMountExactly) {
  std::mt19937 rng(4);
  std::normal_distribution<double> N(0, 1);
  const Eigen::Isometry3d X = someMount();
  std::vector<MotionPair> pairs;
  for (int k = 0; k < 20; ++k) {
    MotionPair p;
    p.A.linear() = expSO3(0.4 * Eigen::Vector3d(N(rng), N(rng), N(rng)));
    p.A.translation() = Eigen::Vector3d(N(rng), N(rng), 0.3 * N(rng));
    p.B = X.inverse() * p.A * X;
    pairs.push_back(p);
  }
  const HandEyeSolution s = solveHandEye(pairs, 0.0);
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_GT(s.axis_spread_2, 0.05);
  EXPECT_LT(rotationError(s.X.linear(), X.linear()), 1e-9);
  EXPECT_LT((s.X.translation() - X.translation()).norm(), 1e-7);
}

TEST(HandEye, PlanarMotionRecoversTiltYawAndXyButNeedsZ) {
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0, 1);
  const Eigen::Isometry3d X = someMount();
  std::vector<MotionPair> pairs;
  std::vector<Eigen::Vector3d> floors;
  for (int k = 0; k < 30; ++k) {
    MotionPair p;
    p.A = poseFromPlanar(Eigen::Vector3d(0.5 * N(rng), 0.5 * N(rng), 0.5 * N(rng)));
    p.B = X.inverse() * p.A * X;
    pairs.push_back(p);
    floors.push_back(X.linear().transpose() * Eigen::Vector3d::UnitZ());
  }
  // General Park-Martin cannot do this: the axes are all parallel.
  EXPECT_FALSE(solveHandEyeGeneral(pairs).ok);
  for (bool with_floor : {false, true}) {
    const HandEyeSolution s =
        solveHandEye(pairs, 1.21, with_floor ? floors : std::vector<Eigen::Vector3d>{});
    ASSERT_TRUE(s.ok);
    EXPECT_LT(s.axis_spread_2, 1e-6);
    EXPECT_LT(rotationError(s.X.linear(), X.linear()), 1e-9) << "floor " << with_floor;
    EXPECT_LT((s.X.translation() - X.translation()).norm(), 1e-9);
  }
  // z is whatever the caller says: the data have no say in it.
  EXPECT_NEAR(solveHandEyePlanar(pairs, 0.5).X.translation().z(), 0.5, 1e-12);
}

TEST(HandEye, CensiRecoversWheelIntrinsicsAndTheNavLaser) {
  SensorGeometry g;
  CalibrationParameters truth;
  truth.nav_laser = poseFromXyzRpy(Eigen::Vector3d(0.63, 0.025, 1.07), Eigen::Vector3d(0, 0, 0.04));
  truth.left_radius_scale = 1.011;
  truth.right_radius_scale = 0.993;
  truth.track_scale = 1.025;
  SyntheticConfig cfg;
  cfg.duration = 90;
  cfg.wheel_slip = cfg.nav_xy = cfg.nav_yaw = 0;
  const CalibrationData d = generateSynthetic(cfg, g, truth);
  const WheelOdometryModel w(d.wheel, g.wheel_track);
  std::vector<PlanarOdometryInterval> ivs;
  for (size_t i = 0; i + 10 < d.nav.size(); i += 5) {
    PlanarOdometryInterval iv;
    iv.sensor_motion = planarFromPose(d.nav[i].pose.inverse() * d.nav[i + 10].pose);
    for (const auto& s : w.steps()) {
      const double t0 = d.nav[i].stamp, t1 = d.nav[i + 10].stamp;
      if (s.t1 <= t0 || s.t0 >= t1) continue;
      const double f = (std::min(s.t1, t1) - std::max(s.t0, t0)) / (s.t1 - s.t0);
      iv.wheel_travel.emplace_back(f * s.right, f * s.left);
      iv.chord_error.push_back(f * s.chord_error);
    }
    ivs.push_back(iv);
  }
  const PlanarOdometryCalibration c = solvePlanarOdometryCalibration(ivs, g.wheel_track);
  ASSERT_TRUE(c.ok) << c.message;
  EXPECT_NEAR(c.intrinsics.x(), 1.011, 2e-4);
  EXPECT_NEAR(c.intrinsics.y(), 0.993, 2e-4);
  EXPECT_NEAR(c.intrinsics.z(), 1.025, 2e-4);
  EXPECT_NEAR(c.sensor.x(), 0.63, 1e-3);
  EXPECT_NEAR(c.sensor.y(), 0.025, 1e-3);
  EXPECT_NEAR(c.sensor.z(), 0.04, 1e-4);
}

TEST(HandEye, TimeOffsetFromRateCrossCorrelation) {
  auto ref = [](double t) { return 0.4 * std::sin(0.9 * t) + 0.2 * std::sin(2.3 * t + 0.5); };
  for (double tau : {-0.137, 0.0, 0.0213}) {
    std::vector<double> s, w;
    for (int k = 0; k < 600; ++k) {
      const double t = 0.1 * k + 0.03;
      s.push_back(t + tau);
      w.push_back(ref(t));
    }
    double score = 0;
    EXPECT_NEAR(estimateTimeOffset(s, w, ref, 0.25, &score), tau, 2e-4);
    EXPECT_GT(score, 0.99);
  }
}

TEST(HandEye, GimbalChainSplitHoldsTheAxisCoordinate) {
  SensorGeometry g;
  g.gimbal_joint_origin.translation() = Eigen::Vector3d(0, 0, 0.24);
  g.gimbal_link_T_lidar.translation() = Eigen::Vector3d(0, 0, -0.02);
  const Eigen::Isometry3d prior = poseFromXyzRpy(Eigen::Vector3d(0.15, 0, 1.03), Eigen::Vector3d::Zero());
  CalibrationParameters truth;
  truth.gimbal_base = poseFromXyzRpy(Eigen::Vector3d(0.17, -0.02, 1.05),
                                     Eigen::Vector3d(0.02, 0.015, -0.03));
  truth.gimbal_zero_offset = 0.05;
  const int held = gimbalGaugeCoordinate(g, prior);
  EXPECT_EQ(held, 4) << "the gimbal turns about Y: pitch is the gauge";
  std::vector<std::pair<double, Eigen::Isometry3d>> obs;
  for (double r : {-0.4, 0.05, 0.6}) obs.emplace_back(r, g.lidarPose(truth, r));
  const GimbalSplit s = splitGimbalChain(obs, g, prior, held);
  ASSERT_TRUE(s.ok);
  // Pitch held at the prior's, everything else absorbed elsewhere...
  EXPECT_NEAR(rpyFromRotation(s.gimbal_base.linear()).y(), 0.0, 1e-9);
  // ...yet the LiDAR is where it really is, for every encoder reading.
  CalibrationParameters est = truth;
  est.gimbal_base = s.gimbal_base;
  est.gimbal_zero_offset = s.zero_offset;
  for (double r : {-1.2, 0.0, 0.33, 1.1}) {
    const Eigen::Isometry3d a = g.lidarPose(truth, r), b = g.lidarPose(est, r);
    EXPECT_LT(rotationError(a.linear(), b.linear()), 1e-9);
    EXPECT_LT((a.translation() - b.translation()).norm(), 1e-9);
  }
  // The truth expressed in the same gauge is the split's answer.
  const GimbalSplit e = equivalentGimbalGauge(truth.gimbal_base, truth.gimbal_zero_offset, g, prior, held);
  ASSERT_TRUE(e.ok);
  EXPECT_NEAR(e.zero_offset, s.zero_offset, 1e-9);
  EXPECT_NEAR(e.zero_offset, 0.05 - 0.015, 2e-3);  // ~ zero - pitch for small roll/yaw
}
