// TF helpers the nodelets share.
#pragma once

#include <geometry_msgs/TransformStamped.h>
#include <ros/time.h>
#include <tf2_ros/buffer.h>

#include <string>

namespace robobim {
namespace ros_adapter {

// target <- source at t; when TF has nothing for t yet, the newest transform
// if it is at most max_age older (a slowly moving correction such as
// map <- odom from SLAM). Throws tf2::TransformException otherwise.
geometry_msgs::TransformStamped lookupTransformNear(const tf2_ros::Buffer& buffer, const std::string& target,
                                                    const std::string& source, const ros::Time& t, double max_age);

}  // namespace ros_adapter
}  // namespace robobim
