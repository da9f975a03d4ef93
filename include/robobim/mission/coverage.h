// Step 3 support: which part of the observable wall area has points. The
// observable surface is the step-2 wall segments from the floor to their
// height, in cells (along x height); points arriving during the scan (map
// frame) mark the cell they fall on when they lie within a tolerance of the
// face. Uncovered groups of cells larger than a configurable area are
// holes; each becomes a re-scan goal in front of it at the scan distance.
// ROS-free.
#pragma once

#include "robobim/common/geometry.h"
#include "robobim/mission/grid_analysis.h"
#include "robobim/mission/scan_plan.h"

#include <Eigen/Core>
#include <string>
#include <vector>

namespace robobim {
namespace mission {

struct CoverageConfig {
  double cell = 0.05;               // [m] coverage cells on the walls
  double wall_height = 2.6;         // [m] observable height of every segment
  double face_tolerance = 0.05;     // [m] a point this close to the face counts
  int min_points = 2;               // per covered cell
  double hole_min_area = 0.05;      // [m^2] smaller uncovered groups are not holes
  double rescan_distance = 1.5;     // [m] re-scan goal in front of a hole (clamped to what fits)
};

template <class V>
void forEachParameter(CoverageConfig& c, V&& v) {
  v("cell", c.cell);
  v("wall_height", c.wall_height);
  v("face_tolerance", c.face_tolerance);
  v("min_points", c.min_points);
  v("hole_min_area", c.hole_min_area);
  v("rescan_distance", c.rescan_distance);
}

struct CoverageHole {
  int segment = -1;
  double along_min = 0, along_max = 0, z_min = 0, z_max = 0;  // [m]
  double area = 0;                                            // [m^2]
  Eigen::Vector3d center = Eigen::Vector3d::Zero();           // map frame
};

struct RescanGoal {
  Pose2 pose;
  CoverageHole hole;
  std::string note;
};

class SurfaceCoverage {
 public:
  SurfaceCoverage(const std::vector<WallSegment>& segments, const CoverageConfig& c = CoverageConfig());

  // Points in the map frame (x, y, z); returns how many fell on a wall cell.
  size_t addPoints(const std::vector<Eigen::Vector3f>& points);
  size_t cells() const;          // observable cells
  size_t coveredCells() const;
  double coverage() const;       // [0, 1]
  double coverage(int segment) const;
  std::vector<CoverageHole> holes() const;
  // For each hole a goal facing along the wall, at rescan_distance in front of
  // the hole (or the closest distance that is footprint-free and reachable
  // from `from`); holes without any are returned in `unreachable`.
  std::vector<RescanGoal> rescanGoals(const GridAnalysis& a, const Pose2& from,
                                      std::vector<CoverageHole>* unreachable = nullptr) const;
  const std::vector<WallSegment>& segments() const { return segments_; }

 private:
  struct SegGrid {
    int nx = 0, nz = 0;
    std::vector<uint16_t> count;
  };
  CoverageConfig config_;
  std::vector<WallSegment> segments_;
  std::vector<SegGrid> grids_;
  // Spatial hash of segments (0.5 m cells) for the point association.
  double hash_cell_ = 0.5;
  Eigen::Vector2d hash_min_ = Eigen::Vector2d::Zero();
  int hash_w_ = 0, hash_h_ = 0;
  std::vector<std::vector<int>> hash_;
};

}  // namespace mission
}  // namespace robobim
