// The calibration manoeuvre, ROS-free: figure-eights (a right loop, then a
// left loop, so the robot turns both ways), the speed modulated around its
// cruise value, and the gimbal held at a cycle of angles. The same schedule
// as the simulated drive of `robobim calibrate --sim` (sim_drive.cpp); the
// drive nodelet robobim/CalibrationDrive runs it closed loop on wheel
// odometry (no ground truth needed, so it runs on the robot too).
#pragma once

#include "robobim/sim/route_follower.h"
#include "robobim/sim/world.h"

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <vector>

namespace robobim {
namespace calibration {

struct ManoeuvreConfig {
  double duration = 180;          // [s] of driving, then stop
  double radius = 2.0;            // [m] of both loops of the figure-eight
  double speed = 0.5;             // [m/s] cruise speed
  double speed_variation = 0.3;   // speed (and turn rate) scaled by 1 + this * sin(2 pi t / speed_period)
  double speed_period = 7.0;      // [s]
  std::vector<double> gimbal_angles = {0.0, -0.35, 0.35};  // [rad] commanded holds, cycled
  double hold_time = 12;          // [s] per hold
};

template <class Visit>
void forEachParameter(ManoeuvreConfig& c, Visit&& v) {
  v("duration", c.duration);
  v("radius", c.radius);
  v("speed", c.speed);
  v("speed_variation", c.speed_variation);
  v("speed_period", c.speed_period);
  v("gimbal_angles", c.gimbal_angles);
  v("hold_time", c.hold_time);
}

// Throws std::invalid_argument naming the bad field.
void validate(const ManoeuvreConfig& config);

// Waypoints (every ~0.2 m) of `laps` figure-eights: a right loop clockwise
// about (cx + r, cy), then a left loop counter-clockwise about (cx - r, cy),
// both starting at (cx, cy) heading +y, and a 1.5 m exit leg straight on
// from the crossing (the follower stops at the last waypoint).
std::vector<Eigen::Vector2d> figureEight(double cx, double cy, double r, int laps);
// The same figure for a robot at `start` (heading start.yaw), in the frame
// of `start`'s coordinates (e.g. odom): the first loop to the robot's right.
std::vector<Eigen::Vector2d> figureEightFrom(const sim::Pose2D& start, double r, int laps);
// Point at arc length `s` along the endless figure-eight laid out at `start`
// (loop k = floor(s / (2 pi r)): even loops to the right, odd to the left),
// and the waypoints of the arc [s0, s1] every <= `step` m.
Eigen::Vector2d figureEightPoint(const sim::Pose2D& start, double r, double s);
std::vector<Eigen::Vector2d> figureEightArc(const sim::Pose2D& start, double r, double s0, double s1,
                                            double step = 0.2);
// Enough laps that the route outlasts `duration` at the fastest speed, + 1.
int figureEightLaps(const ManoeuvreConfig& config);

// Speed scale at `t` s into the drive (applied to v and omega alike: the
// curvature, hence the path, stays the same).
double speedScale(const ManoeuvreConfig& config, double t);
// Index into gimbal_angles of the hold at `t` s into the drive.
size_t gimbalHold(const ManoeuvreConfig& config, double t);

struct ManoeuvreProgress {
  double elapsed = 0;        // [s] since the start
  double distance = 0;       // [m] driven (from the poses given)
  double turned_left = 0;    // [rad] accumulated counter-clockwise heading change
  double turned_right = 0;   // [rad] accumulated clockwise heading change (positive)
  int laps_planned = 0;      // figure-eights of the route sim_drive.cpp lays out for the duration
  int loops = 0;             // loops (half figure-eights) started so far
};

struct ManoeuvreCommand {
  double v = 0, omega = 0;   // [m/s, rad/s]
  double gimbal_angle = 0;   // [rad] commanded hold
  size_t hold = 0;           // index of the hold
  bool done = false;         // duration reached or route finished: stop
};

// Closed loop on a planar pose (any frame: odom on the robot): the endless
// figure-eight is laid out at the first pose given and followed (pure
// pursuit) one loop segment at a time, each ending short of the crossing:
// a follower given the whole figure projects the robot onto a later pass
// through the crossing and cuts the figure short.
class CalibrationManoeuvre {
 public:
  explicit CalibrationManoeuvre(const ManoeuvreConfig& config,
                                const sim::RouteFollowerParams& follower = sim::RouteFollowerParams());
  // `t`: seconds since the start of the drive (non-decreasing).
  ManoeuvreCommand update(double t, const sim::Pose2D& pose);
  const ManoeuvreProgress& progress() const { return progress_; }
  const ManoeuvreConfig& config() const { return config_; }
  bool done() const { return done_; }

 private:
  ManoeuvreConfig config_;
  sim::RouteFollowerParams follower_params_;
  void startSegment(int k);
  std::unique_ptr<sim::RouteFollower> follower_;
  ManoeuvreProgress progress_;
  sim::Pose2D origin_, last_;
  int segment_ = 0;
  bool started_ = false, done_ = false;
};

}  // namespace calibration
}  // namespace robobim
