// Sparse pose adjustment of the SLAM graph with Ceres.
#include "robobim/slam/pose_graph.h"

#include <ceres/ceres.h>

#include <array>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace robobim {
namespace slam {

namespace {

inline double scalarPart(double v) { return v; }
template <typename T, int N>
double scalarPart(const ceres::Jet<T, N>& j) {
  return j.a;
}

struct RelativePoseCost {
  RelativePoseCost(const Pose2& r, double sxy, double syaw) : r_(r), ixy_(1.0 / sxy), iyaw_(1.0 / syaw) {}
  template <typename T>
  bool operator()(const T* const a, const T* const b, T* res) const {
    const T c = cos(a[2]), s = sin(a[2]);
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    res[0] = ixy_ * (c * dx + s * dy - r_.x);
    res[1] = ixy_ * (-s * dx + c * dy - r_.y);
    T e = b[2] - a[2] - r_.yaw;
    e -= 2 * M_PI * std::round(scalarPart(e) / (2 * M_PI));
    res[2] = iyaw_ * e;
    return true;
  }
  Pose2 r_;
  double ixy_, iyaw_;
};

}  // namespace

int PoseGraph::addNode(const Pose2& p) {
  nodes_.push_back(p);
  return static_cast<int>(nodes_.size()) - 1;
}

int PoseGraph::addSubmap(const Pose2& p) {
  submaps_.push_back(p);
  return static_cast<int>(submaps_.size()) - 1;
}

void PoseGraph::addConstraint(const Constraint& c) {
  const bool from_submap = c.type != Constraint::kOdometry;
  if (c.node < 0 || c.node >= nodeCount() || c.from < 0 || c.from >= (from_submap ? submapCount() : nodeCount()))
    throw std::out_of_range("pose graph: constraint between unknown poses");
  if (!(c.sigma_xy > 0) || !(c.sigma_yaw > 0)) throw std::invalid_argument("pose graph: sigma must be > 0");
  constraints_.push_back(c);
}

double PoseGraph::normalizedResidual(const Constraint& c) const {
  const Pose2& a = c.type == Constraint::kOdometry ? nodes_.at(c.from) : submaps_.at(c.from);
  const Pose2 e = relative(c.relative, relative(a, nodes_.at(c.node)));
  return std::sqrt((e.x * e.x + e.y * e.y) / (c.sigma_xy * c.sigma_xy) + e.yaw * e.yaw / (c.sigma_yaw * c.sigma_yaw));
}

OptimizationResult PoseGraph::optimize(const Options& options) {
  OptimizationResult out;
  out.normalized_residuals.assign(constraints_.size(), 0.0);
  if (constraints_.empty() || submaps_.empty()) return out;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::array<double, 3>> n(nodes_.size()), s(submaps_.size());
  for (size_t i = 0; i < nodes_.size(); ++i) n[i] = {nodes_[i].x, nodes_[i].y, nodes_[i].yaw};
  for (size_t i = 0; i < submaps_.size(); ++i) s[i] = {submaps_[i].x, submaps_[i].y, submaps_[i].yaw};
  ceres::Problem problem;
  for (const Constraint& c : constraints_) {
    double* a = c.type == Constraint::kOdometry ? n[c.from].data() : s[c.from].data();
    ceres::LossFunction* loss =
        c.type == Constraint::kLoopClosure ? new ceres::HuberLoss(options.huber_scale) : nullptr;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RelativePoseCost, 3, 3, 3>(
                                 new RelativePoseCost(c.relative, c.sigma_xy, c.sigma_yaw)),
                             loss, a, n[c.node].data());
  }
  if (options.fix_first_submap && problem.HasParameterBlock(s[0].data())) problem.SetParameterBlockConstant(s[0].data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.function_tolerance = 1e-8;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  for (size_t i = 0; i < nodes_.size(); ++i)
    if (problem.HasParameterBlock(n[i].data())) nodes_[i] = Pose2(n[i][0], n[i][1], wrapAngle(n[i][2]));
  for (size_t i = 0; i < submaps_.size(); ++i)
    if (problem.HasParameterBlock(s[i].data())) submaps_[i] = Pose2(s[i][0], s[i][1], wrapAngle(s[i][2]));
  for (size_t k = 0; k < constraints_.size(); ++k) out.normalized_residuals[k] = normalizedResidual(constraints_[k]);
  out.ran = true;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace slam
}  // namespace robobim
