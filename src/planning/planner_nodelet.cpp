// robobim/Planner: plans on the occupancy grid with the RRT* + lattice core
// and drives the result with the trajectory tracker. Thin: converts
// messages, reads parameters, calls robobim::planning, publishes
// diagnostics. Planning runs in a worker thread (goals, replans) or in the
// service call (multi-threaded queue), never in the control loop.
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Path.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <tf2/utils.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <atomic>
#include <fstream>
#include <sstream>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

#include "robobim/PlanPath.h"
#include "robobim/PlannerConfig.h"
#include "robobim/PlannerStatus.h"
#include "robobim/Trajectory.h"
#include "robobim/common/robot_model.h"
#include "robobim/planning/octomap_grid.h"
#include "robobim/planning/planner.h"
#include "robobim/planning/tracker.h"

namespace robobim {

namespace pl = planning;

namespace {

Pose2 toPose2(const geometry_msgs::Pose& p) {
  return {p.position.x, p.position.y, tf2::getYaw(p.orientation)};
}

geometry_msgs::Pose toPoseMsg(const Pose2& p) {
  geometry_msgs::Pose m;
  m.position.x = p.x;
  m.position.y = p.y;
  tf2::Quaternion q;
  q.setRPY(0, 0, p.yaw);
  m.orientation = tf2::toMsg(q);
  return m;
}

// nav_msgs/OccupancyGrid -> core grid; throws std::invalid_argument.
OccupancyGrid2D fromMsg(const nav_msgs::OccupancyGrid& msg) {
  OccupancyGrid2D g;
  g.width = static_cast<int>(msg.info.width);
  g.height = static_cast<int>(msg.info.height);
  g.resolution = msg.info.resolution;
  const auto& q = msg.info.origin.orientation;
  const double qn = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (!(qn > 0.5 && qn < 1.5))
    throw std::invalid_argument("map origin orientation is not a unit quaternion");
  tf2::Quaternion tq(q.x, q.y, q.z, q.w);
  double roll, pitch, yaw;
  tf2::Matrix3x3(tq.normalized()).getRPY(roll, pitch, yaw);
  if (std::abs(roll) > 1e-3 || std::abs(pitch) > 1e-3)
    throw std::invalid_argument("map origin is tilted (roll/pitch): a 2D grid must lie in the ground plane");
  g.origin = Pose2(msg.info.origin.position.x, msg.info.origin.position.y, yaw);
  g.data = msg.data;
  g.validate();
  return g;
}

std_msgs::ColorRGBA rgba(float r, float g, float b, float a = 1.f) {
  std_msgs::ColorRGBA c;
  c.r = r;
  c.g = g;
  c.b = b;
  c.a = a;
  return c;
}

}  // namespace

class PlannerNodelet : public nodelet::Nodelet {
 public:
  ~PlannerNodelet() override {
    {
      std::lock_guard<std::mutex> lock(job_mutex_);
      shutdown_ = true;
    }
    job_cv_.notify_all();
    if (worker_.joinable()) worker_.join();
  }

 private:
  struct Job {
    Pose2 goal;
    bool forward_only = false;
    std::string reason;
  };

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("map_frame", map_frame_, "map");
    pnh.param<std::string>("base_frame", base_frame_, "base_link");
    pnh.param("control_rate", control_rate_, 20.0);
    pnh.param("pose_timeout", pose_timeout_, 0.5);
    pnh.param("blocked_check_period", blocked_check_period_, 0.5);
    pnh.param("publish_debug_markers", publish_debug_, true);
    if (control_rate_ <= 0) {
      NODELET_ERROR("~control_rate must be > 0 (got %f); using 20 Hz", control_rate_);
      control_rate_ = 20.0;
    }

    // Robot model: robot_description (+ the package's robot.yaml) or files.
    std::string urdf_file, robot_yaml;
    pnh.param<std::string>("urdf_file", urdf_file, "");
    pnh.param<std::string>("robot_config", robot_yaml, "");
    std::string urdf_xml;
    try {
      if (urdf_file.empty() && nh.getParam("robot_description", urdf_xml)) {
        if (robot_yaml.empty()) throw std::runtime_error("~robot_config (config/robot.yaml) is not set");
        std::ifstream in(robot_yaml);
        if (!in) throw std::runtime_error("cannot open ~robot_config '" + robot_yaml + "'");
        std::stringstream ss;
        ss << in.rdbuf();
        model_ = RobotModel::fromStrings(urdf_xml, ss.str(), "robot_description + " + robot_yaml);
      } else {
        if (urdf_file.empty() || robot_yaml.empty())
          throw std::runtime_error("set robot_description (or ~urdf_file) and ~robot_config");
        model_ = RobotModel::load(urdf_file, robot_yaml);
      }
    } catch (const std::exception& e) {
      NODELET_FATAL("robobim/Planner: robot model: %s", e.what());
      throw;
    }

    // Core options: ~options/<group>/<name> (names as in `robobim plan --set help`).
    pl::PlannerOptions opt;
    XmlRpc::XmlRpcValue options;
    if (pnh.getParam("options", options)) loadOptions(opt, options, "");
    planner_.reset(new pl::PathPlanner(model_, opt));
    tracker_.reset(new pl::TrajectoryTracker(model_.chassis(), pl::TrackerOptions()));

    cmd_pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 1);
    path_pub_ = nh.advertise<nav_msgs::Path>("planner/path", 1, true);
    traj_pub_ = nh.advertise<robobim::Trajectory>("planner/trajectory", 1, true);
    markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>("planner/markers", 1, true);
    status_pub_ = nh.advertise<robobim::PlannerStatus>("planner/status", 10, true);
    tf_buffer_.reset(new tf2_ros::Buffer(ros::Duration(10.0)));
    tf_listener_.reset(new tf2_ros::TransformListener(*tf_buffer_, nh));

    diag_.reset(new diagnostic_updater::Updater(nh, pnh, getName()));
    diag_->setHardwareID("planner");
    diag_->add("planner", this, &PlannerNodelet::diagnose);

    reconfigure_.reset(new dynamic_reconfigure::Server<PlannerConfig>(reconfigure_mutex_, pnh));
    reconfigure_->setCallback([this](PlannerConfig& c, uint32_t level) { reconfigure(c, level); });

    // Optional 3D clearance: the robot-height slab of an OctoMap (tables,
    // overhangs), overlaid onto every 2D map.
    std::string octomap_file;
    pnh.param<std::string>("octomap_file", octomap_file, "");
    if (!octomap_file.empty()) {
      pl::OctomapSlab slab;
      pnh.param("octomap_z_min", slab.z_min, slab.z_min);
      slab.z_max = pl::robotHeight(model_);
      pnh.param("octomap_z_max", slab.z_max, slab.z_max);
      try {
        octomap_obstacles_.reset(new OccupancyGrid2D(pl::octomapToGrid(octomap_file, slab)));
        NODELET_INFO("octomap %s: obstacles between z %.2f and %.2f m overlay the map",
                     octomap_file.c_str(), slab.z_min, slab.z_max);
      } catch (const std::exception& e) {
        NODELET_ERROR("~octomap_file: %s (planning on the 2D map alone)", e.what());
      }
    }
    std::string map_file;
    pnh.param<std::string>("map_file", map_file, "");
    if (!map_file.empty()) {
      try {
        OccupancyGrid2D g = loadMapServerMap(map_file);
        if (octomap_obstacles_) pl::addObstacles(g, *octomap_obstacles_);
        planner_->setMap(g);
        noteMap(g, "file " + map_file);
        bool publish_map = false;
        pnh.param("publish_map", publish_map, false);
        if (publish_map) publishMapFile(nh, g);
      } catch (const std::exception& e) {
        NODELET_ERROR("~map_file '%s': %s (waiting for /map)", map_file.c_str(), e.what());
      }
    } else if (octomap_obstacles_) {
      planner_->setMap(*octomap_obstacles_);  // until /map arrives
      noteMap(*octomap_obstacles_, "octomap");
    }
    map_sub_ = nh.subscribe("map", 1, &PlannerNodelet::mapCallback, this);
    goal_sub_ = nh.subscribe("move_base_simple/goal", 1, &PlannerNodelet::goalCallback, this);
    // Service calls plan for up to their budget: on the multi-threaded queue
    // so they do not hold up the control loop.
    plan_srv_ = getMTPrivateNodeHandle().advertiseService("plan_path", &PlannerNodelet::planService, this);
    control_timer_ = nh.createTimer(ros::Duration(1.0 / control_rate_), &PlannerNodelet::control, this);
    diag_timer_ = nh.createTimer(ros::Duration(1.0), [this](const ros::TimerEvent&) { diag_->update(); });
    status_timer_ = nh.createTimer(ros::Duration(0.5), [this](const ros::TimerEvent&) { publishStatus(); });
    worker_ = std::thread(&PlannerNodelet::workerLoop, this);
    NODELET_INFO("robobim/Planner: footprint %zu vertices, turning radius %.3f m (chassis %.3f m), %s",
                 planner_->footprint().polygon().size(), planner_->turningRadius(),
                 planner_->minTurningRadius(), planner_->hasMap() ? "map loaded" : "waiting for /map");
  }

  void loadOptions(pl::PlannerOptions& opt, XmlRpc::XmlRpcValue& v, const std::string& prefix) {
    if (v.getType() == XmlRpc::XmlRpcValue::TypeStruct) {
      for (auto it = v.begin(); it != v.end(); ++it)
        loadOptions(opt, it->second, prefix.empty() ? it->first : prefix + "." + it->first);
      return;
    }
    std::string text;
    switch (v.getType()) {
      case XmlRpc::XmlRpcValue::TypeBoolean: text = static_cast<bool>(v) ? "true" : "false"; break;
      case XmlRpc::XmlRpcValue::TypeInt: text = std::to_string(static_cast<int>(v)); break;
      case XmlRpc::XmlRpcValue::TypeDouble: text = std::to_string(static_cast<double>(v)); break;
      case XmlRpc::XmlRpcValue::TypeString: text = static_cast<std::string>(v); break;
      default:
        NODELET_ERROR("~options/%s: unsupported value type, ignored", prefix.c_str());
        return;
    }
    try {
      pl::setPlannerOption(opt, prefix, text);
    } catch (const std::invalid_argument& e) {
      NODELET_ERROR("~options: %s; ignored", e.what());
    }
  }

  void publishMapFile(ros::NodeHandle& nh, const OccupancyGrid2D& g) {
    map_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("map", 1, true);
    nav_msgs::OccupancyGrid m;
    m.header.frame_id = map_frame_;
    m.header.stamp = ros::Time::now();
    m.info.map_load_time = m.header.stamp;
    m.info.resolution = static_cast<float>(g.resolution);
    m.info.width = g.width;
    m.info.height = g.height;
    m.info.origin = toPoseMsg(g.origin);
    m.data = g.data;
    map_pub_.publish(m);
  }

  void noteMap(const OccupancyGrid2D& g, const std::string& source) {
    std::lock_guard<std::mutex> lock(state_mutex_);
    map_info_ = std::to_string(g.width) + " x " + std::to_string(g.height) + " cells at " +
                std::to_string(g.resolution) + " m from " + source;
    NODELET_INFO_THROTTLE(10.0, "map: %s", map_info_.c_str());
    map_stamp_ = ros::Time::now();
    map_changed_ = true;
  }

  void mapCallback(const nav_msgs::OccupancyGrid::ConstPtr& msg) {
    try {
      OccupancyGrid2D g = fromMsg(*msg);
      if (octomap_obstacles_) pl::addObstacles(g, *octomap_obstacles_);
      planner_->setMap(g);
      noteMap(g, octomap_obstacles_ ? "/map + octomap" : "/map");
    } catch (const std::exception& e) {
      ++maps_rejected_;
      NODELET_ERROR_THROTTLE(5.0, "rejected /map (%u x %u, %zu values): %s; keeping the previous map",
                             msg->info.width, msg->info.height, msg->data.size(), e.what());
    }
  }

  bool toMapFrame(const geometry_msgs::PoseStamped& in, Pose2& out, std::string& error) {
    const auto& q = in.pose.orientation;
    if (!std::isfinite(in.pose.position.x) || !std::isfinite(in.pose.position.y) ||
        !(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w > 0.25)) {
      error = "pose is not finite or has no valid orientation";
      return false;
    }
    if (in.header.frame_id.empty() || in.header.frame_id == map_frame_) {
      out = toPose2(in.pose);
      return true;
    }
    try {
      geometry_msgs::PoseStamped t = in;
      t.header.stamp = ros::Time(0);
      t = tf_buffer_->transform(t, map_frame_, ros::Duration(0.2));
      out = toPose2(t.pose);
      return true;
    } catch (const tf2::TransformException& e) {
      error = std::string("cannot transform from '") + in.header.frame_id + "': " + e.what();
      return false;
    }
  }

  bool currentPose(Pose2& pose, std::string& error) {
    try {
      const auto t = tf_buffer_->lookupTransform(map_frame_, base_frame_, ros::Time(0));
      if (pose_timeout_ > 0 && !t.header.stamp.isZero() &&
          (ros::Time::now() - t.header.stamp).toSec() > pose_timeout_) {
        error = "TF " + map_frame_ + " -> " + base_frame_ + " is " +
                std::to_string((ros::Time::now() - t.header.stamp).toSec()) + " s old";
        return false;
      }
      pose = {t.transform.translation.x, t.transform.translation.y, tf2::getYaw(t.transform.rotation)};
      return true;
    } catch (const tf2::TransformException& e) {
      error = std::string("no TF ") + map_frame_ + " -> " + base_frame_ + ": " + e.what();
      return false;
    }
  }

  void goalCallback(const geometry_msgs::PoseStamped::ConstPtr& msg) {
    Pose2 goal;
    std::string error;
    if (!toMapFrame(*msg, goal, error)) {
      NODELET_ERROR_THROTTLE(2.0, "goal rejected: %s", error.c_str());
      return;
    }
    NODELET_INFO("new goal (%.2f, %.2f, %.2f) in %s", goal.x, goal.y, goal.yaw, map_frame_.c_str());
    bool forward_only;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      goal_ = goal;
      have_goal_ = true;
      replans_ = 0;
      forward_only = forward_only_ = !config_.allow_reverse;
      stop_requested_ = true;  // drop the old trajectory at once
    }
    queueJob({goal, forward_only, "new goal"});
  }

  void queueJob(const Job& job) {
    {
      std::lock_guard<std::mutex> lock(job_mutex_);
      job_ = job;
      has_job_ = true;
    }
    job_cv_.notify_one();
  }

  void workerLoop() {
    while (true) {
      Job job;
      {
        std::unique_lock<std::mutex> lock(job_mutex_);
        job_cv_.wait(lock, [this] { return has_job_ || shutdown_; });
        if (shutdown_) return;
        job = job_;
        has_job_ = false;
      }
      Pose2 start;
      std::string error;
      setState("planning", job.reason);
      if (!currentPose(start, error)) {
        NODELET_ERROR("cannot plan (%s): %s", job.reason.c_str(), error.c_str());
        recordPlan(nullptr, "no pose: " + error);
        setState("failed", "no pose: " + error);
        continue;
      }
      pl::PlanRequest req;
      req.start = start;
      req.goal = job.goal;
      req.budget = config().time_budget;
      req.allow_reverse = !job.forward_only;
      req.record_debug = publish_debug_;
      const pl::PlanResult r = planner_->plan(req);
      recordPlan(&r, r.message);
      if (r.status != pl::PlanStatus::Success) {
        NODELET_WARN("planning (%s) failed: %s: %s", job.reason.c_str(), pl::toString(r.status),
                     r.message.c_str());
        {
          std::lock_guard<std::mutex> lock(state_mutex_);
          have_goal_ = false;
        }
        setState("failed", std::string(pl::toString(r.status)) + ": " + r.message);
        continue;
      }
      NODELET_INFO("planned (%s) in %.0f ms: %.2f m, %d cusps, %.1f s (%s)", job.reason.c_str(),
                   1000 * r.planning_seconds, r.length, r.cusps, r.trajectory.duration(),
                   r.details.source.c_str());
      {
        std::lock_guard<std::mutex> lock(job_mutex_);
        if (has_job_) continue;  // a newer goal is waiting: this plan is stale
      }
      handOver(r);
    }
  }

  // Publishes a successful plan and gives its trajectory to the tracker.
  void handOver(const pl::PlanResult& r) {
    publishPlan(r);
    std::lock_guard<std::mutex> lock(state_mutex_);
    pending_trajectory_.reset(new pl::Trajectory(r.trajectory));
    pending_path_.reset(new pl::Path(r.path));
  }

  void recordPlan(const pl::PlanResult* r, const std::string& message) {
    std::lock_guard<std::mutex> lock(state_mutex_);
    ++plans_;
    last_plan_status_ = r ? pl::toString(r->status) : "no_pose";
    last_plan_message_ = message;
    last_plan_ms_ = r ? 1000 * r->planning_seconds : 0;
    if (r && r->status != pl::PlanStatus::Success) ++plan_failures_;
  }

  void publishPlan(const pl::PlanResult& r) {
    const ros::Time now = ros::Time::now();
    nav_msgs::Path path;
    path.header.frame_id = map_frame_;
    path.header.stamp = now;
    for (const auto& p : r.path) {
      geometry_msgs::PoseStamped ps;
      ps.header = path.header;
      ps.pose = toPoseMsg(p.pose);
      path.poses.push_back(ps);
    }
    path_pub_.publish(path);
    traj_pub_.publish(toMsg(r.trajectory, now));
    if (publish_debug_) markers_pub_.publish(markers(r, now));
  }

  robobim::Trajectory toMsg(const pl::Trajectory& t, const ros::Time& stamp) const {
    robobim::Trajectory m;
    m.header.frame_id = map_frame_;
    m.header.stamp = stamp;
    for (const auto& p : t.points) {
      robobim::TrajectoryPoint q;
      q.time_from_start = p.t;
      q.s = p.s;
      q.x = p.pose.x;
      q.y = p.pose.y;
      q.yaw = p.pose.yaw;
      q.velocity = p.v;
      q.acceleration = p.a;
      q.curvature = p.curvature;
      m.points.push_back(q);
    }
    return m;
  }

  visualization_msgs::MarkerArray markers(const pl::PlanResult& r, const ros::Time& stamp) const {
    visualization_msgs::MarkerArray out;
    auto base = [&](const std::string& ns, int type, double scale) {
      visualization_msgs::Marker m;
      m.header.frame_id = map_frame_;
      m.header.stamp = stamp;
      m.ns = ns;
      m.id = 0;
      m.type = type;
      m.action = visualization_msgs::Marker::ADD;
      m.pose.orientation.w = 1;
      m.scale.x = m.scale.y = m.scale.z = scale;
      m.color = rgba(1, 1, 1);
      return m;
    };
    auto point = [](double x, double y, double z = 0.02) {
      geometry_msgs::Point p;
      p.x = x;
      p.y = y;
      p.z = z;
      return p;
    };
    // RRT* tree (grey), its path (blue), lattice expansions (orange), final
    // path (green forward, red reverse), footprint at the goal (magenta).
    auto tree = base("rrt_tree", visualization_msgs::Marker::LINE_LIST, 0.01);
    tree.color = rgba(0.6f, 0.6f, 0.6f, 0.7f);
    for (const auto& edge : r.details.tree_edges)
      for (size_t k = 1; k < edge.size() && tree.points.size() < 200000; ++k) {
        tree.points.push_back(point(edge[k - 1].x, edge[k - 1].y, 0.01));
        tree.points.push_back(point(edge[k].x, edge[k].y, 0.01));
      }
    auto rrt = base("rrt_path", visualization_msgs::Marker::LINE_STRIP, 0.03);
    rrt.color = rgba(0.1f, 0.4f, 1.0f, 0.8f);
    for (const auto& p : r.details.rrt_path) rrt.points.push_back(point(p.x, p.y, 0.03));
    auto lattice = base("lattice_search", visualization_msgs::Marker::POINTS, 0.03);
    lattice.color = rgba(1.0f, 0.6f, 0.0f, 0.6f);
    for (size_t k = 0; k < r.details.lattice_expanded.size() && k < 50000; ++k)
      lattice.points.push_back(point(r.details.lattice_expanded[k].x, r.details.lattice_expanded[k].y, 0.015));
    auto path = base("path", visualization_msgs::Marker::LINE_STRIP, 0.05);
    for (const auto& p : r.path) {
      path.points.push_back(point(p.pose.x, p.pose.y, 0.05));
      path.colors.push_back(p.direction > 0 ? rgba(0.1f, 0.8f, 0.1f) : rgba(0.9f, 0.1f, 0.1f));
    }
    auto fp = base("goal_footprint", visualization_msgs::Marker::LINE_STRIP, 0.02);
    fp.color = rgba(0.9f, 0.1f, 0.9f);
    if (!r.path.empty()) {
      const Pose2 g = r.path.back().pose;
      const double c = std::cos(g.yaw), s = std::sin(g.yaw);
      const auto& poly = planner_->footprint().polygon();
      for (size_t k = 0; k <= poly.size(); ++k) {
        const auto& v = poly[k % poly.size()];
        fp.points.push_back(point(g.x + c * v.x() - s * v.y(), g.y + s * v.x() + c * v.y(), 0.05));
      }
    }
    for (auto* m : {&tree, &rrt, &lattice, &path, &fp}) {
      if (m->points.size() < 2 && m->type != visualization_msgs::Marker::POINTS)
        m->action = visualization_msgs::Marker::DELETE;
      out.markers.push_back(*m);
    }
    return out;
  }

  bool planService(robobim::PlanPath::Request& req, robobim::PlanPath::Response& res) {
    pl::PlanRequest pr;
    std::string error;
    pl::PlanResult r;
    bool ok = true;
    if (req.use_current_pose) {
      ok = currentPose(pr.start, error);
    } else {
      ok = toMapFrame(req.start, pr.start, error);
      if (!ok) error = "start: " + error;
    }
    if (ok) {
      ok = toMapFrame(req.goal, pr.goal, error);
      if (!ok) error = "goal: " + error;
    }
    if (!ok) {
      r.status = pl::PlanStatus::InvalidRequest;
      r.message = error;
    } else {
      const PlannerConfig cfg = config();
      pr.budget = req.time_budget > 0 ? req.time_budget : cfg.time_budget;
      pr.allow_reverse = !req.forward_only && cfg.allow_reverse;
      pr.record_debug = publish_debug_;
      r = planner_->plan(pr);
    }
    recordPlan(&r, r.message);
    res.status = static_cast<uint8_t>(r.status);
    res.status_name = pl::toString(r.status);
    res.message = r.message;
    res.planning_time = r.planning_seconds;
    res.length = r.length;
    res.cusps = r.cusps;
    res.min_turning_radius = std::isfinite(r.min_turning_radius) ? r.min_turning_radius : 0.0;
    res.source = r.details.source;
    const ros::Time now = ros::Time::now();
    res.path.header.frame_id = map_frame_;
    res.path.header.stamp = now;
    for (const auto& p : r.path) {
      geometry_msgs::PoseStamped ps;
      ps.header = res.path.header;
      ps.pose = toPoseMsg(p.pose);
      res.path.poses.push_back(ps);
    }
    res.trajectory = toMsg(r.trajectory, now);
    if (r.status == pl::PlanStatus::Success) {
      publishPlan(r);
      if (req.execute) {
        {
          std::lock_guard<std::mutex> lock(state_mutex_);
          goal_ = pr.goal;
          have_goal_ = true;
          replans_ = 0;
          forward_only_ = !pr.allow_reverse;
        }
        handOver(r);
      }
    } else {
      NODELET_WARN("plan_path: %s: %s", res.status_name.c_str(), res.message.c_str());
    }
    return true;
  }

  void stopRobot() {
    if (!stopped_) {
      cmd_pub_.publish(geometry_msgs::Twist());
      stopped_ = true;
    }
  }

  // Control loop (ROS time: sim time in the simulator).
  void control(const ros::TimerEvent&) {
    std::unique_ptr<pl::Trajectory> fresh;
    std::unique_ptr<pl::Path> fresh_path;
    bool map_changed = false, stop_requested = false;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      fresh.swap(pending_trajectory_);
      fresh_path.swap(pending_path_);
      map_changed = map_changed_;
      map_changed_ = false;
      stop_requested = stop_requested_;
      stop_requested_ = false;
    }
    if (stop_requested && !fresh) {
      tracker_->clear();
      stopRobot();
    }
    if (fresh) {
      tracker_->setTrajectory(*fresh);
      path_ = *fresh_path;
      stopped_ = false;
      last_blocked_check_ = ros::Time::now();
      setState("tracking", "");
    }
    if (tracker_->state() != pl::TrackerState::Tracking) return;

    Pose2 pose;
    std::string error;
    if (!currentPose(pose, error)) {
      NODELET_WARN_THROTTLE(2.0, "stopping: %s", error.c_str());
      cmd_pub_.publish(geometry_msgs::Twist());
      return;
    }
    const ros::Time now = ros::Time::now();
    // Blocked path: check what is left of it against the current map.
    if (map_changed || (now - last_blocked_check_).toSec() >= blocked_check_period_) {
      last_blocked_check_ = now;
      const long blocked = planner_->firstBlocked(path_, tracker_->progressIndex());
      if (blocked >= 0) {
        const auto& p = path_[blocked].pose;
        NODELET_WARN("path blocked at (%.2f, %.2f): stopping and replanning", p.x, p.y);
        tracker_->clear();
        stopped_ = false;
        stopRobot();
        requestReplan("path blocked");
        return;
      }
    }
    const pl::TrackerCommand cmd = tracker_->update(pose, now.toSec());
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      last_cmd_ = cmd;
    }
    geometry_msgs::Twist tw;
    tw.linear.x = cmd.v;
    tw.angular.z = cmd.omega;
    cmd_pub_.publish(tw);
    stopped_ = cmd.v == 0 && cmd.omega == 0;
    if (cmd.state == pl::TrackerState::GoalReached) {
      NODELET_INFO("goal reached (%.2f, %.2f, %.2f)", pose.x, pose.y, pose.yaw);
      {
        std::lock_guard<std::mutex> lock(state_mutex_);
        have_goal_ = false;
        ++goals_reached_;
      }
      setState("goal_reached", cmd.message);
    } else if (cmd.state == pl::TrackerState::Failed) {
      NODELET_WARN("tracking stopped: %s", cmd.message.c_str());
      {
        std::lock_guard<std::mutex> lock(state_mutex_);
        ++tracking_failures_;
      }
      setState("failed", cmd.message);
      if (config().replan_on_failure) requestReplan("tracking failure");
    }
  }

  void requestReplan(const std::string& reason) {
    Job job;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      if (!have_goal_) return;
      if (replans_ >= config_.max_replans) {
        NODELET_ERROR("giving up on goal (%.2f, %.2f): %d replans used", goal_.x, goal_.y, replans_);
        have_goal_ = false;
        state_ = "failed";
        state_message_ = "gave up after " + std::to_string(replans_) + " replans (" + reason + ")";
        return;
      }
      ++replans_;
      job = {goal_, forward_only_, reason};
    }
    queueJob(job);
  }

  PlannerConfig config() {
    std::lock_guard<std::mutex> lock(state_mutex_);
    return config_;
  }

  void reconfigure(PlannerConfig& c, uint32_t) {
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      config_ = c;
    }
    pl::TrackerOptions t = tracker_->options();
    t.goal_position_tolerance = c.goal_position_tolerance;
    t.goal_yaw_tolerance = c.goal_yaw_tolerance;
    t.max_cross_track_error = c.max_cross_track_error;
    t.max_heading_error = c.max_heading_error;
    t.k_lateral = c.k_lateral;
    t.k_heading = c.k_heading;
    t.min_speed = c.min_speed;
    tracker_->setOptions(t);
    pl::TrajectoryLimits l = planner_->trajectoryLimits();
    l.speed_scale = c.speed_scale;
    planner_->setTrajectoryLimits(l);
  }

  void setState(const std::string& state, const std::string& message) {
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      if (state == state_ && message == state_message_) return;
      state_ = state;
      state_message_ = message;
    }
    publishStatus();
  }

  void publishStatus() {
    robobim::PlannerStatus m;
    m.header.stamp = ros::Time::now();
    m.header.frame_id = map_frame_;
    std::lock_guard<std::mutex> lock(state_mutex_);
    m.state = state_;
    m.message = state_message_;
    m.have_goal = have_goal_;
    m.goal_x = goal_.x;
    m.goal_y = goal_.y;
    m.goal_yaw = goal_.yaw;
    m.cross_track_error = last_cmd_.cross_track_error;
    m.heading_error = last_cmd_.heading_error;
    m.remaining = last_cmd_.remaining;
    m.goals_reached = goals_reached_;
    m.plans = plans_;
    m.plan_failures = plan_failures_;
    m.tracking_failures = tracking_failures_;
    m.replans = replans_;
    status_pub_.publish(m);
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    std::lock_guard<std::mutex> lock(state_mutex_);
    if (!planner_->hasMap())
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "waiting for a map");
    else if (last_cmd_.state == pl::TrackerState::Failed)
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "tracking failed: " + last_cmd_.message);
    else if (last_plan_status_ != "ok" && last_plan_status_ != "none")
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "last plan: " + last_plan_status_);
    else
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, pl::toString(tracker_->state()));
    stat.add("map", map_info_);
    stat.add("map age [s]", map_stamp_.isZero() ? -1.0 : (ros::Time::now() - map_stamp_).toSec());
    stat.add("maps rejected", maps_rejected_.load());
    stat.add("plans", plans_);
    stat.add("plan failures", plan_failures_);
    stat.add("last plan", last_plan_status_ + ": " + last_plan_message_);
    stat.add("last plan [ms]", last_plan_ms_);
    stat.add("tracker", pl::toString(tracker_->state()));
    stat.add("cross-track error [m]", last_cmd_.cross_track_error);
    stat.add("heading error [rad]", last_cmd_.heading_error);
    stat.add("remaining [m]", last_cmd_.remaining);
    stat.add("replans for this goal", replans_);
    stat.add("goals reached", goals_reached_);
    stat.add("tracking failures", tracking_failures_);
  }

  // Parameters and model.
  std::string map_frame_, base_frame_;
  double control_rate_ = 20, pose_timeout_ = 0.5, blocked_check_period_ = 0.5;
  bool publish_debug_ = true;
  RobotModel model_;
  std::unique_ptr<OccupancyGrid2D> octomap_obstacles_;
  std::unique_ptr<pl::PathPlanner> planner_;
  std::unique_ptr<pl::TrajectoryTracker> tracker_;  // control loop only
  PlannerConfig config_;

  // ROS.
  ros::Publisher cmd_pub_, path_pub_, traj_pub_, markers_pub_, map_pub_, status_pub_;
  ros::Subscriber map_sub_, goal_sub_;
  ros::ServiceServer plan_srv_;
  ros::Timer control_timer_, diag_timer_, status_timer_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::unique_ptr<diagnostic_updater::Updater> diag_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<PlannerConfig>> reconfigure_;

  // Worker.
  std::thread worker_;
  std::mutex job_mutex_;
  std::condition_variable job_cv_;
  Job job_;
  bool has_job_ = false, shutdown_ = false;

  // Shared state (state_mutex_).
  std::mutex state_mutex_;
  std::unique_ptr<pl::Trajectory> pending_trajectory_;
  std::unique_ptr<pl::Path> pending_path_;
  Pose2 goal_;
  bool have_goal_ = false, forward_only_ = false, map_changed_ = false, stop_requested_ = false;
  int replans_ = 0, plans_ = 0, plan_failures_ = 0, goals_reached_ = 0, tracking_failures_ = 0;
  std::string map_info_ = "none", last_plan_status_ = "none", last_plan_message_;
  std::string state_ = "idle", state_message_;
  double last_plan_ms_ = 0;
  ros::Time map_stamp_;
  pl::TrackerCommand last_cmd_;
  std::atomic<int> maps_rejected_{0};

  // Control loop only.
  pl::Path path_;
  bool stopped_ = true;
  ros::Time last_blocked_check_;
};

}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::PlannerNodelet, nodelet::Nodelet)
