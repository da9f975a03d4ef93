#include "robobim/mission/state_machine.h"

#include <cmath>
#include <sstream>

namespace robobim {
namespace mission {

namespace {
const char* kStateNames[] = {"INIT", "EXPLORE", "SAVE_MAP", "PLAN_SCAN", "SCAN", "RESCAN",
                             "RETURN", "DONE", "PAUSED", "ABORTED", "FAULT"};
}

const char* toString(MissionState s) { return kStateNames[static_cast<int>(s)]; }

bool parseMissionState(const std::string& name, MissionState* s) {
  for (int k = 0; k <= static_cast<int>(MissionState::Fault); ++k)
    if (name == kStateNames[k]) {
      *s = static_cast<MissionState>(k);
      return true;
    }
  return false;
}

bool isActive(MissionState s) {
  return s == MissionState::Explore || s == MissionState::SaveMap || s == MissionState::PlanScan ||
         s == MissionState::Scan || s == MissionState::Rescan || s == MissionState::Return;
}

bool isTerminal(MissionState s) {
  return s == MissionState::Done || s == MissionState::Aborted || s == MissionState::Fault;
}

const char* toString(MissionEvent e) {
  switch (e) {
    case MissionEvent::Start: return "start";
    case MissionEvent::Pause: return "pause";
    case MissionEvent::Resume: return "resume";
    case MissionEvent::Abort: return "abort";
    case MissionEvent::Reset: return "reset";
    case MissionEvent::EStop: return "e-stop";
    case MissionEvent::EStopReleased: return "e-stop released";
    case MissionEvent::LoopClosure: return "loop closure";
    case MissionEvent::ExploreDone: return "explore done";
    case MissionEvent::MapSaved: return "map saved";
    case MissionEvent::PlanReady: return "plan ready";
    case MissionEvent::ScanDone: return "scan done";
    case MissionEvent::RescanDone: return "re-scan done";
    case MissionEvent::Returned: return "returned";
    case MissionEvent::PlanningFailure: return "planning failure";
    case MissionEvent::BlockedPath: return "blocked path";
    case MissionEvent::LocalisationLost: return "localisation lost";
    case MissionEvent::LocalisationRecovered: return "localisation recovered";
    case MissionEvent::Stuck: return "stuck";
    case MissionEvent::Error: return "error";
  }
  return "?";
}

Transition MissionStateMachine::go(Transition t, MissionState to, const std::string& msg) {
  t.to = to;
  t.accepted = true;
  t.changed = to != state_;
  t.message = msg;
  state_ = to;
  history_.push_back(t);
  return t;
}

void MissionStateMachine::restore(MissionState state, MissionState resume, bool estop, const std::string& reason) {
  state_ = state;
  resume_ = state == MissionState::Paused ? resume : MissionState::Init;
  estop_ = estop;
  reason_ = reason;
  paused_by_localisation_ = false;
}

Transition MissionStateMachine::handle(MissionEvent e, const std::string& reason) {
  Transition t;
  t.from = state_;
  t.to = state_;
  t.event = e;
  const std::string why = reason.empty() ? "" : ": " + reason;
  auto ignore = [&](const std::string& msg) {
    t.accepted = false;
    t.message = std::string(toString(e)) + " ignored in " + toString(state_) + (msg.empty() ? "" : " (" + msg + ")");
    history_.push_back(t);
    return t;
  };
  // Events valid in any non-terminal state.
  if (!isTerminal(state_)) {
    switch (e) {
      case MissionEvent::Abort:
        reason_ = "aborted by the operator" + why;
        return go(t, MissionState::Aborted, reason_);
      case MissionEvent::EStop:
        estop_ = true;
        if (isActive(state_)) resume_ = state_;
        if (state_ == MissionState::Init) resume_ = MissionState::Init;
        paused_by_localisation_ = false;
        reason_ = "e-stop" + why;
        return go(t, state_ == MissionState::Init ? MissionState::Init : MissionState::Paused, reason_);
      case MissionEvent::EStopReleased:
        if (!estop_) return ignore("no e-stop latched");
        estop_ = false;
        reason_ = "e-stop released: resume to continue";
        t.accepted = true;
        t.message = reason_;
        history_.push_back(t);
        return t;
      case MissionEvent::Stuck:
      case MissionEvent::Error:
        if (state_ == MissionState::Init && e == MissionEvent::Stuck) return ignore("not moving yet");
        reason_ = std::string(e == MissionEvent::Stuck ? "stuck" : "error") + why;
        return go(t, MissionState::Fault, reason_);
      default:
        break;
    }
  }
  switch (state_) {
    case MissionState::Init:
      if (e == MissionEvent::Start) {
        if (estop_) return ignore("e-stop latched");
        reason_.clear();
        return go(t, MissionState::Explore, "mission started");
      }
      return ignore("not started");
    case MissionState::Paused:
      if (e == MissionEvent::Resume) {
        if (estop_) return ignore("e-stop latched: release it first");
        const MissionState to = resume_;
        resume_ = MissionState::Init;
        paused_by_localisation_ = false;
        reason_.clear();
        return go(t, to, std::string("resumed ") + toString(to));
      }
      if (e == MissionEvent::LocalisationRecovered && paused_by_localisation_ && !estop_) {
        const MissionState to = resume_;
        resume_ = MissionState::Init;
        paused_by_localisation_ = false;
        reason_.clear();
        return go(t, to, std::string("localisation recovered: resumed ") + toString(to));
      }
      if (e == MissionEvent::Pause) return ignore("already paused");
      return ignore(reason_);
    case MissionState::Done:
    case MissionState::Aborted:
    case MissionState::Fault:
      if (e == MissionEvent::Reset) {
        estop_ = false;
        resume_ = MissionState::Init;
        reason_.clear();
        return go(t, MissionState::Init, "reset");
      }
      return ignore("terminal: reset to start again");
    default:
      break;
  }
  // Active states.
  if (e == MissionEvent::Pause) {
    resume_ = state_;
    paused_by_localisation_ = false;
    reason_ = "paused by the operator" + why;
    return go(t, MissionState::Paused, reason_);
  }
  if (e == MissionEvent::LocalisationLost) {
    resume_ = state_;
    paused_by_localisation_ = true;
    reason_ = "localisation lost" + why;
    return go(t, MissionState::Paused, reason_);
  }
  if (e == MissionEvent::PlanningFailure || e == MissionEvent::BlockedPath) {
    // The phase adapts (wall distance, skip, replan); the state stays.
    t.accepted = true;
    t.message = std::string(toString(e)) + " in " + toString(state_) + why + ": replanning";
    history_.push_back(t);
    return t;
  }
  switch (state_) {
    case MissionState::Explore:
      if (e == MissionEvent::LoopClosure) {
        t.accepted = true;
        t.message = "loop closure" + why;
        history_.push_back(t);
        return t;
      }
      if (e == MissionEvent::ExploreDone) return go(t, MissionState::SaveMap, "exploration ended" + why);
      break;
    case MissionState::SaveMap:
      if (e == MissionEvent::MapSaved) return go(t, MissionState::PlanScan, "map saved" + why);
      break;
    case MissionState::PlanScan:
      if (e == MissionEvent::PlanReady) return go(t, MissionState::Scan, "scan planned" + why);
      break;
    case MissionState::Scan:
      if (e == MissionEvent::ScanDone) return go(t, MissionState::Rescan, "scan tour driven" + why);
      break;
    case MissionState::Rescan:
      if (e == MissionEvent::RescanDone) return go(t, MissionState::Return, "re-scans done" + why);
      break;
    case MissionState::Return:
      if (e == MissionEvent::Returned) return go(t, MissionState::Done, "back at the start" + why);
      break;
    default:
      break;
  }
  return ignore("");
}

void ProgressMonitor::start(double t, const Pose2& pose, double remaining) {
  last_t_ = t;
  last_pose_ = pose;
  best_remaining_ = remaining;
  active_ = true;
}

ProgressMonitor::Verdict ProgressMonitor::update(double t, const Pose2& pose, double remaining) {
  if (!active_) start(t, pose, remaining);
  const double moved = std::hypot(pose.x - last_pose_.x, pose.y - last_pose_.y);
  if (best_remaining_ - remaining >= config_.min_progress || moved >= config_.min_progress) {
    last_t_ = t;
    last_pose_ = pose;
    best_remaining_ = std::min(best_remaining_, remaining);
    return Verdict::Ok;
  }
  if (t - last_t_ < config_.window) return Verdict::Ok;
  ++failures_;
  std::ostringstream s;
  s.precision(3);
  s << "no progress for " << t - last_t_ << " s at (" << pose.x << ", " << pose.y << "), " << remaining
    << " m from the goal";
  last_t_ = t;
  last_pose_ = pose;
  best_remaining_ = remaining;
  if (failures_ > config_.max_failures) {
    s << ", after " << config_.max_failures << " back-offs and replans";
    reason_ = s.str();
    return Verdict::Fault;
  }
  reason_ = s.str();
  return Verdict::BackOffAndReplan;
}

void ProgressMonitor::succeeded() {
  failures_ = 0;
  active_ = false;
  reason_.clear();
}

Pose2 ProgressMonitor::backoffPose(const Pose2& pose) const {
  return Pose2(pose.x - config_.backoff_distance * std::cos(pose.yaw),
               pose.y - config_.backoff_distance * std::sin(pose.yaw), pose.yaw);
}

}  // namespace mission
}  // namespace robobim
