#include "robobim/ros/tf.h"

#include <cmath>

namespace robobim {
namespace ros_adapter {

geometry_msgs::TransformStamped lookupTransformNear(const tf2_ros::Buffer& buffer, const std::string& target,
                                                    const std::string& source, const ros::Time& t, double max_age) {
  if (buffer.canTransform(target, source, t)) return buffer.lookupTransform(target, source, t);
  geometry_msgs::TransformStamped tf = buffer.lookupTransform(target, source, ros::Time(0));
  if (std::abs((tf.header.stamp - t).toSec()) > max_age && !tf.header.stamp.isZero())
    throw tf2::ExtrapolationException("newest transform is " + std::to_string((t - tf.header.stamp).toSec()) +
                                      " s older than requested");
  return tf;
}

}  // namespace ros_adapter
}  // namespace robobim
