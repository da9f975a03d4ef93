// The pose graph of the 2D SLAM: scan nodes and submaps with planar global
// poses, and relative-pose constraints between them (a node seen from a
// submap: the node's pose in the submap frame; a node seen from the
// previous node: odometry). optimize() is sparse pose adjustment
// (Konolige et al. 2010) with Ceres: the residual of constraint (a -> b,
// relative r) is diag(1/sigma) * [R_a^T (t_b - t_a) - t_r; wrap(yaw_b -
// yaw_a - yaw_r)], loop closures under a Huber loss. Submap 0 is held fixed
// (the map frame). ROS-free; Ceres stays in the .cpp.
#pragma once

#include "robobim/common/geometry.h"

#include <cstdint>
#include <string>
#include <vector>

namespace robobim {
namespace slam {

struct Constraint {
  enum Type : int { kIntraSubmap = 0, kLoopClosure = 1, kOdometry = 2 };
  Type type = kIntraSubmap;
  // kIntraSubmap / kLoopClosure: `from` is a submap id; kOdometry: a node id.
  int from = 0;
  int node = 0;
  Pose2 relative;            // node pose in the frame of `from`
  double sigma_xy = 0.01;    // [m]
  double sigma_yaw = 0.005;  // [rad]
  double score = 0;          // match score (loop closures)
};

struct OptimizationResult {
  bool ran = false;
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;
  double seconds = 0;
  // Normalised residual norm (in sigmas, before the robust loss) of every
  // constraint after the solve, in the order of constraints().
  std::vector<double> normalized_residuals;
};

class PoseGraph {
 public:
  int addNode(const Pose2& global_pose);
  int addSubmap(const Pose2& global_pose);
  void addConstraint(const Constraint& c);
  // Removes every constraint for which `drop` is true; returns how many.
  template <class Pred>
  size_t removeConstraints(Pred drop) {
    const size_t n = constraints_.size();
    std::vector<Constraint> kept;
    kept.reserve(n);
    for (const auto& c : constraints_)
      if (!drop(c)) kept.push_back(c);
    constraints_.swap(kept);
    return n - constraints_.size();
  }

  int nodeCount() const { return static_cast<int>(nodes_.size()); }
  int submapCount() const { return static_cast<int>(submaps_.size()); }
  const Pose2& node(int id) const { return nodes_.at(id); }
  const Pose2& submap(int id) const { return submaps_.at(id); }
  void setNode(int id, const Pose2& p) { nodes_.at(id) = p; }
  void setSubmap(int id, const Pose2& p) { submaps_.at(id) = p; }
  const std::vector<Pose2>& nodes() const { return nodes_; }
  const std::vector<Pose2>& submaps() const { return submaps_; }
  const std::vector<Constraint>& constraints() const { return constraints_; }

  struct Options {
    int max_iterations = 30;
    double huber_scale = 2.0;  // [sigmas] of the loop closures' Huber loss
    bool fix_first_submap = true;
  };
  OptimizationResult optimize(const Options& options);
  // Normalised residual (sigmas) of one constraint at the current poses.
  double normalizedResidual(const Constraint& c) const;

 private:
  std::vector<Pose2> nodes_, submaps_;
  std::vector<Constraint> constraints_;
};

}  // namespace slam
}  // namespace robobim
