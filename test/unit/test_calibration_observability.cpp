// Observability: the spectrum-based analysis on constructed information
// matrices, and the whole calibration on synthetic drives that leave known
// directions unconstrained (straight line, rotation on the spot, planar
// motion without the ground plane). Unobservable coordinates must come back
// at the prior, flagged; observable ones must be estimated.
#include "robobim/calibration/calibrator.h"
#include "robobim/calibration/geometry.h"
#include "robobim/calibration/hand_eye.h"
#include "robobim/calibration/observability.h"
#include "robobim/calibration/synthetic.h"
#include "robobim/common/robot_model.h"

#include <gtest/gtest.h>

#include <set>

#include "calibration_test_util.h"

using namespace robobim;
using namespace robobim::calibration;
using robobim::calibration::test::names;
using robobim::calibration::test::unobservable;

namespace {

struct Robot {
  RobotModel model = RobotModel::loadDefault(ROBOBIM_SOURCE_DIR);
  SensorGeometry geometry = SensorGeometry::fromRobotModel(model);
  CalibrationParameters nominal = CalibrationParameters::fromRobotModel(model);
};

bool mentions(const std::vector<std::string>& v, const std::string& word) {
  for (const auto& s : v)
    if (s.find(word) != std::string::npos) return true;
  return false;
}

CalibrationResult run(const Robot& robot, const SyntheticConfig& cfg, const CalibrationParameters& truth,
                      CalibrationOptions opt = {}) {
  const CalibrationData d = generateSynthetic(cfg, robot.geometry, truth);
  return calibrate(d, robot.geometry, robot.nominal, opt);
}

void expectHeldAtPrior(const CalibrationResult& r, const CalibrationParameters& prior) {
  const Eigen::VectorXd pv = prior.toVector();
  for (int p = 0; p < kNumParams; ++p) {
    if (!r.estimates[p].observable) {
      EXPECT_NEAR(r.estimates[p].value, pv[p], 1e-9) << paramName(p);
    }
  }
}

}  // namespace

TEST(Observability, PivotsHoldTheCoordinateWithTheLargestShareOfTheNullSpace) {
  // Information of a well-observed problem except: nav z unconstrained, and
  // gimbal pitch and zero offset only through their difference.
  PriorSigmas prior;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(kNumParams + 1, kNumParams);
  for (int p = 0; p < kNumParams; ++p)
    if (p != kNavZ && p != kGimbalPitch && p != kGimbalZeroOffset) J(p, p) = 1e3 / prior.sigma(p);
  J(kGimbalPitch, kGimbalPitch) = 1e4;
  J(kGimbalPitch, kGimbalZeroOffset) = -1e4;
  const Eigen::MatrixXd H = J.transpose() * J;
  const std::vector<bool> active(kNumParams, true);
  const ObservabilityAnalysis a = analyzeObservability(H, prior, 0.1, active);
  EXPECT_EQ(a.held, (std::vector<int>{kNavZ, kGimbalPitch}));
  EXPECT_TRUE(a.observable[kGimbalZeroOffset]) << "the zero offset has the wider prior: it is the one estimated";
  EXPECT_FALSE(a.observable[kNavZ]);
  EXPECT_EQ(a.weak_directions.size(), 2u);
  // Knowing the zero offset better than the mount flips the choice.
  prior.gimbal_zero_offset = 0.1 * M_PI / 180;
  const ObservabilityAnalysis b = analyzeObservability(H, prior, 0.1, active);
  EXPECT_FALSE(b.observable[kGimbalZeroOffset]);
  EXPECT_TRUE(b.observable[kGimbalPitch]);
  // Inactive coordinates are never observable.
  std::vector<bool> some = active;
  some[kTimeOffsetGimbal] = false;
  EXPECT_FALSE(analyzeObservability(H, PriorSigmas{}, 0.1, some).observable[kTimeOffsetGimbal]);
}

TEST(Observability, PlanarDriveWithoutGroundPlaneFlagsHeightsAndLaserTilt) {
  const Robot robot;
  const CalibrationParameters truth = perturbedParameters(robot.nominal, 11);
  SyntheticConfig cfg;
  cfg.duration = 100;
  CalibrationOptions opt;
  opt.use_ground_plane = false;
  const CalibrationResult r = run(robot, cfg, truth, opt);
  const std::set<int> u = unobservable(r);
  for (int p : {kNavZ, kNavRoll, kNavPitch, kGimbalZ, kGimbalPitch})
    EXPECT_TRUE(u.count(p)) << paramName(p) << " not flagged; flagged: " << names(u);
  for (int p : {kNavX, kNavY, kNavYaw, kGimbalX, kGimbalY, kGimbalRoll, kGimbalYaw, kGimbalZeroOffset,
                kTimeOffsetNavScan, kTimeOffsetLidar, kLeftRadiusScale, kRightRadiusScale, kTrackScale})
    EXPECT_FALSE(u.count(p)) << paramName(p) << " wrongly flagged";
  expectHeldAtPrior(r, robot.nominal);
  EXPECT_TRUE(mentions(r.notes, "ground-plane term is off"));
}

TEST(Observability, StraightLineLeavesPositionsAndTrackUnobservable) {
  const Robot robot;
  const CalibrationParameters truth = perturbedParameters(robot.nominal, 12);
  SyntheticConfig cfg;
  cfg.motion = SyntheticMotion::StraightLine;
  cfg.duration = 60;
  const CalibrationResult r = run(robot, cfg, truth);
  const std::set<int> u = unobservable(r);
  for (int p : {kNavX, kNavY, kNavZ, kGimbalX, kGimbalY, kTrackScale})
    EXPECT_TRUE(u.count(p)) << paramName(p) << " not flagged; flagged: " << names(u);
  // The direction of travel still fixes the headings; the floor the rest.
  for (int p : {kNavYaw, kGimbalYaw, kGimbalRoll, kGimbalZ})
    EXPECT_FALSE(u.count(p)) << paramName(p) << " wrongly flagged";
  expectHeldAtPrior(r, robot.nominal);
  EXPECT_FALSE(r.drive_ok);
  EXPECT_TRUE(mentions(r.verdict, "too straight")) << (r.verdict.empty() ? "" : r.verdict[0]);
  EXPECT_TRUE(mentions(r.verdict, "figure-eight"));
}

TEST(Observability, RotationOnTheSpotLeavesOneHeadingPerSensor) {
  const Robot robot;
  const CalibrationParameters truth = perturbedParameters(robot.nominal, 13);
  SyntheticConfig cfg;
  cfg.motion = SyntheticMotion::PureRotation;
  cfg.duration = 60;
  const CalibrationResult r = run(robot, cfg, truth);
  const std::set<int> u = unobservable(r);
  // Turning about base_link's origin, a sensor can be rotated about that
  // point without changing anything: one of x, y, yaw per sensor. The
  // wheels' common scale goes with it.
  EXPECT_TRUE(u.count(kNavX) || u.count(kNavY) || u.count(kNavYaw)) << names(u);
  EXPECT_TRUE(u.count(kGimbalX) || u.count(kGimbalY) || u.count(kGimbalYaw)) << names(u);
  EXPECT_TRUE(u.count(kLeftRadiusScale) || u.count(kRightRadiusScale) || u.count(kTrackScale)) << names(u);
  expectHeldAtPrior(r, robot.nominal);
  EXPECT_TRUE(mentions(r.verdict, "too short")) << "distance driven is ~0";
}

TEST(Observability, GaugeBetweenGimbalPitchAndZeroOffsetIsAlwaysFlagged) {
  const Robot robot;
  const CalibrationParameters truth = perturbedParameters(robot.nominal, 14);
  SyntheticConfig cfg;
  cfg.duration = 100;
  const CalibrationResult r = run(robot, cfg, truth);
  const std::set<int> u = unobservable(r);
  EXPECT_EQ(u, (std::set<int>{kNavZ, kNavRoll, kNavPitch, kGimbalPitch})) << names(u);
  EXPECT_TRUE(mentions(r.notes, "cannot be told apart from the gimbal zero offset"));
  // The LiDAR pose is right for any encoder reading although pitch was held:
  // the error does not depend on the reading (the gauge is exact), and it is
  // within the estimate's own uncertainty.
  std::vector<Eigen::Vector3d> rot_err;
  for (double reading : {-0.6, 0.0, 0.7}) {
    const Eigen::Isometry3d a = robot.geometry.lidarPose(truth, reading + truth.gimbal_zero_offset);
    const Eigen::Isometry3d b = robot.geometry.lidarPose(r.params, reading + truth.gimbal_zero_offset);
    rot_err.push_back(logSO3(b.linear() * a.linear().transpose()));  // base frame
    EXPECT_LT(rot_err.back().norm(), 0.15 * M_PI / 180);
    EXPECT_LT((a.translation() - b.translation()).norm(), 0.006);
  }
  EXPECT_LT((rot_err[0] - rot_err[1]).norm(), 0.01 * M_PI / 180);
  EXPECT_LT((rot_err[2] - rot_err[1]).norm(), 0.01 * M_PI / 180);
}
