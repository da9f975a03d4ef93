// robobim/ChassisSim: the simulated chassis (robobim::chassis::ChassisSim)
// on a pty behind ~link, for the driver's tests, chassis.launch sim:=true
// and sim.launch chassis:=can (docs/chassis.md).
//   ~mode standalone  own chassis model; publishes ~truth (nav_msgs/Odometry,
//                     base_link relative to its start) at ~truth_rate from a
//                     timer of the manager's callback queue
//   ~mode bridge      the simulator moves the robot: decoded commands go out
//                     on sim/chassis/cmd_vel (the simulator's /cmd_vel,
//                     remapped) and sim/chassis/wheel_odom (its wheel
//                     odometry, remapped) drives the reported wheels
// Fault injection for tests: services ~unplug, ~pause_status, ~base_estop
// (std_srvs/SetBool), topics ~inject_raw (std_msgs/String, bytes as they
// are) and ~inject_frame (std_msgs/String "ID#DATA", any length).
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <std_msgs/String.h>
#include <std_srvs/SetBool.h>

#include <memory>

#include "robobim/chassis/chassis_sim.h"
#include "robobim/ros/conversions.h"
#include "robobim/ros/robot.h"

namespace robobim {
namespace chassis {

class ChassisSimNodelet : public nodelet::Nodelet {
 public:
  ~ChassisSimNodelet() override {
    if (sim_) sim_->stop();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string profile_path, mode, true_mounts;
    ChassisSimOptions o;
    int seed = 1;
    double truth_rate = 50;
    pnh.param<std::string>("profile", profile_path, "");
    pnh.param<std::string>("mode", mode, "standalone");
    pnh.param<std::string>("link", o.link, "/tmp/robobim_chassis.tty");
    pnh.param<std::string>("true_mounts", true_mounts, "");
    pnh.param("status_rate", o.status_rate, o.status_rate);
    pnh.param("seed", seed, seed);
    pnh.param("noise", o.noise, o.noise);
    pnh.param("slip_sigma", o.wheel_errors.slip_sigma, 0.002);
    pnh.param("truth_rate", truth_rate, truth_rate);
    o.seed = static_cast<uint64_t>(seed);
    o.own_model = mode == "standalone";
    if (mode != "standalone" && mode != "bridge") {
      NODELET_FATAL("ChassisSim: ~mode must be standalone or bridge, not '%s'", mode.c_str());
      return;
    }
    try {
      const ros_adapter::LoadedRobot robot = ros_adapter::loadRobot(nh, pnh);
      if (!true_mounts.empty()) {
        // the simulator's true-mounts file (calibration format): its wheel scales are the truth
        const CalibrationFile t = CalibrationFile::load(true_mounts);
        o.wheel_errors.left_radius_scale = t.left_radius_scale;
        o.wheel_errors.right_radius_scale = t.right_radius_scale;
        o.wheel_errors.track_scale = t.track_scale;
      }
      sim_.reset(new ChassisSim(ProtocolProfile::load(profile_path), robot.model.chassis(), o));
    } catch (const std::exception& e) {
      NODELET_FATAL("ChassisSim: %s", e.what());
      return;
    }
    if (!o.own_model) {
      cmd_pub_ = nh.advertise<geometry_msgs::Twist>("sim/chassis/cmd_vel", 10);
      sim_->on_command = [this](double v, double w) {
        geometry_msgs::TwistPtr t(new geometry_msgs::Twist);
        t->linear.x = v;
        t->angular.z = w;
        cmd_pub_.publish(t);
      };
      odom_sub_ = nh.subscribe("sim/chassis/wheel_odom", 50, &ChassisSimNodelet::onOdom, this);
    } else {
      truth_pub_ = pnh.advertise<nav_msgs::Odometry>("truth", 50);
      truth_timer_ = nh.createWallTimer(ros::WallDuration(1.0 / truth_rate), [this](const ros::WallTimerEvent&) {
        const ChassisSimState s = sim_->state();
        nav_msgs::OdometryPtr m(new nav_msgs::Odometry(ros_adapter::planarOdometryMsg(
            Pose2(s.truth.x, s.truth.y, s.truth.yaw), Eigen::Matrix3d::Zero(), s.v, s.omega, 0, 0, ros::Time::now(),
            "chassis_start", "base_link_truth", 0)));
        truth_pub_.publish(m);
      });
    }
    services_.push_back(pnh.advertiseService("unplug", &ChassisSimNodelet::onUnplug, this));
    services_.push_back(pnh.advertiseService("pause_status", &ChassisSimNodelet::onPause, this));
    services_.push_back(pnh.advertiseService("base_estop", &ChassisSimNodelet::onBaseEstop, this));
    raw_sub_ = pnh.subscribe("inject_raw", 10, &ChassisSimNodelet::onInjectRaw, this);
    frame_sub_ = pnh.subscribe("inject_frame", 10, &ChassisSimNodelet::onInjectFrame, this);
    std::string err;
    if (!sim_->start(&err)) {
      NODELET_FATAL("ChassisSim: %s", err.c_str());
      return;
    }
    NODELET_INFO("ChassisSim: %s chassis on %s, profile %s, status %.0f Hz, wheel scales %.4f/%.4f, track %.4f",
                 mode.c_str(), sim_->path().c_str(), profile_path.c_str(), o.status_rate,
                 o.wheel_errors.left_radius_scale, o.wheel_errors.right_radius_scale, o.wheel_errors.track_scale);
  }

  void onOdom(const nav_msgs::Odometry::ConstPtr& m) {
    const Pose2 p = ros_adapter::toPose2(m->pose.pose);
    sim::Pose2D q;
    q.x = p.x;
    q.y = p.y;
    q.yaw = p.yaw;
    sim_->feedOdometry(q, m->twist.twist.linear.x, m->twist.twist.angular.z);
  }
  bool onUnplug(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res) {
    std::string err;
    if (req.data) {
      sim_->unplug();
      res.success = true;
    } else {
      res.success = sim_->replug(&err);
    }
    res.message = req.data ? "unplugged" : (res.success ? "replugged at " + sim_->path() : err);
    return true;
  }
  bool onPause(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res) {
    sim_->setStatusPaused(req.data);
    res.success = true;
    res.message = req.data ? "status paused" : "status resumed";
    return true;
  }
  bool onBaseEstop(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res) {
    sim_->setBaseEstop(req.data);
    res.success = true;
    res.message = req.data ? "base e-stop pressed" : "base e-stop released";
    return true;
  }
  void onInjectRaw(const std_msgs::String::ConstPtr& m) { sim_->injectRaw(m->data); }
  void onInjectFrame(const std_msgs::String::ConstPtr& m) {
    CanFrame f;
    const std::string err = parseCompactFrame(m->data, &f);
    if (!err.empty()) {
      NODELET_WARN("ChassisSim: ~inject_frame '%s': %s", m->data.c_str(), err.c_str());
      return;
    }
    sim_->injectFrame(f);
  }

  std::unique_ptr<ChassisSim> sim_;
  ros::Publisher cmd_pub_, truth_pub_;
  ros::Subscriber odom_sub_, raw_sub_, frame_sub_;
  ros::WallTimer truth_timer_;
  std::vector<ros::ServiceServer> services_;
};

}  // namespace chassis
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::chassis::ChassisSimNodelet, nodelet::Nodelet)
