// robobim/RouteDriver: drives the world file's `route:` with pure pursuit on
// /cmd_vel, using the robot's wheel odometry (odom = map = start pose) or
// the simulator's ground truth; publishes /sim/route_done (latched) at the end.
// robobim/GimbalCommander: repeats one GimbalCommand (e.g. a sweep) at a
// fixed rate, as the mission does, so the gimbal's command timeout stays quiet.
#include "robobim/ros/conversions.h"
#include "robobim/ros/parameters.h"
#include "robobim/sim/route_follower.h"
#include "robobim/sim/world.h"

#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <std_msgs/Bool.h>

#include <robobim/GimbalCommand.h>
#include <robobim/GimbalStatus.h>

#include <atomic>
#include <memory>

namespace robobim {
namespace sim {

class RouteDriverNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string world_file, source;
    pnh.param<std::string>("world", world_file, "");
    pnh.param<std::string>("pose_source", source, "odom");
    if (source != "odom" && source != "ground_truth") {
      NODELET_FATAL("RouteDriver: ~pose_source must be 'odom' or 'ground_truth' (got '%s')", source.c_str());
      return;
    }
    RouteFollowerParams p;
    ros_adapter::loadConfig(pnh, &p);
    pnh.param("rate", rate_, 20.0);
    // true: hold still until the bag recorder reports it is recording.
    bool wait_for_recorder = false;
    pnh.param("wait_for_recorder", wait_for_recorder, false);
    waiting_ = wait_for_recorder;
    try {
      const World world = loadWorld(world_file);
      if (world.route.empty()) throw std::runtime_error(world_file + ": the world has no route:");
      // Odometry runs in odom = map = the start pose; ground truth in world.
      std::vector<Eigen::Vector2d> route;
      const Eigen::Isometry3d map_T_world = world.mapFromWorld();
      for (const auto& w : world.route)
        route.push_back(source == "odom" ? (map_T_world * Eigen::Vector3d(w.x(), w.y(), 0)).head<2>() : w);
      follower_.reset(new RouteFollower(route, p));
      NODELET_INFO("RouteDriver: %zu waypoints of %s at %.2f m/s using %s", world.route.size(),
                   world_file.c_str(), p.speed, source.c_str());
    } catch (const std::exception& e) {
      NODELET_FATAL("RouteDriver: %s", e.what());
      return;
    }
    cmd_pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    done_pub_ = nh.advertise<std_msgs::Bool>("sim/route_done", 1, true);
    std_msgs::Bool b;
    done_pub_.publish(b);
    if (waiting_) {
      NODELET_INFO("RouteDriver: waiting for the bag recorder (sim/recorder_ready)");
      ready_sub_ = nh.subscribe<std_msgs::Bool>("sim/recorder_ready", 1, [this](const std_msgs::Bool::ConstPtr& m) {
        if (m->data && waiting_) {
          waiting_ = false;
          NODELET_INFO("RouteDriver: the recorder is recording; starting the route");
        }
      });
    }
    pose_sub_ = nh.subscribe(source == "odom" ? "wheel_odom" : "sim/ground_truth/odom", 10,
                             &RouteDriverNodelet::onPose, this);
  }

  void onPose(const nav_msgs::Odometry::ConstPtr& msg) {
    if (done_ || waiting_) return;
    const ros::Time t = msg->header.stamp;
    if (!last_.isZero() && (t - last_).toSec() < 1.0 / rate_ - 1e-6) return;
    last_ = t;
    const Pose2 p = ros_adapter::toPose2(msg->pose.pose);
    Pose2D pose;
    pose.x = p.x;
    pose.y = p.y;
    pose.yaw = p.yaw;
    const RouteCommand c = follower_->update(pose);
    geometry_msgs::Twist cmd;
    if (c.done) {
      done_ = true;
      cmd_pub_.publish(cmd);
      std_msgs::Bool b;
      b.data = true;
      done_pub_.publish(b);
      NODELET_INFO("RouteDriver: route done at (%.2f, %.2f)", pose.x, pose.y);
      return;
    }
    cmd.linear.x = c.v;
    cmd.angular.z = c.omega;
    cmd_pub_.publish(cmd);
  }

  std::unique_ptr<RouteFollower> follower_;
  ros::Publisher cmd_pub_, done_pub_;
  ros::Subscriber pose_sub_, ready_sub_;
  std::atomic<bool> waiting_{false};
  ros::Time last_;
  double rate_ = 20;
  bool done_ = false;
};

class GimbalCommanderNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string mode;
    pnh.param<std::string>("mode", mode, "sweep");
    const std::map<std::string, uint8_t> modes{{"disabled", GimbalCommand::DISABLED}, {"hold", GimbalCommand::HOLD},
                                               {"angle", GimbalCommand::ANGLE}, {"velocity", GimbalCommand::VELOCITY},
                                               {"sweep", GimbalCommand::SWEEP}};
    auto it = modes.find(mode);
    if (it == modes.end()) {
      NODELET_FATAL("GimbalCommander: ~mode '%s' is not one of disabled, hold, angle, velocity, sweep", mode.c_str());
      return;
    }
    cmd_.mode = it->second;
    pnh.param("angle", cmd_.angle, 0.0);
    pnh.param("velocity", cmd_.velocity, 0.0);
    pnh.param("sweep_min", cmd_.sweep_min, -1.0472);
    pnh.param("sweep_max", cmd_.sweep_max, 1.0472);
    pnh.param("sweep_rate", cmd_.sweep_rate, 0.5236);
    double rate;
    pnh.param("rate", rate, 5.0);
    if (!(rate > 0)) {
      NODELET_FATAL("GimbalCommander: ~rate must be > 0");
      return;
    }
    pub_ = nh.advertise<GimbalCommand>("gimbal/command", 10);
    // The firmware axis (like the real MCU) starts disarmed and refuses
    // commands without `arm`: arm until the axis reports itself armed once
    // (a first message lost before the connection stood would otherwise
    // leave it disarmed for good); afterwards a latched fault stays visible.
    status_sub_ = nh.subscribe<GimbalStatus>("gimbal/status", 5, [this](const GimbalStatus::ConstPtr& s) {
      if (s->armed) armed_seen_ = true;
    });
    timer_ = nh.createTimer(ros::Duration(1.0 / rate), &GimbalCommanderNodelet::tick, this);
  }
  void tick(const ros::TimerEvent&) {
    GimbalCommandPtr m(new GimbalCommand(cmd_));
    m->header.stamp = ros::Time::now();
    m->arm = cmd_.mode != GimbalCommand::DISABLED && !armed_seen_;
    pub_.publish(m);
  }
  GimbalCommand cmd_;
  ros::Publisher pub_;
  ros::Subscriber status_sub_;
  ros::Timer timer_;
  std::atomic<bool> armed_seen_{false};
};

}  // namespace sim
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::sim::RouteDriverNodelet, nodelet::Nodelet)
PLUGINLIB_EXPORT_CLASS(robobim::sim::GimbalCommanderNodelet, nodelet::Nodelet)
