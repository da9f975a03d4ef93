// robobim/Planner: a thin shell round planning::Navigator (goals, plans,
// tracking, replans) and planning::PathPlanner (RRT* + lattice): converts
// messages (robobim/ros), reads parameters, publishes. Planning runs in the
// navigator's worker thread (goals, replans) or in the service call
// (multi-threaded queue), never in the control loop.
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <std_msgs/Empty.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>

#include "robobim/PlannerConfig.h"
#include "robobim/planning/navigator.h"
#include "robobim/planning/octomap_grid.h"
#include "robobim/planning/planner.h"
#include "robobim/ros/conversions.h"
#include "robobim/ros/parameters.h"
#include "robobim/ros/planning_conversions.h"
#include "robobim/ros/reconfigure.h"
#include "robobim/ros/robot.h"

namespace robobim {
namespace planning {

namespace ra = ros_adapter;

class PlannerNodelet : public nodelet::Nodelet {
 public:
  ~PlannerNodelet() override {
    // No callback may reach the navigator once it is gone; it joins its worker.
    control_timer_.stop();
    status_timer_.stop();
    diag_.timer.stop();
    reconfigure_.reset();
    map_sub_.shutdown();
    goal_sub_.shutdown();
    cancel_sub_.shutdown();
    plan_srv_.shutdown();
    navigator_.reset();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    RobotModel model;
    try {
      ra::LoadedRobot robot = ra::loadRobot(nh, pnh);  // with ~calibration_file's mounts
      NODELET_INFO("robobim/Planner: %s", robot.describe().c_str());
      model = std::move(robot.model);
    } catch (const std::exception& e) {
      NODELET_FATAL("robobim/Planner: robot model: %s", e.what());
      throw;
    }
    cfg_.octomap.z_max = robotHeight(model);  // the default slab: up to the robot's top
    ra::loadConfig(pnh, &cfg_);
    if (!(cfg_.control_rate > 0)) {
      NODELET_ERROR("~control_rate must be > 0 (got %f); using %.0f Hz", cfg_.control_rate,
                    PlannerNodeConfig().control_rate);
      cfg_.control_rate = PlannerNodeConfig().control_rate;
    }

    // Core options: ~options/<group>/<name> (names as in `robobim plan --set help`).
    PlannerOptions opt;
    for (const auto& problem : setPlannerOptions(opt, ra::paramAsYaml(pnh, "options")))
      NODELET_ERROR("~options: %s; ignored", problem.c_str());
    planner_.reset(new PathPlanner(model, opt));

    cmd_pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 1);
    path_pub_ = nh.advertise<nav_msgs::Path>("planner/path", 1, true);
    traj_pub_ = nh.advertise<robobim::Trajectory>("planner/trajectory", 1, true);
    markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>("planner/markers", 1, true);
    status_pub_ = nh.advertise<robobim::PlannerStatus>("planner/status", 10, true);
    tf_buffer_.reset(new tf2_ros::Buffer(ros::Duration(10.0)));
    tf_listener_.reset(new tf2_ros::TransformListener(*tf_buffer_, nh));

    NavigatorHooks hooks;
    hooks.now = [] { return ros::Time::now().toSec(); };
    hooks.pose = [this](Pose2* pose, double* stamp, std::string* error) { return lookupPose(pose, stamp, error); };
    hooks.pose_name = "TF " + cfg_.map_frame + " -> " + cfg_.base_frame;
    hooks.on_plan = [this](const PlanResult& r) { publishPlan(r); };
    hooks.on_status = [this] { publishStatus(); };
    hooks.log = [this](LogLevel level, const std::string& text) {
      if (level == LogLevel::Info) NODELET_INFO("%s", text.c_str());
      else if (level == LogLevel::Warn) NODELET_WARN("%s", text.c_str());
      else NODELET_ERROR("%s", text.c_str());
    };
    navigator_.reset(new Navigator(*planner_, model.chassis(), cfg_.navigation, std::move(hooks)));

    diag_ = ra::makeDiagnostics(nh, pnh, getName(), "planner");
    diag_.updater->add("planner", this, &PlannerNodelet::diagnose);
    // The server starts from the struct's values (parameters or defaults).
    reconfigure_.reset(new dynamic_reconfigure::Server<PlannerConfig>(reconfigure_mutex_, pnh));
    PlannerConfig initial = PlannerConfig::__getDefault__();
    ra::toReconfigure(cfg_.navigation, &initial);
    reconfigure_->updateConfig(initial);
    reconfigure_->setCallback([this](PlannerConfig& c, uint32_t) {
      NavigatorConfig n = navigator_->config();
      ra::fromReconfigure(c, &n);
      navigator_->setConfig(n);
    });

    loadMapFiles(nh);
    map_sub_ = nh.subscribe("map", 1, &PlannerNodelet::mapCallback, this);
    goal_sub_ = nh.subscribe("move_base_simple/goal", 1, &PlannerNodelet::goalCallback, this);
    cancel_sub_ = nh.subscribe<std_msgs::Empty>("planner/cancel", 1,
                                                [this](const std_msgs::Empty::ConstPtr&) { navigator_->cancel(); });
    // Service calls plan for up to their budget: on the multi-threaded queue
    // so they do not hold up the control loop.
    plan_srv_ = getMTPrivateNodeHandle().advertiseService("plan_path", &PlannerNodelet::planService, this);
    control_timer_ = nh.createTimer(ros::Duration(1.0 / cfg_.control_rate), [this](const ros::TimerEvent&) {
      if (const auto cmd = navigator_->control()) {
        geometry_msgs::Twist tw;
        tw.linear.x = cmd->v;
        tw.angular.z = cmd->omega;
        cmd_pub_.publish(tw);
      }
    });
    status_timer_ = nh.createTimer(ros::Duration(0.5), [this](const ros::TimerEvent&) { publishStatus(); });
    navigator_->startWorker();
    NODELET_INFO("robobim/Planner: footprint %zu vertices, turning radius %.3f m (chassis %.3f m), %s",
                 planner_->footprint().polygon().size(), planner_->turningRadius(),
                 planner_->minTurningRadius(), planner_->hasMap() ? "map loaded" : "waiting for /map");
  }

  // ~octomap_file (3D clearance: tables, overhangs, overlaid onto every 2D
  // map) and ~map_file (a map to plan on until /map arrives).
  void loadMapFiles(ros::NodeHandle& nh) {
    if (!cfg_.octomap_file.empty()) {
      try {
        octomap_obstacles_.reset(new OccupancyGrid2D(octomapToGrid(cfg_.octomap_file, cfg_.octomap)));
        NODELET_INFO("octomap %s: obstacles between z %.2f and %.2f m overlay the map", cfg_.octomap_file.c_str(),
                     cfg_.octomap.z_min, cfg_.octomap.z_max);
      } catch (const std::exception& e) {
        NODELET_ERROR("~octomap_file: %s (planning on the 2D map alone)", e.what());
      }
    }
    if (!cfg_.map_file.empty()) {
      try {
        OccupancyGrid2D g = loadMapServerMap(cfg_.map_file);
        if (octomap_obstacles_) addObstacles(g, *octomap_obstacles_);
        planner_->setMap(g);
        noteMap(g, "file " + cfg_.map_file);
        if (cfg_.publish_map) {
          map_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("map", 1, true);
          map_pub_.publish(ra::toMsg(g, cfg_.map_frame, ros::Time::now()));
        }
      } catch (const std::exception& e) {
        NODELET_ERROR("~map_file '%s': %s (waiting for /map)", cfg_.map_file.c_str(), e.what());
      }
    } else if (octomap_obstacles_) {
      planner_->setMap(*octomap_obstacles_);  // until /map arrives
      noteMap(*octomap_obstacles_, "octomap");
    }
  }

  void noteMap(const OccupancyGrid2D& g, const std::string& source) {
    {
      std::lock_guard<std::mutex> lock(map_mutex_);
      map_info_ = std::to_string(g.width) + " x " + std::to_string(g.height) + " cells at " +
                  std::to_string(g.resolution) + " m from " + source;
      NODELET_INFO_THROTTLE(10.0, "map: %s", map_info_.c_str());
      map_stamp_ = ros::Time::now();
    }
    navigator_->mapChanged();
  }

  void mapCallback(const nav_msgs::OccupancyGrid::ConstPtr& msg) {
    OccupancyGrid2D g;
    std::string error = ra::fromMsg(*msg, &g);
    if (error.empty()) {
      try {
        if (octomap_obstacles_) addObstacles(g, *octomap_obstacles_);
        planner_->setMap(g);
        noteMap(g, octomap_obstacles_ ? "/map + octomap" : "/map");
        return;
      } catch (const std::exception& e) {
        error = e.what();
      }
    }
    ++maps_rejected_;
    NODELET_ERROR_THROTTLE(5.0, "rejected /map (%u x %u, %zu values): %s; keeping the previous map", msg->info.width,
                           msg->info.height, msg->data.size(), error.c_str());
  }

  bool toMapFrame(const geometry_msgs::PoseStamped& in, Pose2* out, std::string* error) {
    const auto& q = in.pose.orientation;
    if (!std::isfinite(in.pose.position.x) || !std::isfinite(in.pose.position.y) ||
        !(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w > 0.25)) {
      *error = "pose is not finite or has no valid orientation";
      return false;
    }
    if (in.header.frame_id.empty() || in.header.frame_id == cfg_.map_frame) {
      *out = ra::toPose2(in.pose);
      return true;
    }
    try {
      geometry_msgs::PoseStamped t = in;
      t.header.stamp = ros::Time(0);
      *out = ra::toPose2(tf_buffer_->transform(t, cfg_.map_frame, ros::Duration(0.2)).pose);
      return true;
    } catch (const tf2::TransformException& e) {
      *error = "cannot transform from '" + in.header.frame_id + "': " + e.what();
      return false;
    }
  }

  bool lookupPose(Pose2* pose, double* stamp, std::string* error) {
    try {
      const auto t = tf_buffer_->lookupTransform(cfg_.map_frame, cfg_.base_frame, ros::Time(0));
      *pose = Pose2(t.transform.translation.x, t.transform.translation.y, ra::yawOf(t.transform.rotation));
      *stamp = t.header.stamp.toSec();
      return true;
    } catch (const tf2::TransformException& e) {
      *error = "no TF " + cfg_.map_frame + " -> " + cfg_.base_frame + ": " + e.what();
      return false;
    }
  }

  void goalCallback(const geometry_msgs::PoseStamped::ConstPtr& msg) {
    Pose2 goal;
    std::string error;
    if (!toMapFrame(*msg, &goal, &error)) {
      NODELET_ERROR_THROTTLE(2.0, "goal rejected: %s", error.c_str());
      return;
    }
    NODELET_INFO("new goal (%.2f, %.2f, %.2f) in %s", goal.x, goal.y, goal.yaw, cfg_.map_frame.c_str());
    navigator_->setGoal(goal);
  }

  bool planService(robobim::PlanPath::Request& req, robobim::PlanPath::Response& res) {
    Navigator::PlanCall call;
    call.use_current_pose = req.use_current_pose;
    std::string error;
    if (!req.use_current_pose && !toMapFrame(req.start, &call.start, &error)) call.invalid = "start: " + error;
    if (call.invalid.empty() && !toMapFrame(req.goal, &call.goal, &error)) call.invalid = "goal: " + error;
    call.budget = req.time_budget;
    call.forward_only = req.forward_only;
    call.execute = req.execute;
    ra::toResponse(navigator_->planNow(call), cfg_.map_frame, ros::Time::now(), &res);
    return true;
  }

  void publishPlan(const PlanResult& r) {
    const ros::Time now = ros::Time::now();
    path_pub_.publish(ra::toPathMsg(r.path, cfg_.map_frame, now));
    traj_pub_.publish(ra::toMsg(r.trajectory, cfg_.map_frame, now));
    if (cfg_.navigation.record_debug)
      markers_pub_.publish(ra::planMarkers(r, planner_->footprint().polygon(), cfg_.map_frame, now));
  }

  void publishStatus() { status_pub_.publish(ra::toMsg(navigator_->status(), cfg_.map_frame, ros::Time::now())); }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    {
      std::lock_guard<std::mutex> lock(map_mutex_);
      stat.add("map", map_info_);
      stat.add("map age [s]", map_stamp_.isZero() ? -1.0 : (ros::Time::now() - map_stamp_).toSec());
    }
    stat.add("maps rejected", maps_rejected_.load());
    ra::toDiagnostics(navigator_->status(), planner_->hasMap(), &stat);
  }

  PlannerNodeConfig cfg_;
  std::unique_ptr<OccupancyGrid2D> octomap_obstacles_;
  std::unique_ptr<PathPlanner> planner_;
  std::unique_ptr<Navigator> navigator_;
  ros::Publisher cmd_pub_, path_pub_, traj_pub_, markers_pub_, map_pub_, status_pub_;
  ros::Subscriber map_sub_, goal_sub_, cancel_sub_;
  ros::ServiceServer plan_srv_;
  ros::Timer control_timer_, status_timer_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ra::Diagnostics diag_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<PlannerConfig>> reconfigure_;
  std::mutex map_mutex_;
  std::string map_info_ = "none";
  ros::Time map_stamp_;
  std::atomic<int> maps_rejected_{0};
};

}  // namespace planning
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::planning::PlannerNodelet, nodelet::Nodelet)
