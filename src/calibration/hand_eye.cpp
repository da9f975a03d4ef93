#include "robobim/calibration/hand_eye.h"

#include "robobim/calibration/geometry.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>

namespace robobim {
namespace calibration {
namespace {


// Axis scatter of the rotations of A: eigenvalues of sum w a a^T, normalised.
void axisSpread(const std::vector<MotionPair>& pairs, double* s2, double* s3) {
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : pairs) {
    const Eigen::Vector3d a = logSO3(p.A.linear());
    C += p.weight * a * a.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  const Eigen::Vector3d ev = es.eigenvalues();  // ascending
  const double top = std::max(ev[2], 1e-300);
  *s2 = ev[1] / top;
  *s3 = ev[0] / top;
}

// Minimal rotation taking unit u onto unit v.
Eigen::Matrix3d rotationBetween(const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
  return Eigen::Quaterniond::FromTwoVectors(u, v).toRotationMatrix();
}

Eigen::Matrix3d projectToSO3(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

// The common start of the solvers: the axis spread of the pairs, or false
// (with the message) when there are too few of them.
bool startSolution(const std::vector<MotionPair>& pairs, HandEyeSolution* sol) {
  if (pairs.size() < 2) {
    sol->message = "fewer than 2 motion pairs";
    return false;
  }
  axisSpread(pairs, &sol->axis_spread_2, &sol->axis_spread_3);
  return true;
}

}  // namespace

HandEyeSolution solveHandEyeGeneral(const std::vector<MotionPair>& pairs) {
  HandEyeSolution sol;
  if (!startSolution(pairs, &sol)) return sol;
  // Park & Martin: alpha = R_X beta for the rotation vectors; the least-squares
  // rotation is the orthogonal Procrustes solution of sum w alpha beta^T.
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (const auto& p : pairs)
    H += p.weight * logSO3(p.A.linear()) * logSO3(p.B.linear()).transpose();
  const Eigen::Matrix3d R = projectToSO3(H);
  // (R_A - I) t = R t_B - t_A, stacked.
  Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (const auto& p : pairs) {
    const Eigen::Matrix3d M = p.A.linear() - Eigen::Matrix3d::Identity();
    const Eigen::Vector3d r = R * p.B.translation() - p.A.translation();
    N += p.weight * M.transpose() * M;
    g += p.weight * M.transpose() * r;
  }
  N += 1e-9 * N.trace() * Eigen::Matrix3d::Identity();
  sol.X.linear() = R;
  sol.X.translation() = N.ldlt().solve(g);
  sol.ok = sol.axis_spread_2 > 1e-4;
  if (!sol.ok) sol.message = "rotation axes do not span 3D (planar motion)";
  return sol;
}

HandEyeSolution solveHandEyePlanar(const std::vector<MotionPair>& pairs, double z,
                                   const std::vector<Eigen::Vector3d>& floor_normals) {
  HandEyeSolution sol;
  if (!startSolution(pairs, &sol)) return sol;
  // Tilt: the base z axis in the sensor frame, from the floor normals when
  // there are some (far more precise), else from the signed rotation axes.
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  for (const auto& n : floor_normals) up += n;
  if (up.norm() < 1e-9) {
    for (const auto& p : pairs) {
      const double yaw_a = logSO3(p.A.linear()).z();
      up += p.weight * yaw_a * logSO3(p.B.linear());
    }
  }
  if (up.norm() < 1e-12) {
    up = Eigen::Vector3d::UnitZ();
    sol.message = "no rotation and no floor: tilt unknown, assumed level";
  }
  up.normalize();
  const Eigen::Matrix3d R0 = rotationBetween(up, Eigen::Vector3d::UnitZ());
  // (R_A - I) t_xy + t_A = Rz(psi) (R0 t_B)_xy, linear in (tx, ty, c, s).
  Eigen::Matrix4d N = Eigen::Matrix4d::Zero();
  Eigen::Vector4d g = Eigen::Vector4d::Zero();
  for (const auto& p : pairs) {
    const Eigen::Matrix2d RA = p.A.linear().topLeftCorner<2, 2>();
    const Eigen::Vector3d tb = R0 * p.B.translation();
    Eigen::Matrix<double, 2, 4> M;
    M.leftCols<2>() = RA - Eigen::Matrix2d::Identity();
    M.col(2) = -Eigen::Vector2d(tb.x(), tb.y());
    M.col(3) = -Eigen::Vector2d(-tb.y(), tb.x());
    const Eigen::Vector2d rhs = -p.A.translation().head<2>();
    N += p.weight * M.transpose() * M;
    g += p.weight * M.transpose() * rhs;
  }
  N += 1e-9 * N.trace() * Eigen::Matrix4d::Identity();
  const Eigen::Vector4d u = N.ldlt().solve(g);
  const double psi = std::atan2(u[3], u[2]);
  // Re-solve the translation with the unit-norm rotation.
  Eigen::Matrix2d N2 = Eigen::Matrix2d::Zero();
  Eigen::Vector2d g2 = Eigen::Vector2d::Zero();
  const Eigen::Matrix2d Rz = Eigen::Rotation2Dd(psi).toRotationMatrix();
  for (const auto& p : pairs) {
    const Eigen::Matrix2d M = p.A.linear().topLeftCorner<2, 2>() - Eigen::Matrix2d::Identity();
    const Eigen::Vector3d tb = R0 * p.B.translation();
    const Eigen::Vector2d r = Rz * tb.head<2>() - p.A.translation().head<2>();
    N2 += p.weight * M.transpose() * M;
    g2 += p.weight * M.transpose() * r;
  }
  N2 += 1e-9 * std::max(N2.trace(), 1e-12) * Eigen::Matrix2d::Identity();
  const Eigen::Vector2d txy = N2.ldlt().solve(g2);
  sol.X.linear() = Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R0;
  sol.X.translation() = Eigen::Vector3d(txy.x(), txy.y(), z);
  sol.ok = true;
  return sol;
}

HandEyeSolution solveHandEye(const std::vector<MotionPair>& pairs, double z_if_planar,
                             const std::vector<Eigen::Vector3d>& floor_normals) {
  double s2 = 0, s3 = 0;
  if (pairs.size() >= 2) axisSpread(pairs, &s2, &s3);
  // Rotation axes that spread by less than ~6 degrees rms: treat as planar.
  if (s2 > 0.01) {
    HandEyeSolution g = solveHandEyeGeneral(pairs);
    if (g.ok) return g;
  }
  return solveHandEyePlanar(pairs, z_if_planar, floor_normals);
}

PlanarOdometryCalibration solvePlanarOdometryCalibration(
    const std::vector<PlanarOdometryInterval>& intervals, double track) {
  PlanarOdometryCalibration out;
  if (intervals.size() < 3) {
    out.message = "fewer than 3 intervals";
    return out;
  }
  // 1) yaw_k = J_r * sum(R)/track - J_l * sum(L)/track  (J = s / s_t), linear.
  Eigen::Matrix2d N = Eigen::Matrix2d::Zero();
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  for (const auto& iv : intervals) {
    Eigen::Vector2d a = Eigen::Vector2d::Zero();
    for (const auto& w : iv.wheel_travel) a += Eigen::Vector2d(w.x(), -w.y()) / track;
    N += a * a.transpose();
    g += a * iv.sensor_motion.z();
  }
  Eigen::Vector2d J(1.0, 1.0);  // (J_r, J_l)
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(N);
  if (es.eigenvalues()[0] > 1e-6 * std::max(es.eigenvalues()[1], 1e-300) && es.eigenvalues()[1] > 0) {
    J = N.ldlt().solve(g);
  } else {
    out.message = "turns too small to separate the wheel radii: nominal ratios kept";
  }
  // 2) With J fixed the base motion's translation scales with s_t:
  //    (R_A - I) t + s_t t'_A - R(psi) t_B = 0, homogeneous in (tx, ty, s_t, c, s).
  Eigen::Matrix<double, 5, 5> Q = Eigen::Matrix<double, 5, 5>::Zero();
  for (const auto& iv : intervals) {
    Eigen::Vector3d A = Eigen::Vector3d::Zero();  // with s_t = 1
    for (size_t i = 0; i < iv.wheel_travel.size(); ++i) {
      const double R = iv.wheel_travel[i].x(), L = iv.wheel_travel[i].y();
      const double ds = 0.5 * (J.x() * R + J.y() * L);
      const double dphi = (J.x() * R - J.y() * L) / track;
      const double e = i < iv.chord_error.size() ? iv.chord_error[i] : 0.0;
      const double c = ds * sinc(0.5 * dphi);
      A = composePlanar(A, Eigen::Vector3d(c * std::cos(0.5 * dphi + e), c * std::sin(0.5 * dphi + e), dphi));
    }
    const double ca = std::cos(A.z()), sa = std::sin(A.z());
    const Eigen::Vector2d tb = iv.sensor_motion.head<2>();
    Eigen::Matrix<double, 2, 5> M;
    M << ca - 1, -sa, A.x(), -tb.x(), tb.y(),  //
        sa, ca - 1, A.y(), -tb.y(), -tb.x();
    Q += M.transpose() * M;
  }
  // Minimise z^T Q z subject to c^2 + s^2 = 1: eliminate u = (tx, ty, s_t).
  const Eigen::Matrix3d Quu = Q.topLeftCorner<3, 3>() + 1e-12 * Q.trace() * Eigen::Matrix3d::Identity();
  const Eigen::Matrix<double, 3, 2> Quv = Q.topRightCorner<3, 2>();
  const Eigen::Matrix2d S = Q.bottomRightCorner<2, 2>() - Quv.transpose() * Quu.ldlt().solve(Quv);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es2(S);
  Eigen::Vector2d v = es2.eigenvectors().col(0);
  Eigen::Vector3d u = -Quu.ldlt().solve(Quv * v);
  if (u.z() < 0) {
    v = -v;
    u = -u;
  }
  const double st = u.z();
  if (!(st > 0.5 && st < 2.0)) {
    out.message = "track scale estimate " + std::to_string(st) + " implausible: motion not exciting";
    return out;
  }
  out.intrinsics = Eigen::Vector3d(J.y() * st, J.x() * st, st);
  out.sensor = Eigen::Vector3d(u.x(), u.y(), std::atan2(v.y(), v.x()));
  out.ok = true;
  return out;
}

double estimateTimeOffset(const std::vector<double>& stamps, const std::vector<double>& rates,
                          const std::function<double(double)>& ref, double max_offset,
                          double* score_out) {
  const size_t n = std::min(stamps.size(), rates.size());
  if (n < 10) {
    if (score_out) *score_out = 0;
    return 0.0;
  }
  double mean_w = 0;
  for (size_t k = 0; k < n; ++k) mean_w += rates[k];
  mean_w /= static_cast<double>(n);
  auto score = [&](double tau) {
    double sxy = 0, sxx = 0, syy = 0, mean_r = 0;
    std::vector<double> r(n);
    for (size_t k = 0; k < n; ++k) mean_r += (r[k] = ref(stamps[k] - tau));
    mean_r /= static_cast<double>(n);
    for (size_t k = 0; k < n; ++k) {
      const double x = rates[k] - mean_w, y = r[k] - mean_r;
      sxy += x * y;
      sxx += x * x;
      syy += y * y;
    }
    return sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : 0.0;
  };
  // Coarse grid, then a fine one around the peak, then a parabola.
  double best = 0, best_s = -2;
  for (double tau = -max_offset; tau <= max_offset + 1e-12; tau += 0.005) {
    const double s = score(tau);
    if (s > best_s) best_s = s, best = tau;
  }
  const double h = 0.0005;
  double center = best;
  for (double tau = center - 0.006; tau <= center + 0.006 + 1e-12; tau += h) {
    const double s = score(tau);
    if (s > best_s) best_s = s, best = tau;
  }
  const double sm = score(best - h), s0 = score(best), sp = score(best + h);
  const double den = sm - 2 * s0 + sp;
  if (den < 0) best += 0.5 * h * (sm - sp) / den;
  if (score_out) *score_out = best_s;
  return best;
}

int gimbalGaugeCoordinate(const SensorGeometry& geometry, const Eigen::Isometry3d& gimbal_base) {
  const Eigen::Vector3d axis_parent =
      gimbal_base.linear() * geometry.gimbal_joint_origin.linear() * geometry.gimbal_axis;
  const Eigen::Matrix3d E = rpyToLeftRotationJacobian(rpyFromRotation(gimbal_base.linear()));
  const Eigen::Vector3d c = E.colPivHouseholderQr().solve(axis_parent);
  int best = 0;
  c.cwiseAbs().maxCoeff(&best);
  return 3 + best;
}

namespace {
// Finds delta so that coordinate `held` of Q * Rot(a, delta) * O^-1 equals
// `target`; the root closest to `near`.
bool solveGauge(const Eigen::Isometry3d& Q, const SensorGeometry& g, double target, int held,
                double near, double* delta) {
  const Eigen::Isometry3d Oinv = g.gimbal_joint_origin.inverse();
  auto f = [&](double d) {
    Eigen::Isometry3d T = Q;
    T.rotate(Eigen::AngleAxisd(d, g.gimbal_axis));
    T = T * Oinv;
    return wrapAngle(rpyFromRotation(T.linear())[held - 3] - target);
  };
  double best = std::numeric_limits<double>::infinity();
  bool found = false;
  const double step = M_PI / 360;
  double a = near - M_PI, fa = f(a);
  for (int i = 1; i <= 720; ++i) {
    const double b = near - M_PI + i * step, fb = f(b);
    // A sign change with small values is a root (not the +-pi wrap).
    if (fa * fb <= 0 && std::abs(fa) < 0.5 && std::abs(fb) < 0.5) {
      double lo = a, hi = b, flo = fa;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi), fm = f(mid);
        if ((fm <= 0) == (flo <= 0)) lo = mid, flo = fm; else hi = mid;
      }
      const double r = 0.5 * (lo + hi);
      if (std::abs(r - near) < std::abs(best - near)) best = r;
      found = true;
    }
    a = b;
    fa = fb;
  }
  if (found) *delta = best;
  return found;
}

// The split of Q = gimbal_base * O * Rot(a, -zero_offset) whose coordinate
// `held` is `target` (solveGauge's root closest to `near`); not ok if none.
GimbalSplit splitAtGauge(const Eigen::Isometry3d& Q, const SensorGeometry& g, double target, int held,
                         double near) {
  GimbalSplit out;
  double delta = near;
  if (!solveGauge(Q, g, target, held, near, &delta)) return out;
  Eigen::Isometry3d T = Q;
  T.rotate(Eigen::AngleAxisd(delta, g.gimbal_axis));
  out.gimbal_base = T * g.gimbal_joint_origin.inverse();
  out.zero_offset = delta;
  out.ok = true;
  return out;
}
}  // namespace

GimbalSplit splitGimbalChain(const std::vector<std::pair<double, Eigen::Isometry3d>>& rp,
                             const SensorGeometry& g, const Eigen::Isometry3d& prior, int held) {
  GimbalSplit out;
  if (rp.empty()) return out;
  // Q = gimbal_base * O * Rot(a, -delta) from each reading; average.
  Eigen::Matrix3d Rsum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d tsum = Eigen::Vector3d::Zero();
  for (const auto& [reading, X] : rp) {
    Eigen::Isometry3d Q = g.base_T_gimbal_parent.inverse() * X * g.gimbal_link_T_lidar.inverse();
    Q.rotate(Eigen::AngleAxisd(-reading, g.gimbal_axis));
    Rsum += Q.linear();
    tsum += Q.translation();
  }
  Eigen::Isometry3d Q = Eigen::Isometry3d::Identity();
  Q.linear() = projectToSO3(Rsum);
  Q.translation() = tsum / static_cast<double>(rp.size());
  return splitAtGauge(Q, g, rpyFromRotation(prior.linear())[held - 3], held, 0.0);
}

GimbalSplit equivalentGimbalGauge(const Eigen::Isometry3d& gimbal_base, double zero_offset,
                                  const SensorGeometry& g, const Eigen::Isometry3d& reference,
                                  int held) {
  Eigen::Isometry3d Q = gimbal_base * g.gimbal_joint_origin;
  Q.rotate(Eigen::AngleAxisd(-zero_offset, g.gimbal_axis));
  return splitAtGauge(Q, g, rpyFromRotation(reference.linear())[held - 3], held, zero_offset);
}

}  // namespace calibration
}  // namespace robobim
