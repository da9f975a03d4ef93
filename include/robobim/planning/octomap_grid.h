// 3D clearance from an OctoMap: the slab of the octree the robot's body can
// touch (above the floor, below the robot's height: tables, overhangs) as a
// 2D occupancy grid, and overlaying such obstacles onto a 2D map.
#pragma once

#include <string>

#include "robobim/common/occupancy_grid.h"

namespace robobim {
class RobotModel;
namespace planning {

struct OctomapSlab {
  double z_min = 0.05;     // [m] voxels entirely below (the floor) do not block
  double z_max = 1.4;      // [m] voxels entirely above (ceilings, lintels) do not block
  double resolution = 0;   // [m] of the grid; 0: the octree's resolution
};

// Highest point of the robot's collision shapes (URDF), the gimbal anywhere
// in its range: the default z_max of the slab.
double robotHeight(const RobotModel& model);

// Reads an OctoMap file (.bt binary or .ot) and projects the slab onto a
// grid over the octree's x-y extent (axis-aligned, origin yaw 0): a cell is
// occupied (100) when an occupied voxel in the slab overlaps it, free (0)
// when only free voxels do, unknown (-1) otherwise. Throws MapLoadError.
OccupancyGrid2D octomapToGrid(const std::string& path, const OctomapSlab& slab);

// Marks as occupied every cell of `grid` whose centre lies in an occupied
// cell of `obstacles` (any resolution, origin or rotation). Other cells keep
// their value.
void addObstacles(OccupancyGrid2D& grid, const OccupancyGrid2D& obstacles);

}  // namespace planning
}  // namespace robobim
