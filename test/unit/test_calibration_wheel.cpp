// Wheel-odometry model of the calibration: exact at nominal intrinsics,
// recovers the true motion with the true intrinsics, and its analytic
// Jacobians agree with central differences.
#include "robobim/calibration/geometry.h"
#include "robobim/calibration/synthetic.h"
#include "robobim/calibration/wheel_model.h"
#include "residuals.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace robobim;
using namespace robobim::calibration;

namespace {

// Odometry integrated with Euler steps (x += ds cos(phi); phi += dphi), as
// many chassis drivers do, from a wheel-speed profile.
std::vector<OdometrySample> eulerOdometry(double duration, double rate, double track) {
  std::vector<OdometrySample> out;
  double x = 0, y = 0, phi = 0;
  for (int k = 0; k <= static_cast<int>(duration * rate); ++k) {
    const double t = k / rate;
    OdometrySample s;
    s.stamp = t;
    s.pose = poseFromPlanar(Eigen::Vector3d(x, y, phi));
    out.push_back(s);
    const double vr = 0.6 + 0.3 * std::sin(0.7 * t), vl = 0.6 - 0.25 * std::sin(0.4 * t + 1);
    const double ds = 0.5 * (vr + vl) / rate, dphi = (vr - vl) / track / rate;
    x += ds * std::cos(phi);
    y += ds * std::sin(phi);
    phi += dphi;
  }
  return out;
}

template <int N, typename F>
Eigen::Matrix<double, 3, N> numericJacobian(F f, const Eigen::Matrix<double, N, 1>& x0, double h) {
  Eigen::Matrix<double, 3, N> J;
  for (int i = 0; i < N; ++i) {
    Eigen::Matrix<double, N, 1> a = x0, b = x0;
    a[i] += h;
    b[i] -= h;
    J.col(i) = (f(a) - f(b)) / (2 * h);
  }
  return J;
}

}  // namespace

TEST(WheelModel, ReproducesEulerOdometryAtNominalIntrinsics) {
  const auto odo = eulerOdometry(20.0, 50.0, 0.52);
  const WheelOdometryModel m(odo, 0.52);
  for (size_t k = 0; k < odo.size(); k += 37) {
    const Eigen::Vector3d p = m.poseAt(odo[k].stamp, Eigen::Vector3d::Ones());
    const Eigen::Vector3d e = planarFromPose(odo[k].pose);
    EXPECT_NEAR(p.x(), e.x(), 1e-9);
    EXPECT_NEAR(p.y(), e.y(), 1e-9);
    EXPECT_NEAR(wrapAngle(p.z() - e.z()), 0.0, 1e-12);
  }
}

TEST(WheelModel, TrueIntrinsicsRecoverTheTrueMotion) {
  SyntheticConfig cfg;
  cfg.duration = 40;
  cfg.wheel_slip = 0;
  SensorGeometry g;
  CalibrationParameters truth;
  truth.left_radius_scale = 1.012;
  truth.right_radius_scale = 0.991;
  truth.track_scale = 1.03;
  SyntheticTruth gt;
  const CalibrationData d = generateSynthetic(cfg, g, truth, &gt);
  const WheelOdometryModel m(d.wheel, g.wheel_track);
  const Eigen::Vector3d p_true(1.012, 0.991, 1.03);
  double nominal_err = 0;
  for (double t0 = 1.0; t0 < 35.0; t0 += 3.1) {
    const double t1 = t0 + 2.3;
    const Eigen::Vector3d truth_rel =
        planarFromPose(gt.base_pose(t0).inverse() * gt.base_pose(t1));
    const Eigen::Vector3d est = m.relativeMotion(t0, t1, p_true);
    EXPECT_NEAR((est.head<2>() - truth_rel.head<2>()).norm(), 0.0, 2e-5) << "t0 " << t0;
    EXPECT_NEAR(wrapAngle(est.z() - truth_rel.z()), 0.0, 2e-6);
    nominal_err = std::max(nominal_err, (m.relativeMotion(t0, t1, Eigen::Vector3d::Ones()).head<2>() -
                                         truth_rel.head<2>()).norm());
  }
  // The nominal intrinsics are visibly wrong (the test has teeth).
  EXPECT_GT(nominal_err, 1e-3);
}

TEST(WheelModel, StepJacobianMatchesCentralDifferences) {
  const auto odo = eulerOdometry(5.0, 50.0, 0.52);
  const WheelOdometryModel m(odo, 0.52);
  WheelStep cases[3] = {m.steps()[40], m.steps()[40], m.steps()[40]};
  cases[1].right = 0.05, cases[1].left = -0.04, cases[1].chord_error = 0.01;    // sharp turn
  cases[2].right = -0.02, cases[2].left = -0.0199999, cases[2].chord_error = 0;  // reversing, ~straight
  for (const WheelStep& s : cases) {
    for (double alpha : {0.3, 1.0}) {
      const Eigen::Vector4d x0(1.01, 0.98, 1.02, alpha);
      Eigen::Matrix<double, 3, 4> J;
      m.stepMotion(s, alpha, x0.head<3>(), &J);
      const auto Jn = numericJacobian<4>(
          [&](const Eigen::Vector4d& x) { return m.stepMotion(s, x[3], x.head<3>()); }, x0, 1e-6);
      EXPECT_LT((J - Jn).cwiseAbs().maxCoeff(), 1e-8) << "analytic\n" << J << "\nnumeric\n" << Jn;
    }
  }
}

TEST(WheelModel, IntervalJacobianMatchesCentralDifferences) {
  const auto odo = eulerOdometry(10.0, 50.0, 0.52);
  const WheelOdometryModel m(odo, 0.52);
  // Endpoints inside steps (the time derivative is the velocity there), one
  // interval within a single step, one over many.
  const double intervals[3][2] = {{2.013, 2.017}, {1.234, 3.871}, {0.507, 9.293}};
  for (const auto& iv : intervals) {
    Eigen::Matrix<double, 5, 1> x0;
    x0 << 0.99, 1.015, 1.04, iv[0], iv[1];
    Eigen::Matrix<double, 3, 5> J;
    m.relativeMotion(iv[0], iv[1], x0.head<3>(), &J);
    const auto Jn = numericJacobian<5>(
        [&](const Eigen::Matrix<double, 5, 1>& x) { return m.relativeMotion(x[3], x[4], x.head<3>()); },
        x0, 1e-7);
    EXPECT_LT((J - Jn).cwiseAbs().maxCoeff(), 2e-6) << "analytic\n" << J << "\nnumeric\n" << Jn;
  }
}

TEST(WheelModel, CeresCostJacobianMatchesNumeric) {
  const auto odo = eulerOdometry(10.0, 50.0, 0.52);
  const WheelOdometryModel m(odo, 0.52);
  internal::WheelMotionCost cost(&m, 3.0, 4.2);
  double p[3] = {1.01, 0.99, 1.02}, tau[1] = {0.013};
  const double* params[2] = {p, tau};
  double r[3], J0[9], J1[3];
  double* jac[2] = {J0, J1};
  ASSERT_TRUE(cost.Evaluate(params, r, jac));
  const double h = 1e-7;
  for (int i = 0; i < 4; ++i) {
    double pa[3] = {p[0], p[1], p[2]}, pb[3] = {p[0], p[1], p[2]}, ta[1] = {tau[0]}, tb[1] = {tau[0]};
    if (i < 3) pa[i] += h, pb[i] -= h; else ta[0] += h, tb[0] -= h;
    const double* pa_[2] = {pa, ta};
    const double* pb_[2] = {pb, tb};
    double ra[3], rb[3];
    cost.Evaluate(pa_, ra, nullptr);
    cost.Evaluate(pb_, rb, nullptr);
    for (int k = 0; k < 3; ++k) {
      const double num = (ra[k] - rb[k]) / (2 * h);
      const double ana = i < 3 ? J0[k * 3 + i] : J1[k];
      EXPECT_NEAR(ana, num, 2e-6) << "row " << k << " param " << i;
    }
  }
}

TEST(WheelModel, CovarianceGrowsWithDistance) {
  const auto odo = eulerOdometry(20.0, 50.0, 0.52);
  const WheelOdometryModel m(odo, 0.52);
  NoiseModel n;
  const Eigen::Matrix3d a = m.relativeCovariance(1.0, 2.0, Eigen::Vector3d::Ones(), n);
  const Eigen::Matrix3d b = m.relativeCovariance(1.0, 6.0, Eigen::Vector3d::Ones(), n);
  EXPECT_GT(b.trace(), 3 * a.trace());
  EXPECT_GT(a.determinant(), 0.0);
}

TEST(WheelModel, RejectsBadInput) {
  std::vector<OdometrySample> one(1);
  EXPECT_THROW(WheelOdometryModel(one, 0.52), std::invalid_argument);
  auto odo = eulerOdometry(2.0, 50.0, 0.52);
  odo[10].stamp = odo[9].stamp;
  try {
    WheelOdometryModel m(odo, 0.52);
    FAIL() << "accepted a repeated stamp";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sample 10"), std::string::npos) << e.what();
  }
}
