// robobim/FilterChain: runs the filter chain (src/filtering) on every cloud.
//   sub  points_in   sensor_msgs/PointCloud2 with x y z intensity ring time
//   pub  points_out  the filtered cloud, same frame and stamp, same fields
//   srv  ~reload     std_srvs/Trigger: re-read ~chain (the old chain stays on error)
// Parameters (config/filter.yaml): ~chain (list of stages), ~sensor_frame,
// ~time_samples, ~tf_timeout, ~robot_config (robot.yaml; the URDF comes from
// robot_description). The self-filter and range stages need the poses of the
// robot's links and of the sensor in the cloud's frame over the revolution:
// they come from TF at stamp + t for ~time_samples times t spanning the
// points' time field, so a moving gimbal and a moving robot are handled.
#include "robobim/filtering/filter_chain.h"
#include "robobim/ros/parameters.h"
#include "robobim/ros/point_cloud.h"
#include "robobim/ros/robot.h"

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <algorithm>
#include <deque>
#include <memory>
#include <sstream>

namespace robobim {
namespace filtering {

namespace ra = ros_adapter;

class FilterChainNodelet : public nodelet::Nodelet {
 private:
  struct Pending {
    sensor_msgs::PointCloud2ConstPtr msg;
    std::shared_ptr<Cloud> cloud;
    double span = 0;  // [s] largest point time
  };
  enum class TfStatus { Ok, Wait };

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("sensor_frame", sensor_frame_, "velodyne");
    pnh.param("time_samples", time_samples_, 5);
    pnh.param("tf_timeout", tf_timeout_, 0.5);
    pnh.param("max_pending", max_pending_, 20);
    if (time_samples_ < 1 || time_samples_ > 100) {
      NODELET_ERROR("FilterChain: ~time_samples must be in [1, 100] (got %d); using 5", time_samples_);
      time_samples_ = 5;
    }
    if (!(tf_timeout_ >= 0)) {
      NODELET_ERROR("FilterChain: ~tf_timeout must be >= 0 (got %g); using 0.5", tf_timeout_);
      tf_timeout_ = 0.5;
    }
    tf_buffer_.reset(new tf2_ros::Buffer(ros::Duration(15.0)));
    tf_listener_.reset(new tf2_ros::TransformListener(*tf_buffer_, nh));

    std::string error;
    if (!loadChain(&error)) NODELET_ERROR("FilterChain: %s; clouds are not processed until ~reload succeeds", error.c_str());

    pub_ = nh.advertise<sensor_msgs::PointCloud2>("points_out", 5);
    sub_ = nh.subscribe("points_in", 10, &FilterChainNodelet::cloudCallback, this);
    reload_srv_ = pnh.advertiseService("reload", &FilterChainNodelet::reload, this);
    retry_timer_ = nh.createWallTimer(ros::WallDuration(0.02), [this](const ros::WallTimerEvent&) {
      processPending();
    });
    diagnostics_ = ra::makeDiagnostics(nh, pnh, getName(), "filter_chain");
    diagnostics_.updater->add("filter chain", this, &FilterChainNodelet::diagnose);
  }

  bool loadChain(std::string* error) {
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    const YAML::Node list = ra::paramAsYaml(pnh, "chain");
    if (!list) {
      *error = "parameter ~chain is not set (load config/filter.yaml)";
      return false;
    }
    try {
      const auto configs = parseChainYaml(YAML::Dump(list));
      std::unique_ptr<RobotModel> model;
      const bool needs_model = std::any_of(configs.begin(), configs.end(), [](const StageConfig& c) {
        return c.type == "self_filter";
      });
      if (needs_model) {  // with ~calibration_file's mounts, like every nodelet
        try {
          model.reset(new RobotModel(ra::loadRobotModel(getNodeHandle(), pnh)));
        } catch (const std::exception& e) {
          throw ConfigError(std::string("self_filter needs the robot model: ") + e.what());
        }
      }
      FilterChain chain;
      chain.configure(configs, model.get());
      chain_ = std::move(chain);
      configured_ = true;
      NODELET_INFO("FilterChain: %s", chain_.describe().c_str());
      return true;
    } catch (const std::exception& e) {
      *error = e.what();
      return false;
    }
  }

  bool reload(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    std::string error;
    res.success = loadChain(&error);
    res.message = res.success ? chain_.describe() : error;
    if (!res.success) NODELET_ERROR("FilterChain: reload failed, keeping the previous chain: %s", error.c_str());
    return true;
  }

  void cloudCallback(const sensor_msgs::PointCloud2ConstPtr& msg) {
    ++clouds_in_;
    Pending p;
    p.msg = msg;
    p.cloud = std::make_shared<Cloud>();
    const std::string err = ra::fromMsg(*msg, p.cloud.get(), true);
    if (!err.empty()) {
      ++dropped_malformed_;
      last_error_ = "malformed cloud: " + err;
      NODELET_ERROR_THROTTLE(5.0, "FilterChain: dropping a malformed cloud (frame '%s', stamp %.3f): %s",
                             msg->header.frame_id.c_str(), msg->header.stamp.toSec(), err.c_str());
      return;
    }
    if (!configured_) {
      ++dropped_config_;
      NODELET_ERROR_THROTTLE(5.0, "FilterChain: no valid ~chain; cloud not processed");
      return;
    }
    float span = 0;
    for (const auto& q : *p.cloud)
      if (q.time > span && q.time < 1.0f) span = q.time;  // times >= 1 s are not one revolution
    p.span = span;
    pending_.push_back(p);
    while (static_cast<int>(pending_.size()) > max_pending_) {
      ++dropped_tf_;
      NODELET_ERROR_THROTTLE(5.0, "FilterChain: %zu clouds wait for TF; dropping the oldest", pending_.size());
      pending_.pop_front();
    }
    processPending();
  }

  // Tracks of the links and the sensor at the cloud's sample times.
  TfStatus buildContext(const Pending& p, CloudContext* ctx, std::string* err) {
    const std::string& frame = p.msg->header.frame_id;
    const int n = p.span > 0 ? time_samples_ : 1;
    std::vector<double> times;
    for (int k = 0; k < n; ++k) times.push_back(n == 1 ? 0.0 : p.span * k / (n - 1));
    auto track = [&](const std::string& child, PoseTrack* out) {
      if (child == frame) {
        *out = PoseTrack(Eigen::Isometry3d::Identity());
        return true;
      }
      for (double t : times) {
        try {
          const auto tf = tf_buffer_->lookupTransform(frame, child, p.msg->header.stamp + ros::Duration(t));
          out->add(t, tf2::transformToEigen(tf));
        } catch (const tf2::TransformException& e) {
          *err = std::string("no transform '") + frame + "' <- '" + child + "' at stamp + " +
                 std::to_string(t) + " s: " + e.what();
          return false;
        }
      }
      return true;
    };
    for (const auto& link : chain_.requiredLinks()) {
      PoseTrack t;
      if (!track(link, &t)) return TfStatus::Wait;
      ctx->links[link] = t;
    }
    if (chain_.needsSensorTrack() && !sensor_frame_.empty()) {
      if (!track(sensor_frame_, &ctx->sensor)) return TfStatus::Wait;
    }
    return TfStatus::Ok;
  }

  void processPending() {
    while (!pending_.empty()) {
      Pending& p = pending_.front();
      CloudContext ctx;
      std::string err;
      const auto t0 = ros::WallTime::now();
      if (buildContext(p, &ctx, &err) == TfStatus::Wait) {
        const double age = (ros::Time::now() - p.msg->header.stamp).toSec() - p.span;
        if (age <= tf_timeout_) return;  // TF may still arrive; keep the order of clouds
        ++dropped_tf_;
        last_error_ = err;
        NODELET_ERROR_THROTTLE(5.0, "FilterChain: dropping cloud at %.3f after %.2f s without TF: %s",
                               p.msg->header.stamp.toSec(), age, err.c_str());
        pending_.pop_front();
        continue;
      }
      tf_ms_ = (ros::WallTime::now() - t0).toSec() * 1e3;
      sensor_msgs::PointCloud2Ptr out(new sensor_msgs::PointCloud2);
      try {
        chain_.apply(*p.cloud, ctx, &filtered_);
      } catch (const std::exception& e) {
        ++dropped_error_;
        last_error_ = e.what();
        NODELET_ERROR_THROTTLE(5.0, "FilterChain: cloud at %.3f not filtered: %s", p.msg->header.stamp.toSec(), e.what());
        pending_.pop_front();
        continue;
      }
      ra::toMsg(filtered_, p.msg->header, out.get());
      pub_.publish(out);
      ++clouds_out_;
      last_stats_ = chain_.lastStats();
      for (size_t i = 0; i < last_stats_.size(); ++i) {
        if (stage_ms_sum_.size() != last_stats_.size()) stage_ms_sum_.assign(last_stats_.size(), 0.0);
        stage_ms_sum_[i] += last_stats_[i].milliseconds;
      }
      ++stats_count_;
      pending_.pop_front();
    }
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    if (!configured_) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "no valid filter chain (see ~chain)");
    } else if (dropped_malformed_ + dropped_tf_ + dropped_error_ > reported_drops_) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "clouds dropped: " + last_error_);
    } else {
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "filtering");
    }
    reported_drops_ = dropped_malformed_ + dropped_tf_ + dropped_error_;
    stat.add("clouds in", clouds_in_);
    stat.add("clouds out", clouds_out_);
    stat.add("dropped (malformed)", dropped_malformed_);
    stat.add("dropped (no TF)", dropped_tf_);
    stat.add("dropped (stage error)", dropped_error_);
    stat.add("dropped (no chain)", dropped_config_);
    stat.add("waiting for TF", pending_.size());
    stat.add("TF lookups [ms]", tf_ms_);
    double total = 0;
    for (size_t i = 0; i < last_stats_.size(); ++i) {
      const auto& s = last_stats_[i];
      std::ostringstream ss;
      ss << s.points_in << " -> " << s.points_out << " points, " << s.milliseconds << " ms (mean "
         << (stats_count_ ? stage_ms_sum_[i] / stats_count_ : 0.0) << " ms)";
      stat.add("stage " + std::to_string(i) + " " + s.name + " (" + s.type + ")", ss.str());
      total += s.milliseconds;
    }
    stat.add("chain [ms]", total);
  }

  FilterChain chain_;
  Cloud filtered_;
  bool configured_ = false;
  std::string sensor_frame_;
  int time_samples_ = 5, max_pending_ = 20;
  double tf_timeout_ = 0.5;
  std::deque<Pending> pending_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Publisher pub_;
  ros::Subscriber sub_;
  ros::ServiceServer reload_srv_;
  ros::WallTimer retry_timer_;
  ra::Diagnostics diagnostics_;
  std::vector<StageStats> last_stats_;
  std::vector<double> stage_ms_sum_;
  size_t stats_count_ = 0;
  size_t clouds_in_ = 0, clouds_out_ = 0, dropped_malformed_ = 0, dropped_tf_ = 0, dropped_error_ = 0,
         dropped_config_ = 0, reported_drops_ = 0;
  double tf_ms_ = 0;
  std::string last_error_;
};

}  // namespace filtering
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::filtering::FilterChainNodelet, nodelet::Nodelet)
