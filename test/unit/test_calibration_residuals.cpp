// Residuals of the calibration: zero at the truth on noise-free data, not zero
// away from it, and their (automatic) Jacobians on the manifold agree with
// numeric differentiation (ceres::GradientChecker).
#include "residuals.h"
#include "robobim/calibration/geometry.h"
#include "robobim/calibration/synthetic.h"

#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>
#include <gtest/gtest.h>

#include <memory>

using namespace robobim;
using namespace robobim::calibration;
using namespace robobim::calibration::internal;

namespace {

using PoseManifold = ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>>;

void toBlock(const Eigen::Isometry3d& T, double* b) {
  Eigen::Quaterniond q(T.linear());
  b[0] = q.x(), b[1] = q.y(), b[2] = q.z(), b[3] = q.w();
  b[4] = T.translation().x(), b[5] = T.translation().y(), b[6] = T.translation().z();
}

struct Fixture : public ::testing::Test {
  void SetUp() override {
    geometry.gimbal_joint_origin.translation() = Eigen::Vector3d(0, 0, 0.24);
    geometry.gimbal_link_T_lidar.translation() = Eigen::Vector3d(0, 0, -0.02);
    nominal.nav_laser = poseFromXyzRpy(Eigen::Vector3d(0.6, 0, 1.07), Eigen::Vector3d::Zero());
    nominal.gimbal_base = poseFromXyzRpy(Eigen::Vector3d(0.15, 0, 1.03), Eigen::Vector3d::Zero());
    truth = perturbedParameters(nominal, 3);
    SyntheticConfig cfg;
    cfg.duration = 40;
    cfg.wheel_slip = cfg.nav_xy = cfg.nav_yaw = cfg.lidar_xyz = cfg.lidar_rot = 0;
    cfg.gimbal_noise = cfg.plane_tilt = cfg.plane_d = 0;
    cfg.sweep = true;  // the gimbal moves: every derivative is exercised
    cfg.gimbal_angles = {-0.4, 0.5};
    data = generateSynthetic(cfg, geometry, truth);
    wheel = WheelOdometryModel(data.wheel, geometry.wheel_track);
    track.build(data.lidar);
    setBlocks(truth);
  }
  void setBlocks(const CalibrationParameters& p) {
    toBlock(p.nav_laser, nav);
    toBlock(p.gimbal_base, gb);
    zero[0] = p.gimbal_zero_offset;
    tau_n[0] = p.time_offset_nav_scan;
    tau_l[0] = p.time_offset_lidar;
    tau_g[0] = p.time_offset_gimbal;
    intr[0] = p.left_radius_scale, intr[1] = p.right_radius_scale, intr[2] = p.track_scale;
  }
  // Checks the Jacobians (tangent space) against numeric differences and
  // returns the residual norm. The wheel model is smooth only between its
  // 20 ms steps, so Ridders' extrapolation must start from a small step.
  double check(const ceres::CostFunction& cost, const std::vector<const ceres::Manifold*>& manifolds,
               std::vector<double*> params) {
    ceres::NumericDiffOptions nd;
    nd.ridders_relative_initial_step_size = 1e-5;
    ceres::GradientChecker checker(&cost, &manifolds, nd);
    ceres::GradientChecker::ProbeResults res;
    std::vector<const double*> cp(params.begin(), params.end());
    checker.Probe(cp.data(), 1e-5, &res);
    EXPECT_TRUE(res.return_value);
    for (size_t b = 0; b < res.local_jacobians.size(); ++b) {
      const Eigen::MatrixXd& a = res.local_jacobians[b];
      const Eigen::MatrixXd& n = res.local_numeric_jacobians[b];
      for (int i = 0; i < a.rows(); ++i)
        for (int j = 0; j < a.cols(); ++j)
          EXPECT_NEAR(a(i, j), n(i, j), 1e-7 + 1e-5 * std::abs(n(i, j)))
              << "block " << b << " row " << i << " col " << j;
    }
    double sq = 0;
    for (int i = 0; i < res.residuals.size(); ++i) sq += res.residuals[i] * res.residuals[i];
    return std::sqrt(sq);
  }

  SensorGeometry geometry;
  CalibrationParameters nominal, truth;
  CalibrationData data;
  WheelOdometryModel wheel;
  LidarTrack track;
  double nav[7], gb[7], zero[1], tau_n[1], tau_l[1], tau_g[1], intr[3];
  PoseManifold pose_manifold;
};

}  // namespace

TEST_F(Fixture, NavWheelResidualZeroAtTruthAndJacobianChecks) {
  const auto& n = data.nav;
  const size_t i = 50, j = 60;
  const Eigen::Isometry3d B = poseFromPlanar(planarFromPose(n[i].pose.inverse() * n[j].pose));
  auto* f = new NavWheelResidual(&wheel, n[i].stamp, n[j].stamp, B, Eigen::Matrix3d::Identity(), &geometry);
  ceres::AutoDiffCostFunction<NavWheelResidual, 3, 3, 1, 7> cost(f);
  const double at_truth = check(cost, {nullptr, nullptr, &pose_manifold}, {intr, tau_n, nav});
  // (The 20 ms wheel steps are constant-curvature arcs; the steering weave
  // bends within a step: ~0.02 mm.)
  EXPECT_LT(at_truth, 1e-4);
  setBlocks(nominal);
  const double at_nominal = check(cost, {nullptr, nullptr, &pose_manifold}, {intr, tau_n, nav});
  EXPECT_GT(at_nominal, 1e-3);
}

TEST_F(Fixture, LidarWheelResidualZeroAtTruthAndJacobianChecks) {
  const auto& l = data.lidar;
  const size_t i = 120, j = 131;
  const Eigen::Isometry3d B = l[i].pose.inverse() * l[j].pose;
  auto* f = new LidarWheelResidual(&wheel, l[i].stamp, l[j].stamp, B, Matrix6d::Identity(), &geometry,
                                   &data.gimbal);
  ceres::AutoDiffCostFunction<LidarWheelResidual, 6, 3, 1, 7, 1, 1> cost(f);
  const std::vector<const ceres::Manifold*> m = {nullptr, nullptr, &pose_manifold, nullptr, nullptr};
  EXPECT_LT(check(cost, m, {intr, tau_l, gb, zero, tau_g}), 2e-5);
  // The gimbal time offset matters while the gimbal moves.
  tau_g[0] += 0.02;
  EXPECT_GT(check(cost, m, {intr, tau_l, gb, zero, tau_g}), 1e-4);
}

TEST_F(Fixture, LoopResidualZeroAtTruthAndJacobianChecks) {
  const auto& n = data.nav;
  const size_t i = 80, j = 91;
  const Eigen::Isometry3d B = poseFromPlanar(planarFromPose(n[i].pose.inverse() * n[j].pose));
  auto* f = new NavLidarLoopResidual(n[i].stamp, n[j].stamp, B, Eigen::Matrix3d::Identity(), &geometry,
                                     &data.gimbal, &track);
  ceres::AutoDiffCostFunction<NavLidarLoopResidual, 3, 7, 7, 1, 1, 1, 1> cost(f);
  const std::vector<const ceres::Manifold*> m = {&pose_manifold, &pose_manifold, nullptr,
                                                 nullptr,        nullptr,        nullptr};
  // Interpolating the 10 Hz gimbal-LiDAR track between sweeps costs a little
  // (the base accelerates between sweeps: ~0.1-0.3 mm, ~0.01 deg).
  EXPECT_LT(check(cost, m, {nav, gb, zero, tau_n, tau_l, tau_g}), 5e-4);
  tau_n[0] += 0.03;
  EXPECT_GT(check(cost, m, {nav, gb, zero, tau_n, tau_l, tau_g}), 3e-3);
}

TEST_F(Fixture, GroundPlaneResidualZeroAtTruthAndJacobianChecks) {
  const GroundPlaneObservation& p = data.ground[77];
  auto* f = new GroundPlaneResidual(p.stamp, p.normal, p.d, Eigen::Matrix3d::Identity(), &geometry,
                                    &data.gimbal);
  ceres::AutoDiffCostFunction<GroundPlaneResidual, 3, 7, 1, 1, 1> cost(f);
  const std::vector<const ceres::Manifold*> m = {&pose_manifold, nullptr, nullptr, nullptr};
  // (Linear interpolation of the 200 Hz encoder readings costs ~1e-6.)
  EXPECT_LT(check(cost, m, {gb, zero, tau_l, tau_g}), 1e-5);
  zero[0] += 0.01;  // the floor tilts in the LiDAR's view
  EXPECT_GT(check(cost, m, {gb, zero, tau_l, tau_g}), 5e-3);
}

TEST_F(Fixture, MountCoordinatePriorJacobianChecks) {
  for (int c = 0; c < 6; ++c) {
    ceres::AutoDiffCostFunction<MountCoordinatePrior, 1, 7> cost(new MountCoordinatePrior(c, 0.1, 3.0));
    check(cost, {&pose_manifold}, {gb});
  }
  // Value: the prior of the URDF rpy coordinate.
  MountCoordinatePrior pitch(4, 0.0, 1.0);
  double r = 0;
  pitch(gb, &r);
  EXPECT_NEAR(r, rpyFromRotation(truth.gimbal_base.linear()).y(), 1e-12);
}

TEST(ResidualHelpers, LidarTrackInterpolatesLikePoseBuffer) {
  std::vector<OdometrySample> s(3);
  s[0].stamp = 0, s[1].stamp = 0.1, s[2].stamp = 0.2;
  s[1].pose = poseFromXyzRpy(Eigen::Vector3d(0.1, 0.02, 0), Eigen::Vector3d(0.01, 0, 0.2));
  s[2].pose = poseFromXyzRpy(Eigen::Vector3d(0.2, 0.05, 0.01), Eigen::Vector3d(0.02, 0.01, 0.4));
  LidarTrack t;
  t.build(s);
  const Pose<double> p = t.at(0.15);
  const Eigen::Quaterniond qa(s[1].pose.linear()), qb(s[2].pose.linear());
  EXPECT_LT(p.q.angularDistance(qa.slerp(0.5, qb)), 1e-12);
  EXPECT_LT((p.t - 0.5 * (s[1].pose.translation() + s[2].pose.translation())).norm(), 1e-12);
}

TEST(ResidualHelpers, ScrewInterpolationIsExactOnAnArc) {
  // Constant body twist: a helix piece.
  Eigen::Matrix<double, 6, 1> xi;
  xi << 0.05, 0.002, 0.001, 0.01, -0.02, 0.09;
  auto exp_se3 = [](const Eigen::Matrix<double, 6, 1>& x) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
    M.topLeftCorner<3, 3>() = skew(x.tail<3>());
    M.topRightCorner<3, 1>() = x.head<3>();
    Eigen::Matrix4d E = Eigen::Matrix4d::Identity(), term = Eigen::Matrix4d::Identity();
    for (int k = 1; k < 30; ++k) E += (term = term * M / k);
    T.matrix() = E;
    return T;
  };
  for (double theta_scale : {1.0, 8.0}) {  // small-angle series and the exact branch
    const Eigen::Matrix<double, 6, 1> x = xi * theta_scale;
    const Pose<double> D = Pose<double>::constant(exp_se3(x));
    for (double a : {0.0, 0.3, 0.77, 1.0}) {
      const Pose<double> P = screwInterpolate(D, a);
      const Eigen::Isometry3d want = exp_se3(a * x);
      EXPECT_LT((P.t - want.translation()).norm(), 1e-9) << a;
      EXPECT_LT(P.q.angularDistance(Eigen::Quaterniond(want.linear())), 1e-9);
    }
  }
}
