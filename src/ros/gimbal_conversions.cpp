#include "robobim/ros/gimbal_conversions.h"

namespace robobim {
namespace ros_adapter {

robobim::GimbalStatus toMsg(const gimbal::StatusSample& s, const std::string& frame, uint32_t host_faults) {
  robobim::GimbalStatus st;
  st.header.stamp = ros::Time(s.stamp);
  st.header.frame_id = frame;
  st.mode = s.mode;
  st.armed = s.armed;
  st.angle = s.angle;
  st.velocity = s.velocity;
  st.angle_setpoint = s.angle_setpoint;
  st.velocity_setpoint = s.velocity_setpoint;
  st.motor_command = s.motor_command;
  st.faults = s.faults | host_faults;
  st.mcu_time_us = s.mcu_us;
  st.reset_cause = s.reset_cause;
  return st;
}

sensor_msgs::JointState jointStateMsg(const gimbal::StatusSample& s, const std::string& joint) {
  sensor_msgs::JointState js;
  js.header.stamp = ros::Time(s.stamp);
  js.name.push_back(joint);
  js.position.push_back(s.angle);
  js.velocity.push_back(s.velocity);
  return js;
}

}  // namespace ros_adapter
}  // namespace robobim
