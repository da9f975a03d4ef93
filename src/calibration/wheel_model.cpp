#include "robobim/calibration/wheel_model.h"

#include "robobim/calibration/geometry.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace robobim {
namespace calibration {
namespace {

// sin(h)/h and its derivative, with series near 0.
double sincDerivative(double h) {
  return std::abs(h) < 1e-4 ? -h / 3.0 : (h * std::cos(h) - std::sin(h)) / (h * h);
}

// d(a o b)/da and d(a o b)/db for planar composition.
void composeJacobians(const Eigen::Vector3d& a, const Eigen::Vector3d& b, Eigen::Matrix3d* Ja,
                      Eigen::Matrix3d* Jb) {
  const double c = std::cos(a.z()), s = std::sin(a.z());
  const Eigen::Vector2d rb(c * b.x() - s * b.y(), s * b.x() + c * b.y());
  *Ja << 1, 0, -rb.y(), 0, 1, rb.x(), 0, 0, 1;
  *Jb << c, -s, 0, s, c, 0, 0, 0, 1;
}

}  // namespace

WheelOdometryModel::WheelOdometryModel(const std::vector<OdometrySample>& wheel,
                                       double nominal_track)
    : track_(nominal_track) {
  if (wheel.size() < 2)
    throw std::invalid_argument("wheel odometry has " + std::to_string(wheel.size()) +
                                " samples; at least 2 are needed");
  if (!(nominal_track > 0)) throw std::invalid_argument("nominal track must be > 0");
  origin_ = planarFromPose(wheel.front().pose);
  steps_.reserve(wheel.size() - 1);
  for (size_t k = 1; k < wheel.size(); ++k) {
    const double dt = wheel[k].stamp - wheel[k - 1].stamp;
    if (!(dt > 0))
      throw std::invalid_argument("wheel odometry stamps not increasing at sample " +
                                  std::to_string(k) + " (" + std::to_string(wheel[k - 1].stamp) +
                                  " -> " + std::to_string(wheel[k].stamp) + ")");
    const Eigen::Vector3d d =
        planarFromPose(wheel[k - 1].pose.inverse() * wheel[k].pose);
    const double dphi = d.z();
    const double chord = std::hypot(d.x(), d.y());
    WheelStep s;
    s.t0 = wheel[k - 1].stamp;
    s.t1 = wheel[k].stamp;
    double ds = 0;
    if (chord > 1e-12) {
      const double h = 0.5 * dphi;
      const double along = d.x() * std::cos(h) + d.y() * std::sin(h);
      const double sign = along >= 0 ? 1.0 : -1.0;
      ds = sign * chord / sinc(h);
      const double gamma = std::atan2(sign * d.y(), sign * d.x());
      s.chord_error = wrapAngle(gamma - h);
    }
    s.right = ds + 0.5 * dphi * track_;
    s.left = ds - 0.5 * dphi * track_;
    steps_.push_back(s);
  }
}

bool WheelOdometryModel::covers(double t0, double t1, double max_gap) const {
  if (steps_.empty() || t0 < startTime() || t1 > endTime()) return false;
  for (size_t k = stepIndex(t0); k < steps_.size() && steps_[k].t0 < t1; ++k)
    if (steps_[k].t1 - steps_[k].t0 > max_gap) return false;
  return true;
}

size_t WheelOdometryModel::stepIndex(double t) const {
  auto it = std::upper_bound(steps_.begin(), steps_.end(), t,
                             [](double tt, const WheelStep& s) { return tt < s.t0; });
  if (it == steps_.begin()) return 0;
  return std::min<size_t>(static_cast<size_t>(it - steps_.begin()) - 1, steps_.size() - 1);
}

Eigen::Vector3d WheelOdometryModel::stepMotion(const WheelStep& s, double alpha,
                                               const Eigen::Vector3d& p,
                                               Eigen::Matrix<double, 3, 4>* J) const {
  const double sl = p.x(), sr = p.y(), st = p.z();
  const double ds1 = 0.5 * (sr * s.right + sl * s.left);
  const double dphi1 = (sr * s.right - sl * s.left) / (st * track_);
  const double ds = alpha * ds1, dphi = alpha * dphi1, e = alpha * s.chord_error;
  const double h = 0.5 * dphi;
  const double sc = sinc(h);
  const double c = ds * sc;
  const double g = h + e;
  const double cg = std::cos(g), sg = std::sin(g);
  if (J) {
    const Eigen::RowVector4d dds(0.5 * alpha * s.left, 0.5 * alpha * s.right, 0.0, ds1);
    const Eigen::RowVector4d ddphi(-alpha * s.left / (st * track_), alpha * s.right / (st * track_),
                                   -dphi / st, dphi1);
    const Eigen::RowVector4d de(0, 0, 0, s.chord_error);
    const Eigen::RowVector4d dc = dds * sc + ds * sincDerivative(h) * 0.5 * ddphi;
    const Eigen::RowVector4d dg = 0.5 * ddphi + de;
    J->row(0) = dc * cg - c * sg * dg;
    J->row(1) = dc * sg + c * cg * dg;
    J->row(2) = ddphi;
  }
  return {c * cg, c * sg, dphi};
}

Eigen::Vector3d WheelOdometryModel::relativeMotion(double t0, double t1,
                                                   const Eigen::Vector3d& p,
                                                   Eigen::Matrix<double, 3, 5>* J) const {
  if (steps_.empty()) throw std::logic_error("relativeMotion on an empty wheel model");
  if (t1 < t0) throw std::invalid_argument("relativeMotion: t1 < t0");
  const size_t k0 = stepIndex(t0), k1 = stepIndex(t1);
  Eigen::Matrix<double, 3, 4> Js;
  if (k0 == k1) {
    const WheelStep& s = steps_[k0];
    const double dt = s.t1 - s.t0;
    const Eigen::Vector3d m = stepMotion(s, (t1 - t0) / dt, p, J ? &Js : nullptr);
    if (J) {
      J->leftCols<3>() = Js.leftCols<3>();
      J->col(3) = -Js.col(3) / dt;
      J->col(4) = Js.col(3) / dt;
    }
    return m;
  }
  // Tail of step k0 (an arc's sub-arc has the same shape), full steps, head of k1.
  const WheelStep& s0 = steps_[k0];
  const double dt0 = s0.t1 - s0.t0;
  Eigen::Vector3d A = stepMotion(s0, (s0.t1 - t0) / dt0, p, J ? &Js : nullptr);
  Eigen::Matrix<double, 3, 5> JA = Eigen::Matrix<double, 3, 5>::Zero();
  if (J) {
    JA.leftCols<3>() = Js.leftCols<3>();
    JA.col(3) = -Js.col(3) / dt0;
  }
  Eigen::Matrix3d Ja, Jb;
  for (size_t k = k0 + 1; k <= k1; ++k) {
    const WheelStep& s = steps_[k];
    const double dt = s.t1 - s.t0;
    const double alpha = k == k1 ? (t1 - s.t0) / dt : 1.0;
    const Eigen::Vector3d b = stepMotion(s, alpha, p, J ? &Js : nullptr);
    if (J) {
      composeJacobians(A, b, &Ja, &Jb);
      Eigen::Matrix<double, 3, 5> Jbf = Eigen::Matrix<double, 3, 5>::Zero();
      Jbf.leftCols<3>() = Js.leftCols<3>();
      if (k == k1) Jbf.col(4) = Js.col(3) / dt;
      JA = Ja * JA + Jb * Jbf;
    }
    A = composePlanar(A, b);
  }
  if (J) *J = JA;
  return A;
}

Eigen::Matrix3d WheelOdometryModel::relativeCovariance(double t0, double t1,
                                                       const Eigen::Vector3d& p,
                                                       const NoiseModel& noise) const {
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  if (steps_.empty() || t1 <= t0) return S;
  const size_t k0 = stepIndex(t0), k1 = stepIndex(t1);
  for (size_t k = k0; k <= k1; ++k) {
    const WheelStep& s = steps_[k];
    const double a = std::max(s.t0, t0), b = std::min(s.t1, t1);
    if (b <= a) continue;
    const double f = (b - a) / (s.t1 - s.t0);
    const Eigen::Vector3d m = stepMotion(s, f, p);
    // Independent noise on each wheel's travel, variance ~ distance rolled.
    const double R = f * s.right, L = f * s.left, T = p.z() * track_;
    const double ds = 0.5 * (p.y() * R + p.x() * L), dphi = m.z();
    Eigen::Matrix<double, 3, 2> J;
    J << 0.5 * p.y(), 0.5 * p.x(),                                                 //
        0.25 * p.y() * dphi + 0.5 * ds * p.y() / T, 0.25 * p.x() * dphi - 0.5 * ds * p.x() / T,  //
        p.y() / T, -p.x() / T;
    const double k2 = noise.wheel_slip_per_sqrt_m * noise.wheel_slip_per_sqrt_m;
    const Eigen::Vector2d var(k2 * std::abs(p.y() * R) + 1e-14, k2 * std::abs(p.x() * L) + 1e-14);
    Eigen::Matrix3d Q = J * var.asDiagonal() * J.transpose();
    Q(2, 2) += noise.wheel_heading_per_sqrt_m * noise.wheel_heading_per_sqrt_m * std::abs(ds);
    Q(1, 1) += 1e-10 * std::abs(ds);
    const Eigen::Matrix3d Ad = adjointPlanar(inversePlanar(m));
    S = Ad * S * Ad.transpose() + Q;
  }
  return S;
}

Eigen::Vector2d WheelOdometryModel::velocity(double t) const {
  if (steps_.empty()) return Eigen::Vector2d::Zero();
  const WheelStep& s = steps_[stepIndex(t)];
  const double dt = s.t1 - s.t0;
  return {0.5 * (s.right + s.left) / dt, (s.right - s.left) / (track_ * dt)};
}

Eigen::Vector3d WheelOdometryModel::poseAt(double t, const Eigen::Vector3d& p) const {
  return composePlanar(origin_, relativeMotion(startTime(), std::max(t, startTime()), p));
}

Eigen::Vector2d WheelOdometryModel::encoderTravel(double ds, double dphi, const Eigen::Vector3d& p,
                                                  double nominal_track) {
  const double true_track = p.z() * nominal_track;
  const double right = ds + 0.5 * dphi * true_track;
  const double left = ds - 0.5 * dphi * true_track;
  return {right / p.y(), left / p.x()};
}

}  // namespace calibration
}  // namespace robobim
