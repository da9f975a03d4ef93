// robobim/JointSweep: publishes a triangle-wave sweep of the gimbal joint as
// sensor_msgs/JointState, for bring-up without the gimbal or the simulator.
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>

#include <cmath>

namespace robobim {
namespace gimbal {

class JointSweepNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("joint", joint_, "gimbal_joint");
    pnh.param("min", min_, -M_PI / 3);
    pnh.param("max", max_, M_PI / 3);
    pnh.param("rate", rate_, M_PI / 6);
    double hz;
    pnh.param("publish_rate", hz, 100.0);
    if (!(max_ > min_) || !(rate_ > 0) || !(hz > 0)) {
      NODELET_ERROR("JointSweep: need max > min, rate > 0, publish_rate > 0 (got min %.3f max %.3f "
                    "rate %.3f publish_rate %.1f); not publishing", min_, max_, rate_, hz);
      return;
    }
    pub_ = nh.advertise<sensor_msgs::JointState>("joint_states", 10);
    timer_ = nh.createTimer(ros::Duration(1.0 / hz), &JointSweepNodelet::tick, this);
    NODELET_INFO("JointSweep: %s between %.1f and %.1f deg at %.1f deg/s", joint_.c_str(),
                 min_ * 180 / M_PI, max_ * 180 / M_PI, rate_ * 180 / M_PI);
  }

  void tick(const ros::TimerEvent&) {
    const ros::Time now = ros::Time::now();
    if (start_.isZero()) start_ = now;
    const double span = max_ - min_;
    const double period = 2 * span / rate_;
    const double phase = std::fmod((now - start_).toSec(), period);
    const bool rising = phase < period / 2;
    sensor_msgs::JointStatePtr msg(new sensor_msgs::JointState);
    msg->header.stamp = now;
    msg->name.push_back(joint_);
    msg->position.push_back(rising ? min_ + rate_ * phase : max_ - rate_ * (phase - period / 2));
    msg->velocity.push_back(rising ? rate_ : -rate_);
    pub_.publish(msg);
  }

  std::string joint_;
  double min_ = 0, max_ = 0, rate_ = 0;
  ros::Time start_;
  ros::Publisher pub_;
  ros::Timer timer_;
};

}  // namespace gimbal
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::gimbal::JointSweepNodelet, nodelet::Nodelet)
