// robobim/ChassisDriver: the ROS face of robobim::chassis::ChassisDriver
// (docs/chassis.md). /cmd_vel in; /wheel_odom (each status cycle), TF
// odom -> base_link (~publish_tf), chassis/status, diagnostics out; e-stop
// from the chassis/estop topic (std_msgs/Bool, held) and service; enable,
// disable and reset services; limits live through dynamic_reconfigure.
// All CAN I/O runs on the driver's own thread: these callbacks only post to
// it and never block the nodelet manager.
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/Twist.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <robobim/ChassisConfig.h>
#include <robobim/ChassisStatus.h>
#include <ros/ros.h>
#include <std_msgs/Bool.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/transform_broadcaster.h>

#include <atomic>
#include <cmath>
#include <memory>

#include "robobim/chassis/driver.h"
#include "robobim/ros/conversions.h"
#include "robobim/ros/parameters.h"
#include "robobim/ros/robot.h"

namespace robobim {
namespace chassis {

class ChassisDriverNodelet : public nodelet::Nodelet {
 public:
  ~ChassisDriverNodelet() override {
    if (driver_) driver_->stop();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string port, interface, profile_path;
    int baud = 115200;
    pnh.param<std::string>("port", port, "");
    pnh.param<std::string>("interface", interface, "");
    pnh.param<std::string>("profile", profile_path, "");
    pnh.param("serial_baud", baud, baud);
    pnh.param<std::string>("odom_frame", odom_frame_, "odom");
    pnh.param<std::string>("base_frame", base_frame_, "base_link");
    pnh.param("publish_tf", publish_tf_, true);
    pnh.param("auto_enable", auto_enable_, false);
    DriverConfig cfg;
    ros_adapter::loadConfig(pnh, &cfg);
    if (port.empty() == interface.empty()) {
      NODELET_FATAL("ChassisDriver: set exactly one of ~port (slcan adapter, e.g. /dev/ttyACM0) and ~interface "
                    "(SocketCAN, e.g. can0)");
      return;
    }
    try {
      const ros_adapter::LoadedRobot robot = ros_adapter::loadRobot(nh, pnh);
      const ProtocolProfile profile = ProtocolProfile::load(profile_path);
      const CalibrationFile& cal = robot.calibration;
      const Kinematics kin(robot.model.chassis(),
                           {cal.left_radius_scale, cal.right_radius_scale, cal.track_scale});
      const std::string spec = port.empty() ? "socketcan:" + interface : "slcan:" + port;
      driver_.reset(new ChassisDriver(profile, makeTransport(spec, profile.bitrate, baud), kin,
                                      CommandLimits::fromParams(robot.model.chassis()), cfg,
                                      [] { return ros::Time::now().toSec(); }));
      NODELET_INFO("ChassisDriver: %s, profile %s (%s), %s; wheel scales %.4f/%.4f, track %.4f; keep-alive %.0f Hz, "
                   "cmd_vel timeout %.0f ms, status timeout %.0f ms",
                   spec.c_str(), profile.name.c_str(), profile_path.c_str(), robot.describe().c_str(),
                   cal.left_radius_scale, cal.right_radius_scale, cal.track_scale, cfg.keepalive_rate,
                   cfg.cmd_vel_timeout * 1e3, cfg.status_timeout * 1e3);
    } catch (const std::exception& e) {
      NODELET_FATAL("ChassisDriver: %s", e.what());
      return;
    }
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("wheel_odom", 200);
    status_pub_ = nh.advertise<robobim::ChassisStatus>("chassis/status", 50);
    driver_->on_odometry = [this](const OdometrySample& s) { publishOdometry(s); };
    driver_->on_cycle = [this](const DriverStatus& s) {
      last_cycle_wall_.store(ros::WallTime::now().toSec());
      status_pub_.publish(toMsg(s, ros::Time::now()));
    };
    driver_->on_mode = [this](Mode from, Mode to, const std::string& why) {
      if (to == Mode::Estop || to == Mode::Fault)
        NODELET_WARN("ChassisDriver: %s -> %s: %s", toString(from), toString(to), why.c_str());
      else
        NODELET_INFO("ChassisDriver: %s -> %s: %s", toString(from), toString(to), why.c_str());
      // ~auto_enable: once, at the first link-up (never after an e-stop or a fault)
      if (auto_enable_ && to == Mode::Disabled && from == Mode::Disconnected && !auto_enabled_) {
        auto_enabled_ = true;
        const std::string r = driver_->enable();
        if (!r.empty()) NODELET_WARN("ChassisDriver: auto_enable refused: %s", r.c_str());
      }
    };
    driver_->on_warning = [this](const std::string& w) { NODELET_WARN("ChassisDriver: %s", w.c_str()); };
    driver_->on_info = [this](const std::string& w) { NODELET_INFO("ChassisDriver: %s", w.c_str()); };

    cmd_sub_ = nh.subscribe("cmd_vel", 10, &ChassisDriverNodelet::onCmdVel, this, ros::TransportHints().tcpNoDelay());
    estop_sub_ = nh.subscribe("chassis/estop", 10, &ChassisDriverNodelet::onEstop, this,
                              ros::TransportHints().tcpNoDelay());
    services_.push_back(nh.advertiseService("chassis/enable", &ChassisDriverNodelet::onEnable, this));
    services_.push_back(nh.advertiseService("chassis/disable", &ChassisDriverNodelet::onDisable, this));
    services_.push_back(nh.advertiseService("chassis/reset", &ChassisDriverNodelet::onReset, this));
    services_.push_back(nh.advertiseService("chassis/estop", &ChassisDriverNodelet::onEstopService, this));

    reconfigure_.reset(new dynamic_reconfigure::Server<robobim::ChassisConfig>(pnh));
    reconfigure_->setCallback([this](robobim::ChassisConfig& c, uint32_t) {
      const std::string r = driver_->setLimits(CommandLimits::fromFields(c));
      if (!r.empty()) NODELET_ERROR("ChassisDriver: limits refused: %s", r.c_str());
    });

    diagnostics_ = ros_adapter::makeDiagnostics(nh, pnh, getName(), driver_->status().transport, 1.0);
    diagnostics_.updater->add("chassis", this, &ChassisDriverNodelet::diagnose);
    // While no status cycle arrives, the status still comes at 2 Hz (silence is not health).
    idle_timer_ = nh.createWallTimer(ros::WallDuration(0.5), [this](const ros::WallTimerEvent&) {
      if (ros::WallTime::now().toSec() - last_cycle_wall_.load() > 0.5)
        status_pub_.publish(toMsg(driver_->status(), ros::Time::now()));
    });
    driver_->start();
  }

  void onCmdVel(const geometry_msgs::Twist::ConstPtr& m) {
    const std::string r = driver_->command(m->linear.x, m->angular.z);
    if (!r.empty()) NODELET_WARN_THROTTLE(2.0, "ChassisDriver: /cmd_vel rejected: %s", r.c_str());
  }
  void onEstop(const std_msgs::Bool::ConstPtr& m) { driver_->setEstopInput(m->data, "chassis/estop topic"); }

  static bool answer(std_srvs::Trigger::Response& res, const std::string& refusal, const std::string& ok) {
    res.success = refusal.empty();
    res.message = refusal.empty() ? ok : refusal;
    return true;
  }
  bool onEnable(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    return answer(res, driver_->enable(), "enabled (the chassis confirms its drive mode on chassis/status)");
  }
  bool onDisable(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    return answer(res, driver_->disable(), "disabled");
  }
  bool onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    return answer(res, driver_->reset(), std::string("reset: ") + toString(driver_->mode()));
  }
  bool onEstopService(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    driver_->estop("chassis/estop service");
    return answer(res, "", "e-stop latched (chassis/reset clears it)");
  }

  void publishOdometry(const OdometrySample& s) {
    const ros::Time stamp(s.stamp);
    nav_msgs::OdometryPtr m(new nav_msgs::Odometry(ros_adapter::planarOdometryMsg(
        s.pose, s.covariance, s.twist.v, s.twist.omega, s.speed_sigma, s.yaw_rate_sigma, stamp, odom_frame_,
        base_frame_)));
    odom_pub_.publish(m);
    if (publish_tf_) {
      geometry_msgs::TransformStamped t;
      t.header = m->header;
      t.child_frame_id = base_frame_;
      t.transform.translation.x = s.pose.x;
      t.transform.translation.y = s.pose.y;
      t.transform.rotation = m->pose.pose.orientation;
      tf_.sendTransform(t);
    }
  }

  robobim::ChassisStatusPtr toMsg(const DriverStatus& s, const ros::Time& stamp) const {
    robobim::ChassisStatusPtr m(new robobim::ChassisStatus);
    m->header.stamp = stamp;
    m->header.frame_id = base_frame_;
    m->mode = static_cast<uint8_t>(s.mode);
    m->mode_name = toString(s.mode);
    m->reason = s.reason;
    m->enabled = s.mode == Mode::Enabled && s.enable_confirmed;
    m->estop = s.mode == Mode::Estop;
    m->estop_input = s.estop_input;
    m->faults = s.faults;
    m->fault_names = faultNames(s.faults);
    m->link = s.link;
    m->transport = s.transport;
    m->chassis_mode = s.chassis_mode;
    m->motors_enabled = s.report.get(Signal::MotorsEnabled, 1.0) != 0;
    m->battery_voltage = static_cast<float>(s.report.get(Signal::BaseBatteryVoltage, NAN));
    m->ui_battery_voltage = static_cast<float>(s.report.get(Signal::UiBatteryVoltage, NAN));
    m->left_wheel_speed = static_cast<float>(s.report.get(Signal::LeftWheelSpeed, 0.0));
    m->right_wheel_speed = static_cast<float>(s.report.get(Signal::RightWheelSpeed, 0.0));
    m->cmd_linear = static_cast<float>(s.target.v);
    m->cmd_angular = static_cast<float>(s.target.omega);
    m->sent_linear = static_cast<float>(s.sent.v);
    m->sent_angular = static_cast<float>(s.sent.omega);
    m->limited = s.limits_hit.any();
    m->frames_received = s.transport_stats.rx_frames;
    m->frames_sent = s.transport_stats.tx_frames;
    m->frames_malformed = s.transport_stats.rx_malformed + s.decode.malformed;
    m->frames_out_of_range = s.decode.out_of_range;
    m->frames_unknown = s.decode.unknown;
    return m;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& d) {
    const DriverStatus s = driver_->status();
    using diagnostic_msgs::DiagnosticStatus;
    if (s.mode == Mode::Estop || s.mode == Mode::Fault)
      d.summary(DiagnosticStatus::ERROR, std::string(toString(s.mode)) + ": " + s.reason);
    else if (s.mode == Mode::Disconnected)
      d.summary(DiagnosticStatus::ERROR, "no status from the chassis: " + s.reason);
    else if (s.decode.malformed + s.decode.out_of_range + s.transport_stats.rx_malformed > last_bad_)
      d.summary(DiagnosticStatus::WARN, std::string(toString(s.mode)) + ", bad frames on the bus");
    else
      d.summary(DiagnosticStatus::OK, toString(s.mode));
    last_bad_ = s.decode.malformed + s.decode.out_of_range + s.transport_stats.rx_malformed;
    d.add("transport", s.transport + (s.transport_open ? " (open)" : " (closed)"));
    d.add("faults", faultNames(s.faults));
    d.add("chassis mode", s.chassis_mode);
    d.add("enable confirmed", s.enable_confirmed);
    d.add("status age [ms]", s.status_age * 1e3);
    d.add("cmd_vel age [ms]", s.command_age * 1e3);
    d.add("battery [V]", s.report.get(Signal::BaseBatteryVoltage, NAN));
    d.add("frames received", s.transport_stats.rx_frames);
    d.add("frames sent", s.transport_stats.tx_frames);
    d.add("corrupt lines/reads", s.transport_stats.rx_malformed);
    d.add("malformed frames", s.decode.malformed);
    d.add("out-of-range frames", s.decode.out_of_range);
    d.add("unknown identifiers", s.decode.unknown);
    d.add("adapter errors", s.transport_stats.tx_errors);
    d.add("bus events", s.counters.bus_events);
    d.add("bus-off", s.transport_stats.bus_off);
    d.add("port losses / opens", std::to_string(s.transport_stats.losses) + " / " + std::to_string(s.transport_stats.opens));
    d.add("watchdog stops", s.counters.watchdog_stops);
    d.add("status timeouts", s.counters.status_timeouts);
    d.add("commands rejected", s.counters.commands_rejected);
    d.add("keep-alives limited", s.counters.limited);
    d.add("odometry steps refused", s.counters.odom_rejected);
    d.add("last bad frame", s.last_bad_frame);
    d.add("last error", s.last_error);
  }

  std::unique_ptr<ChassisDriver> driver_;
  std::unique_ptr<dynamic_reconfigure::Server<robobim::ChassisConfig>> reconfigure_;
  ros_adapter::Diagnostics diagnostics_;
  ros::Publisher odom_pub_, status_pub_;
  ros::Subscriber cmd_sub_, estop_sub_;
  std::vector<ros::ServiceServer> services_;
  ros::WallTimer idle_timer_;
  tf2_ros::TransformBroadcaster tf_;
  std::string odom_frame_, base_frame_;
  bool publish_tf_ = true, auto_enable_ = false, auto_enabled_ = false;
  std::atomic<double> last_cycle_wall_{0.0};
  uint64_t last_bad_ = 0;
};

}  // namespace chassis
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::chassis::ChassisDriverNodelet, nodelet::Nodelet)
