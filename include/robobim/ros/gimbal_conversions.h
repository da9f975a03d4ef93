// Gimbal MCU telemetry -> robobim/GimbalStatus and sensor_msgs/JointState.
#pragma once

#include "robobim/gimbal/gimbal_link.h"

#include <robobim/GimbalStatus.h>
#include <sensor_msgs/JointState.h>

#include <string>

namespace robobim {
namespace ros_adapter {

// `host_faults` (FAULT_LINK_DOWN, FAULT_VERSION_MISMATCH) are or'ed in.
robobim::GimbalStatus toMsg(const gimbal::StatusSample& s, const std::string& frame, uint32_t host_faults = 0);
sensor_msgs::JointState jointStateMsg(const gimbal::StatusSample& s, const std::string& joint);

}  // namespace ros_adapter
}  // namespace robobim
