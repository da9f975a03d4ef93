// robobim/Deskew: gimbal-aware per-point motion compensation of LiDAR sweeps.
//
// Subscribes (relative names, remap as needed):
//   velodyne_points       sensor_msgs/PointCloud2   one revolution, fields x y z [ring] <time_field>
//   gimbal/joint_states   sensor_msgs/JointState    the gimbal joint (>= 200 Hz)
//   odom                  nav_msgs/Odometry         pose_source: odometry (frame -> base_frame)
//   imu/data              sensor_msgs/Imu           optional: refines rotation between poses
// Publishes:
//   deskew/points         the sweep in target_frame, stamped at the reference time
//   deskew/points_base    (publish_base) the sweep in base_frame at the reference time
// The thin ROS layer: parameters, message conversion, TF, diagnostics. The
// work (motion streams, waiting, deskewing) is robobim::deskew::SweepPipeline.
#include "robobim/deskew/sweep_pipeline.h"
#include "robobim/ros/conversions.h"
#include "robobim/ros/parameters.h"
#include "robobim/ros/point_cloud.h"
#include "robobim/ros/robot.h"
#include "robobim/ros/tf.h"
#include "robobim/DeskewConfig.h"

#include <dynamic_reconfigure/server.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <memory>
#include <mutex>

namespace robobim {
namespace deskew {

namespace ra = ros_adapter;
using ReconfigureConfig = robobim::DeskewConfig;  // generated from cfg/Deskew.cfg

class DeskewNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try {
      pipeline_.reset(new SweepPipeline(makePipeline(nh, pnh)));
    } catch (const std::exception& e) {
      NODELET_FATAL("Deskew: %s; not running", e.what());
      return;  // inert: no subscriptions
    }
    const PipelineConfig& pc = pipeline_->config();
    pipeline_->setHooks([this](MotionModel* m, const DeskewResult& r) { return prepareTarget(m, r); },
                        [this](const SweepInput& in, std::uint8_t** t, std::uint8_t** b) { allocate(in, t, b); },
                        [this](const SweepInput&, const DeskewResult& r) { publish(r); },
                        pc.pose_source == "tf" ? SweepPipeline::PoseCovered([this](double t) {
                          return tf_buffer_->canTransform(target_frame_, base_frame_, ros::Time(t));
                        })
                                               : SweepPipeline::PoseCovered());
    pub_points_ = nh.advertise<sensor_msgs::PointCloud2>("deskew/points", 4);
    pub_base_ = nh.advertise<sensor_msgs::PointCloud2>("deskew/points_base", 4);
    const auto hints = ros::TransportHints().tcpNoDelay();
    sub_cloud_ = nh.subscribe("velodyne_points", 4, &DeskewNodelet::onCloud, this, hints);
    sub_joint_ = nh.subscribe("gimbal/joint_states", 200, &DeskewNodelet::onJointState, this, hints);
    if (pc.pose_source == "odometry")
      sub_odom_ = nh.subscribe("odom", 200, &DeskewNodelet::onOdometry, this, hints);
    sub_imu_ = nh.subscribe("imu/data", 400, &DeskewNodelet::onImu, this, hints);
    tf_buffer_.reset(new tf2_ros::Buffer(ros::Duration(30.0)));
    tf_listener_.reset(new tf2_ros::TransformListener(*tf_buffer_, nh));
    diagnostics_ = ra::makeDiagnostics(nh, pnh, getName(), "deskew");
    diagnostics_.updater->add("Deskew", this, &DeskewNodelet::diagnose);
    wait_timer_ = nh.createTimer(ros::Duration(0.02), [this](const ros::TimerEvent&) {
      std::lock_guard<std::mutex> lock(mutex_);
      pipeline_->process(ros::Time::now().toSec());
      logProblems();
    });
    reconfigure_.reset(new dynamic_reconfigure::Server<ReconfigureConfig>(reconfigure_mutex_, pnh));
    reconfigure_->setCallback([this](ReconfigureConfig& cfg, uint32_t) { onReconfigure(cfg); });
    NODELET_INFO("Deskew: %s -> %s (target %s, poses from %s, gimbal joint '%s', %s, knots %.2f ms; %s)",
                 sub_cloud_.getTopic().c_str(), pub_points_.getTopic().c_str(), target_frame_.c_str(),
                 pc.pose_source == "tf" ? "TF" : sub_odom_.getTopic().c_str(), gimbal_joint_.c_str(),
                 pc.sensor_frame.empty() ? "sensor frame from the cloud" : pc.sensor_frame.c_str(),
                 pipeline_->deskewConfig().knot_interval * 1e3, robot_description_.c_str());
  }

  // Parameters: every default is the structs' (sweep_pipeline.h); the offsets
  // come from explicit parameters, else ~calibration_file, else 0.
  SweepPipeline makePipeline(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    const ra::LoadedRobot robot = ra::loadRobot(nh, pnh);
    robot_description_ = robot.describe();
    PipelineConfig pc;
    DeskewConfig dc;
    MotionConfig mc;
    ra::loadConfig(pnh, &pc);
    ra::loadConfig(pnh, &dc);
    ra::loadConfig(pnh, &mc);
    if (!pnh.getParam("group_interval", dc.group_interval))  // else the LiDAR's timing table
      dc.group_interval = groupIntervalOf(pc.lidar_config);
    const std::string bad = applyChoices(pc, &dc, &mc);
    if (!bad.empty()) throw std::runtime_error(bad);
    const CalibrationFile& cal = robot.calibration;
    auto offset = [&](const char* name, double from_calibration) {
      double v = from_calibration;
      pnh.param(name, v, from_calibration);
      pnh.setParam(name, v);  // so dynamic_reconfigure starts from it
      return v;
    };
    mc.gimbal_time_offset = offset("gimbal_time_offset", cal.timeOffset("gimbal"));
    mc.gimbal_zero_offset = offset("gimbal_zero_offset", cal.gimbal_zero_offset.value_or(0.0));
    dc.lidar_time_offset = offset("lidar_time_offset", cal.timeOffset("velodyne_points"));
    mc.pose_time_offset = offset("pose_time_offset", cal.timeOffset("wheel_odom"));
    mc.imu_time_offset = offset("imu_time_offset", cal.timeOffset("imu"));
    target_frame_ = pc.target_frame;
    base_frame_ = pc.base_frame;
    time_field_ = pc.time_field;
    tf_sample_interval_ = pc.tf_sample_interval;
    gimbal_joint_ = robot.model.gimbal().joint;
    return SweepPipeline(robot.model, dc, mc, pc);
  }

  void onReconfigure(ReconfigureConfig& cfg) {
    std::lock_guard<std::mutex> lock(mutex_);
    DeskewConfig c = pipeline_->deskewConfig();
    parseStampAt(cfg.stamp_at, &c.stamp_at);
    parseOnBadData(cfg.on_bad_data, &c.on_bad_data);
    c.keep_dropped_as_nan = cfg.keep_dropped_as_nan;
    c.knot_interval = cfg.knot_interval;
    c.lidar_time_offset = cfg.lidar_time_offset;
    MotionConfig m = pipeline_->motionConfig();
    m.gimbal_time_offset = cfg.gimbal_time_offset;
    m.gimbal_zero_offset = cfg.gimbal_zero_offset;
    m.pose_time_offset = cfg.pose_time_offset;
    m.imu_time_offset = cfg.imu_time_offset;
    m.pose_max_extrapolation = cfg.pose_max_extrapolation;
    m.gimbal_max_extrapolation = cfg.gimbal_max_extrapolation;
    m.use_imu = cfg.use_imu;
    pipeline_->reconfigure(c, m, cfg.max_wait, cfg.publish_base);
  }

  // ------------------------------------------------------------ motion streams
  void onOdometry(const nav_msgs::OdometryConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!msg->child_frame_id.empty() && msg->child_frame_id != base_frame_) {
      NODELET_ERROR_THROTTLE(5.0, "Deskew: odometry child_frame_id '%s' is not base_frame '%s'; ignored",
                             msg->child_frame_id.c_str(), base_frame_.c_str());
      return;
    }
    odom_frame_ = msg->header.frame_id;
    const std::string why = pipeline_->addPose(msg->header.stamp.toSec(), ra::toEigen(msg->pose.pose));
    if (!why.empty()) NODELET_WARN_THROTTLE(5.0, "Deskew: %s; ignored", why.c_str());
    process();
  }

  void onJointState(const sensor_msgs::JointStateConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    size_t i = 0;
    while (i < msg->name.size() && msg->name[i] != gimbal_joint_) ++i;
    if (i == msg->name.size()) return;  // another joint's state
    const double position = i < msg->position.size() ? msg->position[i] : std::nan("");
    const std::string why = pipeline_->addGimbal(msg->header.stamp.toSec(), position);
    if (!why.empty()) NODELET_ERROR_THROTTLE(5.0, "Deskew: '%s': %s; ignored", gimbal_joint_.c_str(), why.c_str());
    process();
  }

  void onImu(const sensor_msgs::ImuConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    const Eigen::Vector3d w(msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z);
    const std::string why = pipeline_->addImu(msg->header.stamp.toSec(), msg->header.frame_id, w);
    if (!why.empty()) NODELET_ERROR_THROTTLE(5.0, "Deskew: %s", why.c_str());
  }

  // ----------------------------------------------------------------- clouds
  void onCloud(const sensor_msgs::PointCloud2ConstPtr& cloud) {
    SweepInput in;
    in.received = std::chrono::steady_clock::now();
    in.owner = std::shared_ptr<const void>(cloud.get(), [cloud](const void*) {});
    in.data = cloud->data.data();
    in.bytes = cloud->data.size();
    in.stamp = cloud->header.stamp.toSec();
    in.frame = cloud->header.frame_id;
    in.arrival = ros::Time::now().toSec();
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string error = ra::toCloudLayout(*cloud, time_field_, &in.layout);
    if (!error.empty()) pipeline_->reject(in, error);
    else pipeline_->push(std::move(in), ros::Time::now().toSec());
    logProblems();
  }

  void process() {
    pipeline_->process(ros::Time::now().toSec());
    logProblems();
  }

  void allocate(const SweepInput& in, std::uint8_t** target, std::uint8_t** base) {
    const auto& src = *static_cast<const sensor_msgs::PointCloud2*>(in.owner.get());
    out_ = ra::cloudLike(src, target_frame_);
    *target = out_->data.data();
    out_base_ = base ? ra::cloudLike(src, base_frame_) : nullptr;
    if (base) *base = out_base_->data.data();
    in_bytes_ = src.data.size();
  }

  void publish(const DeskewResult& r) {
    for (const auto& o : {out_, out_base_}) {
      if (!o) continue;
      o->header.stamp = ros::Time(r.t_ref);
      o->width = r.out_width;
      o->height = r.out_height;
      o->row_step = r.out_row_step;
      o->data.resize(r.out_bytes);
      // Dense when no NaN was passed through or written for a dropped point.
      o->is_dense = r.invalid == 0 && (r.dropped == 0 || r.out_bytes < in_bytes_);
    }
    pub_points_.publish(out_);
    if (out_base_ && r.base_written) pub_base_.publish(out_base_);
    last_age_ = (ros::Time::now() - ros::Time(r.t_last)).toSec();
  }

  // Fills the pose stream from TF for pose_source tf, and the correction
  // target <- odometry frame when the odometry is not in target_frame.
  std::string prepareTarget(MotionModel* motion, const DeskewResult& r) {
    try {
      if (pipeline_->config().pose_source == "tf") {
        motion->clearPoses();
        motion->setTargetCorrection(Eigen::Isometry3d::Identity());
        const double off = pipeline_->motionConfig().pose_time_offset;
        const double a = r.t_first - 2 * tf_sample_interval_, b = r.t_last + 2 * tf_sample_interval_;
        const int n = static_cast<int>(std::ceil((b - a) / tf_sample_interval_));
        for (int i = 0; i <= n; ++i) {
          const ros::Time t(a + (b - a) * i / n + off);
          if (!tf_buffer_->canTransform(target_frame_, base_frame_, t)) continue;
          motion->addPose(t.toSec(), tf2::transformToEigen(tf_buffer_->lookupTransform(target_frame_, base_frame_, t)));
        }
        return "";  // coverage problems are the deskewer's to report, per point
      }
      if (odom_frame_.empty() || odom_frame_ == target_frame_) {
        motion->setTargetCorrection(Eigen::Isometry3d::Identity());
        return "";
      }
      // target <- odometry frame (e.g. map <- odom from SLAM) at the sweep; it
      // moves slowly, so the newest one within 1 s serves when SLAM has not
      // published for this instant yet.
      const auto tf = ra::lookupTransformNear(*tf_buffer_, target_frame_, odom_frame_, ros::Time(r.t_first), 1.0);
      motion->setTargetCorrection(tf2::transformToEigen(tf));
      return "";
    } catch (const tf2::TransformException& e) {
      return "no transform " + target_frame_ + " <- " +
             (pipeline_->config().pose_source == "tf" ? base_frame_ : odom_frame_) + ": " + e.what();
    }
  }

  void logProblems() {
    for (const auto& d : pipeline_->takeDrops()) {
      last_problem_time_ = ros::WallTime::now();
      NODELET_ERROR_THROTTLE(5.0, "Deskew: dropped cloud stamped %.6f (frame '%s'): %s", std::get<0>(d),
                             std::get<1>(d).c_str(), std::get<2>(d).c_str());
    }
    for (const auto& p : pipeline_->takePartials()) {
      last_problem_time_ = ros::WallTime::now();
      NODELET_ERROR_THROTTLE(5.0, "Deskew: published a partially deskewed cloud (%zu of %zu points): %s",
                             std::get<0>(p), std::get<1>(p), std::get<2>(p).c_str());
    }
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& s) {
    std::lock_guard<std::mutex> lock(mutex_);
    const PipelineStats& st = pipeline_->stats();
    const bool recent = !st.last_error.empty() && (ros::WallTime::now() - last_problem_time_).toSec() < 5.0;
    if (st.clouds_in == 0) s.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no cloud received yet");
    else if (recent && st.last_error.rfind("dropped", 0) == 0) s.summary(diagnostic_msgs::DiagnosticStatus::ERROR, st.last_error);
    else if (recent) s.summary(diagnostic_msgs::DiagnosticStatus::WARN, st.last_error);
    else s.summary(diagnostic_msgs::DiagnosticStatus::OK, "deskewing");
    for (const auto& kv : pipeline_->report()) s.add(kv.first, kv.second);
    s.add("age of last sweep end at publish [s]", last_age_);
  }

  std::unique_ptr<SweepPipeline> pipeline_;
  std::string target_frame_, base_frame_, time_field_, gimbal_joint_, odom_frame_, robot_description_;
  double tf_sample_interval_ = 0.005, last_age_ = 0;
  size_t in_bytes_ = 0;
  sensor_msgs::PointCloud2Ptr out_, out_base_;  // the sweep being written
  ros::WallTime last_problem_time_;
  std::mutex mutex_;
  ros::Subscriber sub_cloud_, sub_joint_, sub_odom_, sub_imu_;
  ros::Publisher pub_points_, pub_base_;
  ros::Timer wait_timer_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ra::Diagnostics diagnostics_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<ReconfigureConfig>> reconfigure_;
};

}  // namespace deskew
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::deskew::DeskewNodelet, nodelet::Nodelet)
