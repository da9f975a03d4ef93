// robobim/Simulator: the ROS face of robobim::sim::Simulator. Runs the
// simulation on its own thread, publishes /clock and every sensor and
// ground-truth topic (docs/sim.md), takes /cmd_vel and /gimbal/command.
// Parameters: SimConfig and SimNodeConfig (their forEachParameter lists);
// messages: robobim/ros/sim_conversions.h.
#include "robobim/ros/parameters.h"
#include "robobim/ros/sim_conversions.h"
#include "robobim/sim/sim_node.h"
#include "robobim/sim/simulator.h"

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/Twist.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <std_msgs/UInt32.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include <boost/make_shared.hpp>

#include <atomic>
#include <limits>
#include <mutex>
#include <thread>

namespace robobim {
namespace sim {

namespace ra = ros_adapter;

class SimulatorNodelet : public nodelet::Nodelet {
 public:
  ~SimulatorNodelet() override {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string package_dir;
    if (!pnh.getParam("package_dir", package_dir)) {
      NODELET_FATAL("robobim/Simulator: parameter ~package_dir (the robobim package path, "
                    "$(find robobim)) is required");
      return;
    }
    SimConfig c;
    ra::loadConfig(pnh, &c);
    c.setDefaults(package_dir);
    ra::loadConfig(pnh, &node_);
    // The gimbal axis' parameters: ~gimbal/firmware/* or ~gimbal/simple/*
    // (~gimbal/model/* is the old name of the latter).
    std::string err = ra::numberMap(pnh, "gimbal/" + c.gimbal_model, &c.gimbal_overrides);
    if (err.empty() && c.gimbal_model == "simple")
      err = ra::numberMap(pnh, "gimbal/model", &c.gimbal_overrides);
    if (err.empty()) err = node_.apply(&c);
    if (!err.empty()) {
      NODELET_FATAL("robobim/Simulator: ~%s", err.c_str());
      return;
    }
    try {
      sim_.reset(new Simulator(c));
    } catch (const std::exception& e) {
      NODELET_FATAL("robobim/Simulator: %s", e.what());
      ros::shutdown();
      return;
    }
    clock_every_ = std::max<uint64_t>(1, std::llround(c.physics_rate / node_.clock_rate));
    stats_.requested_rtf = node_.real_time_factor;

    // Queues hold ~2 s of messages at full rate: a recorder or a slow
    // subscriber that stalls briefly (while it writes a cloud) loses nothing.
    clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", 4000);
    imu_pub_ = nh.advertise<sensor_msgs::Imu>("imu/data", 2000);
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("wheel_odom", 500);
    scan_pub_ = nh.advertise<sensor_msgs::LaserScan>("nav_scan", 50);
    joint_pub_ = nh.advertise<sensor_msgs::JointState>("gimbal/joint_states", 2000);
    status_pub_ = nh.advertise<robobim::GimbalStatus>("gimbal/status", 500);
    gt_odom_pub_ = nh.advertise<nav_msgs::Odometry>("sim/ground_truth/odom", 1000);
    gt_gimbal_pub_ = nh.advertise<sensor_msgs::JointState>("sim/ground_truth/gimbal", 2000);
    gt_extrinsics_pub_ = nh.advertise<robobim::SimExtrinsics>("sim/ground_truth/extrinsics", 1, true);
    const uint32_t cloud_queue = c.vlp_packets ? 2000 : 20;
    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("velodyne_points", cloud_queue);
    if (c.truth_points) gt_points_pub_ = nh.advertise<sensor_msgs::PointCloud2>("sim/ground_truth/points", cloud_queue);
    collisions_pub_ = nh.advertise<std_msgs::UInt32>("sim/collisions", 10, true);
    world_marker_pub_ = nh.advertise<visualization_msgs::MarkerArray>("sim/world_marker", 1, true);
    cmd_sub_ = nh.subscribe("cmd_vel", 10, &SimulatorNodelet::onCmdVel, this);
    gimbal_sub_ = nh.subscribe("gimbal/command", 10, &SimulatorNodelet::onGimbalCommand, this);

    diagnostics_.reset(new diagnostic_updater::Updater(nh, pnh, getName()));
    diagnostics_->setHardwareID("robobim_sim");
    diagnostics_->add("simulator", this, &SimulatorNodelet::diagnose);

    connectOutputs();
    gt_extrinsics_pub_.publish(ra::toExtrinsicsMsg(*sim_));
    world_marker_pub_.publish(ra::toMarkerArray(sim_->world(), node_.map_frame));
    publishCollisions(0);
    if (node_.publish_tf && node_.publish_map_to_odom)
      static_tf_.sendTransform(ra::toTransformStamped(Eigen::Isometry3d::Identity(), ros::Time(sim_->time()),
                                                      node_.map_frame, node_.odom_frame));
    NODELET_INFO("robobim/Simulator: world '%s' (%zu triangles), start (%.2f, %.2f, %.1f deg), seed %d, "
                 "noise %s, real_time_factor %.2f, VLP-32C %.0f rpm (%s timing), %d threads, gimbal axis: %s",
                 sim_->world().source.c_str(), sim_->world().mesh.size(), sim_->world().start.x,
                 sim_->world().start.y, sim_->world().start.yaw * 180 / M_PI, static_cast<int>(c.seed),
                 c.noise ? "on" : "off", node_.real_time_factor, sim_->vlp32c().rpm,
                 sim_->vlp32c().timing.c_str(), c.threads,
                 c.gimbal_model == "firmware" ? "the firmware's controller on its plant model"
                                              : "the simple model");
    running_ = true;
    thread_ = std::thread(&SimulatorNodelet::loop, this);
  }

  // ------------------------------------------------------------- inputs --
  void onCmdVel(const geometry_msgs::Twist::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(input_mutex_);
    pending_cmd_vel_ = *msg;
    have_cmd_vel_ = true;
  }
  void onGimbalCommand(const robobim::GimbalCommand::ConstPtr& msg) {
    const GimbalCommandData c = ra::fromMsg(*msg);
    std::lock_guard<std::mutex> lock(input_mutex_);
    pending_gimbal_.push_back(c);
  }
  void applyInputs() {
    geometry_msgs::Twist cmd;
    bool have_cmd;
    std::vector<GimbalCommandData> gimbal;
    {
      std::lock_guard<std::mutex> lock(input_mutex_);
      have_cmd = have_cmd_vel_;
      have_cmd_vel_ = false;
      cmd = pending_cmd_vel_;
      gimbal.swap(pending_gimbal_);
    }
    if (have_cmd) {
      const uint64_t clamps = sim_->chassis().steeringClamps();
      const std::string err = sim_->commandVelocity(cmd.linear.x, cmd.angular.z);
      if (!err.empty()) {
        ++stats_.rejected_cmd_vel;
        NODELET_WARN_THROTTLE(2.0, "robobim/Simulator: /cmd_vel rejected: %s", err.c_str());
      } else if (sim_->chassis().steeringClamps() != clamps) {
        NODELET_WARN_THROTTLE(5.0, "robobim/Simulator: /cmd_vel (v %.2f, omega %.2f) needs steering %.1f deg; "
                              "clamped to the %.1f deg limit (%lu clamps so far)",
                              cmd.linear.x, cmd.angular.z, sim_->chassis().lastRequestedSteering() * 180 / M_PI,
                              sim_->chassis().params().max_steering_angle * 180 / M_PI,
                              static_cast<unsigned long>(sim_->chassis().steeringClamps()));
      }
    }
    for (const auto& g : gimbal) {
      const std::string err = sim_->commandGimbal(g);
      if (!err.empty()) {
        ++stats_.rejected_gimbal;
        NODELET_WARN_THROTTLE(2.0, "robobim/Simulator: /gimbal/command (mode %s) rejected: %s",
                              gimbalModeName(g.mode), err.c_str());
      }
    }
  }

  // ------------------------------------------------------------ outputs --
  template <class Msg>
  static boost::shared_ptr<Msg> shared(Msg&& m) { return boost::make_shared<Msg>(std::move(m)); }

  void connectOutputs() {
    const std::string imu_frame = sim_->config().imu_link, nav_frame = sim_->config().nav_link,
                      velodyne_frame = sim_->config().velodyne_link;
    const std::string joint = sim_->nominalModel().gimbal().joint;
    const std::string gimbal_frame = sim_->nominalModel().gimbal().parent_link;
    SimOutputs o;
    o.imu = [this, imu_frame](const ImuSample& s) {
      if (imu_pub_.getNumSubscribers() == 0) return;
      imu_pub_.publish(shared(ra::toMsg(s, imu_frame, sim_->imuConfig())));
    };
    o.wheel_odom = [this](const WheelOdomSample& s) {
      auto m = shared(ra::toMsg(s, node_.odom_frame, node_.base_frame));
      odom_pub_.publish(m);
      if (node_.publish_tf && node_.publish_odom_tf) tf_.sendTransform(ra::toTransformStamped(*m));
    };
    o.ground_truth = [this](const GroundTruthSample& s) {
      gt_odom_pub_.publish(shared(ra::toMsg(s, node_.world_frame, node_.base_frame)));
    };
    o.joint_state = [this, joint](const GimbalSample& s) {
      joint_pub_.publish(shared(ra::toJointStateMsg(s, joint)));
      gt_gimbal_pub_.publish(shared(ra::toTruthJointStateMsg(s, joint)));
    };
    o.gimbal_status = [this, gimbal_frame](const GimbalSample& s) {
      status_pub_.publish(shared(ra::toGimbalStatusMsg(s, gimbal_frame)));
      stats_.last_gimbal = s.state;
    };
    o.nav_scan = [this, nav_frame](const NavScan& s) { scan_pub_.publish(shared(ra::toMsg(s, nav_frame))); };
    o.velodyne = [this, velodyne_frame](const VelodyneCloud& cloud) {
      ++stats_.clouds;
      stats_.points += cloud.points.size();
      if (gt_points_pub_) {
        sensor_msgs::PointCloud2Ptr t(new sensor_msgs::PointCloud2);
        ra::truthToMsg(cloud, node_.world_frame, t.get());
        gt_points_pub_.publish(t);
      }
      sensor_msgs::PointCloud2Ptr m(new sensor_msgs::PointCloud2);
      ra::toMsg(cloud, velodyne_frame, m.get());
      cloud_pub_.publish(m);
    };
    o.collision = [this](uint64_t n, double t) {
      NODELET_WARN("robobim/Simulator: collision %lu at t = %.3f s: the robot's body touches the world at "
                   "(%.2f, %.2f); it stopped", static_cast<unsigned long>(n), t,
                   sim_->chassis().state().pose.x, sim_->chassis().state().pose.y);
      publishCollisions(n);
    };
    sim_->setOutputs(o);
  }

  void publishCollisions(uint64_t n) {
    std_msgs::UInt32 m;
    m.data = static_cast<uint32_t>(n);
    collisions_pub_.publish(m);
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& s) { ra::toDiagnostics(*sim_, stats_, &s); }

  // --------------------------------------------------------------- loop --
  void loop() {
    const double rtf = node_.real_time_factor, duration = node_.duration, start = sim_->time();
    RealTimePacer pacer(rtf, start);
    double next_diag = start;
    const double end = duration > 0 ? start + duration : std::numeric_limits<double>::infinity();
    while (running_ && ros::ok() && sim_->time() < end) {
      applyInputs();
      sim_->step();
      if (sim_->steps() % clock_every_ == 0) {
        rosgraph_msgs::ClockPtr c(new rosgraph_msgs::Clock);
        c->clock = ros::Time(sim_->time());
        clock_pub_.publish(c);
        pacer.pace(sim_->time());
      }
      if (sim_->time() >= next_diag) {
        stats_.measured_rtf = pacer.measure(sim_->time());
        next_diag = sim_->time() + 1.0;
        diagnostics_->force_update();
        publishCollisions(sim_->collisions());
      }
    }
    const double wall_total = pacer.wallElapsed(), sim_total = sim_->time() - start;
    NODELET_INFO("robobim/Simulator: %.2f s of sim time in %.2f s wall: real-time factor %.3f "
                 "(requested %.2f, 0 = as fast as possible)", sim_total, wall_total,
                 wall_total > 0 ? sim_total / wall_total : 0.0, rtf);
    if (running_ && ros::ok() && duration > 0) {
      NODELET_INFO("robobim/Simulator: ran the requested %.1f s of sim time; stopping", duration);
      ros::shutdown();
    }
  }

  SimNodeConfig node_;
  std::unique_ptr<Simulator> sim_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  uint64_t clock_every_ = 2;
  ros::Publisher clock_pub_, imu_pub_, odom_pub_, scan_pub_, cloud_pub_, joint_pub_, status_pub_;
  ros::Publisher gt_odom_pub_, gt_gimbal_pub_, gt_extrinsics_pub_, gt_points_pub_, collisions_pub_, world_marker_pub_;
  ros::Subscriber cmd_sub_, gimbal_sub_;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  std::unique_ptr<diagnostic_updater::Updater> diagnostics_;
  std::mutex input_mutex_;
  geometry_msgs::Twist pending_cmd_vel_;
  bool have_cmd_vel_ = false;
  std::vector<GimbalCommandData> pending_gimbal_;
  SimNodeStats stats_;
};

}  // namespace sim
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::sim::SimulatorNodelet, nodelet::Nodelet)
