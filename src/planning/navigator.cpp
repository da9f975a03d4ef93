#include "robobim/planning/navigator.h"

#include <cstdarg>
#include <cstdio>
#include <stdexcept>

namespace robobim {
namespace planning {

namespace {

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char buf[512];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return buf;
}

constexpr double kPoseWarningPeriod = 2.0;  // [s] between "stopping: no pose" warnings

}  // namespace

Navigator::Navigator(PathPlanner& planner, const ChassisParams& chassis, const NavigatorConfig& config,
                     NavigatorHooks hooks)
    : planner_(planner), hooks_(std::move(hooks)), config_(config), tracker_(chassis, config.tracking) {
  if (!hooks_.now || !hooks_.pose) throw std::invalid_argument("Navigator: the now and pose hooks are required");
  setConfig(config);
}

Navigator::~Navigator() {
  {
    std::lock_guard<std::mutex> lock(job_mutex_);
    shutdown_ = true;
  }
  job_cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void Navigator::startWorker() {
  if (worker_.joinable()) return;
  worker_ = std::thread([this] {
    while (true) {
      Job job;
      {
        std::unique_lock<std::mutex> lock(job_mutex_);
        job_cv_.wait(lock, [this] { return has_job_ || shutdown_; });
        if (shutdown_) return;
        job = job_;
        has_job_ = false;
      }
      runJob(job);
    }
  });
}

bool Navigator::runPendingJob() {
  Job job;
  {
    std::lock_guard<std::mutex> lock(job_mutex_);
    if (!has_job_) return false;
    job = job_;
    has_job_ = false;
  }
  runJob(job);
  return true;
}

void Navigator::queueJob(const Job& job) {
  {
    std::lock_guard<std::mutex> lock(job_mutex_);
    job_ = job;
    has_job_ = true;
  }
  job_cv_.notify_one();
}

void Navigator::setGoal(const Pose2& goal) {
  Job job;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    status_.goal = goal;
    status_.have_goal = true;
    status_.replans = 0;
    forward_only_ = !config_.allow_reverse;
    stop_requested_ = true;  // drop the old trajectory at once
    job = {goal, forward_only_, "new goal", ++goal_id_};
  }
  queueJob(job);
}

void Navigator::cancel() {
  {
    std::lock_guard<std::mutex> lock(job_mutex_);
    has_job_ = false;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    status_.have_goal = false;
    stop_requested_ = true;
    ++goal_id_;
    pending_trajectory_.reset();
    pending_path_.reset();
  }
  log(LogLevel::Info, "goal cancelled");
  setState("idle", "cancelled");
}

void Navigator::mapChanged() {
  std::lock_guard<std::mutex> lock(mutex_);
  map_changed_ = true;
}

PlanResult Navigator::plan(const PlanRequest& request) const {
  return hooks_.plan ? hooks_.plan(request) : planner_.plan(request);
}

void Navigator::runJob(const Job& job) {
  if (!setState("planning", job.reason, job.goal_id)) return;  // cancelled or superseded
  Pose2 start;
  std::string error;
  if (!currentPose(&start, &error)) {
    log(LogLevel::Error, "cannot plan (" + job.reason + "): " + error);
    recordPlan(nullptr, "no pose: " + error);
    setState("failed", "no pose: " + error, job.goal_id);
    return;
  }
  const NavigatorConfig cfg = config();
  PlanRequest req;
  req.start = start;
  req.goal = job.goal;
  req.budget = cfg.time_budget;
  req.allow_reverse = !job.forward_only;
  req.record_debug = cfg.record_debug;
  const PlanResult r = plan(req);
  recordPlan(&r, r.message);
  if (r.status != PlanStatus::Success) {
    log(LogLevel::Warn, "planning (" + job.reason + ") failed: " + toString(r.status) + ": " + r.message);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (job.goal_id != goal_id_) return;
      status_.have_goal = false;
    }
    setState("failed", std::string(toString(r.status)) + ": " + r.message, job.goal_id);
    return;
  }
  log(LogLevel::Info, format("planned (%s) in %.0f ms: %.2f m, %d cusps, %.1f s (%s)", job.reason.c_str(),
                             1000 * r.planning_seconds, r.length, r.cusps, r.trajectory.duration(),
                             r.details.source.c_str()));
  {
    std::lock_guard<std::mutex> lock(job_mutex_);
    if (has_job_) return;  // a newer job is waiting: this plan is stale
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (job.goal_id != goal_id_) return;
  }
  if (hooks_.on_plan) hooks_.on_plan(r);
  std::lock_guard<std::mutex> lock(mutex_);
  if (job.goal_id != goal_id_) return;
  pending_trajectory_.reset(new Trajectory(r.trajectory));
  pending_path_.reset(new Path(r.path));
}

PlanResult Navigator::planNow(const PlanCall& call) {
  PlanRequest req;
  PlanResult r;
  std::string error;
  if (call.use_current_pose) {
    if (!currentPose(&req.start, &error) && error.empty()) error = "no pose";
  } else {
    req.start = call.start;
  }
  if (error.empty()) error = call.invalid;
  if (!error.empty()) {
    r.status = PlanStatus::InvalidRequest;
    r.message = error;
  } else {
    const NavigatorConfig cfg = config();
    req.goal = call.goal;
    req.budget = call.budget > 0 ? call.budget : cfg.time_budget;
    req.allow_reverse = !call.forward_only && cfg.allow_reverse;
    req.record_debug = cfg.record_debug;
    r = plan(req);
  }
  recordPlan(&r, r.message);
  if (r.status != PlanStatus::Success) {
    log(LogLevel::Warn, std::string("plan_path: ") + toString(r.status) + ": " + r.message);
    return r;
  }
  if (hooks_.on_plan) hooks_.on_plan(r);
  if (call.execute) {  // plans queued or running for an older goal are dropped (goal_id_)
    std::lock_guard<std::mutex> lock(mutex_);
    status_.goal = req.goal;
    status_.have_goal = true;
    status_.replans = 0;
    forward_only_ = !req.allow_reverse;
    ++goal_id_;
    pending_trajectory_.reset(new Trajectory(r.trajectory));
    pending_path_.reset(new Path(r.path));
  }
  return r;
}

void Navigator::recordPlan(const PlanResult* r, const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++status_.plans;
  status_.last_plan_status = r ? toString(r->status) : "no_pose";
  status_.last_plan_message = message;
  status_.last_plan_ms = r ? 1000 * r->planning_seconds : 0;
  if (r && r->status != PlanStatus::Success) ++status_.plan_failures;
}

bool Navigator::currentPose(Pose2* pose, std::string* error) const {
  double stamp = 0;
  if (!hooks_.pose(pose, &stamp, error)) return false;
  double timeout;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    timeout = config_.pose_timeout;
  }
  if (timeout > 0 && stamp != 0) {
    const double age = hooks_.now() - stamp;
    if (age > timeout) {
      *error = hooks_.pose_name + " is " + std::to_string(age) + " s old";
      return false;
    }
  }
  return true;
}

std::optional<VelocityCommand> Navigator::control() {
  std::unique_ptr<Trajectory> fresh;
  std::unique_ptr<Path> fresh_path;
  bool map_changed = false, stop_requested = false, config_changed = false;
  NavigatorConfig cfg;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    fresh.swap(pending_trajectory_);
    fresh_path.swap(pending_path_);
    map_changed = map_changed_;
    map_changed_ = false;
    stop_requested = stop_requested_;
    stop_requested_ = false;
    config_changed = config_changed_;
    config_changed_ = false;
    cfg = config_;
  }
  if (config_changed) tracker_.setOptions(cfg.tracking);
  std::optional<VelocityCommand> out;
  auto stopRobot = [&] {
    if (!stopped_) {
      out = VelocityCommand();
      stopped_ = true;
    }
  };
  auto noteTracker = [&] {
    std::lock_guard<std::mutex> lock(mutex_);
    status_.tracker = tracker_.state();
  };
  if (stop_requested && !fresh) {
    tracker_.clear();
    stopRobot();
  }
  const double now = hooks_.now();
  if (fresh) {
    tracker_.setTrajectory(*fresh);
    path_ = *fresh_path;
    stopped_ = false;
    last_blocked_check_ = now;
    setState("tracking", "");
  }
  noteTracker();
  if (tracker_.state() != TrackerState::Tracking) return out;

  Pose2 pose;
  std::string error;
  if (!currentPose(&pose, &error)) {
    if (now - last_pose_warning_ >= kPoseWarningPeriod) {
      last_pose_warning_ = now;
      log(LogLevel::Warn, "stopping: " + error);
    }
    return VelocityCommand();  // every step until the pose is back
  }
  // Blocked path: check what is left of it against the current map.
  if (map_changed || now - last_blocked_check_ >= cfg.blocked_check_period) {
    last_blocked_check_ = now;
    const long blocked = planner_.firstBlocked(path_, tracker_.progressIndex());
    if (blocked >= 0) {
      const Pose2& p = path_[blocked].pose;
      log(LogLevel::Warn, format("path blocked at (%.2f, %.2f): stopping and replanning", p.x, p.y));
      tracker_.clear();
      noteTracker();
      stopped_ = false;
      stopRobot();
      requestReplan("path blocked");
      return out;
    }
  }
  const TrackerCommand cmd = tracker_.update(pose, now);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    status_.last_command = cmd;
    status_.tracker = tracker_.state();
  }
  out = VelocityCommand{cmd.v, cmd.omega};
  stopped_ = cmd.v == 0 && cmd.omega == 0;
  if (cmd.state == TrackerState::GoalReached) {
    log(LogLevel::Info, format("goal reached (%.2f, %.2f, %.2f)", pose.x, pose.y, pose.yaw));
    {
      std::lock_guard<std::mutex> lock(mutex_);
      status_.have_goal = false;
      ++status_.goals_reached;
    }
    setState("goal_reached", cmd.message);
  } else if (cmd.state == TrackerState::Failed) {
    log(LogLevel::Warn, "tracking stopped: " + cmd.message);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++status_.tracking_failures;
    }
    setState("failed", cmd.message);
    if (cfg.replan_on_failure) requestReplan("tracking failure");
  }
  return out;
}

void Navigator::requestReplan(const std::string& reason) {
  Job job;
  bool give_up = false;
  int used = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!status_.have_goal) return;
    give_up = status_.replans >= config_.max_replans;
    if (give_up) status_.have_goal = false;
    else ++status_.replans;
    used = status_.replans;
    job = {status_.goal, forward_only_, reason, goal_id_};
  }
  if (give_up) {
    log(LogLevel::Error, format("giving up on goal (%.2f, %.2f): %d replans used", job.goal.x, job.goal.y, used));
    setState("failed", "gave up after " + std::to_string(used) + " replans (" + reason + ")");
    return;
  }
  queueJob(job);
}

void Navigator::setConfig(const NavigatorConfig& c) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    config_ = c;
    config_changed_ = true;
  }
  TrajectoryLimits l = planner_.trajectoryLimits();
  l.speed_scale = c.speed_scale;
  planner_.setTrajectoryLimits(l);
}

NavigatorConfig Navigator::config() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return config_;
}

NavigatorStatus Navigator::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_;
}

bool Navigator::setState(const std::string& state, const std::string& message, std::optional<uint64_t> goal_id) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (goal_id && *goal_id != goal_id_) return false;
    if (state == status_.state && message == status_.message) return true;
    status_.state = state;
    status_.message = message;
  }
  if (hooks_.on_status) hooks_.on_status();
  return true;
}

void Navigator::log(LogLevel level, const std::string& text) const {
  if (hooks_.log) hooks_.log(level, text);
}

}  // namespace planning
}  // namespace robobim
