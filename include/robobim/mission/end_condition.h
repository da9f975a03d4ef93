// The end of the wall-following loop (thesis §4.3): the "mixed loop
// closure" — SLAM reports a loop closure while the robot is within 0.3 m /
// 10 deg of a pose it held earlier on the boundary (at least a loop's length
// of travel before). Either alone is not enough: a loop closure in the
// middle of a room is not the end of the boundary, and passing a pose again
// after a dead end is not a loop. When SLAM stays silent, a second
// geometric lap ends the loop anyway (never hang). ROS-free.
#pragma once

#include "robobim/common/geometry.h"

#include <string>
#include <vector>

namespace robobim {
namespace mission {

// What the SLAM engineer's loop-closure message is turned into (adapter
// point: src/mission/mission_nodelet.cpp).
struct LoopClosureEvent {
  double stamp = 0;           // [s] when SLAM accepted the closure
  Pose2 pose;                 // robot pose (map frame) at the closure, after the correction
  bool has_matched_pose = false;
  Pose2 matched_pose;         // the earlier pose it matched, when SLAM says
  double matched_stamp = 0;   // [s]
  double score = 0;           // SLAM's match quality (informative)
  std::string source;         // e.g. "slam"
};

struct EndConditionConfig {
  double position_tolerance = 0.3;     // [m]
  double yaw_tolerance = 0.17453;      // [rad] 10 deg
  double min_loop_length = 6.0;        // [m] travelled between the earlier pose and now
  double record_spacing = 0.2;         // [m] between recorded boundary poses
  double event_window = 10.0;          // [s] loop closure and pose match at most this far apart
  bool require_loop_closure = true;    // false: the pose match alone ends the loop
  double lap_fallback = 1.0;           // after a pose match, this many more loop lengths without a
                                       // SLAM loop closure end the loop anyway (<= 0: never)
};

template <class V>
void forEachParameter(EndConditionConfig& c, V&& v) {
  v("position_tolerance", c.position_tolerance);
  v("yaw_tolerance", c.yaw_tolerance);
  v("min_loop_length", c.min_loop_length);
  v("record_spacing", c.record_spacing);
  v("event_window", c.event_window);
  v("require_loop_closure", c.require_loop_closure);
  v("lap_fallback", c.lap_fallback);
}

struct BoundaryPose {
  double stamp = 0;
  Pose2 pose;
  double odometer = 0;  // [m] travelled when recorded
};

class MixedLoopClosure {
 public:
  explicit MixedLoopClosure(const EndConditionConfig& c = EndConditionConfig()) : config_(c) {}

  // A pose on the boundary (while wall following); kept every record_spacing.
  void recordBoundaryPose(double stamp, const Pose2& pose, double odometer);
  void onLoopClosure(const LoopClosureEvent& e);
  // The robot's pose now; returns closed().
  bool update(double stamp, const Pose2& pose, double odometer);

  bool closed() const { return closed_; }
  // Why it closed ("mixed loop closure: ..." or the fallback's words).
  const std::string& reason() const { return reason_; }
  // Index into boundary() of the earlier pose matched (-1 none yet).
  int matchedIndex() const { return matched_; }
  const std::vector<BoundaryPose>& boundary() const { return boundary_; }
  const std::vector<LoopClosureEvent>& events() const { return events_; }
  void restore(const std::vector<BoundaryPose>& b) { boundary_ = b; }
  void reset();

 private:
  // Earlier boundary pose within tolerance of `pose`, at least a loop's
  // length of travel before `odometer`; -1 none.
  int findMatch(const Pose2& pose, double odometer) const;
  void close(const std::string& why);

  EndConditionConfig config_;
  std::vector<BoundaryPose> boundary_;
  std::vector<LoopClosureEvent> events_;
  bool closed_ = false;
  std::string reason_;
  int matched_ = -1;
  double last_match_stamp_ = -1e300, first_match_odometer_ = -1;
  double last_event_stamp_ = -1e300;
};

}  // namespace mission
}  // namespace robobim
