// The planner node's state machine without ROS: each transition of
// planning::Navigator (new goal, plan success and failure, no or stale pose,
// blocked path and replans, giving up, tracking failure, goal reached,
// cancel, goals arriving while a plan runs, plan_path) on a real planner, a
// fake clock and a robot that executes the commands exactly (unicycle). Plans
// run in the test's thread (runPendingJob), so every step is deterministic
// but the planner's own timing. Also: the node's defaults in
// config/planner.yaml and cfg/Planner.cfg equal the config structs'.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cctype>
#include <chrono>
#include <fstream>
#include <regex>
#include <sstream>

#include "planning_test_util.h"
#include "robobim/common/parameters.h"
#include "robobim/planning/navigator.h"

using namespace robobim;
using namespace robobim::planning;
using namespace planning_test;

namespace {

constexpr double kDt = 0.05;  // control period [s]

class NavigatorTest : public ::testing::Test {
 protected:
  NavigatorTest() : model_(robot()) {
    PlannerOptions o;
    o.rrt.seed = 11;
    planner_.reset(new PathPlanner(model_, o));
    room_ = makeGrid(160, 80);  // 8 x 4 m, open; outside the grid is an obstacle
    planner_->setMap(room_);
  }

  std::unique_ptr<Navigator> make(const NavigatorConfig& cfg = NavigatorConfig()) {
    NavigatorHooks h;
    h.now = [this] { return now_; };
    h.pose = [this](Pose2* p, double* stamp, std::string* error) {
      if (!have_pose_) {
        *error = "no localisation";
        return false;
      }
      *p = pose_;
      *stamp = stamp_;
      return true;
    };
    h.on_plan = [this](const PlanResult& r) { published_.push_back(r); };
    h.on_status = [this] { states_.push_back(nav_->status().state); };
    h.log = [this](LogLevel level, const std::string& text) {
      if (level != LogLevel::Info) warnings_.push_back(text);
    };
    h.plan = [this](const PlanRequest& req) {
      requests_.push_back(req);
      if (during_plan_) {
        auto f = during_plan_;
        during_plan_ = nullptr;
        f();
      }
      return planner_->plan(req);
    };
    auto nav = std::make_unique<Navigator>(*planner_, model_.chassis(), cfg, std::move(h));
    nav_ = nav.get();
    return nav;
  }

  // One control step; the robot executes the command exactly.
  std::optional<VelocityCommand> step() {
    const auto cmd = nav_->control();
    if (cmd) last_cmd_ = *cmd;
    pose_.x += last_cmd_.v * std::cos(pose_.yaw) * kDt;
    pose_.y += last_cmd_.v * std::sin(pose_.yaw) * kDt;
    pose_.yaw = wrapAngle(pose_.yaw + last_cmd_.omega * kDt);
    now_ += kDt;
    if (stamp_ != 0) stamp_ = now_;  // a live pose source
    return cmd;
  }

  // Steps until the state is `state` (or max_steps); true when reached.
  bool driveUntil(const std::string& state, int max_steps = 2000) {
    for (int k = 0; k < max_steps; ++k) {
      step();
      if (nav_->status().state == state) return true;
    }
    return false;
  }

  // A goal, planned and handed to the tracker.
  void startDriving(const Pose2& goal) {
    nav_->setGoal(goal);
    ASSERT_TRUE(nav_->runPendingJob());
    ASSERT_EQ(nav_->status().state, "planning") << nav_->status().message;
    step();
    ASSERT_EQ(nav_->status().state, "tracking") << nav_->status().message;
  }

  RobotModel model_;
  std::unique_ptr<PathPlanner> planner_;
  OccupancyGrid2D room_;
  Navigator* nav_ = nullptr;
  double now_ = 100.0;
  Pose2 pose_{1.0, 2.0, 0.0};
  double stamp_ = 0;  // static pose unless set
  bool have_pose_ = true;
  VelocityCommand last_cmd_;
  std::vector<PlanResult> published_;
  std::vector<PlanRequest> requests_;
  std::vector<std::string> states_, warnings_;
  std::function<void()> during_plan_;
  const Pose2 goal_{6.5, 2.0, 0.0};
};

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_F(NavigatorTest, StartsIdleAndCommandsNothing) {
  auto nav = make();
  EXPECT_EQ(nav->status().state, "idle");
  EXPECT_FALSE(nav->status().have_goal);
  EXPECT_FALSE(nav->runPendingJob());
  EXPECT_FALSE(nav->control());
}

TEST_F(NavigatorTest, NewGoalPlansFromTheCurrentPoseAndTracks) {
  NavigatorConfig cfg;
  cfg.time_budget = 0.7;
  auto nav = make(cfg);
  nav->setGoal(goal_);
  EXPECT_TRUE(nav->status().have_goal);
  EXPECT_EQ(nav->status().goal.x, goal_.x);
  EXPECT_EQ(nav->status().state, "idle");  // nothing planned yet
  ASSERT_TRUE(nav->runPendingJob());
  EXPECT_FALSE(nav->runPendingJob());  // one job per goal
  ASSERT_EQ(requests_.size(), 1u);
  EXPECT_EQ(requests_[0].start.x, pose_.x);
  EXPECT_EQ(requests_[0].start.y, pose_.y);
  EXPECT_EQ(requests_[0].goal.x, goal_.x);
  EXPECT_EQ(requests_[0].budget, 0.7);
  EXPECT_TRUE(requests_[0].allow_reverse);
  EXPECT_TRUE(requests_[0].record_debug);
  ASSERT_EQ(published_.size(), 1u);
  EXPECT_EQ(published_[0].status, PlanStatus::Success);
  EXPECT_EQ(nav->status().state, "planning");
  EXPECT_EQ(nav->status().plans, 1);
  EXPECT_EQ(nav->status().last_plan_status, "ok");
  const auto cmd = step();  // the control loop takes the trajectory
  ASSERT_TRUE(cmd);
  EXPECT_EQ(nav->status().state, "tracking");
  EXPECT_EQ(nav->status().tracker, TrackerState::Tracking);
  ASSERT_GE(states_.size(), 2u);
  EXPECT_EQ(states_[states_.size() - 2], "planning");
  EXPECT_EQ(states_.back(), "tracking");
}

TEST_F(NavigatorTest, GoalReached) {
  auto nav = make();
  startDriving(goal_);
  ASSERT_TRUE(driveUntil("goal_reached")) << nav->status().state << ": " << nav->status().message;
  const NavigatorStatus s = nav->status();
  EXPECT_EQ(s.goals_reached, 1);
  EXPECT_FALSE(s.have_goal);
  EXPECT_EQ(s.tracking_failures, 0);
  const TrackerOptions tol;
  EXPECT_LT(std::hypot(pose_.x - goal_.x, pose_.y - goal_.y), tol.goal_position_tolerance);
  EXPECT_LT(std::abs(wrapAngle(pose_.yaw - goal_.yaw)), tol.goal_yaw_tolerance);
  EXPECT_EQ(last_cmd_.v, 0.0);
  // At rest: no more commands, nothing to plan.
  EXPECT_FALSE(nav->control());
  EXPECT_FALSE(nav->runPendingJob());
}

TEST_F(NavigatorTest, PlanFailureDropsTheGoal) {
  OccupancyGrid2D g = room_;
  fillRect(g, 6.0, 1.5, 7.0, 2.5);  // on the goal
  planner_->setMap(g);
  auto nav = make();
  nav->setGoal(goal_);
  ASSERT_TRUE(nav->runPendingJob());
  const NavigatorStatus s = nav->status();
  EXPECT_EQ(s.state, "failed");
  EXPECT_TRUE(contains(s.message, "goal_in_collision")) << s.message;
  EXPECT_FALSE(s.have_goal);
  EXPECT_EQ(s.plans, 1);
  EXPECT_EQ(s.plan_failures, 1);
  EXPECT_EQ(s.last_plan_status, "goal_in_collision");
  EXPECT_TRUE(published_.empty());
  EXPECT_FALSE(nav->control());  // never moves
}

TEST_F(NavigatorTest, NoPoseToPlanFrom) {
  auto nav = make();
  have_pose_ = false;
  nav->setGoal(goal_);
  ASSERT_TRUE(nav->runPendingJob());
  const NavigatorStatus s = nav->status();
  EXPECT_EQ(s.state, "failed");
  EXPECT_EQ(s.message, "no pose: no localisation");
  EXPECT_EQ(s.last_plan_status, "no_pose");
  EXPECT_EQ(s.plans, 1);
  EXPECT_EQ(s.plan_failures, 0);  // not the planner's failure
  EXPECT_TRUE(requests_.empty());
  EXPECT_TRUE(s.have_goal);  // kept: the next goal or replan uses it
}

TEST_F(NavigatorTest, StalePoseStopsTheRobotUntilItIsFresh) {
  NavigatorConfig cfg;
  cfg.pose_timeout = 0.5;
  auto nav = make(cfg);
  stamp_ = now_;  // live
  startDriving(goal_);
  for (int k = 0; k < 10; ++k) step();
  ASSERT_GT(last_cmd_.v, 0.0);
  warnings_.clear();
  // The pose source stops: its stamp ages.
  const double frozen = now_;
  Pose2 p;
  std::string error;
  now_ = frozen + 0.4;
  stamp_ = frozen;
  EXPECT_TRUE(nav->currentPose(&p, &error)) << error;
  now_ = frozen + 0.6;
  EXPECT_FALSE(nav->currentPose(&p, &error));
  EXPECT_TRUE(contains(error, "pose is 0.6")) << error;
  for (int k = 0; k < 5; ++k) {
    const auto cmd = nav->control();
    ASSERT_TRUE(cmd) << "a stop is commanded every step";
    EXPECT_EQ(cmd->v, 0.0);
    EXPECT_EQ(cmd->omega, 0.0);
    now_ += kDt;
  }
  EXPECT_EQ(warnings_.size(), 1u) << "the warning is throttled";
  EXPECT_EQ(nav->status().state, "tracking");  // the trajectory is kept
  EXPECT_EQ(nav->status().tracker, TrackerState::Tracking);
  // Fresh again: driving resumes.
  last_cmd_ = VelocityCommand();
  stamp_ = now_;
  bool moving = false;
  for (int k = 0; k < 20 && !moving; ++k) moving = step() && last_cmd_.v > 0;
  EXPECT_TRUE(moving);
  // A stale pose also refuses to plan.
  now_ += 1.0;
  stamp_ = now_ - 1.0;
  pose_ = Pose2(1.0, 2.0, 0.0);
  nav->setGoal(goal_);
  ASSERT_TRUE(nav->runPendingJob());
  EXPECT_TRUE(contains(nav->status().message, "no pose: pose is 1.0")) << nav->status().message;
}

TEST_F(NavigatorTest, StaticPoseNeverGoesStale) {
  auto nav = make();
  stamp_ = 0;
  now_ += 1e6;
  Pose2 p;
  std::string error;
  EXPECT_TRUE(nav->currentPose(&p, &error)) << error;
  NavigatorConfig off;
  off.pose_timeout = 0;  // no timeout
  nav->setConfig(off);
  stamp_ = 1.0;
  EXPECT_TRUE(nav->currentPose(&p, &error)) << error;
}

TEST_F(NavigatorTest, NewMapBlockingThePathStopsAndReplansRoundIt) {
  NavigatorConfig cfg;
  cfg.blocked_check_period = 100;  // only the new map triggers the check
  auto nav = make(cfg);
  startDriving(goal_);
  for (int k = 0; k < 10; ++k) step();
  ASSERT_GT(last_cmd_.v, 0.0);
  OccupancyGrid2D blocked = room_;
  fillRect(blocked, 3.8, 1.8, 4.2, 2.2);  // on the straight path
  planner_->setMap(blocked);
  nav->mapChanged();
  const auto cmd = step();  // checked at once on a new map
  ASSERT_TRUE(cmd);
  EXPECT_EQ(cmd->v, 0.0);
  EXPECT_EQ(cmd->omega, 0.0);
  NavigatorStatus s = nav->status();
  EXPECT_EQ(s.tracker, TrackerState::Idle);
  EXPECT_EQ(s.replans, 1);
  EXPECT_TRUE(s.have_goal);
  EXPECT_FALSE(step()) << "stopped once, then silent until the new plan";
  // The replan starts where the robot stopped.
  ASSERT_TRUE(nav->runPendingJob());
  ASSERT_EQ(requests_.size(), 2u);
  EXPECT_NEAR(requests_[1].start.x, pose_.x, 1e-9);
  EXPECT_GT(requests_[1].start.x, 1.0);
  ASSERT_EQ(published_.size(), 2u);
  EXPECT_EQ(planner_->firstBlocked(published_[1].path), -1);
  EXPECT_GE(planner_->firstBlocked(published_[0].path), 0);
  step();
  EXPECT_EQ(nav->status().state, "tracking");
  ASSERT_TRUE(driveUntil("goal_reached")) << nav->status().state << ": " << nav->status().message;
  EXPECT_EQ(nav->status().goals_reached, 1);
  EXPECT_EQ(nav->status().replans, 1);
}

TEST_F(NavigatorTest, WithoutANewMapTheCheckWaitsForItsPeriod) {
  NavigatorConfig cfg;
  cfg.blocked_check_period = 0.52;
  auto nav = make(cfg);
  startDriving(goal_);  // checked at t0 (the hand-over)
  OccupancyGrid2D blocked = room_;
  fillRect(blocked, 3.8, 1.8, 4.2, 2.2);
  planner_->setMap(blocked);  // no mapChanged(): only the periodic check sees it
  int steps = 0;
  while (nav->status().replans == 0 && steps < 40) {
    step();
    ++steps;
  }
  // Checked at the hand-over, then 0.52 s later: at the 11th step (0.55 s).
  EXPECT_EQ(steps, 11);
  EXPECT_EQ(nav->status().replans, 1);
}

TEST_F(NavigatorTest, GivesUpAfterMaxReplans) {
  NavigatorConfig cfg;
  cfg.max_replans = 0;
  auto nav = make(cfg);
  startDriving(goal_);
  step();
  OccupancyGrid2D blocked = room_;
  fillRect(blocked, 3.8, 1.8, 4.2, 2.2);
  planner_->setMap(blocked);
  nav->mapChanged();
  step();
  const NavigatorStatus s = nav->status();
  EXPECT_EQ(s.state, "failed");
  EXPECT_EQ(s.message, "gave up after 0 replans (path blocked)");
  EXPECT_FALSE(s.have_goal);
  EXPECT_FALSE(nav->runPendingJob());
  ASSERT_FALSE(warnings_.empty());
  EXPECT_TRUE(contains(warnings_.back(), "giving up")) << warnings_.back();
}

TEST_F(NavigatorTest, TrackingFailureReplansUnlessDisabled) {
  for (const bool replan : {true, false}) {
    SCOPED_TRACE(replan ? "replan_on_failure" : "no replan");
    pose_ = Pose2(1.0, 2.0, 0.0);
    last_cmd_ = VelocityCommand();
    NavigatorConfig cfg;
    cfg.replan_on_failure = replan;
    auto nav = make(cfg);
    startDriving(goal_);
    for (int k = 0; k < 10; ++k) step();
    pose_.y += 0.5;  // pushed off the path, beyond max_cross_track_error (0.3 m)
    step();
    const NavigatorStatus s = nav->status();
    EXPECT_EQ(s.state, "failed");
    EXPECT_EQ(s.tracking_failures, 1);
    EXPECT_EQ(last_cmd_.v, 0.0);
    EXPECT_TRUE(s.have_goal);
    EXPECT_EQ(s.replans, replan ? 1 : 0);
    EXPECT_EQ(nav->runPendingJob(), replan);
    if (replan) {
      EXPECT_NEAR(requests_.back().start.y, pose_.y, 1e-9);
      step();
      EXPECT_EQ(nav->status().state, "tracking");
    }
  }
}

TEST_F(NavigatorTest, CancelWhileTrackingStopsTheRobot) {
  auto nav = make();
  startDriving(goal_);
  for (int k = 0; k < 10; ++k) step();
  nav->cancel();
  EXPECT_EQ(nav->status().state, "idle");
  EXPECT_EQ(nav->status().message, "cancelled");
  EXPECT_FALSE(nav->status().have_goal);
  const auto cmd = step();
  ASSERT_TRUE(cmd);
  EXPECT_EQ(cmd->v, 0.0);
  EXPECT_EQ(nav->status().tracker, TrackerState::Idle);
  EXPECT_FALSE(step());
  EXPECT_FALSE(nav->runPendingJob());
}

TEST_F(NavigatorTest, CancelDropsQueuedAndRunningPlans) {
  auto nav = make();
  nav->setGoal(goal_);
  nav->cancel();
  EXPECT_FALSE(nav->runPendingJob()) << "the queued plan is gone";
  // Cancelled while the plan runs: its result is not driven.
  nav->setGoal(goal_);
  during_plan_ = [this] { nav_->cancel(); };
  ASSERT_TRUE(nav->runPendingJob());
  EXPECT_TRUE(published_.empty());
  EXPECT_FALSE(step());
  EXPECT_EQ(nav->status().state, "idle");
  EXPECT_EQ(nav->status().tracker, TrackerState::Idle);
}

TEST_F(NavigatorTest, AGoalWhileAPlanRunsSupersedesIt) {
  auto nav = make();
  const Pose2 second(5.0, 3.0, M_PI / 2);
  nav->setGoal(goal_);
  during_plan_ = [&] { nav_->setGoal(second); };
  ASSERT_TRUE(nav->runPendingJob());
  EXPECT_TRUE(published_.empty()) << "the stale plan is dropped";
  EXPECT_FALSE(step());
  ASSERT_TRUE(nav->runPendingJob());
  ASSERT_EQ(published_.size(), 1u);
  EXPECT_NEAR(published_[0].path.back().pose.x, second.x, 1e-6);
  EXPECT_NEAR(published_[0].path.back().pose.y, second.y, 1e-6);
  EXPECT_EQ(nav->status().goal.x, second.x);
  step();
  EXPECT_EQ(nav->status().state, "tracking");
  EXPECT_EQ(nav->status().plans, 2);
}

TEST_F(NavigatorTest, ANewGoalWhileTrackingDropsTheTrajectoryAtOnce) {
  auto nav = make();
  startDriving(goal_);
  for (int k = 0; k < 10; ++k) step();
  ASSERT_GT(last_cmd_.v, 0.0);
  nav->setGoal(Pose2(2.5, 3.0, M_PI / 2));
  const auto cmd = step();
  ASSERT_TRUE(cmd);
  EXPECT_EQ(cmd->v, 0.0);
  EXPECT_EQ(nav->status().tracker, TrackerState::Idle);
  EXPECT_EQ(nav->status().replans, 0);
  EXPECT_TRUE(nav->runPendingJob());
}

TEST_F(NavigatorTest, ForwardOnlyFromTheConfigAtGoalTime) {
  NavigatorConfig cfg;
  cfg.allow_reverse = false;
  cfg.record_debug = false;
  auto nav = make(cfg);
  nav->setGoal(goal_);
  cfg.allow_reverse = true;
  nav->setConfig(cfg);  // later changes do not touch this goal's plans
  ASSERT_TRUE(nav->runPendingJob());
  ASSERT_EQ(requests_.size(), 1u);
  EXPECT_FALSE(requests_[0].allow_reverse);
  EXPECT_FALSE(requests_[0].record_debug);
}

TEST_F(NavigatorTest, ConfigSetsTheSpeedScaleAndTheTracker) {
  NavigatorConfig cfg;
  cfg.speed_scale = 0.4;
  auto nav = make(cfg);
  EXPECT_DOUBLE_EQ(planner_->trajectoryLimits().speed_scale, 0.4);
  cfg.speed_scale = 0.8;
  cfg.tracking.max_cross_track_error = 0.05;
  nav->setConfig(cfg);
  EXPECT_DOUBLE_EQ(planner_->trajectoryLimits().speed_scale, 0.8);
  EXPECT_EQ(nav->config().tracking.max_cross_track_error, 0.05);
  // The tighter bound applies from the next control step.
  startDriving(goal_);
  for (int k = 0; k < 5; ++k) step();
  ASSERT_EQ(nav->status().state, "tracking");
  pose_.y += 0.1;
  step();
  EXPECT_EQ(nav->status().state, "failed");
  EXPECT_EQ(nav->status().tracking_failures, 1);
}

TEST_F(NavigatorTest, PlanNowAnswersAndDrivesOnlyWhenAsked) {
  NavigatorConfig cfg;
  cfg.time_budget = 0.6;
  auto nav = make(cfg);
  Navigator::PlanCall call;
  call.use_current_pose = true;
  call.goal = goal_;
  PlanResult r = nav->planNow(call);
  ASSERT_EQ(r.status, PlanStatus::Success) << r.message;
  EXPECT_EQ(requests_.back().budget, 0.6);
  EXPECT_EQ(requests_.back().start.x, pose_.x);
  EXPECT_EQ(published_.size(), 1u);
  EXPECT_FALSE(step()) << "not executed";
  EXPECT_FALSE(nav->status().have_goal);
  // From a given start, forward only, own budget.
  call.use_current_pose = false;
  call.start = Pose2(2.0, 1.5, 0.0);
  call.forward_only = true;
  call.budget = 0.3;
  r = nav->planNow(call);
  EXPECT_EQ(r.status, PlanStatus::Success) << r.message;
  EXPECT_EQ(requests_.back().start.x, 2.0);
  EXPECT_FALSE(requests_.back().allow_reverse);
  EXPECT_EQ(requests_.back().budget, 0.3);
  // A malformed request is answered without planning.
  const size_t planned = requests_.size();
  call.invalid = "goal: pose is not finite";
  r = nav->planNow(call);
  EXPECT_EQ(r.status, PlanStatus::InvalidRequest);
  EXPECT_EQ(r.message, "goal: pose is not finite");
  EXPECT_EQ(requests_.size(), planned);
  EXPECT_EQ(nav->status().last_plan_status, "invalid_request");
  // No pose for use_current_pose.
  call = Navigator::PlanCall();
  call.use_current_pose = true;
  call.goal = goal_;
  have_pose_ = false;
  r = nav->planNow(call);
  EXPECT_EQ(r.status, PlanStatus::InvalidRequest);
  EXPECT_EQ(r.message, "no localisation");
  // Executed: it becomes the goal and is driven.
  have_pose_ = true;
  call.execute = true;
  r = nav->planNow(call);
  ASSERT_EQ(r.status, PlanStatus::Success) << r.message;
  EXPECT_TRUE(nav->status().have_goal);
  EXPECT_FALSE(nav->runPendingJob());
  step();
  EXPECT_EQ(nav->status().state, "tracking");
  ASSERT_TRUE(driveUntil("goal_reached"));
  EXPECT_EQ(nav->status().plans, 5);
  EXPECT_EQ(nav->status().plan_failures, 2);
}

TEST_F(NavigatorTest, WorkerThreadPlansQueuedGoals) {
  auto nav = make();
  nav->startWorker();
  nav->setGoal(goal_);
  for (int k = 0; k < 400 && nav->status().plans == 0; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(nav->status().plans, 1);
  for (int k = 0; k < 100 && !nav->control(); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(nav->status().state, "tracking");
}

// The defaults: config/planner.yaml and cfg/Planner.cfg show the values of
// the structs (the only defaults), and list no parameter the node ignores.
TEST(PlannerNodeDefaults, YamlAndCfgEqualTheStructs) {
  PlannerNodeConfig defaults;
  const auto values = dumpParameters(defaults);
  const YAML::Node yaml = YAML::LoadFile(kSrc + "/config/planner.yaml");
  for (const auto& kv : yaml) {
    const std::string key = kv.first.as<std::string>();
    if (key == "options") continue;  // the core's options (setPlannerOptions)
    const auto it = values.find(key);
    ASSERT_NE(it, values.end()) << "config/planner.yaml: '" << key << "' is no parameter of the node";
    if (key == "octomap_z_max") continue;
    const std::string v = kv.second.Scalar();
    if (v == "true" || v == "false" || !std::isdigit(static_cast<unsigned char>(v.empty() ? 'x' : v[0])))
      EXPECT_EQ(v, it->second) << key;
    else
      EXPECT_DOUBLE_EQ(std::stod(v), std::stod(it->second)) << key;
  }
  std::ifstream in(kSrc + "/cfg/Planner.cfg");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string cfg = ss.str();
  const std::regex add(R"rx(\.add\("(\w+)",\s*(\w+),\s*\d+,\s*"[^"]*",\s*([^,)]+))rx");
  int n = 0;
  for (auto m = std::sregex_iterator(cfg.begin(), cfg.end(), add); m != std::sregex_iterator(); ++m, ++n) {
    const std::string name = (*m)[1], type = (*m)[2], dflt = (*m)[3];
    const auto it = values.find(name);
    ASSERT_NE(it, values.end()) << "cfg/Planner.cfg: '" << name << "' is no parameter of the node";
    if (type == "bool_t")
      EXPECT_EQ(dflt == "True" ? "true" : "false", it->second) << name;
    else
      EXPECT_DOUBLE_EQ(std::stod(dflt), std::stod(it->second)) << name;
  }
  EXPECT_EQ(n, 12);
  // The tracker's defaults are TrackerOptions'.
  EXPECT_EQ(values.at("k_heading"), dumpParameters(NavigatorConfig()).at("k_heading"));
}

TEST(PlannerNodeDefaults, CoreOptionsFromAYamlTree) {
  PlannerOptions o;
  const auto problems = setPlannerOptions(
      o, YAML::Load("{turning_radius_margin: 0.2, rrt: {goal_bias: 0.1, use_lattice: false}, "
                    "collision: {occupied_threshold: 50}, lattice: {nope: 1}, limits: [1, 2]}"));
  EXPECT_DOUBLE_EQ(o.turning_radius_margin, 0.2);
  EXPECT_DOUBLE_EQ(o.rrt.goal_bias, 0.1);
  EXPECT_FALSE(o.rrt.use_lattice);
  EXPECT_EQ(o.collision.occupied_threshold, 50);
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_TRUE(contains(problems[0], "lattice.nope")) << problems[0];
  EXPECT_TRUE(contains(problems[1], "limits")) << problems[1];
  EXPECT_TRUE(setPlannerOptions(o, YAML::Node()).empty());
  // config/planner.yaml's options all exist.
  PlannerOptions file;
  EXPECT_TRUE(setPlannerOptions(file, YAML::LoadFile(kSrc + "/config/planner.yaml")["options"]).empty());
}
