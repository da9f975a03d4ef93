// The mission state machine (the thesis' SMACH machine, which Debian 12
// lacks, as a ROS-free core): states, events, every transition in one
// table-like function, pause/resume with the interrupted state kept, e-stop
// latched until released, localisation loss as an automatic pause, FAULT and
// ABORTED terminal until reset. The no-progress monitor turns "the robot
// does not get closer" into back off / replan / FAULT with the reason.
#pragma once

#include "robobim/common/geometry.h"

#include <string>
#include <vector>

namespace robobim {
namespace mission {

enum class MissionState { Init, Explore, SaveMap, PlanScan, Scan, Rescan, Return, Done, Paused, Aborted, Fault };
// "INIT", "EXPLORE", ... (the names used in the saved state and on /mission/state).
const char* toString(MissionState s);
bool parseMissionState(const std::string& name, MissionState* s);
// Explore .. Return: the robot works (and may be paused).
bool isActive(MissionState s);
bool isTerminal(MissionState s);  // Done, Aborted, Fault

enum class MissionEvent {
  Start,                  // operator
  Pause,                  // operator
  Resume,                 // operator
  Abort,                  // operator
  Reset,                  // operator: from a terminal state back to INIT
  EStop,                  // e-stop pressed: stop at once, latched
  EStopReleased,          // e-stop released (still paused until Resume)
  LoopClosure,            // SLAM (consumed by the explorer)
  ExploreDone,            // step 1 ended (explored or budget)
  MapSaved,
  PlanReady,
  ScanDone,
  RescanDone,
  Returned,               // back at the start
  PlanningFailure,        // one goal could not be planned (the phase adapts)
  BlockedPath,            // the path ahead became blocked (replan)
  LocalisationLost,
  LocalisationRecovered,
  Stuck,                  // the monitor gave up: repeated no-progress
  Error,                  // a phase cannot go on (no free space, saving failed, no plan)
};
const char* toString(MissionEvent e);

struct Transition {
  MissionState from = MissionState::Init, to = MissionState::Init;
  MissionEvent event = MissionEvent::Start;
  bool accepted = false;   // false: ignored in this state (message says why)
  bool changed = false;    // to != from
  std::string message;
};

class MissionStateMachine {
 public:
  MissionStateMachine() = default;

  Transition handle(MissionEvent e, const std::string& reason = "");

  MissionState state() const { return state_; }
  // The state a pause interrupted (resume goes there); Init when not paused.
  MissionState resumeState() const { return resume_; }
  bool estopLatched() const { return estop_; }
  bool pausedByLocalisation() const { return paused_by_localisation_; }
  // Why the machine is where it is (fault reason, pause reason, ...).
  const std::string& reason() const { return reason_; }
  const std::vector<Transition>& history() const { return history_; }
  // Restores a saved state (resume after a restart). An active state stays
  // active; a saved PAUSED keeps its resume state.
  void restore(MissionState state, MissionState resume, bool estop, const std::string& reason);

 private:
  Transition go(Transition t, MissionState to, const std::string& msg);
  MissionState state_ = MissionState::Init;
  MissionState resume_ = MissionState::Init;
  bool estop_ = false;
  bool paused_by_localisation_ = false;
  std::string reason_;
  std::vector<Transition> history_;
};

struct ProgressConfig {
  double window = 20.0;        // [s] without progress -> a failure
  double min_progress = 0.15;  // [m] closer to the goal (or moved) counts as progress
  int max_failures = 3;        // back-off + replan cycles before FAULT
  double backoff_distance = 0.4;  // [m] reverse this far before replanning
};

template <class V>
void forEachParameter(ProgressConfig& c, V&& v) {
  v("window", c.window);
  v("min_progress", c.min_progress);
  v("max_failures", c.max_failures);
  v("backoff_distance", c.backoff_distance);
}

class ProgressMonitor {
 public:
  enum class Verdict { Ok, BackOffAndReplan, Fault };
  explicit ProgressMonitor(const ProgressConfig& c = ProgressConfig()) : config_(c) {}

  // A new goal: remaining distance known at t.
  void start(double t, const Pose2& pose, double remaining);
  // Regular update while driving; `remaining` [m] to the goal along the path.
  Verdict update(double t, const Pose2& pose, double remaining);
  // The goal was reached: the failure count resets.
  void succeeded();
  // The pose to back off to (reverse along the heading).
  Pose2 backoffPose(const Pose2& pose) const;
  int failures() const { return failures_; }
  const std::string& reason() const { return reason_; }

 private:
  ProgressConfig config_;
  double last_t_ = 0, best_remaining_ = 0;
  Pose2 last_pose_;
  int failures_ = 0;
  bool active_ = false;
  std::string reason_;
};

}  // namespace mission
}  // namespace robobim
