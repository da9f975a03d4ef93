// The scan quality of a growing cloud, evaluated while the robot drives:
// clouds are appended (one fixed frame, bounded by max_points) and the
// evaluation runs on its own thread over an immutable snapshot, so no cloud
// waits while one runs. The ROS-free core of robobim/ScanQuality.
#pragma once

#include "robobim/filtering/cloud.h"
#include "robobim/quality/surface_quality.h"

#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace robobim {
namespace quality {

struct LiveEvaluatorOptions {
  bool accumulate = true;      // false: each cloud replaces the previous one
  int max_points = 5000000;    // accumulated points at most (newer clouds are refused)
};

class LiveQualityEvaluator {
 public:
  // Called on the evaluation thread with each new report.
  using OnReport = std::function<void(const QualityReport& report, const std::string& frame, double stamp)>;
  using OnError = std::function<void(const std::string& error)>;

  LiveQualityEvaluator(const QualityParams& params, const LiveEvaluatorOptions& options, OnReport on_report,
                       OnError on_error = {});
  ~LiveQualityEvaluator();  // stops and joins the thread
  LiveQualityEvaluator(const LiveQualityEvaluator&) = delete;
  LiveQualityEvaluator& operator=(const LiveQualityEvaluator&) = delete;

  // Appends a cloud; returns "" or why it was not added (another frame than
  // the accumulated one, max_points reached).
  std::string add(std::shared_ptr<const filtering::Cloud> cloud, const std::string& frame, double stamp);
  // A cloud the node could not convert (counted; `why` kept as the last error).
  void reject(const std::string& why);
  // Evaluates on the thread when clouds arrived since the last evaluation.
  void request();
  // Evaluates now, even without new clouds, and waits for it: false with a
  // reason when there is nothing to evaluate or it took longer than timeout.
  bool evaluateNow(double timeout_s, QualityReport* report, std::string* error);
  void reset();  // drops the accumulated points

  struct Status {
    size_t clouds_in = 0, clouds_bad = 0, clouds_over = 0, points = 0, evaluations = 0;
    bool has_report = false;
    QualityReport last;
    std::string last_error;
  };
  Status status() const;

 private:
  using Chunk = std::shared_ptr<const filtering::Cloud>;
  void loop();
  void evaluate(const std::vector<Chunk>& chunks, const std::string& frame, double stamp);

  const QualityParams params_;
  const LiveEvaluatorOptions options_;
  OnReport on_report_;
  OnError on_error_;
  mutable std::mutex mutex_;
  std::condition_variable cv_, done_cv_;
  bool stop_ = false, requested_ = false;
  std::vector<Chunk> chunks_;
  size_t generation_ = 0, evaluated_generation_ = 0;
  std::string frame_;
  double stamp_ = 0;
  Status status_;
  std::thread worker_;  // last: started after everything it uses
};

}  // namespace quality
}  // namespace robobim
