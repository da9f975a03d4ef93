// Pure-pursuit follower of a waypoint polyline for an Ackermann chassis: the
// simulator's scripted route driver (the planning module brings the real
// tracker). ROS-free.
#pragma once

#include "robobim/sim/world.h"

#include <Eigen/Core>
#include <vector>

namespace robobim {
namespace sim {

struct RouteFollowerParams {
  double speed = 0.6;            // [m/s] cruise speed
  double min_speed = 0.1;        // [m/s] while approaching the goal
  double lookahead = 0.9;        // [m] pure-pursuit look-ahead distance
  double goal_tolerance = 0.15;  // [m] done within this distance of the last waypoint
  double deceleration = 0.5;     // [m/s^2] for the stop at the goal
  double wheelbase = 0.6;        // [m]
  double max_steering = 0.5236;  // [rad] commands never ask for more
};

// The parameters of robobim/RouteDriver that configure the follower.
template <class Visit>
void forEachParameter(RouteFollowerParams& p, Visit&& v) {
  v("speed", p.speed);
  v("min_speed", p.min_speed);
  v("lookahead", p.lookahead);
  v("goal_tolerance", p.goal_tolerance);
  v("deceleration", p.deceleration);
  v("wheelbase", p.wheelbase);
  v("max_steering", p.max_steering);
}

struct RouteCommand {
  double v = 0, omega = 0;
  bool done = false;
  double remaining = 0;     // [m] along the route to its end
  double cross_track = 0;   // [m] distance from the route
};

class RouteFollower {
 public:
  // `route`: waypoints in the frame the poses will be given in; the robot's
  // start is prepended by the first update() so the first leg starts where it is.
  RouteFollower(const std::vector<Eigen::Vector2d>& route, const RouteFollowerParams& params);
  RouteCommand update(const Pose2D& pose);
  const std::vector<Eigen::Vector2d>& path() const { return path_; }

 private:
  std::vector<Eigen::Vector2d> path_;
  std::vector<double> s_;  // arc length at each vertex
  RouteFollowerParams p_;
  double progress_ = 0;    // [m] monotone projection of the robot on the path
  bool started_ = false, done_ = false;
  Eigen::Vector2d pointAt(double s) const;
};

}  // namespace sim
}  // namespace robobim
