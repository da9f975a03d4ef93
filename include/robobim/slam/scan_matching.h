// Scan matching of the 2D SLAM, ROS-free (Ceres stays in the .cpp files):
//
//  - matchScan(): local refinement of a scan's pose against a probability
//    grid with Ceres: one residual per point, (1 - P) at the transformed
//    point with P bicubically interpolated, plus translation and rotation
//    priors pulling towards the motion prior (Cartographer's
//    CeresScanMatcher2D design).
//  - FastCorrelativeMatcher: exhaustive correlative search over a window
//    (x, y, yaw) by branch and bound over precomputed multi-resolution max
//    grids (Olson 2009; Hess et al. 2016): the level-d grid holds, per cell,
//    the maximum of the 2^d x 2^d block starting there, so the score of a
//    2^d-wide block of translations is an upper bound for each of them.
//    bruteForce() scores every candidate at full resolution (the tests
//    compare the two).
#pragma once

#include "robobim/common/geometry.h"
#include "robobim/slam/probability_grid.h"

#include <Eigen/Core>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace robobim {
namespace slam {

using PointCloud2D = std::vector<Eigen::Vector2d>;

// Points moved by a planar pose.
PointCloud2D transformPoints(const PointCloud2D& points, const Pose2& pose);
// One point per occupied voxel (the first one in scan order), voxel edge `size`.
PointCloud2D voxelFilter(const PointCloud2D& points, double size);
// voxelFilter with the edge doubled until at most max_points remain.
PointCloud2D adaptiveVoxelFilter(const PointCloud2D& points, double size, size_t max_points);

struct CeresMatchOptions {
  double occupied_space_weight = 1.0;
  double translation_weight = 2.0;  // pull towards the prior's x, y (per metre)
  double rotation_weight = 5.0;     // pull towards the prior's yaw (per radian)
  int max_iterations = 20;
};

struct MatchResult {
  Pose2 pose;
  double score = 0;  // mean probability of the points at `pose`
  bool converged = false;
  int iterations = 0;
};

// Mean grid probability (bilinear) of `points` (in the scan frame) at `pose`.
double scoreAt(const ProbabilityGrid& grid, const PointCloud2D& points, const Pose2& pose);

// Refines `initial` (pose of the scan frame in the grid frame) with Ceres;
// the priors pull towards `prior`.
MatchResult matchScan(const ProbabilityGrid& grid, const PointCloud2D& points, const Pose2& initial,
                      const Pose2& prior, const CeresMatchOptions& options);

struct SearchWindow {
  double linear_x = 0.5, linear_y = 0.5;  // [m] half-widths
  double angular = 0.1;                   // [rad] half-width
};

// A region the search must skip (to find the best match outside the first
// peak): poses within `radius` and `angle` of `center`.
struct SearchExclusion {
  Pose2 center;
  double radius = 0;  // [m]
  double angle = 0;   // [rad]
};

struct CorrelativeResult {
  Pose2 pose;
  double score = 0;          // mean probability at full resolution
  uint64_t candidates = 0;   // scored candidates (the search's work)
};

// Real-time correlative search (Olson 2009, Cartographer's
// RealTimeCorrelativeScanMatcher2D): every candidate of a small window at
// full resolution, scored by the mean probability of the points times
// exp(-(translation_cost |dt|^2 + rotation_cost dyaw^2)), so that among equal
// scores the one nearest the prediction wins. It widens the basin of the
// Ceres refinement from about a cell to the window.
struct RealTimeSearch {
  double linear = 0.15;          // [m] half-width
  double angular = 0.06;         // [rad] half-width
  double translation_cost = 1.0; // [1/m^2]
  double rotation_cost = 1.0;    // [1/rad^2]
  size_t max_points = 250;       // the points are thinned to at most this many
};
CorrelativeResult realTimeMatch(const ProbabilityGrid& grid, const PointCloud2D& points, const Pose2& initial,
                                const RealTimeSearch& search);

// The surfaces a submap has seen, below the grid's resolution: for every
// cell that received hits, the mean of those hits (a wall's points average
// onto the wall, wherever it lies within the cell). refineToSurfaces()
// matches a scan point to the line through the means around it.
class SurfaceMap {
 public:
  explicit SurfaceMap(double cell = 0.05) : cell_(cell) {}
  void insert(const PointCloud2D& points);
  // The mean nearest to q among the cells within `reach` cells, and the
  // normal of the line fitted through the means of the 5 x 5 cells around
  // it; false when there is none or the neighbourhood is not a line.
  bool line(const Eigen::Vector2d& q, Eigen::Vector2d* point, Eigen::Vector2d* normal, int reach = 2) const;
  size_t size() const { return cells_.size(); }
  size_t memoryBytes() const { return cells_.size() * (sizeof(uint64_t) + sizeof(Acc) + 16); }

 private:
  struct Acc {
    float sx = 0, sy = 0;
    uint32_t n = 0;
  };
  uint64_t key(int i, int j) const {
    return (static_cast<uint64_t>(static_cast<uint32_t>(i)) << 32) | static_cast<uint32_t>(j);
  }
  const Acc* find(int i, int j) const;
  double cell_;
  std::unordered_map<uint64_t, Acc> cells_;
};

struct SurfaceMatchOptions {
  int iterations = 5;
  double max_distance = 0.15;        // [m] correspondences farther than this are dropped
  double huber = 0.02;               // [m]
  double translation_weight = 2.0;   // as CeresMatchOptions, per point-to-line residual of the mean point
  double rotation_weight = 5.0;
};

// Point-to-line Gauss-Newton of `points` (scan frame) against the surfaces,
// from `initial`, with the priors towards `prior`; the result's score is
// the fraction of points with a correspondence.
MatchResult refineToSurfaces(const SurfaceMap& map, const PointCloud2D& points, const Pose2& initial,
                             const Pose2& prior, const SurfaceMatchOptions& options);

class FastCorrelativeMatcher {
 public:
  // Precomputes `depth` levels (level 0 = the grid) of the grid.
  FastCorrelativeMatcher(const ProbabilityGrid& grid, int depth);

  // Best pose within the window around `initial` whose score exceeds
  // min_score; false when none does. `max_range` sets the angular step
  // (one cell at that range); 0 = the farthest point.
  bool match(const PointCloud2D& points, const Pose2& initial, const SearchWindow& window, double min_score,
             CorrelativeResult* result, const SearchExclusion* exclude = nullptr, double max_range = 0) const;
  // The same by scoring every candidate at full resolution.
  bool bruteForce(const PointCloud2D& points, const Pose2& initial, const SearchWindow& window, double min_score,
                  CorrelativeResult* result, double max_range = 0) const;

  int depth() const { return static_cast<int>(levels_.size()); }
  size_t memoryBytes() const;

 private:
  struct Level {
    int width = 0, height = 0;  // level cells; cell (0,0) is grid cell (-(w-1), -(w-1))
    int offset = 0;             // 2^d - 1
    std::vector<uint8_t> cells;
    uint8_t at(int gi, int gj) const {  // gi, gj: grid cell indices
      const int i = gi + offset, j = gj + offset;
      if (i < 0 || j < 0 || i >= width || j >= height) return 0;
      return cells[static_cast<size_t>(j) * width + i];
    }
  };
  struct Discretized;
  struct Candidate;
  Discretized discretize(const PointCloud2D& points, const Pose2& initial, const SearchWindow& window,
                         double max_range) const;
  void score(const Discretized& d, int level, std::vector<Candidate>* candidates) const;
  bool branchAndBound(const Discretized& d, std::vector<Candidate>& candidates, int level, double* best_score,
                      Candidate* best, const SearchExclusion* exclude, uint64_t* work) const;
  bool excluded(const Discretized& d, const Candidate& c, int level, const SearchExclusion* exclude,
                bool whole_block) const;

  double resolution_ = 0.05;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  std::vector<Level> levels_;
};

}  // namespace slam
}  // namespace robobim
