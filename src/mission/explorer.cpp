#include "robobim/mission/explorer.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace robobim {
namespace mission {

const char* toString(ExplorePhase p) {
  switch (p) {
    case ExplorePhase::FollowWall: return "follow_wall";
    case ExplorePhase::Frontiers: return "frontiers";
    case ExplorePhase::Done: return "done";
  }
  return "?";
}

const char* toString(ExploreOutcome o) {
  switch (o) {
    case ExploreOutcome::Running: return "running";
    case ExploreOutcome::Explored: return "explored";
    case ExploreOutcome::BudgetTime: return "budget_time";
    case ExploreOutcome::BudgetDistance: return "budget_distance";
    case ExploreOutcome::NoFreeSpace: return "no_free_space";
  }
  return "?";
}

namespace {
std::string xy(const Eigen::Vector2d& p) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(2);
  s << "(" << p.x() << ", " << p.y() << ")";
  return s.str();
}
}  // namespace

Explorer::Explorer(const ExplorerConfig& config)
    : config_(config),
      follower_(config.follow, config.robot_radius),
      end_(config.end),
      blacklist_(config.frontier.match_distance) {}

void Explorer::setMap(const OccupancyGrid2D& grid) {
  grid.validate();
  pending_grid_ = grid;
  pending_ = true;
  ++map_updates_;
}

void Explorer::ensureAnalysis() {
  if (!pending_) return;
  analysis_ = std::make_unique<GridAnalysis>(pending_grid_, config_.robot_radius, config_.classifier);
  pending_ = false;
}

void Explorer::note(const std::string& s) { log_.push_back(s); }

void Explorer::restore(ExplorePhase phase, double t0, double odometer0) {
  phase_ = phase;
  t0_ = t0;
  odo0_ = odometer0;
  started_ = true;
}

void Explorer::onLoopClosure(const LoopClosureEvent& e) {
  end_.onLoopClosure(e);
  if (phase_ == ExplorePhase::FollowWall && end_.closed()) {
    note(end_.reason());
    phase_ = config_.frontier_phase ? ExplorePhase::Frontiers : ExplorePhase::Done;
    if (phase_ == ExplorePhase::Done) outcome_ = ExploreOutcome::Explored, outcome_reason_ = end_.reason();
  }
}

void Explorer::observe(double t, const Pose2& pose, double odometer) {
  if (!started_) t0_ = t, odo0_ = odometer, started_ = true;
  if (phase_ != ExplorePhase::FollowWall) return;
  end_.recordBoundaryPose(t, pose, odometer);
  if (end_.update(t, pose, odometer)) {
    note(end_.reason());
    phase_ = config_.frontier_phase ? ExplorePhase::Frontiers : ExplorePhase::Done;
    if (phase_ == ExplorePhase::Done) outcome_ = ExploreOutcome::Explored, outcome_reason_ = end_.reason();
  }
}

ExploreStep Explorer::finish(ExploreOutcome o, const std::string& why) {
  if ((o == ExploreOutcome::BudgetTime || o == ExploreOutcome::BudgetDistance) && analysis_) {
    // What is left: the frontiers of the map as it is now.
    frontier_report_.clear();
    for (const Frontier& f : extractFrontiers(*analysis_, config_.frontier)) {
      FrontierReport r;
      r.centroid = f.centroid;
      r.size = f.size;
      const BlacklistEntry* e = blacklist_.match(f, *analysis_);
      r.status = e ? "blacklisted: " + e->reason : "open";
      frontier_report_.push_back(r);
    }
  }
  phase_ = ExplorePhase::Done;
  outcome_ = o;
  outcome_reason_ = why;
  note(std::string(toString(o)) + ": " + why);
  ExploreStep s;
  s.kind = ExploreStep::Done;
  s.phase = phase_;
  s.reason = why;
  return s;
}

ExploreStep Explorer::next(double t, const Pose2& pose, double odometer, GoalPlanner& planner) {
  if (!started_) t0_ = t, odo0_ = odometer, started_ = true;
  ExploreStep wait;
  wait.kind = ExploreStep::Wait;
  wait.phase = phase_;
  if (phase_ == ExplorePhase::Done) {
    ExploreStep s;
    s.kind = ExploreStep::Done;
    s.phase = phase_;
    s.reason = outcome_reason_;
    return s;
  }
  ensureAnalysis();
  if (!analysis_) {
    wait.reason = "no map yet";
    return wait;
  }
  if (t - t0_ >= config_.budget.max_time) {
    std::ostringstream s;
    s << "time budget of " << config_.budget.max_time << " s reached in phase " << toString(phase_);
    return finish(ExploreOutcome::BudgetTime, s.str());
  }
  if (odometer - odo0_ >= config_.budget.max_distance) {
    std::ostringstream s;
    s << "distance budget of " << config_.budget.max_distance << " m reached in phase " << toString(phase_);
    return finish(ExploreOutcome::BudgetDistance, s.str());
  }
  if (phase_ == ExplorePhase::FollowWall) {
    if (config_.max_follow_distance > 0 && odometer - odo0_ >= config_.max_follow_distance) {
      note("wall following ends after its distance limit without a loop closure");
      phase_ = ExplorePhase::Frontiers;
    } else {
      ExploreStep s = followStep(t, pose, odometer, planner);
      if (s.kind != ExploreStep::Wait || phase_ == ExplorePhase::FollowWall) return s;
    }
  }
  if (phase_ == ExplorePhase::Done) return finish(outcome_, outcome_reason_);
  return frontierStep(t, pose, planner);
}

ExploreStep Explorer::followStep(double t, const Pose2& pose, double odometer, GoalPlanner& planner) {
  (void)t;
  (void)odometer;
  ExploreStep out;
  out.kind = ExploreStep::Wait;
  out.phase = phase_;
  for (int p = 0; p < config_.proposals_per_step; ++p) {
    const FollowProposal prop =
        follower_.propose(*analysis_, pose, [&planner](const Pose2& q) { return planner.isFree(q); });
    if (prop.status == FollowStatus::NoFreeSpace) {
      // At the very start this is a bad start pose; later a localisation problem.
      return finish(ExploreOutcome::NoFreeSpace, prop.message);
    }
    if (prop.status == FollowStatus::NoBoundary) {
      note("wall following: " + prop.message + "; exploring frontiers");
      phase_ = ExplorePhase::Frontiers;
      return out;
    }
    if (follower_.skips() > config_.max_follow_skips) {
      note("wall following abandoned after " + std::to_string(follower_.skips()) +
           " boundary stretches nothing could be planned to (last: " + follower_.lastFailure() + ")");
      phase_ = ExplorePhase::Frontiers;
      return out;
    }
    std::string why;
    for (const GoalCandidate& c : prop.candidates) {
      ++out.plans_tried;
      const PlanAttempt r = planner.plan(pose, c.pose);
      if (r.ok) {
        follower_.accept(c);
        out.kind = ExploreStep::Drive;
        out.goal = c.pose;
        out.plan = r;
        out.reason = c.reason;
        return out;
      }
      why = r.status + (r.message.empty() ? "" : ": " + r.message);
    }
    follower_.reject(why);
  }
  out.reason = "no wall-following goal could be planned yet (" + follower_.lastFailure() + ")";
  return out;
}

ExploreStep Explorer::frontierStep(double t, const Pose2& pose, GoalPlanner& planner) {
  ExploreStep out;
  out.kind = ExploreStep::Wait;
  out.phase = phase_;
  frontier_goal_ = false;
  std::vector<Frontier> fs = extractFrontiers(*analysis_, config_.frontier);
  findApproaches(*analysis_, pose, config_.frontier, &fs);
  frontier_report_.clear();
  std::vector<Frontier> open;
  bool waiting_for_map = false;
  for (Frontier& f : fs) {
    FrontierReport rep;
    rep.centroid = f.centroid;
    rep.size = f.size;
    if (const BlacklistEntry* e = blacklist_.match(f, *analysis_)) {
      rep.status = "blacklisted: " + e->reason;
      frontier_report_.push_back(rep);
      continue;
    }
    std::string reason;
    if (!f.approachable) {
      reason = f.reason;
    } else {
      for (const auto& v : visited_) {
        if ((v.first - f.centroid).norm() > config_.frontier.match_distance) continue;
        if (map_updates_ > v.second)
          reason = "still unknown after the robot reached its approach pose (not observable from the reachable space)";
        else
          waiting_for_map = true;
      }
      if (reason.empty() && std::hypot(f.approach.x - pose.x, f.approach.y - pose.y) < config_.frontier.min_goal_distance) {
        visited_.push_back({f.centroid, map_updates_});
        waiting_for_map = true;
        continue;
      }
    }
    if (!reason.empty()) {
      blacklist_.add(f, reason, t);
      note("frontier at " + xy(f.centroid) + " blacklisted: " + reason);
      rep.status = "blacklisted: " + reason;
      frontier_report_.push_back(rep);
      continue;
    }
    rep.status = "open";
    frontier_report_.push_back(rep);
    open.push_back(f);
  }
  if (open.empty()) {
    if (waiting_for_map) {
      out.reason = "waiting for a map update after reaching a frontier";
      return out;
    }
    std::ostringstream s;
    s << "no reachable frontier left";
    if (!blacklist_.entries().empty()) {
      s << "; left (blacklisted): ";
      for (size_t k = 0; k < blacklist_.entries().size(); ++k) {
        const BlacklistEntry& e = blacklist_.entries()[k];
        s << (k ? "; " : "") << xy(e.centroid) << " " << e.size << " m: " << e.reason;
      }
    }
    return finish(ExploreOutcome::Explored, s.str());
  }
  const double w = config_.frontier.size_weight;
  std::sort(open.begin(), open.end(), [w](const Frontier& a, const Frontier& b) {
    return a.path_distance - w * a.size < b.path_distance - w * b.size;
  });
  for (int k = 0; k < std::min<int>(config_.frontiers_per_step, static_cast<int>(open.size())); ++k) {
    const Frontier& f = open[k];
    std::string why;
    for (double yaw : {f.approach.yaw, pose.yaw, wrapAngle(f.approach.yaw + M_PI)}) {
      ++out.plans_tried;
      const Pose2 goal(f.approach.x, f.approach.y, yaw);
      const PlanAttempt r = planner.plan(pose, goal);
      if (r.ok) {
        frontier_goal_ = true;
        target_ = f;
        out.kind = ExploreStep::Drive;
        out.goal = goal;
        out.plan = r;
        out.reason = "frontier at " + xy(f.centroid);
        return out;
      }
      why = "planner: " + r.status + (r.message.empty() ? "" : ": " + r.message);
    }
    int n = 0;
    for (auto& a : attempts_)
      if ((a.first - f.centroid).norm() <= config_.frontier.match_distance) n = ++a.second;
    if (n == 0) attempts_.push_back({f.centroid, n = 1});
    if (n >= config_.frontier.max_attempts) {
      blacklist_.add(f, why, t);
      note("frontier at " + xy(f.centroid) + " blacklisted: " + why);
    }
  }
  out.reason = "no frontier could be planned to in this step";
  return out;
}

void Explorer::reportDrive(bool reached, const std::string& why, double t, const Pose2& pose, double odometer) {
  observe(t, pose, odometer);
  if (phase_ == ExplorePhase::Frontiers && frontier_goal_) {
    frontier_goal_ = false;
    if (reached) {
      visited_.push_back({target_.centroid, map_updates_});
      return;
    }
    int n = 0;
    for (auto& a : attempts_)
      if ((a.first - target_.centroid).norm() <= config_.frontier.match_distance) n = ++a.second;
    if (n == 0) attempts_.push_back({target_.centroid, n = 1});
    if (n >= config_.frontier.max_attempts) {
      blacklist_.add(target_, "driving failed: " + why, t);
      note("frontier at " + xy(target_.centroid) + " blacklisted: driving failed: " + why);
    }
  } else if (phase_ == ExplorePhase::FollowWall && !reached) {
    follower_.reject("drive failed: " + why);
  }
}

std::string Explorer::summary() const {
  std::ostringstream s;
  s << toString(outcome_);
  if (!outcome_reason_.empty()) s << ": " << outcome_reason_;
  if (outcome_ != ExploreOutcome::Explored) {
    int open = 0;
    for (const FrontierReport& r : frontier_report_) open += r.status == "open";
    s << "; left: " << open << " open frontier(s), " << blacklist_.entries().size() << " blacklisted";
    for (const FrontierReport& r : frontier_report_)
      if (r.status == "open") s << "; open " << xy(r.centroid) << " " << r.size << " m";
  }
  if (!end_.reason().empty()) s << " [loop: " << end_.reason() << "]";
  return s.str();
}

}  // namespace mission
}  // namespace robobim
