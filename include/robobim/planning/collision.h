// Footprint collision checking against an occupancy grid: an exact Euclidean
// distance transform of the obstacle cells, a conservative circle-cover test
// against it far from obstacles, and an exact polygon-versus-cells test
// (scanline rasterisation of the oriented footprint) near them.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "robobim/common/occupancy_grid.h"
#include "robobim/planning/types.h"

namespace robobim {
class RobotModel;
namespace planning {

// Cells j, i0..i1 of one grid row.
struct CellRun {
  int j, i0, i1;
};

struct Circle {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 0;
};

// The robot's ground footprint: a convex polygon in base_link (CCW), with a
// cover of circles (their union contains the polygon) for the fast test.
class Footprint {
 public:
  Footprint() = default;
  // Takes the convex hull of `points`; throws std::invalid_argument if it has
  // no area. `cover_tolerance` bounds how far the circle cover may stick out
  // beyond the polygon's minimum-area bounding rectangle [m].
  explicit Footprint(const std::vector<Eigen::Vector2d>& points, double cover_tolerance = 0.015);
  // The convex hull of the footprint links' collision boxes (RobotModel::footprintPolygon).
  static Footprint fromRobotModel(const RobotModel& model, double cover_tolerance = 0.015);

  const std::vector<Eigen::Vector2d>& polygon() const { return polygon_; }
  const std::vector<Circle>& coverCircles() const { return circles_; }
  // A circle inside the polygon (at its centroid); any collision-free pose
  // keeps this disk free, which the reachability pre-check uses.
  const Circle& inscribedCircle() const { return inscribed_; }
  // Largest distance of a polygon point from base_link [m]: bounds how far a
  // footprint point moves when the pose rotates.
  double maxRadius() const { return max_radius_; }
  // Every edge pushed outwards by `margin` (a superset of the Minkowski sum
  // with a disk of that radius).
  Footprint inflated(double margin) const;

 private:
  std::vector<Eigen::Vector2d> polygon_;
  std::vector<Circle> circles_;
  Circle inscribed_;
  double max_radius_ = 0;
  double cover_tolerance_ = 0.015;
};

// Exact Euclidean distance transform (Felzenszwalb & Huttenlocher) with the
// nearest obstacle cell of every cell. Cells outside the grid are obstacles.
class DistanceField {
 public:
  DistanceField() = default;
  // obstacle[j * width + i] != 0 marks an obstacle cell.
  DistanceField(int width, int height, double resolution, const std::vector<uint8_t>& obstacle);
  // Distance from the centre of cell (i, j) to the centre of the nearest
  // obstacle cell [m]; 0 on obstacles and outside the grid.
  float distance(int i, int j) const {
    if (i < 0 || j < 0 || i >= width_ || j >= height_) return 0.f;
    return dist_[idx(i, j)];
  }
  // Nearest obstacle cell of (i, j) (may lie one cell outside the grid).
  Eigen::Vector2i nearestObstacle(int i, int j) const;
  float maxDistance() const { return max_distance_; }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  size_t idx(int i, int j) const { return static_cast<size_t>(j) * width_ + i; }
  int width_ = 0, height_ = 0;
  double resolution_ = 0;
  float max_distance_ = 0;
  std::vector<float> dist_;          // [m]
  std::vector<int32_t> nearest_;     // padded index of the nearest obstacle, (w+2) columns
};

struct CollisionOptions {
  bool unknown_is_obstacle = true;  // cells with value -1
  int occupied_threshold = 65;      // cells with value >= this are obstacles
  double margin = 0.05;             // [m] safety margin added to the footprint (> 0)
};

// Footprint-versus-grid checks. Poses are in the map frame (the grid's
// origin may be rotated). Immutable after construction: safe to share
// between threads.
class CollisionChecker {
 public:
  // Throws std::invalid_argument for an invalid grid or margin.
  CollisionChecker(const OccupancyGrid2D& grid, const Footprint& footprint,
                   const CollisionOptions& options = CollisionOptions());

  // The inflated footprint (footprint + margin) touches no obstacle cell.
  bool isFree(const Pose2& pose) const;
  // Exact polygon-vs-cells test only (no distance-field shortcut); `inflated`
  // selects footprint + margin or the bare footprint.
  bool isFreeExact(const Pose2& pose, bool inflated) const;
  // Conservative lower bound of the distance between the bare footprint and
  // the nearest obstacle [m] (negative means "may collide").
  double clearanceLowerBound(const Pose2& pose) const;
  // Distance between the bare footprint and the nearest obstacle cell [m]
  // (within about resolution/4), 0 when it collides. For metrics.
  double clearance(const Pose2& pose) const;

  // Certified continuous check of a curve pose(s), s in [0, length], whose
  // base_link moves at unit speed with |curvature| <= max_curvature: the bare
  // footprint keeps at least margin/2 from every obstacle cell everywhere on
  // the curve (step sizes follow from the distance field, so far from
  // obstacles a curve costs a few look-ups).
  bool isCurveFree(const std::function<Pose2(double)>& pose_at, double length,
                   double max_curvature) const;
  // Length of the certified-free initial part of the curve (== length when
  // the whole curve is free).
  double freeLength(const std::function<Pose2(double)>& pose_at, double length,
                    double max_curvature) const;
  // Step along a curve for which margin/2 clearance is certified between two
  // exact checks of the inflated footprint.
  double exactStep(double max_curvature) const;

  // Cells (grid indices) touched by the (inflated or bare) footprint at a
  // pose given in the grid frame, appended to `cells` as (i, j).
  void footprintCells(const Pose2& pose_grid, bool inflated,
                      std::vector<Eigen::Vector2i>& cells) const;
  // The same as row runs (one per row), appended to `runs`.
  void footprintRuns(const Pose2& pose_grid, bool inflated, std::vector<CellRun>& runs) const;

  bool isObstacleCell(int i, int j) const {
    return !grid_.inside(i, j) || obstacle_[static_cast<size_t>(j) * grid_.width + i] != 0;
  }
  // No obstacle cell in row j, columns i0..i1 (outside the grid = obstacle).
  bool isRowFree(int j, int i0, int i1) const {
    if (j < 0 || j >= grid_.height || i0 < 0 || i1 >= grid_.width) return false;
    const int32_t* row = row_prefix_.data() + static_cast<size_t>(j) * (grid_.width + 1);
    return row[i1 + 1] == row[i0];
  }
  // True when some pose of the map fits the footprint's inscribed circle.
  bool hasFreeSpace() const;

  Pose2 toGrid(const Pose2& map_pose) const;
  Pose2 toMap(const Pose2& grid_pose) const;
  Eigen::Vector2i cellOf(const Pose2& map_pose) const;

  const OccupancyGrid2D& grid() const { return grid_; }
  const DistanceField& field() const { return field_; }
  const Footprint& footprint() const { return footprint_; }
  const Footprint& inflatedFootprint() const { return inflated_; }
  const CollisionOptions& options() const { return options_; }


 private:
  bool polygonFree(const std::vector<Eigen::Vector2d>& polygon, const Pose2& pose_grid) const;
  double circleLowerBound(const Circle& c, const Pose2& pose_grid, double cos_yaw,
                          double sin_yaw) const;

  OccupancyGrid2D grid_;
  Footprint footprint_, inflated_;
  CollisionOptions options_;
  std::vector<uint8_t> obstacle_;
  std::vector<int32_t> row_prefix_;  // per row: obstacle cells left of column i
  DistanceField field_;
  double cos_o_ = 1, sin_o_ = 0;
};

// Calls f(i, j) for every grid cell (resolution `res`, cell (i, j) covers
// [i, i+1) x [j, j+1) * res) that intersects the convex polygon (grid-frame
// metres). Stops early and returns false when f returns false.
bool forEachCellInConvexPolygon(const std::vector<Eigen::Vector2d>& polygon, double res,
                                const std::function<bool(int, int)>& f);

}  // namespace planning
}  // namespace robobim
