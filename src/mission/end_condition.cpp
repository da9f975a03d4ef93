#include "robobim/mission/end_condition.h"

#include <cmath>
#include <sstream>

namespace robobim {
namespace mission {

void MixedLoopClosure::reset() {
  boundary_.clear();
  events_.clear();
  closed_ = false;
  reason_.clear();
  matched_ = -1;
  last_match_stamp_ = last_event_stamp_ = -1e300;
  first_match_odometer_ = -1;
}

void MixedLoopClosure::recordBoundaryPose(double stamp, const Pose2& pose, double odometer) {
  if (!boundary_.empty()) {
    const BoundaryPose& b = boundary_.back();
    if (std::hypot(pose.x - b.pose.x, pose.y - b.pose.y) < config_.record_spacing) return;
  }
  boundary_.push_back({stamp, pose, odometer});
}

int MixedLoopClosure::findMatch(const Pose2& pose, double odometer) const {
  int best = -1;
  double best_d = 1e300;
  for (size_t k = 0; k < boundary_.size(); ++k) {
    const BoundaryPose& b = boundary_[k];
    if (odometer - b.odometer < config_.min_loop_length) break;  // recorded in order of travel
    const double d = std::hypot(pose.x - b.pose.x, pose.y - b.pose.y);
    if (d > config_.position_tolerance) continue;
    if (std::abs(wrapAngle(pose.yaw - b.pose.yaw)) > config_.yaw_tolerance) continue;
    if (d < best_d) best_d = d, best = static_cast<int>(k);
  }
  return best;
}

void MixedLoopClosure::close(const std::string& why) {
  if (closed_) return;
  closed_ = true;
  reason_ = why;
}

void MixedLoopClosure::onLoopClosure(const LoopClosureEvent& e) {
  events_.push_back(e);
  last_event_stamp_ = e.stamp;
  if (closed_) return;
  // The pose at the closure itself may be the match (SLAM's pose is the corrected one).
  double odometer = boundary_.empty() ? 0 : boundary_.back().odometer;
  const int m = findMatch(e.pose, odometer);
  if (m >= 0) {
    matched_ = m;
    std::ostringstream s;
    s.precision(3);
    s << "mixed loop closure: SLAM loop closure at t = " << e.stamp << " s at a pose within "
      << std::hypot(e.pose.x - boundary_[m].pose.x, e.pose.y - boundary_[m].pose.y) << " m of the boundary pose of t = "
      << boundary_[m].stamp << " s (" << odometer - boundary_[m].odometer << " m of boundary earlier)";
    close(s.str());
  } else if (e.stamp - last_match_stamp_ <= config_.event_window && matched_ >= 0) {
    std::ostringstream s;
    s.precision(3);
    s << "mixed loop closure: SLAM loop closure at t = " << e.stamp << " s, " << e.stamp - last_match_stamp_
      << " s after the robot was back at the boundary pose of t = " << boundary_[matched_].stamp << " s";
    close(s.str());
  }
}

bool MixedLoopClosure::update(double stamp, const Pose2& pose, double odometer) {
  if (closed_) return true;
  const int m = findMatch(pose, odometer);
  if (m >= 0) {
    matched_ = m;
    last_match_stamp_ = stamp;
    if (first_match_odometer_ < 0) first_match_odometer_ = odometer;
    std::ostringstream s;
    s.precision(3);
    if (stamp - last_event_stamp_ <= config_.event_window) {
      s << "mixed loop closure: back within " << std::hypot(pose.x - boundary_[m].pose.x, pose.y - boundary_[m].pose.y)
        << " m / " << std::abs(wrapAngle(pose.yaw - boundary_[m].pose.yaw)) * 180 / M_PI
        << " deg of the boundary pose of t = " << boundary_[m].stamp << " s, " << stamp - last_event_stamp_
        << " s after a SLAM loop closure";
      close(s.str());
    } else if (!config_.require_loop_closure) {
      s << "loop closed by pose alone (require_loop_closure false): back at the boundary pose of t = "
        << boundary_[m].stamp << " s";
      close(s.str());
    }
  }
  if (!closed_ && first_match_odometer_ >= 0 && config_.lap_fallback > 0 &&
      odometer - first_match_odometer_ >= config_.lap_fallback * config_.min_loop_length && m >= 0) {
    std::ostringstream s;
    s.precision(3);
    s << "loop closed without SLAM: the robot came back to the boundary pose of t = " << boundary_[m].stamp
      << " s again " << odometer - first_match_odometer_
      << " m after the first return and no SLAM loop closure arrived (check the SLAM)";
    close(s.str());
  }
  return closed_;
}

}  // namespace mission
}  // namespace robobim
