#include "robobim/deskew/sensor_chain.h"

#include "robobim/common/robot_model.h"

#include <stdexcept>

namespace robobim {
namespace deskew {

Eigen::Isometry3d SensorChain::baseTSensor(double beta_true) const {
  if (!on_gimbal) return base_T_joint * joint_T_sensor;
  return base_T_joint * Eigen::AngleAxisd(beta_true, axis) * joint_T_sensor;
}

SensorChain SensorChain::fromRobotModel(const RobotModel& model, const std::string& sensor_frame) {
  if (!model.hasLink(sensor_frame))
    throw std::runtime_error("robot model has no link '" + sensor_frame +
                             "' (the LiDAR cloud's frame_id)");
  SensorChain c;
  c.sensor_frame = sensor_frame;
  c.on_gimbal = model.isOnGimbal(sensor_frame);
  if (!c.on_gimbal) {
    c.base_T_joint = model.linkPose(sensor_frame);
    return c;
  }
  const GimbalParams& g = model.gimbal();
  c.base_T_joint = model.linkPose(g.parent_link) * g.origin;
  c.axis = g.axis.normalized();
  // linkPose(sensor, 0) = base_T_joint * joint_T_sensor.
  c.joint_T_sensor = c.base_T_joint.inverse() * model.linkPose(sensor_frame, 0.0);
  return c;
}

}  // namespace deskew
}  // namespace robobim
