// robobim/CalibrationDrive: drives the calibration manoeuvre
// (robobim/calibration/manoeuvre.h: figure-eights both ways, speed varying,
// gimbal holds at several angles) closed loop on /wheel_odom, which is what
// the real robot has (no ground truth needed; drift over a few minutes does
// not matter for a calibration drive). Logs its progress every ~10 s; when
// the duration is over it stops the robot, publishes calibration_drive/done
// (latched) and, with ~shutdown_when_done, ends the process (in the
// simulator's manager: the BagRecorder closes the bag on unload; standalone
// on the robot: roslaunch's required="true" stops rosbag record, which
// closes its bag on SIGINT).
#include "robobim/calibration/manoeuvre.h"
#include "robobim/ros/parameters.h"

#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <std_msgs/Bool.h>

#include <robobim/GimbalCommand.h>
#include <robobim/GimbalStatus.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>

namespace robobim {
namespace calibration {

class CalibrationDriveNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    ManoeuvreConfig c;
    ros_adapter::loadConfig(pnh, &c);
    sim::RouteFollowerParams fp;
    pnh.param("lookahead", fp.lookahead, fp.lookahead);
    pnh.param("wheelbase", fp.wheelbase, fp.wheelbase);
    pnh.param("max_steering", fp.max_steering, fp.max_steering);
    pnh.param("rate", rate_, 20.0);
    pnh.param("max_speed", max_speed_, 0.8);
    pnh.param("start_delay", start_delay_, 2.0);
    pnh.param("settle_time", settle_time_, 1.0);
    pnh.param("log_period", log_period_, 10.0);
    pnh.param("odom_timeout", odom_timeout_, 0.5);
    pnh.param("command_gimbal", command_gimbal_, true);
    pnh.param("shutdown_when_done", shutdown_when_done_, true);
    bool wait_for_recorder = false, sim = true, confirm = false;
    pnh.param("wait_for_recorder", wait_for_recorder, false);
    pnh.param("sim", sim, true);
    pnh.param("confirm", confirm, false);
    waiting_ = wait_for_recorder;
    if (!sim && !confirm) {
      NODELET_FATAL("CalibrationDrive: on the real robot the drive needs confirm:=true (clear a %.0f x %.0f m "
                    "area around the robot, keep the emergency stop in hand); not driving",
                    8 * c.radius + 2, 4 * c.radius + 2);
      finish(false);
      return;
    }
    try {
      validate(c);
      if (!(rate_ > 0) || !(max_speed_ > 0) || c.speed * (1 + c.speed_variation) > max_speed_ + 1e-9)
        throw std::invalid_argument("~rate must be > 0 and speed * (1 + speed_variation) <= ~max_speed (" +
                                    std::to_string(max_speed_) + " m/s)");
      manoeuvre_.reset(new CalibrationManoeuvre(c, fp));
      gimbal_angle_ = c.gimbal_angles.front();
    } catch (const std::exception& e) {
      NODELET_FATAL("CalibrationDrive: %s", e.what());
      finish(false);
      return;
    }
    std::string angles;
    for (double a : c.gimbal_angles) angles += (angles.empty() ? "" : ", ") + std::to_string(a * 180 / M_PI);
    NODELET_INFO("CalibrationDrive: %.0f s of figure-eights (r = %.2f m, %.2f m/s +-%.0f %%), gimbal holds "
                 "[%s] deg for %.0f s each, closed loop on wheel_odom",
                 c.duration, c.radius, c.speed, 100 * c.speed_variation, angles.c_str(), c.hold_time);

    cmd_pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    gimbal_pub_ = nh.advertise<GimbalCommand>("gimbal/command", 10);
    done_pub_ = nh.advertise<std_msgs::Bool>("calibration_drive/done", 1, true);
    std_msgs::Bool b;
    done_pub_.publish(b);
    if (waiting_) {
      NODELET_INFO("CalibrationDrive: waiting for the bag recorder (sim/recorder_ready)");
      ready_sub_ = nh.subscribe<std_msgs::Bool>("sim/recorder_ready", 1, [this](const std_msgs::Bool::ConstPtr& m) {
        if (m->data && waiting_) {
          waiting_ = false;
          NODELET_INFO("CalibrationDrive: the recorder is recording");
        }
      });
    }
    status_sub_ = nh.subscribe<GimbalStatus>("gimbal/status", 5, [this](const GimbalStatus::ConstPtr& s) {
      if (s->armed) armed_seen_ = true;
    });
    odom_sub_ = nh.subscribe("wheel_odom", 20, &CalibrationDriveNodelet::onOdom, this);
    gimbal_timer_ = nh.createTimer(ros::Duration(0.2), &CalibrationDriveNodelet::tick, this);
  }

  // 5 Hz: the gimbal hold (repeated, so the MCU's command timeout stays
  // quiet) and the odometry watchdog.
  void tick(const ros::TimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return;
    if (command_gimbal_) {
      GimbalCommandPtr m(new GimbalCommand);
      m->header.stamp = ros::Time::now();
      m->mode = GimbalCommand::ANGLE;
      m->angle = gimbal_angle_;
      m->arm = !armed_seen_;
      gimbal_pub_.publish(m);
    }
    if (driving_ && !last_odom_wall_.isZero() && (ros::WallTime::now() - last_odom_wall_).toSec() > odom_timeout_ &&
        (ros::Time::now() - last_odom_stamp_).toSec() > odom_timeout_) {
      cmd_pub_.publish(geometry_msgs::Twist());
      NODELET_WARN_THROTTLE(5.0, "CalibrationDrive: no wheel_odom for %.1f s: stopped", odom_timeout_);
    }
  }

  void onOdom(const nav_msgs::Odometry::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return;
    const ros::Time t = msg->header.stamp;
    last_odom_wall_ = ros::WallTime::now();
    last_odom_stamp_ = t;
    if (waiting_) return;
    const double late = (ros::Time::now() - t).toSec();
    if (driving_ && late > odom_timeout_ / 2)
      NODELET_WARN_THROTTLE(5.0, "CalibrationDrive: wheel_odom arrives %.2f s late: commands this late run into the "
                            "chassis' cmd_vel timeout (on the simulator: lower real_time_factor)", late);
    if (start_.isZero()) {
      start_ = t + ros::Duration(start_delay_);
      NODELET_INFO("CalibrationDrive: starting in %.1f s (gimbal to its first hold)", start_delay_);
    }
    if (t < start_) {
      cmd_pub_.publish(geometry_msgs::Twist());
      return;
    }
    if (done_) {
      if ((t - done_stamp_).toSec() >= settle_time_) finish(true);
      return;
    }
    if (!last_.isZero() && (t - last_).toSec() < 1.0 / rate_ - 1e-6) return;
    last_ = t;
    driving_ = true;
    sim::Pose2D pose;
    pose.x = msg->pose.pose.position.x;
    pose.y = msg->pose.pose.position.y;
    const auto& q = msg->pose.pose.orientation;
    pose.yaw = std::atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z));
    const double elapsed = (t - start_).toSec();
    const ManoeuvreCommand c = manoeuvre_->update(elapsed, pose);
    gimbal_angle_ = c.gimbal_angle;
    const ManoeuvreProgress& p = manoeuvre_->progress();
    if (elapsed >= next_log_ || c.done) {
      next_log_ += log_period_;
      NODELET_INFO("CalibrationDrive: %.0f / %.0f s, %.1f m, turned %.0f deg left / %.0f deg right, gimbal hold "
                   "%.1f deg",
                   elapsed, manoeuvre_->config().duration, p.distance, p.turned_left * 180 / M_PI,
                   p.turned_right * 180 / M_PI, c.gimbal_angle * 180 / M_PI);
    }
    geometry_msgs::Twist cmd;
    if (c.done) {
      done_ = true;
      driving_ = false;
      done_stamp_ = t;
      cmd_pub_.publish(cmd);
      NODELET_INFO("CalibrationDrive: done after %.1f s: %.1f m, %.0f deg left, %.0f deg right; robot stopped",
                   elapsed, p.distance, p.turned_left * 180 / M_PI, p.turned_right * 180 / M_PI);
      std_msgs::Bool b;
      b.data = true;
      done_pub_.publish(b);
      if (settle_time_ <= 0) finish(true);
      return;
    }
    cmd.linear.x = c.v;
    cmd.angular.z = c.omega;
    cmd_pub_.publish(cmd);
  }

  void finish(bool ok) {
    finished_ = true;
    if (cmd_pub_) cmd_pub_.publish(geometry_msgs::Twist());
    if (!shutdown_when_done_) return;
    if (ok) NODELET_INFO("CalibrationDrive: shutting down (the recorder closes the bag)");
    ros::shutdown();
  }

  std::unique_ptr<CalibrationManoeuvre> manoeuvre_;
  ros::Publisher cmd_pub_, gimbal_pub_, done_pub_;
  ros::Subscriber odom_sub_, ready_sub_, status_sub_;
  ros::Timer gimbal_timer_;
  std::mutex mutex_;
  std::atomic<bool> waiting_{false}, armed_seen_{false};
  ros::Time start_, last_, done_stamp_, last_odom_stamp_;
  ros::WallTime last_odom_wall_;
  double rate_ = 20, max_speed_ = 0.8, start_delay_ = 2, settle_time_ = 1, log_period_ = 10, next_log_ = 0,
         odom_timeout_ = 0.5, gimbal_angle_ = 0;
  bool command_gimbal_ = true, shutdown_when_done_ = true, driving_ = false, done_ = false, finished_ = false;
};

}  // namespace calibration
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::calibration::CalibrationDriveNodelet, nodelet::Nodelet)
