// robobim/CloudAccumulator: accumulates deskewed sweeps (deskew/points) into
// one voxel-thinned cloud in ~map_frame with bounded memory and writes it as
// PLY + PCD on the ~save service (std_srvs/Trigger) and on shutdown. While
// someone subscribes, the map is published on mapping/cloud every
// ~publish_interval seconds (rviz's "Accumulated scan").
#include "robobim/deskew/cloud_accumulator.h"
#include "robobim/ros/parameters.h"
#include "robobim/ros/point_cloud.h"

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <cstring>
#include <deque>
#include <memory>
#include <mutex>

namespace robobim {
namespace deskew {

class CloudAccumulatorNodelet : public nodelet::Nodelet {
 public:
  ~CloudAccumulatorNodelet() override {
    if (save_on_shutdown_ && map_) {
      std::string msg;
      save(&msg);  // logging may be gone already; the files are what matters
    }
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    double voxel = 0.02;
    int max_points = 20000000;
    pnh.param<std::string>("map_frame", map_frame_, "map");
    pnh.param("voxel", voxel, 0.02);
    pnh.param("max_points", max_points, 20000000);
    pnh.param<std::string>("ply_path", ply_path_, "");
    pnh.param<std::string>("pcd_path", pcd_path_, "");
    pnh.param("save_on_shutdown", save_on_shutdown_, true);
    pnh.param("every_n", every_n_, 1);
    pnh.param("time_fieldout", time_fieldout_, 1.0);
    double publish_interval = 2.0;
    pnh.param("publish_interval", publish_interval, 2.0);
    if (!(voxel > 0) || max_points <= 0 || every_n_ < 1) {
      NODELET_ERROR("CloudAccumulator: need voxel > 0, max_points > 0, every_n >= 1; not running");
      return;
    }
    map_.reset(new CloudAccumulator(voxel, static_cast<size_t>(max_points)));
    tf_buffer_.reset(new tf2_ros::Buffer(ros::Duration(60.0)));
    tf_listener_.reset(new tf2_ros::TransformListener(*tf_buffer_, nh));
    sub_ = nh.subscribe("deskew/points", 8, &CloudAccumulatorNodelet::onCloud, this);
    save_srv_ = pnh.advertiseService("save", &CloudAccumulatorNodelet::onSave, this);
    map_pub_ = nh.advertise<sensor_msgs::PointCloud2>("mapping/cloud", 1, /*latch=*/true);
    if (publish_interval > 0)
      publish_timer_ = nh.createWallTimer(ros::WallDuration(publish_interval),
                                          [this](const ros::WallTimerEvent&) { publishMap(); });
    timer_ = nh.createTimer(ros::Duration(0.05), [this](const ros::TimerEvent&) {
      std::lock_guard<std::mutex> l(mutex_);
      drain();
    });
    diagnostics_ = ros_adapter::makeDiagnostics(nh, pnh, getName(), "cloud_accumulator");
    diagnostics_.updater->add("CloudAccumulator", this, &CloudAccumulatorNodelet::diagnose);
    NODELET_INFO("CloudAccumulator: %s -> %s, voxel %.3f m, at most %d points%s%s", sub_.getTopic().c_str(),
                 map_frame_.c_str(), voxel, max_points, ply_path_.empty() ? "" : ", writes ",
                 ply_path_.c_str());
  }

  void onCloud(const sensor_msgs::PointCloud2ConstPtr& c) {
    std::lock_guard<std::mutex> l(mutex_);
    if (received_++ % every_n_ != 0) return;
    const ros_adapter::CloudView view(*c, {{"x", ros_adapter::kFloat32}, {"y", ros_adapter::kFloat32},
                                           {"z", ros_adapter::kFloat32}});
    if (!view.ok()) {
      NODELET_ERROR_THROTTLE(5.0, "CloudAccumulator: %s; cloud ignored", view.error().c_str());
      ++rejected_;
      return;
    }
    pending_.push_back(c);
    while (pending_.size() > 20) {
      pending_.pop_front();
      ++rejected_;
      NODELET_ERROR_THROTTLE(5.0, "CloudAccumulator: no transform %s <- cloud frame for 20 clouds; "
                             "dropping the oldest", map_frame_.c_str());
    }
    drain();
  }

  // Adds the waiting clouds whose transform into map_frame is known.
  void drain() {
    while (!pending_.empty()) {
      const auto& c = pending_.front();
      geometry_msgs::TransformStamped tf;
      try {
        tf = tf_buffer_->lookupTransform(map_frame_, c->header.frame_id, c->header.stamp);
      } catch (const tf2::TransformException& e) {
        if ((ros::Time::now() - c->header.stamp).toSec() < time_fieldout_) return;  // wait for TF
        NODELET_ERROR_THROTTLE(5.0, "CloudAccumulator: %s; cloud stamped %.3f skipped", e.what(),
                               c->header.stamp.toSec());
        ++rejected_;
        pending_.pop_front();
        continue;
      }
      namespace ra = ros_adapter;
      const ra::CloudView v(*c, {{"x", ra::kFloat32}, {"y", ra::kFloat32}, {"z", ra::kFloat32},
                                 {"intensity", ra::kAnyNumeric, false}, {"time", ra::kAnyNumeric, false},
                                 {"ring", ra::kAnyNumeric, false}});
      // Optional fields are used in the one type the accumulator reads: time
      // (float32 s after the stamp) and ring (uint16) give each voxel its first
      // point's, for the survey exports (docs/bim.md).
      const auto offsetIf = [&v](const char* name, uint8_t datatype) {
        const ra::CloudField* f = v.field(name);
        return f && f->datatype == datatype ? static_cast<int>(f->offset) : -1;
      };
      const int intensity = offsetIf("intensity", sensor_msgs::PointField::FLOAT32);
      const int time = offsetIf("time", sensor_msgs::PointField::FLOAT32);
      const int ring = offsetIf("ring", sensor_msgs::PointField::UINT16);
      for (uint32_t row = 0; row < c->height; ++row)
        map_->add(c->data.data() + static_cast<size_t>(row) * c->row_step, c->width, c->point_step,
                  v.field("x")->offset, v.field("y")->offset, v.field("z")->offset, intensity, time, ring,
                  c->header.stamp.toSec(), tf2::transformToEigen(tf));
      ++clouds_;
      if (map_->full() && !warned_full_) {
        NODELET_WARN("CloudAccumulator: map holds max_points = %zu voxels; new voxels are refused", map_->size());
        warned_full_ = true;
      }
      pending_.pop_front();
    }
  }

  void publishMap() {
    if (map_pub_.getNumSubscribers() == 0) return;
    sensor_msgs::PointCloud2Ptr m(new sensor_msgs::PointCloud2);
    std::vector<CloudAccumulator::Point> pts;
    {
      std::lock_guard<std::mutex> l(mutex_);
      pts = map_->points();
    }
    m->header.stamp = ros::Time::now();
    m->header.frame_id = map_frame_;
    ros_adapter::setFloat32Layout(m.get(), {"x", "y", "z", "intensity"}, pts.size());
    std::memcpy(m->data.data(), pts.data(), m->data.size());
    map_pub_.publish(m);
  }

  bool save(std::string* message) {
    std::lock_guard<std::mutex> l(mutex_);
    if (ply_path_.empty() && pcd_path_.empty()) {
      *message = "no ~ply_path or ~pcd_path set";
      return false;
    }
    try {
      if (!ply_path_.empty()) map_->writePly(ply_path_);
      if (!pcd_path_.empty()) map_->writePcd(pcd_path_);
    } catch (const std::exception& e) {
      *message = e.what();
      return false;
    }
    *message = "wrote " + std::to_string(map_->size()) + " points to " + ply_path_ +
               (pcd_path_.empty() ? "" : " and " + pcd_path_);
    return true;
  }

  bool onSave(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    res.success = save(&res.message);
    if (res.success) NODELET_INFO("CloudAccumulator: %s", res.message.c_str());
    else NODELET_ERROR("CloudAccumulator: save failed: %s", res.message.c_str());
    return true;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& s) {
    std::lock_guard<std::mutex> l(mutex_);
    if (map_->full()) s.summary(diagnostic_msgs::DiagnosticStatus::WARN, "map full: new voxels refused");
    else if (clouds_ == 0) s.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no cloud accumulated yet");
    else s.summary(diagnostic_msgs::DiagnosticStatus::OK, "accumulating");
    s.add("clouds accumulated", clouds_);
    s.add("clouds rejected", rejected_);
    s.add("points in map", map_->size());
    s.add("points merged", map_->added());
    s.add("points refused (full)", map_->refused());
    s.add("voxel [m]", map_->voxel());
  }

  std::string map_frame_, ply_path_, pcd_path_;
  bool save_on_shutdown_ = true, warned_full_ = false;
  int every_n_ = 1;
  double time_fieldout_ = 1.0;
  uint64_t received_ = 0, clouds_ = 0, rejected_ = 0;
  std::unique_ptr<CloudAccumulator> map_;
  std::deque<sensor_msgs::PointCloud2ConstPtr> pending_;
  std::mutex mutex_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Subscriber sub_;
  ros::ServiceServer save_srv_;
  ros::Publisher map_pub_;
  ros::Timer timer_;
  ros::WallTimer publish_timer_;
  ros_adapter::Diagnostics diagnostics_;
};

}  // namespace deskew
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::deskew::CloudAccumulatorNodelet, nodelet::Nodelet)
