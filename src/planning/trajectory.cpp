#include "robobim/planning/trajectory.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "robobim/common/robot_model.h"

namespace robobim {
namespace planning {

int countCusps(const Path& path) {
  int cusps = 0;
  for (size_t i = 1; i < path.size(); ++i)
    if (path[i].direction != path[i - 1].direction) ++cusps;
  return cusps;
}

double pathLength(const Path& path) {
  double l = 0;
  for (size_t i = 1; i < path.size(); ++i)
    l += std::hypot(path[i].pose.x - path[i - 1].pose.x, path[i].pose.y - path[i - 1].pose.y);
  return l;
}

TrajectoryLimits TrajectoryLimits::fromChassis(const ChassisParams& c) {
  TrajectoryLimits l;
  l.max_speed = c.max_speed;
  l.max_reverse_speed = c.max_reverse_speed;
  l.max_acceleration = c.max_acceleration;
  l.max_deceleration = c.max_deceleration;
  l.max_steering_rate = c.max_steering_rate;
  l.wheelbase = c.wheelbase;
  return l;
}

Trajectory timeParametrize(const Path& path, const TrajectoryLimits& lim) {
  if (path.empty()) throw std::invalid_argument("timeParametrize: empty path");
  if (!(lim.max_speed > 0 && lim.max_reverse_speed > 0 && lim.max_acceleration > 0 &&
        lim.max_deceleration > 0 && lim.max_lateral_acceleration > 0 &&
        lim.max_steering_rate > 0 && lim.wheelbase > 0 && lim.speed_scale > 0 &&
        lim.speed_scale <= 1 && lim.steering_transition > 0))
    throw std::invalid_argument("timeParametrize: every limit must be > 0 (speed_scale in (0, 1])");
  const size_t n = path.size();
  Trajectory traj;
  traj.points.resize(n);
  if (n == 1) {
    traj.points[0].pose = path[0].pose;
    traj.points[0].s = path[0].s;
    traj.points[0].curvature = path[0].curvature;
    traj.points[0].direction = path[0].direction;
    return traj;
  }
  // Interval k = motion from sample k to k+1; its curvature and direction
  // are those of sample k+1 (the sample that ends it).
  std::vector<double> ds(n - 1), kappa(n - 1);
  std::vector<int> dir(n - 1);
  for (size_t k = 0; k + 1 < n; ++k) {
    ds[k] = std::max(0.0, path[k + 1].s - path[k].s);
    kappa[k] = path[k + 1].curvature;
    dir[k] = path[k + 1].direction;
  }
  auto vmaxDir = [&](int d) {
    return lim.speed_scale * (d > 0 ? lim.max_speed : lim.max_reverse_speed);
  };
  auto curveLimit = [&](double k) {
    const double ak = std::abs(k);
    return ak < 1e-9 ? 1e9 : std::sqrt(lim.speed_scale * lim.max_lateral_acceleration / ak);
  };
  std::vector<double> vlim(n, 1e9);
  for (size_t k = 0; k + 1 < n; ++k) {
    const double v = std::min(vmaxDir(dir[k]), curveLimit(kappa[k]));
    vlim[k] = std::min(vlim[k], v);
    vlim[k + 1] = std::min(vlim[k + 1], v);
  }
  // Standstill at the ends and at cusps.
  vlim[0] = vlim[n - 1] = 0;
  for (size_t k = 1; k + 1 < n; ++k)
    if (dir[k] != dir[k - 1]) vlim[k] = 0;
  // Steering through a curvature step of d_delta over steering_transition
  // metres takes d_delta / rate seconds: cap the speed around the step. At a
  // cusp the wheels turn while the robot stops and starts again, and at the
  // start they are assumed straight.
  auto capAround = [&](size_t k, double dd, bool after_only) {
    if (dd < 1e-6) return;
    const double v = lim.max_steering_rate * lim.steering_transition / dd;
    const double before = after_only ? 0.0 : 0.5 * lim.steering_transition;
    const double after = after_only ? lim.steering_transition : 0.5 * lim.steering_transition;
    for (size_t m = k; m > 0 && path[k].s - path[m].s <= before; --m) vlim[m] = std::min(vlim[m], v);
    for (size_t m = k; m < n && path[m].s - path[k].s <= after; ++m) vlim[m] = std::min(vlim[m], v);
  };
  auto steer = [&](double kappa) { return std::atan(lim.wheelbase * kappa); };
  capAround(0, std::abs(steer(kappa[0])), true);
  for (size_t k = 1; k + 1 < n; ++k)
    capAround(k, std::abs(steer(kappa[k]) - steer(kappa[k - 1])), dir[k] != dir[k - 1]);
  // Forward (acceleration) and backward (deceleration) passes on |v|.
  std::vector<double> v(vlim);
  const double acc = lim.speed_scale * lim.max_acceleration;
  const double dec = lim.speed_scale * lim.max_deceleration;
  for (size_t k = 0; k + 1 < n; ++k)
    v[k + 1] = std::min(v[k + 1], std::sqrt(v[k] * v[k] + 2.0 * acc * ds[k]));
  for (size_t k = n - 1; k > 0; --k)
    v[k - 1] = std::min(v[k - 1], std::sqrt(v[k] * v[k] + 2.0 * dec * ds[k - 1]));

  double t = 0;
  for (size_t k = 0; k < n; ++k) {
    TrajectoryPoint& p = traj.points[k];
    p.pose = path[k].pose;
    p.s = path[k].s;
    p.t = t;
    const int d = k + 1 < n ? dir[k] : dir[n - 2];
    p.direction = d;
    p.v = d * v[k];
    p.curvature = k + 1 < n ? kappa[k] : kappa[n - 2];
    if (k + 1 < n) {
      p.a = ds[k] > 1e-12 ? (v[k + 1] * v[k + 1] - v[k] * v[k]) / (2.0 * ds[k]) : 0.0;
      const double vs = v[k] + v[k + 1];
      t += vs > 1e-12 ? 2.0 * ds[k] / vs : 0.0;
    }
  }
  return traj;
}

TrajectoryPoint Trajectory::at(double t) const {
  if (points.empty()) return TrajectoryPoint();
  if (t <= points.front().t) return points.front();
  if (t >= points.back().t) return points.back();
  auto it = std::upper_bound(points.begin(), points.end(), t,
                             [](double tt, const TrajectoryPoint& p) { return tt < p.t; });
  const TrajectoryPoint& b = *it;
  const TrajectoryPoint& a = *(it - 1);
  const double tau = t - a.t;
  const double speed = std::abs(a.v) + a.a * tau;
  const double ds = std::abs(a.v) * tau + 0.5 * a.a * tau * tau;
  const double span = b.s - a.s;
  const double f = span > 1e-12 ? std::clamp(ds / span, 0.0, 1.0) : 1.0;
  TrajectoryPoint p = a;
  p.t = t;
  p.s = a.s + f * span;
  p.pose.x = a.pose.x + f * (b.pose.x - a.pose.x);
  p.pose.y = a.pose.y + f * (b.pose.y - a.pose.y);
  p.pose.yaw = wrapAngle(a.pose.yaw + f * wrapAngle(b.pose.yaw - a.pose.yaw));
  p.v = a.direction * std::max(0.0, speed);
  return p;
}

TrajectoryViolations checkTrajectory(const Trajectory& traj, const TrajectoryLimits& lim,
                                     double max_curvature) {
  TrajectoryViolations out;
  const auto& p = traj.points;
  const double tol = 1e-9;
  for (size_t k = 0; k < p.size(); ++k) {
    const double vmax = p[k].v >= 0 ? lim.max_speed : lim.max_reverse_speed;
    out.max_speed_excess = std::max(out.max_speed_excess, std::abs(p[k].v) - vmax);
    out.max_curvature_excess =
        std::max(out.max_curvature_excess, std::abs(p[k].curvature) - max_curvature);
    out.max_lateral_accel_excess =
        std::max(out.max_lateral_accel_excess,
                 p[k].v * p[k].v * std::abs(p[k].curvature) - lim.max_lateral_acceleration);
    if (k + 1 < p.size()) {
      const double ds = p[k + 1].s - p[k].s;
      if (ds > 1e-9) {
        const double a = (p[k + 1].v * p[k + 1].v - p[k].v * p[k].v) / (2 * ds);
        out.max_accel_excess = std::max(out.max_accel_excess,
                                        a >= 0 ? a - lim.max_acceleration : -a - lim.max_deceleration);
      }
      if (p[k + 1].direction != p[k].direction && std::abs(p[k + 1].v) > tol) ++out.moving_cusps;
    }
  }
  out.ends_at_rest = !p.empty() && std::abs(p.back().v) < tol && std::abs(p.front().v) < tol;
  out.max_speed_excess = std::max(0.0, out.max_speed_excess);
  out.max_curvature_excess = std::max(0.0, out.max_curvature_excess);
  out.max_lateral_accel_excess = std::max(0.0, out.max_lateral_accel_excess);
  out.max_accel_excess = std::max(0.0, out.max_accel_excess);
  return out;
}

std::string TrajectoryViolations::describe() const {
  std::ostringstream os;
  os << "speed +" << max_speed_excess << " m/s, accel +" << max_accel_excess
     << " m/s^2, curvature +" << max_curvature_excess << " 1/m, lateral accel +"
     << max_lateral_accel_excess << " m/s^2, moving cusps " << moving_cusps
     << (ends_at_rest ? "" : ", does not start/end at rest");
  return os.str();
}

}  // namespace planning
}  // namespace robobim
