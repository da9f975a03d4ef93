// The node-independent part of robobim/Deskew: one motion model per sensor
// frame fed by the pose, gimbal and IMU streams, sweeps held until the motion
// data covers them (or they waited max_wait), deskewing them in arrival
// order, and the statistics the node reports. ROS-free: the nodelet converts
// messages, supplies what needs TF and publishes.
#pragma once

#include "robobim/common/parameters.h"
#include "robobim/common/robot_model.h"
#include "robobim/deskew/deskewer.h"
#include "robobim/deskew/motion_model.h"

#include <chrono>
#include <deque>
#include <functional>
#include <map>
#include <tuple>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace robobim {
namespace deskew {

struct PipelineConfig {
  std::string target_frame = "odom";      // frame of the deskewed sweep (map once localisation runs)
  std::string pose_source = "odometry";   // odometry (nav_msgs/Odometry) | tf (target <- base)
  std::string time_field = "time";        // per-point time field
  std::string time_unit = "s";            // s | ms | us | ns
  std::string time_reference = "first";   // first | last | absolute
  std::string stamp_at = "first";         // output stamp: first | middle | last firing
  std::string on_bad_data = "drop";       // drop | partial
  std::string imu_mode = "sweep";         // sweep | interval
  std::string lidar_config;               // LiDAR timing table (group interval) when group_interval is unset
  double tf_sample_interval = 0.005;      // [s] pose_source tf: TF sampled this often over a sweep
  std::string base_frame = "base_link";
  std::string sensor_frame;      // "" = each cloud's frame_id (must be a URDF link)
  double max_wait = 0.1;         // [s] (the clock of push/process) a sweep waits for motion data
  int max_pending = 4;           // sweeps held while waiting
  bool publish_base = false;     // also deskew into base_link at the reference time
};

template <class Visit>
void forEachParameter(PipelineConfig& c, Visit&& v) {
  v("target_frame", c.target_frame);
  v("pose_source", c.pose_source);
  v("time_field", c.time_field);
  v("time_unit", c.time_unit);
  v("time_reference", c.time_reference);
  v("stamp_at", c.stamp_at);
  v("on_bad_data", c.on_bad_data);
  v("imu_mode", c.imu_mode);
  v("lidar_config", c.lidar_config);
  v("tf_sample_interval", c.tf_sample_interval);
  v("base_frame", c.base_frame);
  v("sensor_frame", c.sensor_frame);
  v("max_wait", c.max_wait);
  v("max_pending", c.max_pending);
  v("publish_base", c.publish_base);
}
template <class Visit>
void forEachParameter(DeskewConfig& c, Visit&& v) {
  v("keep_dropped_as_nan", c.keep_dropped_as_nan);
  v("max_sweep_duration", c.max_sweep_duration);
  v("knot_interval", c.knot_interval);
  v("check_monotone", c.check_monotone);
  v("rewrite_time", c.rewrite_time);
}
template <class Visit>
void forEachParameter(MotionConfig& c, Visit&& v) {
  v("pose_max_gap", c.pose_max_gap);
  v("gimbal_max_gap", c.gimbal_max_gap);
  v("pose_max_extrapolation", c.pose_max_extrapolation);
  v("gimbal_max_extrapolation", c.gimbal_max_extrapolation);
  v("use_imu", c.use_imu);
  v("gimbal_smoothing", c.gimbal_smoothing);
  v("imu_max_gap", c.imu_max_gap);
  v("buffer_duration", c.buffer_duration);
}

// Applies the string-valued choices of `c` (time_unit, time_reference,
// stamp_at, on_bad_data, imu_mode, pose_source) to the core configs and
// checks the numbers; returns "" or which value is not allowed and why.
std::string applyChoices(const PipelineConfig& c, DeskewConfig* deskew, MotionConfig* motion);
// The firing-group quantum [s] of a LiDAR timing table (config/sensors/
// vlp32c.yaml: timing_models.<timing>.group_us); throws naming the file.
double groupIntervalOf(const std::string& lidar_config);

// One sweep as received: the raw records (kept alive by `owner`), where the
// fields are, and when it arrived.
struct SweepInput {
  std::shared_ptr<const void> owner;
  CloudLayout layout;
  const std::uint8_t* data = nullptr;
  size_t bytes = 0;
  double stamp = 0;       // header stamp [s]
  std::string frame;      // header frame
  double arrival = 0;     // [s] same clock as process(now)
  std::chrono::steady_clock::time_point received;  // wall clock, for the latency figure
};

struct PipelineStats {
  uint64_t clouds_in = 0, clouds_out = 0, clouds_partial = 0, clouds_dropped = 0;
  uint64_t dropped_time = 0, dropped_motion = 0, dropped_layout = 0;
  uint64_t points_deskewed = 0, points_dropped = 0, points_invalid = 0;
  uint64_t odom_rejected = 0, joint_rejected = 0, imu_rejected = 0;
  double last_latency_ms = 0, max_latency_ms = 0, sum_latency_ms = 0;
  size_t last_groups = 0, last_knots = 0;
  std::string last_error;  // "dropped: ..." or "partial: ..."
};

class SweepPipeline {
 public:
  // Called for each sweep ready to deskew. It may fill the motion model's
  // poses (pose source TF) and its target correction; returns "" or why the
  // sweep cannot be deskewed (then it is dropped as missing motion data).
  using PrepareTarget = std::function<std::string(MotionModel* motion, const DeskewResult& prepared)>;
  // Output buffers for a sweep of `bytes` bytes: target frame and, when
  // publish_base, base frame (else nullptr). The node allocates its messages.
  using Allocate = std::function<void(const SweepInput& in, std::uint8_t** target, std::uint8_t** base)>;
  // A deskewed sweep: publish what was written into the allocated buffers.
  using Publish = std::function<void(const SweepInput& in, const DeskewResult& result)>;
  // True when the pose source (TF) covers true time t; unset: the odometry stream decides.
  using PoseCovered = std::function<bool(double t)>;

  SweepPipeline(RobotModel model, const DeskewConfig& deskew, const MotionConfig& motion,
                const PipelineConfig& config);
  void setHooks(PrepareTarget prepare, Allocate allocate, Publish publish, PoseCovered pose_covered = {});
  // Live changes (offsets, extrapolation bounds, use_imu, knots, max_wait, publish_base).
  void reconfigure(const DeskewConfig& deskew, const MotionConfig& motion, double max_wait, bool publish_base);

  const RobotModel& model() const { return model_; }
  const DeskewConfig& deskewConfig() const { return deskew_config_; }
  const MotionConfig& motionConfig() const { return motion_config_; }
  const PipelineConfig& config() const { return config_; }

  // Motion streams. Each returns "" or why the sample is ignored (counted).
  std::string addPose(double stamp, const Eigen::Isometry3d& target_T_base);
  std::string addGimbal(double stamp, double reading);
  // Angular velocity [rad/s] in `frame` (base_frame or a URDF link).
  std::string addImu(double stamp, const std::string& frame, const Eigen::Vector3d& w);

  // A new sweep: pass 1 at once. Returns "" or why it was dropped at once
  // (also reported through dropped()); a queue beyond max_pending drops the oldest.
  std::string push(SweepInput in, double now);
  // A sweep the node could not even describe (missing or mistyped field):
  // counted and reported as dropped.
  void reject(const SweepInput& in, const std::string& why);
  // Deskews the waiting sweeps in arrival order, each as soon as the motion
  // streams cover its last firing or when it has waited max_wait.
  void process(double now);

  size_t pending() const { return pending_.size(); }
  const PipelineStats& stats() const { return stats_; }
  uint64_t imuFallbacks() const;
  // The statistics as (name, value) lines for diagnostics.
  std::vector<std::pair<std::string, std::string>> report() const;
  // Every drop since the last call, for the node's log: (stamp, frame, why).
  std::vector<std::tuple<double, std::string, std::string>> takeDrops();
  // Partially deskewed sweeps since the last call: (deskewed, points, why).
  std::vector<std::tuple<size_t, size_t, std::string>> takePartials();

 private:
  struct Pending {
    SweepInput in;
    DeskewResult prepared;
  };
  MotionModel* motionFor(const std::string& frame, std::string* error);
  void deskew(Pending& job, MotionModel* motion);
  void drop(const SweepInput& in, const std::string& why, std::uint32_t causes);
  template <typename T>
  static void remember(std::deque<std::pair<double, T>>* history, double stamp, const T& value);

  RobotModel model_;
  DeskewConfig deskew_config_;
  MotionConfig motion_config_;
  PipelineConfig config_;
  Deskewer deskewer_;
  PrepareTarget prepare_;
  Allocate allocate_;
  Publish publish_;
  PoseCovered pose_covered_;
  std::map<std::string, std::unique_ptr<MotionModel>> motions_;
  // Short histories so that a motion model created later (first cloud of a
  // frame) starts with the samples already received.
  std::deque<std::pair<double, Eigen::Isometry3d>> pose_history_;
  std::deque<std::pair<double, double>> gimbal_history_;
  std::deque<std::pair<double, Eigen::Vector3d>> imu_history_;
  std::deque<Pending> pending_;
  const void* prepared_for_ = nullptr;  // the sweep the deskewer holds (pass 1)
  PipelineStats stats_;
  std::vector<std::tuple<double, std::string, std::string>> drops_;
  std::vector<std::tuple<size_t, size_t, std::string>> partials_;
};

}  // namespace deskew
}  // namespace robobim
