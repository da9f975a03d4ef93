#include "robobim/deskew/sweep_pipeline.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace robobim {
namespace deskew {

std::string applyChoices(const PipelineConfig& c, DeskewConfig* d, MotionConfig* m) {
  if (c.pose_source != "odometry" && c.pose_source != "tf")
    return "~pose_source must be 'odometry' or 'tf', got '" + c.pose_source + "'";
  if (!parseTimeUnit(c.time_unit, &d->time_unit) || !parseTimeReference(c.time_reference, &d->time_reference) ||
      !parseStampAt(c.stamp_at, &d->stamp_at) || !parseOnBadData(c.on_bad_data, &d->on_bad_data))
    return "bad parameter: time_unit '" + c.time_unit + "' (s|ms|us|ns), time_reference '" + c.time_reference +
           "' (first|last|absolute), stamp_at '" + c.stamp_at + "' (first|middle|last), on_bad_data '" +
           c.on_bad_data + "' (drop|partial)";
  if (c.imu_mode == "sweep") m->imu_mode = MotionConfig::ImuMode::Sweep;
  else if (c.imu_mode == "interval") m->imu_mode = MotionConfig::ImuMode::Interval;
  else return "~imu_mode must be 'sweep' or 'interval', got '" + c.imu_mode + "'";
  if (!(d->group_interval > 0) || !(d->max_sweep_duration > 0) || d->knot_interval < 0)
    return "need group_interval > 0, max_sweep_duration > 0, knot_interval >= 0";
  return "";
}

double groupIntervalOf(const std::string& lidar_config) {
  if (lidar_config.empty())
    throw std::runtime_error("set ~group_interval or ~lidar_config (config/sensors/vlp32c.yaml)");
  try {
    const YAML::Node y = YAML::LoadFile(lidar_config);
    return y["timing_models"][y["timing"].as<std::string>()]["group_us"].as<double>() * 1e-6;
  } catch (const std::exception& e) {
    throw std::runtime_error("~lidar_config '" + lidar_config + "': cannot read timing_models.<timing>.group_us (" +
                             e.what() + ")");
  }
}

SweepPipeline::SweepPipeline(RobotModel model, const DeskewConfig& deskew, const MotionConfig& motion,
                             const PipelineConfig& config)
    : model_(std::move(model)), deskew_config_(deskew), motion_config_(motion), config_(config),
      deskewer_(deskew) {
  config_.max_pending = std::max(1, config_.max_pending);
}

void SweepPipeline::setHooks(PrepareTarget prepare, Allocate allocate, Publish publish, PoseCovered pose_covered) {
  prepare_ = std::move(prepare);
  allocate_ = std::move(allocate);
  publish_ = std::move(publish);
  pose_covered_ = std::move(pose_covered);
}

void SweepPipeline::reconfigure(const DeskewConfig& deskew, const MotionConfig& motion, double max_wait,
                                bool publish_base) {
  deskew_config_ = deskew;
  deskewer_.setConfig(deskew);
  motion_config_ = motion;
  for (auto& kv : motions_) kv.second->setConfig(motion);
  config_.max_wait = max_wait;
  config_.publish_base = publish_base;
}

template <typename T>
void SweepPipeline::remember(std::deque<std::pair<double, T>>* history, double stamp, const T& value) {
  history->emplace_back(stamp, value);
  while (history->size() > 2 && history->front().first < stamp - 2.0) history->pop_front();
}

std::string SweepPipeline::addPose(double stamp, const Eigen::Isometry3d& pose) {
  if (!pose.matrix().allFinite() || !std::isfinite(stamp) ||
      (!pose_history_.empty() && stamp <= pose_history_.back().first)) {
    ++stats_.odom_rejected;
    return "odometry sample at " + std::to_string(stamp) + " is not finite or not newer than the previous one";
  }
  remember(&pose_history_, stamp, pose);
  for (auto& kv : motions_) kv.second->addPose(stamp, pose);
  return "";
}

std::string SweepPipeline::addGimbal(double stamp, double reading) {
  if (!std::isfinite(reading) || !(stamp > 0)) {
    ++stats_.joint_rejected;
    return "gimbal joint state has no finite position or no stamp";
  }
  if (!gimbal_history_.empty() && stamp <= gimbal_history_.back().first) {
    ++stats_.joint_rejected;
    return "joint state at " + std::to_string(stamp) + " is not newer than the previous one";
  }
  remember(&gimbal_history_, stamp, reading);
  for (auto& kv : motions_) kv.second->addGimbalReading(stamp, reading);
  return "";
}

std::string SweepPipeline::addImu(double stamp, const std::string& frame, const Eigen::Vector3d& w) {
  if (!motion_config_.use_imu) return "";
  Eigen::Matrix3d base_R_imu = Eigen::Matrix3d::Identity();
  if (frame != config_.base_frame) {
    if (!model_.hasLink(frame)) {
      ++stats_.imu_rejected;
      return "IMU frame '" + frame + "' is not a link of the robot model; IMU ignored";
    }
    base_R_imu = model_.linkPose(frame).linear();
  }
  if (!w.allFinite() || (!imu_history_.empty() && stamp <= imu_history_.back().first)) {
    ++stats_.imu_rejected;
    return "";  // quietly: a late or broken gyro sample only costs the refinement
  }
  const Eigen::Vector3d w_base = base_R_imu * w;
  remember(&imu_history_, stamp, w_base);
  for (auto& kv : motions_) kv.second->addAngularVelocity(stamp, w_base);
  return "";
}

MotionModel* SweepPipeline::motionFor(const std::string& frame, std::string* error) {
  auto it = motions_.find(frame);
  if (it != motions_.end()) return it->second.get();
  try {
    std::unique_ptr<MotionModel> m(new MotionModel(SensorChain::fromRobotModel(model_, frame), motion_config_));
    for (const auto& p : pose_history_) m->addPose(p.first, p.second);
    for (const auto& g : gimbal_history_) m->addGimbalReading(g.first, g.second);
    for (const auto& w : imu_history_) m->addAngularVelocity(w.first, w.second);
    MotionModel* raw = m.get();
    motions_[frame] = std::move(m);
    return raw;
  } catch (const std::exception& e) {
    *error = e.what();
    return nullptr;
  }
}

void SweepPipeline::reject(const SweepInput& in, const std::string& why) {
  ++stats_.clouds_in;
  drop(in, why, 0);
}

std::string SweepPipeline::push(SweepInput in, double now) {
  ++stats_.clouds_in;
  DeskewResult r;
  // A layout the core cannot read is reported like the node's own field
  // checks (no cause bit): it is the sender's format, not the data.
  std::string error = Deskewer::checkLayout(in.layout, in.bytes);
  if (error.empty() && !deskewer_.prepare(in.layout, in.data, in.bytes, in.stamp, &r)) error = r.error;
  if (!error.empty()) {
    drop(in, error, r.causes);
    return error;
  }
  prepared_for_ = in.owner.get();
  pending_.push_back({std::move(in), r});
  while (pending_.size() > static_cast<size_t>(config_.max_pending)) {
    drop(pending_.front().in,
         "more than " + std::to_string(config_.max_pending) +
             " clouds waiting for motion data (is the pose or gimbal stream running?)",
         0);
    pending_.pop_front();
  }
  process(now);
  return "";
}

void SweepPipeline::process(double now) {
  while (!pending_.empty()) {
    Pending& p = pending_.front();
    const std::string frame = config_.sensor_frame.empty() ? p.in.frame : config_.sensor_frame;
    std::string error;
    MotionModel* motion = motionFor(frame, &error);
    if (!motion) {
      drop(p.in, error, kCauseLayout);
      pending_.pop_front();
      continue;
    }
    const double t_last = p.prepared.t_last;
    const bool waited_enough = now - p.in.arrival >= config_.max_wait;
    const bool covered = pose_covered_
                             ? pose_covered_(t_last + motion_config_.pose_time_offset) &&
                                   motion->gimbalCoveredUntil() >= t_last
                             : motion->coveredUntil() >= t_last;
    if (!covered && !waited_enough) return;
    Pending job = std::move(p);
    pending_.pop_front();
    deskew(job, motion);
  }
}

void SweepPipeline::deskew(Pending& job, MotionModel* motion) {
  const SweepInput& in = job.in;
  std::string error;
  DeskewResult r = job.prepared;
  if (prepared_for_ != in.owner.get()) {  // the core holds another cloud: prepare again
    if (!deskewer_.prepare(in.layout, in.data, in.bytes, in.stamp, &r)) error = r.error;
    prepared_for_ = in.owner.get();
  }
  if (error.empty() && prepare_) {
    error = prepare_(motion, r);
    if (!error.empty()) r.causes |= kCauseMissingPose;
  }
  if (!error.empty()) {
    drop(in, error, r.causes);
    return;
  }
  std::uint8_t *target = nullptr, *base = nullptr;
  allocate_(in, &target, config_.publish_base ? &base : nullptr);
  if (!deskewer_.finish(*motion, target, config_.publish_base ? base : nullptr, &r)) {
    drop(in, r.error, r.causes);
    return;
  }
  publish_(in, r);
  const double latency_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - in.received).count();
  ++stats_.clouds_out;
  stats_.points_deskewed += r.deskewed;
  stats_.points_dropped += r.dropped;
  stats_.points_invalid += r.invalid;
  stats_.last_latency_ms = latency_ms;
  stats_.max_latency_ms = std::max(stats_.max_latency_ms, latency_ms);
  stats_.sum_latency_ms += latency_ms;
  stats_.last_groups = r.groups;
  stats_.last_knots = r.knots;
  if (!r.error.empty()) {
    ++stats_.clouds_partial;
    stats_.last_error = "partial: " + r.error;
    partials_.emplace_back(r.deskewed, r.points, r.error);
  }
}

void SweepPipeline::drop(const SweepInput& in, const std::string& why, std::uint32_t causes) {
  ++stats_.clouds_dropped;
  if (causes & (kCauseTimeNonFinite | kCauseTimeOutOfRange | kCauseTimeNonMonotone)) ++stats_.dropped_time;
  if (causes & (kCauseMissingPose | kCauseMissingGimbal)) ++stats_.dropped_motion;
  if (causes & kCauseLayout) ++stats_.dropped_layout;
  stats_.points_dropped += in.layout.points();
  stats_.last_error = "dropped: " + why;
  drops_.emplace_back(in.stamp, in.frame, why);
}

uint64_t SweepPipeline::imuFallbacks() const {
  uint64_t n = 0;
  for (const auto& kv : motions_) n += kv.second->imuFallbacks();
  return n;
}

std::vector<std::pair<std::string, std::string>> SweepPipeline::report() const {
  const PipelineStats& st = stats_;
  auto n = [](double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  };
  return {{"clouds received", n(st.clouds_in)},
          {"clouds published", n(st.clouds_out)},
          {"clouds published partially", n(st.clouds_partial)},
          {"clouds dropped", n(st.clouds_dropped)},
          {"  dropped: bad times", n(st.dropped_time)},
          {"  dropped: missing pose/gimbal data", n(st.dropped_motion)},
          {"  dropped: bad layout / frame", n(st.dropped_layout)},
          {"points deskewed", n(st.points_deskewed)},
          {"points dropped", n(st.points_dropped)},
          {"points without coordinates (NaN, passed through)", n(st.points_invalid)},
          {"latency last [ms]", n(st.last_latency_ms)},
          {"latency mean [ms]", n(st.clouds_out ? st.sum_latency_ms / st.clouds_out : 0.0)},
          {"latency max [ms]", n(st.max_latency_ms)},
          {"firing groups (last cloud)", n(st.last_groups)},
          {"knots (last cloud)", n(st.last_knots)},
          {"clouds waiting", n(pending_.size())},
          {"IMU fallbacks (lookups without IMU coverage)", n(imuFallbacks())},
          {"rejected samples odom/joint/imu",
           std::to_string(st.odom_rejected) + "/" + std::to_string(st.joint_rejected) + "/" +
               std::to_string(st.imu_rejected)},
          {"last error", st.last_error}};
}

std::vector<std::tuple<double, std::string, std::string>> SweepPipeline::takeDrops() {
  std::vector<std::tuple<double, std::string, std::string>> out;
  out.swap(drops_);
  return out;
}

std::vector<std::tuple<size_t, size_t, std::string>> SweepPipeline::takePartials() {
  std::vector<std::tuple<size_t, size_t, std::string>> out;
  out.swap(partials_);
  return out;
}

}  // namespace deskew
}  // namespace robobim
