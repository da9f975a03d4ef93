// robobim/ScanQuality: scan quality of the (accumulated) cloud per surface.
//   sub  points_in      sensor_msgs/PointCloud2 (x y z; e.g. /filter/points)
//   pub  scan_quality   robobim/ScanQuality, after each evaluation
//   pub  markers        visualization_msgs/MarkerArray: per-surface heat map of points per cell + labels
//   srv  ~compute_scan_parameters  robobim/ComputeScanParameters (the optimiser, docs/quality.md)
//   srv  ~write_report  std_srvs/Trigger: evaluate now and write ~report_path
//   srv  ~reset         std_srvs/Trigger: drop the accumulated points
// Parameters: config/quality.yaml (sections quality, uniformity, scan_model,
// optimizer) plus ~accumulate, ~evaluate_period, ~max_points, ~report_path,
// ~lidar_config and the robot (robot_description, ~robot_config,
// ~calibration_file) for the scan model. The accumulation and the
// evaluation thread are quality::LiveQualityEvaluator.
#include "robobim/ComputeScanParameters.h"
#include "robobim/ScanQuality.h"
#include "robobim/common/file_io.h"
#include "robobim/quality/config.h"
#include "robobim/quality/live_evaluator.h"
#include "robobim/quality/scan_model.h"
#include "robobim/ros/parameters.h"
#include "robobim/ros/point_cloud.h"
#include "robobim/ros/quality_conversions.h"
#include "robobim/ros/robot.h"

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>
#include <visualization_msgs/MarkerArray.h>
#include <yaml-cpp/yaml.h>

#include <memory>
#include <sstream>

namespace robobim {
namespace quality {

namespace ra = ros_adapter;

class ScanQualityNodelet : public nodelet::Nodelet {
 public:
  ~ScanQualityNodelet() override {
    evaluator_.reset();  // joins the evaluation thread before the publishers go
    // The services on the private queue go before the spinner and the queue.
    params_srv_.shutdown();
    report_srv_.shutdown();
    if (service_spinner_) service_spinner_->stop();
    service_spinner_.reset();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try {
      YAML::Node root(YAML::NodeType::Map);
      for (const char* section : {"quality", "uniformity", "scan_model", "optimizer", "sweep"}) {
        const YAML::Node n = ra::paramAsYaml(pnh, section);
        if (n) root[section] = n;
      }
      std::stringstream ss;
      ss << root;
      config_ = parseQualityConfig(ss.str(), getName() + " parameters");
    } catch (const std::exception& e) {
      NODELET_ERROR("ScanQuality: %s; using the defaults", e.what());
      config_ = QualityConfig();
    }
    LiveEvaluatorOptions options;
    pnh.param("accumulate", options.accumulate, options.accumulate);
    pnh.param("max_points", options.max_points, options.max_points);
    options.max_points = std::max(1000, options.max_points);
    double evaluate_period = 5.0;
    pnh.param("evaluate_period", evaluate_period, evaluate_period);
    pnh.param<std::string>("report_path", report_path_, "");
    pnh.param("marker_alpha", marker_alpha_, 0.8);
    if (!(evaluate_period > 0)) {
      NODELET_ERROR("ScanQuality: ~evaluate_period must be > 0 (got %g); using 5 s", evaluate_period);
      evaluate_period = 5.0;
    }
    loadScanModel();

    quality_pub_ = nh.advertise<robobim::ScanQuality>("scan_quality", 2, true);
    marker_pub_ = nh.advertise<visualization_msgs::MarkerArray>("markers", 2, true);
    evaluator_.reset(new LiveQualityEvaluator(
        config_.quality, options,
        [this](const QualityReport& r, const std::string& frame, double stamp) { onReport(r, frame, stamp); },
        [this](const std::string& why) { NODELET_ERROR_THROTTLE(5.0, "ScanQuality: %s", why.c_str()); }));
    sub_ = nh.subscribe("points_in", 50, &ScanQualityNodelet::cloudCallback, this);
    reset_srv_ = pnh.advertiseService("reset", &ScanQualityNodelet::resetSrv, this);
    // The optimiser and a forced evaluation take seconds: their services run
    // on their own queue and thread, so clouds keep arriving meanwhile.
    ros::NodeHandle svc_nh(pnh);
    svc_nh.setCallbackQueue(&service_queue_);
    report_srv_ = svc_nh.advertiseService("write_report", &ScanQualityNodelet::writeReportSrv, this);
    params_srv_ = svc_nh.advertiseService("compute_scan_parameters", &ScanQualityNodelet::computeScanParameters, this);
    service_spinner_.reset(new ros::AsyncSpinner(1, &service_queue_));
    service_spinner_->start();
    timer_ = nh.createTimer(ros::Duration(evaluate_period), [this](const ros::TimerEvent&) { evaluator_->request(); });
    diagnostics_ = ra::makeDiagnostics(nh, pnh, getName(), "scan_quality");
    diagnostics_.updater->add("scan quality", this, &ScanQualityNodelet::diagnose);
    NODELET_INFO("ScanQuality: %s, evaluating every %.1f s, report '%s'",
                 options.accumulate ? "accumulating clouds" : "per cloud", evaluate_period, report_path_.c_str());
  }

  void loadScanModel() {
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string lidar_config;
    pnh.param<std::string>("lidar_config", lidar_config, "");
    try {
      if (lidar_config.empty()) throw std::runtime_error("~lidar_config must name config/sensors/<lidar>.yaml");
      const RobotModel robot = ra::loadRobotModel(getNodeHandle(), pnh);
      config_.optimizer.speed_max = std::min(config_.optimizer.speed_max, robot.chassis().max_speed);
      config_.optimizer.rate_max = std::min(config_.optimizer.rate_max, robot.gimbal().max_velocity);
      scan_model_.reset(new ScanModel(LidarModel::load(lidar_config), robot, config_.scan_model));
    } catch (const std::exception& e) {
      model_error_ = e.what();
      NODELET_ERROR("ScanQuality: scan model unavailable (~compute_scan_parameters will fail): %s", e.what());
    }
  }

  void cloudCallback(const sensor_msgs::PointCloud2ConstPtr& msg) {
    auto cloud = std::make_shared<filtering::Cloud>();
    const std::string err = ra::fromMsg(*msg, cloud.get(), false);
    if (!err.empty()) {
      evaluator_->reject("malformed cloud: " + err);
      NODELET_ERROR_THROTTLE(5.0, "ScanQuality: ignoring a malformed cloud: %s", err.c_str());
      return;
    }
    const std::string why = evaluator_->add(cloud, msg->header.frame_id, msg->header.stamp.toSec());
    if (!why.empty()) NODELET_ERROR_THROTTLE(5.0, "ScanQuality: cloud not added: %s", why.c_str());
  }

  void onReport(const QualityReport& rep, const std::string& frame, double stamp) {
    std_msgs::Header header;
    header.frame_id = frame;
    header.stamp = ros::Time(stamp);
    quality_pub_.publish(ra::toMsg(rep, config_.quality, header));
    marker_pub_.publish(ra::coverageMarkers(rep, config_.quality, header, marker_alpha_));
    std::string error;
    if (!report_path_.empty() && !writeReport(rep, &error)) NODELET_ERROR_THROTTLE(5.0, "ScanQuality: %s", error.c_str());
  }

  bool writeReport(const QualityReport& rep, std::string* error) {
    try {
      writeFileAtomic(report_path_, qualityJson(rep, config_.quality, "robobim/ScanQuality " + getName()));
      return true;
    } catch (const std::exception& e) {
      *error = e.what();
      return false;
    }
  }

  bool writeReportSrv(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    QualityReport rep;
    if (!evaluator_->evaluateNow(120.0, &rep, &res.message)) {
      res.success = false;
      return true;
    }
    if (report_path_.empty()) {
      res.success = true;
      res.message = "evaluated; ~report_path is empty so nothing was written";
      return true;
    }
    res.success = writeReport(rep, &res.message);
    if (res.success) res.message = "wrote " + report_path_;
    return true;
  }

  bool resetSrv(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    evaluator_->reset();
    res.success = true;
    res.message = "accumulated points dropped";
    return true;
  }

  bool computeScanParameters(robobim::ComputeScanParameters::Request& req,
                             robobim::ComputeScanParameters::Response& res) {
    if (!scan_model_) {
      res.success = false;
      res.message = "scan model unavailable: " + model_error_;
      return true;
    }
    if (!(req.wall_distance > 0) || !std::isfinite(req.wall_distance)) {
      res.success = false;
      res.message = "wall_distance must be a finite number > 0 (got " + std::to_string(req.wall_distance) + ")";
      return true;
    }
    OptimizerParams p = config_.optimizer;
    if (req.min_density > 0) p.min_density = req.min_density;
    if (req.max_time_per_metre > 0) p.max_time_per_metre = req.max_time_per_metre;
    const auto t0 = ros::WallTime::now();
    const OptimizerResult r = optimizeScanParameters(*scan_model_, req.wall_distance, p);
    res.success = r.feasible;
    res.message = r.message;
    res.evaluations = static_cast<uint32_t>(r.evaluations);
    auto& o = res.parameters;
    o.robot_speed = r.setting.speed;
    o.gimbal_sweep_rate = r.setting.gimbal.rate;
    o.gimbal_sweep_min = r.setting.gimbal.min;
    o.gimbal_sweep_max = r.setting.gimbal.max;
    o.wall_distance = r.setting.wall_distance;
    o.lidar_rpm = scan_model_->lidar().rpm;
    o.predicted_density = r.evaluation.density;
    o.predicted_uniformity = r.evaluation.uniformity;
    o.time_per_metre = r.evaluation.time_per_metre;
    NODELET_INFO("ScanQuality: scan parameters for d = %.2f m: v %.3f m/s, gimbal %.1f deg/s in [%.0f, %.0f] deg, "
                 "uniformity %.3f, density %.0f /m2 (%s, %u evaluations, %.1f s)",
                 req.wall_distance, o.robot_speed, o.gimbal_sweep_rate * 180 / M_PI, o.gimbal_sweep_min * 180 / M_PI,
                 o.gimbal_sweep_max * 180 / M_PI, o.predicted_uniformity, o.predicted_density, r.message.c_str(),
                 res.evaluations, (ros::WallTime::now() - t0).toSec());
    return true;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    const LiveQualityEvaluator::Status st = evaluator_->status();
    if (st.clouds_bad > reported_bad_) stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, st.last_error);
    else if (!scan_model_) stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "scan model unavailable: " + model_error_);
    else stat.summary(diagnostic_msgs::DiagnosticStatus::OK, st.has_report ? "evaluating" : "waiting for points");
    reported_bad_ = st.clouds_bad;
    stat.add("clouds in", st.clouds_in);
    stat.add("clouds ignored (malformed / other frame)", st.clouds_bad);
    stat.add("clouds not added (max_points)", st.clouds_over);
    stat.add("points accumulated", st.points);
    stat.add("evaluations", st.evaluations);
    if (st.has_report) {
      stat.add("surfaces", st.last.surfaces.size());
      stat.add("mean density [1/m^2]", st.last.mean_density);
      stat.add("mean coverage", st.last.mean_coverage);
      stat.add("mean uniformity", st.last.mean_uniformity);
      stat.add("last evaluation [s]", st.last.seconds);
    }
  }

  QualityConfig config_;
  std::unique_ptr<ScanModel> scan_model_;
  std::string model_error_, report_path_;
  double marker_alpha_ = 0.8;
  size_t reported_bad_ = 0;
  ros::CallbackQueue service_queue_;  // declared before what uses it: destroyed after
  ros::Publisher quality_pub_, marker_pub_;
  std::unique_ptr<LiveQualityEvaluator> evaluator_;
  ros::Subscriber sub_;
  ros::ServiceServer report_srv_, reset_srv_, params_srv_;
  std::unique_ptr<ros::AsyncSpinner> service_spinner_;
  ros::Timer timer_;
  ra::Diagnostics diagnostics_;
};

}  // namespace quality
}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::quality::ScanQualityNodelet, nodelet::Nodelet)
