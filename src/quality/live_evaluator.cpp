#include "robobim/quality/live_evaluator.h"

#include <chrono>

namespace robobim {
namespace quality {

LiveQualityEvaluator::LiveQualityEvaluator(const QualityParams& params, const LiveEvaluatorOptions& options,
                                           OnReport on_report, OnError on_error)
    : params_(params), options_(options), on_report_(std::move(on_report)), on_error_(std::move(on_error)),
      worker_(&LiveQualityEvaluator::loop, this) {}

LiveQualityEvaluator::~LiveQualityEvaluator() {
  {
    std::lock_guard<std::mutex> lk(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  done_cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

std::string LiveQualityEvaluator::add(std::shared_ptr<const filtering::Cloud> cloud, const std::string& frame,
                                      double stamp) {
  std::lock_guard<std::mutex> lk(mutex_);
  ++status_.clouds_in;
  if (frame_.empty()) frame_ = frame;
  if (frame != frame_) {
    ++status_.clouds_bad;
    status_.last_error = "cloud in frame '" + frame + "', accumulating in '" + frame_ + "'";
    return status_.last_error + " (feed clouds in one fixed frame, or call ~reset)";
  }
  stamp_ = stamp;
  if (!options_.accumulate) {
    chunks_.assign(1, cloud);
    status_.points = cloud->size();
    ++generation_;
    return "";
  }
  if (status_.points + cloud->size() > static_cast<size_t>(options_.max_points)) {
    ++status_.clouds_over;
    return std::to_string(status_.points) + " points accumulated (~max_points); newer clouds are not added";
  }
  status_.points += cloud->size();
  chunks_.push_back(std::move(cloud));
  ++generation_;
  return "";
}

void LiveQualityEvaluator::reject(const std::string& why) {
  std::lock_guard<std::mutex> lk(mutex_);
  ++status_.clouds_in;
  ++status_.clouds_bad;
  status_.last_error = why;
}

void LiveQualityEvaluator::request() {
  {
    std::lock_guard<std::mutex> lk(mutex_);
    if (chunks_.empty() || generation_ == evaluated_generation_) return;  // nothing new
    requested_ = true;
  }
  cv_.notify_all();
}

bool LiveQualityEvaluator::evaluateNow(double timeout_s, QualityReport* report, std::string* error) {
  std::unique_lock<std::mutex> lk(mutex_);
  if (chunks_.empty()) {
    *error = "no points received yet";
    return false;
  }
  const size_t target = status_.evaluations + (requested_ ? 2 : 1);
  evaluated_generation_ = generation_ - 1;  // force a fresh evaluation
  requested_ = true;
  cv_.notify_all();
  done_cv_.wait_for(lk, std::chrono::duration<double>(timeout_s),
                    [&] { return status_.evaluations >= target || stop_; });
  if (status_.evaluations < target) {
    *error = "evaluation did not finish in " + std::to_string(static_cast<int>(timeout_s)) + " s";
    return false;
  }
  *report = status_.last;
  return status_.has_report;
}

void LiveQualityEvaluator::reset() {
  std::lock_guard<std::mutex> lk(mutex_);
  chunks_.clear();
  status_.points = 0;
  frame_.clear();
}

LiveQualityEvaluator::Status LiveQualityEvaluator::status() const {
  std::lock_guard<std::mutex> lk(mutex_);
  return status_;
}

void LiveQualityEvaluator::loop() {
  std::unique_lock<std::mutex> lk(mutex_);
  while (!stop_) {
    cv_.wait(lk, [this] { return stop_ || requested_; });
    if (stop_) break;
    requested_ = false;
    const std::vector<Chunk> snapshot = chunks_;
    evaluated_generation_ = generation_;
    const std::string frame = frame_;
    const double stamp = stamp_;
    lk.unlock();
    evaluate(snapshot, frame, stamp);
    lk.lock();
    ++status_.evaluations;
    done_cv_.notify_all();
  }
}

void LiveQualityEvaluator::evaluate(const std::vector<Chunk>& chunks, const std::string& frame, double stamp) {
  filtering::Cloud all;
  size_t n = 0;
  for (const auto& c : chunks) n += c->size();
  all.reserve(n);
  for (const auto& c : chunks) all.insert(all.end(), c->begin(), c->end());
  QualityReport rep;
  try {
    rep = evaluateQuality(all, params_);
  } catch (const std::exception& e) {
    const std::string why = std::string("evaluation failed: ") + e.what();
    if (on_error_) on_error_(why);
    std::lock_guard<std::mutex> lk(mutex_);
    status_.last_error = why;
    return;
  }
  if (on_report_) on_report_(rep, frame, stamp);
  std::lock_guard<std::mutex> lk(mutex_);
  status_.last = rep;
  status_.has_report = true;
}

}  // namespace quality
}  // namespace robobim
