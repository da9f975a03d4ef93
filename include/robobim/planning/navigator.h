// The planner node's state machine, ROS-free (issue 12): goals and
// plan_path calls in; plans from a worker thread (or the caller's thread);
// the trajectory tracker in the control loop; the rest of the path checked
// against every new map and periodically, a stop and a replan when it is
// blocked or tracking fails (up to max_replans per goal); the robot stopped
// while its pose is missing or stale. robobim/Planner converts messages and
// calls it; everything it decides is tested in test_planning_navigator.
//
//   state     idle ─goal─► planning ─ok─► tracking ─► goal_reached
//                             │  ▲                 │
//                   failure ◄─┘  └─blocked/failed──┘ (replans) ─► failed
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "robobim/planning/octomap_grid.h"
#include "robobim/planning/planner.h"
#include "robobim/planning/tracker.h"

namespace robobim {
struct ChassisParams;
namespace planning {

// What the navigator does with goals, plans and the tracker. The values
// under "dynamic_reconfigure" are cfg/Planner.cfg's, live-tunable.
struct NavigatorConfig {
  // dynamic_reconfigure
  double time_budget = 1.0;           // [s] per plan (goals, replans, plan_path's default)
  bool allow_reverse = true;          // false: forward only (Dubins curves)
  double speed_scale = 1.0;           // (0, 1] of the chassis speed limits the trajectory uses
  TrackerOptions tracking;            // goal tolerances, error bounds, gains, creep speed
  bool replan_on_failure = true;      // replan from the current pose after a tracking failure
  int max_replans = 3;                // per goal (blocked path or tracking failure)
  // start-up parameters
  double pose_timeout = 0.5;          // [s] an older pose stops the robot; <= 0: never stale
  double blocked_check_period = 0.5;  // [s] re-check the rest of the path against the map
  bool record_debug = true;           // keep each plan's tree and lattice expansions (markers)
};

template <class Visit>
void forEachParameter(NavigatorConfig& c, Visit&& v) {
  v("time_budget", c.time_budget);
  v("allow_reverse", c.allow_reverse);
  v("speed_scale", c.speed_scale);
  v("goal_position_tolerance", c.tracking.goal_position_tolerance);
  v("goal_yaw_tolerance", c.tracking.goal_yaw_tolerance);
  v("max_cross_track_error", c.tracking.max_cross_track_error);
  v("max_heading_error", c.tracking.max_heading_error);
  v("k_lateral", c.tracking.k_lateral);
  v("k_heading", c.tracking.k_heading);
  v("min_speed", c.tracking.min_speed);
  v("replan_on_failure", c.replan_on_failure);
  v("max_replans", c.max_replans);
  v("pose_timeout", c.pose_timeout);
  v("blocked_check_period", c.blocked_check_period);
  v("publish_debug_markers", c.record_debug);
}

// Every private parameter of robobim/Planner (config/planner.yaml) but the
// robot's (ros_adapter::loadRobot) and the core options (~options/...).
struct PlannerNodeConfig {
  std::string map_frame = "map";
  std::string base_frame = "base_link";
  double control_rate = 20.0;  // [Hz] tracker and /cmd_vel
  std::string map_file;        // map_server YAML to plan on until /map arrives
  bool publish_map = false;    // also publish map_file on /map (latched)
  std::string octomap_file;    // OctoMap (.bt) whose robot-height slab overlays every map
  // z_max: the node sets robotHeight() before reading the parameters.
  OctomapSlab octomap;
  NavigatorConfig navigation;
};

template <class Visit>
void forEachParameter(PlannerNodeConfig& c, Visit&& v) {
  v("map_frame", c.map_frame);
  v("base_frame", c.base_frame);
  v("control_rate", c.control_rate);
  v("map_file", c.map_file);
  v("publish_map", c.publish_map);
  v("octomap_file", c.octomap_file);
  v("octomap_z_min", c.octomap.z_min);
  v("octomap_z_max", c.octomap.z_max);
  forEachParameter(c.navigation, v);
}

// A snapshot for /planner/status and diagnostics.
struct NavigatorStatus {
  std::string state = "idle";  // idle, planning, tracking, goal_reached, failed
  std::string message;         // the last event, e.g. why tracking stopped
  bool have_goal = false;
  Pose2 goal;                  // map frame
  TrackerState tracker = TrackerState::Idle;
  TrackerCommand last_command;
  int goals_reached = 0, plans = 0, plan_failures = 0, tracking_failures = 0;
  int replans = 0;                         // for the current goal
  std::string last_plan_status = "none";  // toString(PlanStatus), "no_pose" or "none"
  std::string last_plan_message;
  double last_plan_ms = 0;
};

enum class LogLevel { Info, Warn, Error };

// The navigator's view of the world. `now` and `pose` are required.
struct NavigatorHooks {
  std::function<double()> now;  // [s] the clock of the poses and the control loop (ROS time)
  // The robot's pose in the map frame and its stamp [s] (0: a static pose,
  // never stale); false with `error` set when there is none.
  std::function<bool(Pose2* pose, double* stamp, std::string* error)> pose;
  std::string pose_name = "pose";  // in messages, e.g. "TF map -> base_link"
  // A successful plan that will be driven, or that plan_path asked for: to
  // publish. Called from the planning thread.
  std::function<void(const PlanResult&)> on_plan;
  std::function<void()> on_status;  // the state or its message changed
  std::function<void(LogLevel, const std::string&)> log;
  // Replaces PathPlanner::plan (tests).
  std::function<PlanResult(const PlanRequest&)> plan;
};

struct VelocityCommand {
  double v = 0;      // [m/s] signed
  double omega = 0;  // [rad/s]
};

// Thread-safe: setGoal, cancel, mapChanged, planNow, setConfig and status
// from any thread; control() from one thread (the control loop).
class Navigator {
 public:
  // `planner` must outlive the navigator; its trajectory speed scale follows
  // the config.
  Navigator(PathPlanner& planner, const ChassisParams& chassis, const NavigatorConfig& config,
            NavigatorHooks hooks);
  ~Navigator();  // stops the worker (a plan in progress finishes first)
  Navigator(const Navigator&) = delete;
  Navigator& operator=(const Navigator&) = delete;

  // Plans queued by goals and replans run in a thread of their own from
  // now on; without it, runPendingJob() runs them in the caller's thread.
  void startWorker();
  bool runPendingJob();  // false: nothing queued

  // A new goal (map frame): the current trajectory is dropped at the next
  // control step and a plan from the current pose is queued. A plan still
  // running for an older goal is discarded when it ends.
  void setGoal(const Pose2& goal);
  // Drops the goal, any queued or running plan and the trajectory; the
  // robot stops at the next control step.
  void cancel();
  // The map changed: the rest of the path is checked at the next step.
  void mapChanged();

  // plan_path: plans now, in the caller's thread.
  struct PlanCall {
    bool use_current_pose = false;  // start at currentPose() instead of `start`
    Pose2 start, goal;
    std::string invalid;            // non-empty: the request was malformed (invalid_request)
    double budget = 0;              // [s]; <= 0: the config's time_budget
    bool forward_only = false;      // (reversing also needs the config's allow_reverse)
    bool execute = false;           // drive it: it becomes the goal
  };
  PlanResult planNow(const PlanCall& call);

  // One control step: the velocity to command, if any is due.
  std::optional<VelocityCommand> control();

  // The pose from the hook, refused when older than pose_timeout.
  bool currentPose(Pose2* pose, std::string* error) const;

  void setConfig(const NavigatorConfig& config);  // tracker options apply from the next control step
  NavigatorConfig config() const;
  NavigatorStatus status() const;

 private:
  struct Job {
    Pose2 goal;
    bool forward_only = false;
    std::string reason;
    uint64_t goal_id = 0;
  };
  void queueJob(const Job& job);
  void runJob(const Job& job);
  PlanResult plan(const PlanRequest& request) const;
  void recordPlan(const PlanResult* result, const std::string& message);
  // Sets the state (and notifies) unless goal_id is given and is no longer
  // the current goal's; false then.
  bool setState(const std::string& state, const std::string& message,
                std::optional<uint64_t> goal_id = std::nullopt);
  void requestReplan(const std::string& reason);
  void log(LogLevel level, const std::string& text) const;

  PathPlanner& planner_;
  NavigatorHooks hooks_;

  // Shared state (mutex_).
  mutable std::mutex mutex_;
  NavigatorConfig config_;
  bool config_changed_ = false;
  NavigatorStatus status_;
  bool forward_only_ = false;
  uint64_t goal_id_ = 0;  // changes with every goal and cancel
  bool map_changed_ = false, stop_requested_ = false;
  std::unique_ptr<Trajectory> pending_trajectory_;
  std::unique_ptr<Path> pending_path_;

  // Plan jobs (job_mutex_).
  std::mutex job_mutex_;
  std::condition_variable job_cv_;
  Job job_;
  bool has_job_ = false, shutdown_ = false;
  std::thread worker_;

  // Control loop only.
  TrajectoryTracker tracker_;
  Path path_;
  bool stopped_ = true;
  double last_blocked_check_ = 0;
  double last_pose_warning_ = -1e300;
};

}  // namespace planning
}  // namespace robobim
