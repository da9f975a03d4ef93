#include "robobim/sim/route_follower.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

namespace robobim {
namespace sim {

RouteFollower::RouteFollower(const std::vector<Eigen::Vector2d>& route, const RouteFollowerParams& params)
    : path_(route), p_(params) {
  if (route.empty()) throw std::runtime_error("RouteFollower: the route has no waypoints");
  if (!(p_.speed > 0) || !(p_.lookahead > 0) || !(p_.wheelbase > 0) || !(p_.max_steering > 0))
    throw std::runtime_error("RouteFollower: speed, lookahead, wheelbase and max_steering must be > 0");
}

Eigen::Vector2d RouteFollower::pointAt(double s) const {
  if (s <= 0) return path_.front();
  for (size_t i = 1; i < path_.size(); ++i)
    if (s <= s_[i]) {
      const double seg = s_[i] - s_[i - 1];
      const double a = seg > 0 ? (s - s_[i - 1]) / seg : 1.0;
      return path_[i - 1] + a * (path_[i] - path_[i - 1]);
    }
  // Beyond the end: extend the last leg so the look-ahead keeps pulling straight.
  const size_t n = path_.size();
  const Eigen::Vector2d dir = n >= 2 ? (path_[n - 1] - path_[n - 2]).normalized() : Eigen::Vector2d::UnitX();
  return path_.back() + (s - s_.back()) * dir;
}

RouteCommand RouteFollower::update(const Pose2D& pose) {
  const Eigen::Vector2d p(pose.x, pose.y);
  if (!started_) {
    path_.insert(path_.begin(), p);
    s_.assign(path_.size(), 0.0);
    for (size_t i = 1; i < path_.size(); ++i) s_[i] = s_[i - 1] + (path_[i] - path_[i - 1]).norm();
    started_ = true;
  }
  RouteCommand c;
  // Project onto the path, never moving backwards along it. A loop route
  // passes near its own later legs (corridor_loop's last leg runs over its
  // first one): a leg about as near as the nearest (within kTie) but more
  // than kLap earlier along the path wins, or the route would jump a lap ahead.
  constexpr double kTie = 0.3, kLap = 2.0;  // [m]
  std::vector<std::pair<double, double>> candidates;  // (s, distance), increasing s
  double best = std::numeric_limits<double>::infinity(), best_s = progress_;
  for (size_t i = 1; i < path_.size(); ++i) {
    if (s_[i] < progress_ - 1e-9) continue;
    const Eigen::Vector2d a = path_[i - 1], d = path_[i] - path_[i - 1];
    const double len2 = d.squaredNorm();
    double u = len2 > 0 ? (p - a).dot(d) / len2 : 0;
    u = std::max(0.0, std::min(1.0, u));
    const double s = s_[i - 1] + u * std::sqrt(len2);
    if (s < progress_) continue;
    const double dist = (a + u * d - p).norm();
    candidates.emplace_back(s, dist);
    if (dist < best) {
      best = dist;
      best_s = s;
    }
  }
  for (const auto& cand : candidates)
    if (cand.first < best_s - kLap && cand.second <= best + kTie) {
      best_s = cand.first;
      break;
    }
  progress_ = std::max(progress_, best_s);
  c.cross_track = std::isfinite(best) ? best : 0;
  const double total = s_.back();
  const double to_goal = (path_.back() - p).norm();
  c.remaining = std::max(0.0, total - progress_);
  // Near the goal only counts on the last stretch: a loop route may pass its
  // end point early (corridor_loop ends on its first leg).
  const bool at_goal = to_goal < p_.goal_tolerance && c.remaining < p_.lookahead + p_.goal_tolerance;
  if (done_ || at_goal || (progress_ >= total - 1e-6 && c.remaining <= 0)) {
    done_ = true;
    c.done = true;
    return c;
  }
  // Look-ahead point in the robot frame; pure pursuit for a bicycle whose
  // reference is the rear axle: curvature = 2 y / L^2.
  const Eigen::Vector2d target = pointAt(progress_ + p_.lookahead);
  const Eigen::Vector2d d = target - p;
  const double cy = std::cos(pose.yaw), sy = std::sin(pose.yaw);
  const double lx = cy * d.x() + sy * d.y(), ly = -sy * d.x() + cy * d.y();
  const double l2 = std::max(1e-6, lx * lx + ly * ly);
  double curvature = 2 * ly / l2;
  const double k_max = std::tan(p_.max_steering) / p_.wheelbase;
  curvature = std::max(-k_max, std::min(k_max, curvature));
  const double v_stop = std::sqrt(2 * p_.deceleration * std::max(0.0, std::min(c.remaining, to_goal)));
  c.v = std::max(p_.min_speed, std::min(p_.speed, v_stop));
  c.omega = c.v * curvature;
  return c;
}

}  // namespace sim
}  // namespace robobim
