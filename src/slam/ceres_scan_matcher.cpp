// Scan-to-grid refinement with Ceres (bicubic interpolation of the grid's
// correspondence cost 1 - P), the priors of the motion model, and the point
// helpers of scan_matching.h.
#include "robobim/slam/scan_matching.h"

#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>

#include <algorithm>
#include <cmath>
#include <unordered_set>

namespace robobim {
namespace slam {

PointCloud2D transformPoints(const PointCloud2D& points, const Pose2& pose) {
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  PointCloud2D out;
  out.reserve(points.size());
  for (const auto& p : points) out.emplace_back(pose.x + c * p.x() - s * p.y(), pose.y + s * p.x() + c * p.y());
  return out;
}

PointCloud2D voxelFilter(const PointCloud2D& points, double size) {
  std::unordered_set<uint64_t> seen;
  seen.reserve(points.size() * 2);
  PointCloud2D out;
  out.reserve(points.size());
  for (const auto& p : points) {
    const int64_t i = static_cast<int64_t>(std::floor(p.x() / size));
    const int64_t j = static_cast<int64_t>(std::floor(p.y() / size));
    const uint64_t key = (static_cast<uint64_t>(i) << 32) ^ (static_cast<uint64_t>(j) & 0xffffffffull);
    if (seen.insert(key).second) out.push_back(p);
  }
  return out;
}

PointCloud2D adaptiveVoxelFilter(const PointCloud2D& points, double size, size_t max_points) {
  PointCloud2D out = voxelFilter(points, size);
  while (out.size() > max_points && max_points > 0) {
    size *= 1.5;
    out = voxelFilter(points, size);
  }
  return out;
}

namespace {

inline double scalarPart(double v) { return v; }
template <typename T, int N>
double scalarPart(const ceres::Jet<T, N>& j) { return j.a; }

// The grid as ceres::Grid2D of the correspondence cost 1 - P (rows = y,
// columns = x); outside the grid the cost of an unknown cell.
class CostGrid {
 public:
  enum { DATA_DIMENSION = 1 };
  explicit CostGrid(const ProbabilityGrid& g) : g_(g) {}
  void GetValue(int row, int col, double* f) const { *f = 1.0 - g_.probability(col, row); }

 private:
  const ProbabilityGrid& g_;
};

struct OccupiedSpaceCost {
  OccupiedSpaceCost(const ceres::BiCubicInterpolator<CostGrid>& interp, const ProbabilityGrid& g,
                    const PointCloud2D& pts, double weight)
      : interp_(interp), pts_(pts), weight_(weight / std::sqrt(static_cast<double>(pts.size()))),
        ox_(g.origin().x()), oy_(g.origin().y()), inv_res_(1.0 / g.resolution()) {}
  template <typename T>
  bool operator()(const T* const pose, T* residual) const {
    const T c = cos(pose[2]), s = sin(pose[2]);
    for (size_t k = 0; k < pts_.size(); ++k) {
      const T x = pose[0] + c * pts_[k].x() - s * pts_[k].y();
      const T y = pose[1] + s * pts_[k].x() + c * pts_[k].y();
      T v;
      interp_.Evaluate((y - oy_) * inv_res_ - 0.5, (x - ox_) * inv_res_ - 0.5, &v);
      residual[k] = weight_ * v;
    }
    return true;
  }
  const ceres::BiCubicInterpolator<CostGrid>& interp_;
  const PointCloud2D& pts_;
  double weight_, ox_, oy_, inv_res_;
};

struct PriorCost {
  PriorCost(const Pose2& prior, double wt, double wr) : p_(prior), wt_(wt), wr_(wr) {}
  template <typename T>
  bool operator()(const T* const pose, T* r) const {
    r[0] = wt_ * (pose[0] - p_.x);
    r[1] = wt_ * (pose[1] - p_.y);
    T d = pose[2] - p_.yaw;
    // Wrap by the scalar part (a prior and a pose are within pi of each other).
    const double turns = std::round(scalarPart(d) / (2 * M_PI));
    r[2] = wr_ * (d - 2 * M_PI * turns);
    return true;
  }
  Pose2 p_;
  double wt_, wr_;
};

}  // namespace

double scoreAt(const ProbabilityGrid& grid, const PointCloud2D& points, const Pose2& pose) {
  if (points.empty()) return 0;
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  double sum = 0;
  for (const auto& p : points) {
    const double x = (pose.x + c * p.x() - s * p.y() - grid.origin().x()) / grid.resolution() - 0.5;
    const double y = (pose.y + s * p.x() + c * p.y() - grid.origin().y()) / grid.resolution() - 0.5;
    const int i = static_cast<int>(std::floor(x)), j = static_cast<int>(std::floor(y));
    const double fx = x - i, fy = y - j;
    sum += (1 - fx) * (1 - fy) * grid.probability(i, j) + fx * (1 - fy) * grid.probability(i + 1, j) +
           (1 - fx) * fy * grid.probability(i, j + 1) + fx * fy * grid.probability(i + 1, j + 1);
  }
  return sum / static_cast<double>(points.size());
}

MatchResult matchScan(const ProbabilityGrid& grid, const PointCloud2D& points, const Pose2& initial,
                      const Pose2& prior, const CeresMatchOptions& options) {
  MatchResult r;
  r.pose = initial;
  if (points.empty()) return r;
  double x[3] = {initial.x, initial.y, initial.yaw};
  // Keep the prior within pi of the start (angles compare by the scalar part).
  Pose2 pr = prior;
  pr.yaw = initial.yaw + wrapAngle(prior.yaw - initial.yaw);
  CostGrid cg(grid);
  ceres::BiCubicInterpolator<CostGrid> interp(cg);
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  auto* occ = new ceres::AutoDiffCostFunction<OccupiedSpaceCost, ceres::DYNAMIC, 3>(
      new OccupiedSpaceCost(interp, grid, points, options.occupied_space_weight), static_cast<int>(points.size()));
  problem.AddResidualBlock(occ, nullptr, x);
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PriorCost, 3, 3>(
                               new PriorCost(pr, options.translation_weight, options.rotation_weight)),
                           nullptr, x);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = 1;
  so.minimizer_progress_to_stdout = false;
  so.logging_type = ceres::SILENT;
  so.function_tolerance = 1e-7;
  so.gradient_tolerance = 1e-10;
  so.parameter_tolerance = 1e-7;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  r.pose = Pose2(x[0], x[1], wrapAngle(x[2]));
  r.converged = summary.termination_type == ceres::CONVERGENCE;
  r.iterations = static_cast<int>(summary.iterations.size());
  r.score = scoreAt(grid, points, r.pose);
  return r;
}

}  // namespace slam
}  // namespace robobim
