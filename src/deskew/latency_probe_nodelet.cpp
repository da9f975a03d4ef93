// robobim/DeskewLatencyProbe (benchmark tool, `scripts/bench deskew`): in the
// same nodelet manager as robobim/Deskew, publishes analytic 600 RPM VLP-32C
// sweeps with the odometry, gimbal and IMU streams that cover them, and
// measures the wall time from publishing a cloud to receiving its deskewed
// version (publisher -> deskew nodelet -> subscriber, zero copy). Writes a
// JSON summary to ~result_file after ~clouds sweeps.
#include "robobim/common/file_io.h"
#include "robobim/common/robot_model.h"
#include "robobim/deskew/sensor_chain.h"
#include "robobim/deskew/synthetic_sweep.h"
#include "robobim/ros/point_cloud.h"
#include "robobim/ros/robot.h"

#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_eigen/tf2_eigen.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <sstream>
#include <map>
#include <mutex>

namespace robobim {
namespace deskew {

class DeskewLatencyProbeNodelet : public nodelet::Nodelet {
 private:
  static Eigen::Isometry3d base(double t) {
    const double v = 1.0, w = 0.5, yaw = w * t;
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.translation() = Eigen::Vector3d(v / w * std::sin(yaw), -v / w * (std::cos(yaw) - 1.0), 0);
    p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    return p;
  }
  static double beta(double t) { return 0.5 * std::sin(0.5236 / 0.5 * t); }

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string lidar_config;
    pnh.param<std::string>("lidar_config", lidar_config, "");
    pnh.param<std::string>("result_file", result_file_, "");
    pnh.param("clouds", clouds_, 100);
    double rate = 10.0;
    pnh.param("rate", rate, 10.0);
    try {
      const RobotModel model = ros_adapter::loadRobotModel(nh, pnh);
      const SensorChain chain = SensorChain::fromRobotModel(model, "velodyne");
      const SyntheticSweep s = makeSweep(LidarTiming::fromYaml(lidar_config), boxRoom(-8, 12, -6, 7, 3), 0.0,
                                         [&](double t) { return base(t) * chain.baseTSensor(beta(t)); });
      points_ = s.points;
    } catch (const std::exception& e) {
      NODELET_ERROR("DeskewLatencyProbe: %s", e.what());
      return;
    }
    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("velodyne_points", 2);
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("odom", 100);
    joint_pub_ = nh.advertise<sensor_msgs::JointState>("gimbal/joint_states", 400);
    imu_pub_ = nh.advertise<sensor_msgs::Imu>("imu/data", 800);
    sub_ = nh.subscribe("deskew/points", 4, &DeskewLatencyProbeNodelet::onDeskewed, this);
    timer_ = nh.createWallTimer(ros::WallDuration(1.0 / rate), &DeskewLatencyProbeNodelet::tick, this);
    NODELET_INFO("DeskewLatencyProbe: %zu points per sweep, %d sweeps at %.1f Hz", points_.size(), clouds_, rate);
  }

  void publishMotionUntil(double t_end) {
    if (last_motion_ == 0) last_motion_ = t_end - 0.5;  // first burst within the subscriber queues
    for (double t = last_motion_ + 0.001; t <= t_end; t += 0.001) {
      const long ms = std::lround(t * 1000);
      const double ts = ms / 1000.0;
      if (ms % 20 == 0) {
        nav_msgs::OdometryPtr o(new nav_msgs::Odometry);
        o->header.stamp = ros::Time(ts);
        o->header.frame_id = "odom";
        o->child_frame_id = "base_link";
        o->pose.pose = tf2::toMsg(base(ts));
        odom_pub_.publish(o);
      }
      if (ms % 5 == 0) {
        sensor_msgs::JointStatePtr j(new sensor_msgs::JointState);
        j->header.stamp = ros::Time(ts);
        j->name = {"gimbal_joint"};
        j->position = {beta(ts)};
        joint_pub_.publish(j);
      }
      if (ms % 5 == 2) {
        sensor_msgs::ImuPtr m(new sensor_msgs::Imu);
        m->header.stamp = ros::Time(ts);
        m->header.frame_id = "base_link";
        m->angular_velocity.z = 0.5;
        imu_pub_.publish(m);
      }
      last_motion_ = ts;
    }
  }

  void tick(const ros::WallTimerEvent&) {
    if (sent_ >= clouds_ || points_.empty()) return;
    const double stamp = std::floor(ros::Time::now().toSec() * 10) / 10 - 0.2;  // a finished revolution
    publishMotionUntil(stamp + 0.15);
    sensor_msgs::PointCloud2Ptr c(new sensor_msgs::PointCloud2);
    c->header.stamp = ros::Time(stamp);
    c->header.frame_id = "velodyne";
    // VelodynePoint is the Aligned PointXYZIRT record (ring at kVelodyneRingOffset).
    ros_adapter::setXyzirtLayout(c.get(), ros_adapter::XyzirtLayout::Aligned, points_.size());
    std::memcpy(c->data.data(), points_.data(), c->data.size());
    ros::WallDuration(0.01).sleep();  // let the motion samples land first
    {
      std::lock_guard<std::mutex> l(mutex_);
      sent_at_[stamp] = std::chrono::steady_clock::now();
    }
    cloud_pub_.publish(c);
    ++sent_;
  }

  void onDeskewed(const sensor_msgs::PointCloud2ConstPtr& m) {
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> l(mutex_);
    auto it = sent_at_.find(m->header.stamp.toSec());
    if (it == sent_at_.end()) {
      // Stamped at the first firing = the input stamp (stamp_at: first).
      for (auto j = sent_at_.begin(); j != sent_at_.end(); ++j)
        if (std::abs(j->first - m->header.stamp.toSec()) < 1e-6) it = j;
      if (it == sent_at_.end()) return;
    }
    latencies_.push_back(std::chrono::duration<double, std::milli>(now - it->second).count());
    sent_at_.erase(it);
    if (static_cast<int>(latencies_.size()) + 3 >= clouds_ && !written_) writeResult();
  }

  void writeResult() {
    written_ = true;
    std::vector<double> v = latencies_;
    if (v.size() > 5) v.erase(v.begin(), v.begin() + 5);  // warm-up (buffers grow, caches)
    std::sort(v.begin(), v.end());
    const double median = v[v.size() / 2], p95 = v[std::min(v.size() - 1, v.size() * 95 / 100)];
    NODELET_INFO("DeskewLatencyProbe: %zu clouds, latency median %.3f ms, p95 %.3f ms, max %.3f ms", v.size(),
                 median, p95, v.back());
    if (result_file_.empty()) return;
    std::ostringstream out;
    out << "{\"clouds\": " << v.size() << ", \"points\": " << points_.size() << ", \"median_ms\": " << median
        << ", \"p95_ms\": " << p95 << ", \"min_ms\": " << v.front() << ", \"max_ms\": " << v.back() << "}\n";
    writeFileAtomic(result_file_, out.str());
  }

  std::vector<VelodynePoint> points_;
  std::string result_file_;
  int clouds_ = 100, sent_ = 0;
  double last_motion_ = 0;
  bool written_ = false;
  std::mutex mutex_;
  std::map<double, std::chrono::steady_clock::time_point> sent_at_;
  std::vector<double> latencies_;
  ros::Publisher cloud_pub_, odom_pub_, joint_pub_, imu_pub_;
  ros::Subscriber sub_;
  ros::WallTimer timer_;
};

}  // namespace deskew
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::deskew::DeskewLatencyProbeNodelet, nodelet::Nodelet)
