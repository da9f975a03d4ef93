// Rasterises a world mesh into the one 2D occupancy grid of RoboBIM
// (robobim::OccupancyGrid2D, common/occupancy_grid.h: map_server files via
// writeMapServer) for the planner: a cell is occupied when any triangle
// passes through the vertical slab [z_min, z_max] above it (the part of the
// world the robot's body can touch). ROS-free.
#pragma once

#include "robobim/common/occupancy_grid.h"
#include "robobim/sim/mesh.h"
#include "robobim/sim/world.h"

#include <Eigen/Geometry>

namespace robobim {
namespace sim {

struct RasterOptions {
  double resolution = 0.05;  // [m]
  double z_min = 0.05;       // [m] geometry below this (the floor) does not block
  double z_max = 1.4;        // [m] robot height: geometry above it does not block
  double margin = 0.5;       // [m] free border around the geometry's bounds
};

// Rasterises `mesh` after applying `frame_T_mesh` (e.g. World::mapFromWorld()
// so that the grid is in the robot's map frame). A cell is occupied when a
// triangle clipped to the slab overlaps the cell's square (touching counts),
// so thin walls never leak. Cells are kFree or kOccupied; the grid's axes are
// the frame's axes (origin yaw 0).
OccupancyGrid2D rasterise(const TriangleMesh& mesh, const Eigen::Isometry3d& frame_T_mesh,
                          const RasterOptions& options);

// rasterise() of the world's mesh plus the solid interiors of its walls,
// boxes and cylinders (a mesh only has surfaces, so a thick wall would come
// out as two lines with free cells between them). Openings that span the
// whole slab (doors) stay free; a window with a sill below z_max blocks.
OccupancyGrid2D rasteriseWorld(const World& world, const Eigen::Isometry3d& frame_T_world,
                               const RasterOptions& options);

}  // namespace sim
}  // namespace robobim
