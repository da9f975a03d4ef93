// robobim/GimbalDriver: ROS side of the gimbal link. Converts
// robobim/GimbalCommand into protocol commands, and MCU telemetry into
// sensor_msgs/JointState (for robot_state_publisher), robobim/GimbalStatus
// and diagnostics. All serial I/O runs on GimbalLink's own thread; the
// callbacks here never block the nodelet manager.
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <robobim/GimbalCommand.h>
#include <robobim/GimbalDriverConfig.h>
#include <robobim/GimbalStatus.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>

#include "robobim/gimbal/gimbal_link.h"
#include "robobim/ros/gimbal_conversions.h"
#include "robobim/ros/parameters.h"
#include "robobim/ros/robot.h"

namespace robobim {
namespace gimbal {

namespace ra = ros_adapter;

class GimbalDriverNodelet : public nodelet::Nodelet {
 public:
  ~GimbalDriverNodelet() override {
    if (link_) link_->stop();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    DriverConfig config;
    ra::loadConfig(pnh, &config);
    const std::string bad = config.validate();
    if (!bad.empty()) {
      NODELET_FATAL("GimbalDriver: %s; not starting", bad.c_str());
      return;
    }
    LinkOptions opt = config.toLinkOptions();
    command_watchdog_ = config.command_watchdog;
    status_rate_ = config.status_rate;
    link_down_rate_ = config.link_down_status_rate;
    // joint name, frame and limits: the robot model (robot description,
    // ~robot_config, ~calibration_file), never constants
    try {
      const GimbalParams g = ra::loadRobotModel(nh, pnh).gimbal();
      joint_ = g.joint;
      frame_id_ = g.parent_link;
      opt.send_limits = true;
      opt.soft_limit = static_cast<float>(g.soft_limit);
      opt.hard_limit = static_cast<float>(g.hard_limit);
      opt.max_velocity = static_cast<float>(g.max_velocity);
    } catch (const std::exception& e) {
      NODELET_FATAL("GimbalDriver: robot model: %s", e.what());
      return;
    }
    joint_pub_ = nh.advertise<sensor_msgs::JointState>("joint_states", 50);
    status_pub_ = nh.advertise<GimbalStatus>("status", 10);
    command_sub_ = nh.subscribe("command", 10, &GimbalDriverNodelet::onCommand, this);

    updater_.reset(new diagnostic_updater::Updater(nh, pnh, getName()));
    updater_->setHardwareID("gimbal MCU on " + opt.port);
    updater_->add("link", this, &GimbalDriverNodelet::diagLink);
    updater_->add("controller", this, &GimbalDriverNodelet::diagController);
    diag_timer_ = nh.createWallTimer(ros::WallDuration(0.5), [this](const ros::WallTimerEvent&) {
      updater_->force_update();
      checkCommandWatchdog();
    });
    down_timer_ = nh.createWallTimer(ros::WallDuration(1.0 / link_down_rate_),
                                     &GimbalDriverNodelet::publishLinkDown, this);

    link_.reset(new GimbalLink(opt, [] { return ros::Time::now().toSec(); }));
    link_->on_status = [this](const StatusSample& s) { onStatus(s); };
    link_->on_state = [this](LinkState st, const std::string& why) {
      if (st == LinkState::Running)
        NODELET_INFO("GimbalDriver: link running on %s (%s)", port_.c_str(), why.c_str());
      else
        NODELET_WARN("GimbalDriver: link %s: %s", toString(st), why.c_str());
    };
    link_->on_info = [this](const McuInfo& i) {
      NODELET_INFO("GimbalDriver: MCU firmware %s (%s), protocol %u, reset cause %s, clock %s, "
                   "loops %u/%u Hz, faults [%s]",
                   i.fw.c_str(), i.hw.c_str(), i.proto, i.reset_cause.c_str(), i.clock.c_str(),
                   i.inner_hz, i.outer_hz, faultNames(i.faults).c_str());
    };
    link_->on_error = [this](const std::string& what) {
      NODELET_WARN_THROTTLE(1.0, "GimbalDriver: %s", what.c_str());
    };
    port_ = opt.port;
    last_command_wall_.store(ros::WallTime::now().toSec());
    // gains: ~pos_kp ... ~vel_kd (config/gimbal.yaml), live through
    // dynamic_reconfigure; the server's first callback sets them before start()
    reconfigure_.reset(new dynamic_reconfigure::Server<GimbalDriverConfig>(pnh));
    reconfigure_->setCallback([this](GimbalDriverConfig& c, uint32_t) {
      link_->setGains(static_cast<float>(c.pos_kp), static_cast<float>(c.pos_ki),
                      static_cast<float>(c.pos_kd), static_cast<float>(c.vel_kp),
                      static_cast<float>(c.vel_ki), static_cast<float>(c.vel_kd));
      NODELET_INFO("GimbalDriver: gains position %.3g/%.3g/%.3g velocity %.3g/%.3g/%.3g",
                   c.pos_kp, c.pos_ki, c.pos_kd, c.vel_kp, c.vel_ki, c.vel_kd);
    });
    link_->start();
    NODELET_INFO("GimbalDriver: %s at %d baud, joint %s, telemetry %d Hz, keepalive %.0f Hz",
                 opt.port.c_str(), opt.baud, joint_.c_str(), config.telemetry_rate, config.keepalive_rate);
  }

  void onCommand(const GimbalCommand::ConstPtr& msg) {
    if (!std::isfinite(msg->angle) || !std::isfinite(msg->velocity) ||
        !std::isfinite(msg->sweep_min) || !std::isfinite(msg->sweep_max) ||
        !std::isfinite(msg->sweep_rate)) {
      NODELET_ERROR_THROTTLE(1.0, "GimbalDriver: command with a non-finite value ignored");
      return;
    }
    if (msg->mode > GimbalCommand::SWEEP) {
      NODELET_ERROR_THROTTLE(1.0, "GimbalDriver: unknown mode %u ignored", msg->mode);
      return;
    }
    if (msg->mode == GimbalCommand::SWEEP && !(msg->sweep_rate > 0 && msg->sweep_min < msg->sweep_max)) {
      NODELET_ERROR_THROTTLE(1.0, "GimbalDriver: SWEEP needs sweep_min < sweep_max and sweep_rate > 0");
      return;
    }
    last_command_wall_.store(ros::WallTime::now().toSec());
    if (command_watchdog_ > 0 && !keepalive_on_.exchange(true)) {
      link_->setKeepalive(true);
      NODELET_INFO("GimbalDriver: commands again, keepalives resumed");
    }
    link_->sendMode(msg->mode, static_cast<float>(msg->angle), static_cast<float>(msg->velocity),
                    static_cast<float>(msg->sweep_min), static_cast<float>(msg->sweep_max),
                    static_cast<float>(msg->sweep_rate), msg->arm);
  }

  // Dead-man: with command_watchdog > 0, keepalives stop when no
  // GimbalCommand arrived for that long, and the MCU's own timeout
  // (HOLD, then DISABLED with a latched fault) takes over.
  void checkCommandWatchdog() {
    if (command_watchdog_ <= 0 || !link_) return;
    if (ros::WallTime::now().toSec() - last_command_wall_.load() > command_watchdog_ &&
        keepalive_on_.exchange(false)) {
      link_->setKeepalive(false);
      NODELET_WARN("GimbalDriver: no command for %.1f s: keepalives stopped, the MCU will time out",
                   command_watchdog_);
    }
  }

  void onStatus(const StatusSample& s) {
    joint_pub_.publish(ra::jointStateMsg(s, joint_));
    {
      std::lock_guard<std::mutex> lock(mutex_);
      last_ = s;
      have_last_ = true;
      last_status_wall_ = ros::WallTime::now();
      ++status_count_;
    }
    if (status_rate_ > 0 && (last_status_pub_.isZero() ||
                             (ros::WallTime::now() - last_status_pub_).toSec() >= 1.0 / status_rate_)) {
      last_status_pub_ = ros::WallTime::now();
      status_pub_.publish(ra::toMsg(s, frame_id_));
    }
  }

  // While the link is down: a status with FAULT_LINK_DOWN (and the last
  // known state otherwise), so that nobody mistakes silence for health.
  void publishLinkDown(const ros::WallTimerEvent&) {
    if (!link_) return;
    const LinkState st = link_->state();
    uint32_t host_faults = 0;
    if (st == LinkState::VersionMismatch) host_faults |= GimbalStatus::FAULT_VERSION_MISMATCH;
    bool silent;
    StatusSample last;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      silent = !have_last_ || (ros::WallTime::now() - last_status_wall_).toSec() > 0.5;
      last = last_;
    }
    if (st != LinkState::Running || silent) host_faults |= GimbalStatus::FAULT_LINK_DOWN;
    if (!host_faults) return;
    last.stamp = ros::Time::now().toSec();
    last.armed = false;
    status_pub_.publish(ra::toMsg(last, frame_id_, host_faults));
  }

  void diagLink(diagnostic_updater::DiagnosticStatusWrapper& d) {
    const LinkStats s = link_->stats();
    const LinkState st = link_->state();
    const McuInfo info = link_->info();
    const ros::WallTime now = ros::WallTime::now();
    const double dt = last_diag_.isZero() ? 0.0 : (now - last_diag_).toSec();
    const double rate = dt > 0 ? (s.status - last_status_count_) / dt : 0.0;
    const uint64_t crc_now = s.mcu_errors[GP_ERR_CRC] + s.rx_invalid;
    last_diag_ = now;
    last_status_count_ = s.status;
    if (st == LinkState::Running && rate > 0)
      d.summary(diagnostic_msgs::DiagnosticStatus::OK, "running");
    else if (st == LinkState::VersionMismatch)
      d.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "protocol version mismatch");
    else
      d.summary(diagnostic_msgs::DiagnosticStatus::ERROR,
                std::string("link ") + toString(st));
    if (st == LinkState::Running && crc_now > last_crc_)
      d.mergeSummary(diagnostic_msgs::DiagnosticStatus::WARN, "CRC errors on the link");
    last_crc_ = crc_now;
    d.add("state", toString(st));
    d.add("port", port_);
    d.add("status rate [Hz]", rate);
    for (const auto& kv : linkReport(s, info)) d.add(kv.first, kv.second);
  }

  void diagController(diagnostic_updater::DiagnosticStatusWrapper& d) {
    StatusSample s;
    bool have;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      s = last_;
      have = have_last_;
    }
    if (!have) {
      d.summary(diagnostic_msgs::DiagnosticStatus::STALE, "no telemetry yet");
      return;
    }
    const uint32_t trip = GimbalStatus::FAULTS_TRIP;
    if (s.faults & trip)
      d.summary(diagnostic_msgs::DiagnosticStatus::ERROR,
                "fault: " + faultNames(s.faults & trip) + " (send arm to clear)");
    else if (s.faults)
      d.summary(diagnostic_msgs::DiagnosticStatus::WARN, faultNames(s.faults));
    else
      d.summary(diagnostic_msgs::DiagnosticStatus::OK, s.armed ? "armed" : "disarmed");
    for (const auto& kv : controllerReport(s)) d.add(kv.first, kv.second);
  }

  std::unique_ptr<GimbalLink> link_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  std::unique_ptr<dynamic_reconfigure::Server<GimbalDriverConfig>> reconfigure_;
  ros::Publisher joint_pub_, status_pub_;
  ros::Subscriber command_sub_;
  ros::WallTimer diag_timer_, down_timer_;
  std::string joint_, frame_id_, port_;
  double command_watchdog_ = 0, status_rate_ = 100, link_down_rate_ = 2;
  std::atomic<bool> keepalive_on_{true};
  std::atomic<double> last_command_wall_{0.0};  // subscriber thread writes, timer reads
  ros::WallTime last_status_pub_, last_status_wall_, last_diag_;
  uint64_t last_status_count_ = 0, last_crc_ = 0, status_count_ = 0;
  std::mutex mutex_;
  StatusSample last_;
  bool have_last_ = false;
};

}  // namespace gimbal
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::gimbal::GimbalDriverNodelet, nodelet::Nodelet)
