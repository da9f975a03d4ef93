// What the mission needs to know about an occupancy grid (the live SLAM map
// or the saved one): which cells are free, occupied or unknown, the distance
// of every cell to the nearest blocked cell (exact Euclidean distance
// transform), and where the robot's footprint fits (the configuration-space
// free region, approximated by the clearance of base_link against the
// footprint's half width plus a margin). Works in grid indices; the grid's
// origin may be rotated. ROS-free.
#pragma once

#include "robobim/common/geometry.h"
#include "robobim/common/occupancy_grid.h"

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace robobim {
namespace mission {

struct GridClassifier {
  int free_max = 25;          // values 0..free_max are free
  int occupied_min = 65;      // values >= occupied_min are occupied; between / -1: unknown
  bool unknown_blocks = true; // unknown cells count as blocked for clearance and footprint
};

using Cell = Eigen::Vector2i;

class GridAnalysis {
 public:
  // `robot_radius` [m]: the clearance base_link needs (footprint half width +
  // margin) for a cell to be in the footprint-free region. Throws
  // std::invalid_argument for a malformed grid.
  GridAnalysis(const OccupancyGrid2D& grid, double robot_radius, const GridClassifier& c = GridClassifier());

  const OccupancyGrid2D& grid() const { return grid_; }
  int width() const { return grid_.width; }
  int height() const { return grid_.height; }
  double resolution() const { return grid_.resolution; }
  double robotRadius() const { return robot_radius_; }
  const GridClassifier& classifier() const { return classifier_; }

  bool inside(int i, int j) const { return grid_.inside(i, j); }
  bool inside(const Cell& c) const { return grid_.inside(c.x(), c.y()); }
  bool isFree(int i, int j) const { return inside(i, j) && cls_[idx(i, j)] == kFree; }
  bool isOccupied(int i, int j) const { return inside(i, j) && cls_[idx(i, j)] == kOcc; }
  // Unknown, and outside the grid.
  bool isUnknown(int i, int j) const { return !inside(i, j) || cls_[idx(i, j)] == kUnk; }
  // Occupied, unknown when the classifier says so, or outside the grid.
  bool isBlocked(int i, int j) const {
    return !inside(i, j) || cls_[idx(i, j)] == kOcc || (classifier_.unknown_blocks && cls_[idx(i, j)] == kUnk);
  }
  // Distance from the cell centre to the nearest blocked cell's surface [m]
  // (centre distance - resolution/2; 0 on blocked cells and outside).
  double clearance(int i, int j) const {
    return inside(i, j) ? std::max(0.0, static_cast<double>(dist_[idx(i, j)]) - 0.5 * grid_.resolution) : 0.0;
  }
  double clearance(const Cell& c) const { return clearance(c.x(), c.y()); }
  // Nearest blocked cell (may lie outside the grid by one cell).
  Cell nearestBlocked(int i, int j) const;
  // The footprint fits at this cell: free with clearance >= robot radius.
  bool fits(int i, int j) const { return isFree(i, j) && clearance(i, j) >= robot_radius_ - 1e-9; }
  bool fits(const Cell& c) const { return fits(c.x(), c.y()); }

  // Map frame <-> grid indices. cellOf returns false outside the grid.
  bool cellOf(const Eigen::Vector2d& p, Cell* c) const;
  Eigen::Vector2d center(const Cell& c) const { return grid_.cellCenter(c.x(), c.y()); }
  // Direction (grid frame) -> map frame yaw.
  double yawToMap(double grid_yaw) const { return wrapAngle(grid_yaw + grid_.origin.yaw); }
  double yawToGrid(double map_yaw) const { return wrapAngle(map_yaw - grid_.origin.yaw); }
  // Unit vector (map frame) from the nearest blocked cell towards the cell.
  Eigen::Vector2d awayFromWall(const Cell& c) const;

  // Cells reachable from `from` through footprint-free cells (8-connected),
  // as a mask (1 = reachable); empty mask when `from` does not fit.
  std::vector<uint8_t> reachable(const Cell& from) const;
  // The footprint-free cell nearest to p (Euclidean, within max_distance [m]),
  // or false.
  bool nearestFitting(const Eigen::Vector2d& p, double max_distance, Cell* out) const;
  // Breadth-first geodesic distance [m] (8-connected, diagonal sqrt 2) from
  // the seeds through cells where `pass` holds; +inf elsewhere.
  std::vector<float> geodesic(const std::vector<Cell>& seeds, const std::function<bool(int, int)>& pass) const;

  size_t idx(int i, int j) const { return static_cast<size_t>(j) * grid_.width + i; }
  size_t countFree() const;

 private:
  static constexpr uint8_t kFree = 0, kOcc = 1, kUnk = 2;
  OccupancyGrid2D grid_;
  GridClassifier classifier_;
  double robot_radius_;
  std::vector<uint8_t> cls_;
  std::vector<float> dist_;       // [m] centre to nearest blocked centre
  std::vector<int32_t> nearest_;  // padded index (w + 2 columns) of the nearest blocked cell
};

// Eight neighbours, counter-clockwise from east.
extern const int kDx8[8];
extern const int kDy8[8];

// Exact squared Euclidean distance transform (Felzenszwalb & Huttenlocher)
// of a mask (1 = feature) on a w x h grid, distances in cells; `nearest`
// receives the index of the nearest feature cell. With no feature at all the
// distances are +inf and nearest -1.
void distanceTransform(int w, int h, const std::vector<uint8_t>& feature, std::vector<float>* dist_sq,
                       std::vector<int32_t>* nearest);

}  // namespace mission
}  // namespace robobim
