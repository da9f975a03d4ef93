// robobim/Slam: 2D pose-graph SLAM on /nav_scan with /wheel_odom (and
// /imu/data when present). Thin: the algorithm is robobim_slam's Slam
// (ROS-free, docs/slam.md); this converts messages (src/ros), publishes
// TF map -> odom, /map (whole floor), /map_local (window), /slam/loop_closure,
// /slam/graph markers and diagnostics, and serves ~save_map, ~save_state,
// ~load_state. A refused input (NaN ranges, another beam count, time going
// backwards, no odometry for a scan) is logged, throttled, and changes nothing.
#include "robobim/LoopClosure.h"
#include "robobim/SlamLoadState.h"
#include "robobim/SlamSaveMap.h"
#include "robobim/SlamSaveState.h"
#include "robobim/ros/conversions.h"
#include "robobim/ros/parameters.h"
#include "robobim/ros/robot.h"
#include "robobim/slam/slam.h"
#include "robobim/slam/slam_node.h"

#include <nav_msgs/OccupancyGrid.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>

#include <atomic>
#include <memory>
#include <mutex>

namespace robobim {
namespace slam {

class SlamNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    try {
      init();
    } catch (const std::exception& e) {  // the manager would only say "failed to load"
      NODELET_FATAL("Slam: %s; not running", e.what());
      throw;
    }
  }

  void init() {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    SlamConfig cfg;
    ros_adapter::loadConfig(pnh, &cfg);
    ros_adapter::loadConfig(pnh, &node_);
    const std::string bad = node_.check();
    if (!bad.empty()) throw std::invalid_argument("Slam: parameter " + bad);
    const ros_adapter::LoadedRobot robot = ros_adapter::loadRobot(nh, pnh);
    if (!pnh.hasParam("scan_time_offset"))  // the calibration's, unless set explicitly
      cfg.scan_time_offset = robot.calibration.timeOffset("nav_scan") - robot.calibration.timeOffset("wheel_odom");
    const Eigen::Isometry3d laser = robot.model.linkPose(node_.laser_link);
    const Eigen::Isometry3d imu = robot.model.hasLink(node_.imu_link) ? robot.model.linkPose(node_.imu_link)
                                                                      : Eigen::Isometry3d::Identity();
    slam_ = std::make_unique<Slam>(cfg, laser, imu);
    NODELET_INFO("Slam: %s; %s in base_link at (%.3f, %.3f, %.3f), scan time offset %.4f s", robot.describe().c_str(),
                 node_.laser_link.c_str(), laser.translation().x(), laser.translation().y(), laser.translation().z(),
                 cfg.scan_time_offset);
    if (!node_.state_file.empty()) {
      slam_->load(node_.state_file);  // throws with the file and the problem: no half-configured start
      slam_->setLocalizationOnly(cfg.localization_only, Pose2(node_.initial_x, node_.initial_y, node_.initial_yaw));
      NODELET_INFO("Slam: loaded %s (%d nodes)%s", node_.state_file.c_str(), slam_->nodeCount(),
                   cfg.localization_only ? ", localisation only" : "");
    }
    slam_->setLoopClosureCallback([this](const LoopClosureEvent& e) { publishLoop(e); });
    map_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("map", 1, true);
    local_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("map_local", 1);
    loop_pub_ = nh.advertise<robobim::LoopClosure>("slam/loop_closure", 20, true);
    marker_pub_ = nh.advertise<visualization_msgs::MarkerArray>("slam/graph", 1);
    // Callbacks are serialised in arrival order; a loop search inside a scan's
    // callback can take a second or two, so the queues hold ~20 s of input
    // (a dropped odometry message would refuse the scans it covers).
    scan_sub_ = nh.subscribe("nav_scan", 200, &SlamNodelet::onScan, this);
    odom_sub_ = nh.subscribe("wheel_odom", 1000, &SlamNodelet::onOdom, this);
    imu_sub_ = nh.subscribe("imu/data", 8000, &SlamNodelet::onImu, this);
    save_map_srv_ = pnh.advertiseService("save_map", &SlamNodelet::onSaveMap, this);
    save_state_srv_ = pnh.advertiseService("save_state", &SlamNodelet::onSaveState, this);
    load_state_srv_ = pnh.advertiseService("load_state", &SlamNodelet::onLoadState, this);
    tf_ = std::make_unique<tf2_ros::TransformBroadcaster>();
    tf_timer_ = nh.createTimer(ros::Duration(1.0 / node_.tf_rate), [this](const ros::TimerEvent&) { publishTf(); });
    map_timer_ = nh.createTimer(ros::Duration(1.0 / node_.map_rate), [this](const ros::TimerEvent&) { publishMap(false); });
    local_timer_ = nh.createTimer(ros::Duration(1.0 / node_.local_map_rate), [this](const ros::TimerEvent&) { publishMap(true); });
    marker_timer_ = nh.createTimer(ros::Duration(1.0 / node_.marker_rate), [this](const ros::TimerEvent&) { publishMarkers(); });
    diag_ = ros_adapter::makeDiagnostics(nh, pnh, getName(), "nav_laser");
    diag_.updater->add("slam", this, &SlamNodelet::diagnose);
  }

  void onScan(const sensor_msgs::LaserScan::ConstPtr& msg) {
    LaserScan2D s;
    const std::string bad = ros_adapter::fromMsg(*msg, &s);
    if (!bad.empty()) {
      NODELET_ERROR_THROTTLE(2.0, "Slam: /nav_scan refused: %s", bad.c_str());
      return;
    }
    const double since_odom = s.stamp - last_odom_stamp_.load();
    if (last_odom_stamp_.load() > 0 && since_odom > node_.odometry_timeout)
      NODELET_ERROR_THROTTLE(2.0, "Slam: no /wheel_odom for %.2f s (the map is kept; scans wait for odometry)",
                             since_odom);
    const ScanResult r = slam_->addScan(s);
    if (!r.ok)
      NODELET_ERROR_THROTTLE(2.0, "Slam: scan at %.3f refused: %s (the map is kept)", s.stamp, r.message.c_str());
    else if (!r.message.empty())
      NODELET_WARN_THROTTLE(5.0, "Slam: scan at %.3f: %s", s.stamp, r.message.c_str());
    if (r.ok) last_scan_stamp_ = s.stamp;
  }

  void onOdom(const nav_msgs::Odometry::ConstPtr& msg) {
    const double t = msg->header.stamp.toSec();
    const double last = last_odom_stamp_.load();
    if (last > 0 && t - last > node_.odometry_gap && t > last)
      NODELET_WARN_THROTTLE(2.0, "Slam: gap of %.3f s in /wheel_odom (odom -> base_link)", t - last);
    const std::string err = slam_->addOdometry(t, ros_adapter::toPose2(msg->pose.pose));
    if (!err.empty()) {
      NODELET_ERROR_THROTTLE(2.0, "Slam: /wheel_odom refused: %s", err.c_str());
      return;
    }
    last_odom_stamp_ = t;
  }

  void onImu(const sensor_msgs::Imu::ConstPtr& msg) {
    const std::string err = slam_->addImu(msg->header.stamp.toSec(), ros_adapter::toEigen(msg->angular_velocity));
    if (!err.empty()) NODELET_WARN_THROTTLE(5.0, "Slam: /imu/data refused: %s", err.c_str());
  }

  void publishTf() {
    if (!slam_->hasPose()) return;
    const Pose2 m2o = slam_->mapToOdom();
    tf_->sendTransform(ros_adapter::toTransformStamped(poseFromPlanar(Eigen::Vector3d(m2o.x, m2o.y, m2o.yaw)),
                                                      ros::Time::now(), node_.map_frame, node_.odom_frame));
  }

  void publishMap(bool local) {
    if (slam_->nodeCount() == 0) return;
    ros::Publisher& pub = local ? local_pub_ : map_pub_;
    if (local && pub.getNumSubscribers() == 0) return;
    const OccupancyGrid2D g = local ? slam_->exportLocalMap(slam_->currentPose(), node_.local_map_half_size) : slam_->exportMap();
    pub.publish(ros_adapter::toMsg(g, node_.map_frame, ros::Time::now()));
  }

  void publishLoop(const LoopClosureEvent& e) {
    robobim::LoopClosure m;
    m.header.stamp = ros_adapter::fromSec(e.stamp);
    m.header.frame_id = node_.map_frame;
    m.node_id = e.node_id;
    m.submap_id = e.submap_id;
    m.submap_node_id = e.submap_node_id;
    m.relative = ros_adapter::toPose2DMsg(e.relative);
    m.score = e.score;
    m.second_score = e.second_score;
    m.correction = ros_adapter::toPose2DMsg(e.correction);
    m.travelled = e.travelled;
    m.near_earlier_pose = e.near_earlier_pose;
    m.distance_to_earlier = e.distance_to_earlier;
    loop_pub_.publish(m);
    NODELET_INFO("Slam: loop closure node %d -> submap %d (score %.2f, correction %.3f m, %.2f deg)", e.node_id,
                 e.submap_id, e.score, std::hypot(e.correction.x, e.correction.y), e.correction.yaw * 180 / M_PI);
  }

  void publishMarkers() {
    if (marker_pub_.getNumSubscribers() == 0) return;
    visualization_msgs::MarkerArray a;
    const char* ns[3] = {"intra_submap", "loop_closure", "odometry"};
    const float rgb[3][3] = {{0.6f, 0.6f, 0.6f}, {1.f, 0.1f, 0.1f}, {0.2f, 0.4f, 1.f}};
    auto marker = [&](const std::string& name, int type, int id, const float* c, double scale) {
      visualization_msgs::Marker m;
      m.header.frame_id = node_.map_frame;
      m.header.stamp = ros::Time::now();
      m.ns = name;
      m.id = id;
      m.type = type;
      m.pose = ros_adapter::toPoseMsg(Pose2());
      m.scale.x = m.scale.y = m.scale.z = scale;
      m.color.r = c[0], m.color.g = c[1], m.color.b = c[2], m.color.a = 0.8f;
      return m;
    };
    const float node_rgb[3] = {0.1f, 0.8f, 0.2f};
    visualization_msgs::Marker nodes = marker("nodes", visualization_msgs::Marker::POINTS, 0, node_rgb, 0.05);
    for (const NodeInfo& n : slam_->nodes()) nodes.points.push_back(ros_adapter::toPoseMsg(n.pose).position);
    a.markers.push_back(nodes);
    for (int type = 0; type < 3; ++type) {
      visualization_msgs::Marker l = marker(ns[type], visualization_msgs::Marker::LINE_LIST, 1 + type, rgb[type],
                                            type == 1 ? 0.03 : 0.01);
      for (const ConstraintInfo& c : slam_->constraints()) {
        if (c.type != type) continue;
        l.points.push_back(ros_adapter::toPoseMsg(c.from).position);
        l.points.push_back(ros_adapter::toPoseMsg(c.to).position);
      }
      a.markers.push_back(l);
    }
    marker_pub_.publish(a);
  }

  bool onSaveMap(robobim::SlamSaveMap::Request& req, robobim::SlamSaveMap::Response& res) {
    return serve(res, [&] {
      writeMapServer(slam_->exportMap(), req.prefix, "robobim/Slam map");
      return "wrote " + req.prefix + ".pgm and .yaml";
    });
  }

  bool onSaveState(robobim::SlamSaveState::Request& req, robobim::SlamSaveState::Response& res) {
    return serve(res, [&] {
      slam_->save(req.path);
      return "saved " + std::to_string(slam_->nodeCount()) + " nodes to " + req.path;
    });
  }

  bool onLoadState(robobim::SlamLoadState::Request& req, robobim::SlamLoadState::Response& res) {
    return serve(res, [&] {
      slam_->load(req.path);
      slam_->setLocalizationOnly(req.localization_only, ros_adapter::toPose2(req.initial_pose));
      return "loaded " + std::to_string(slam_->nodeCount()) + " nodes from " + req.path +
             (req.localization_only ? " (localisation only)" : "");
    });
  }

  template <class Res, class F>
  bool serve(Res& res, F&& f) {
    try {
      res.message = f();
      res.ok = true;
    } catch (const std::exception& e) {
      res.ok = false;
      res.message = e.what();
      NODELET_ERROR("Slam: %s", e.what());
    }
    return true;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& s) {
    const SlamStats st = slam_->stats();
    if (st.refused > refused_seen_) {
      s.summaryf(diagnostic_msgs::DiagnosticStatus::WARN, "%llu input(s) refused, last: %s",
                 static_cast<unsigned long long>(st.refused - refused_seen_), st.last_refusal.c_str());
      refused_seen_ = st.refused;
    } else if (st.scans == 0) {
      s.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no scans yet");
    } else {
      s.summary(diagnostic_msgs::DiagnosticStatus::OK, slam_->localizationOnly() ? "localising" : "mapping");
    }
    s.add("scan rate [Hz]", st.scan_rate);
    s.add("match score", st.last_match_score);
    s.add("nodes", st.nodes);
    s.add("submaps", st.submaps);
    s.add("loop closures accepted", st.loops_accepted);
    s.add("loop candidates rejected", st.loops_rejected);
    s.add("last closure [s]", st.last_closure_stamp);
    s.add("optimisations", st.optimizations);
    s.add("last optimisation [s]", st.last_optimization_seconds);
    s.add("uncertainty since closure [m]", st.uncertainty_xy);
    s.add("inputs refused", st.refused);
    s.add("memory [MB]", st.memory_bytes / 1e6);
  }

  std::unique_ptr<Slam> slam_;
  SlamNodeConfig node_;
  std::atomic<double> last_odom_stamp_{0}, last_scan_stamp_{0};
  uint64_t refused_seen_ = 0;
  ros::Publisher map_pub_, local_pub_, loop_pub_, marker_pub_;
  ros::Subscriber scan_sub_, odom_sub_, imu_sub_;
  ros::ServiceServer save_map_srv_, save_state_srv_, load_state_srv_;
  ros::Timer tf_timer_, map_timer_, local_timer_, marker_timer_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_;
  ros_adapter::Diagnostics diag_;
};

}  // namespace slam
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::slam::SlamNodelet, nodelet::Nodelet)
