#include "robobim/planning/octomap_grid.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "robobim/common/robot_model.h"

namespace robobim {
namespace planning {

double robotHeight(const RobotModel& model) {
  const GimbalParams& g = model.gimbal();
  double top = 0;
  for (int k = 0; k <= 36; ++k) {
    const double angle = g.lower + (g.upper - g.lower) * k / 36.0;
    for (const auto& link : model.links()) {
      const Eigen::Isometry3d pose = model.linkPose(link, model.isOnGimbal(link) ? angle : 0.0);
      for (const auto& s : model.collisionShapes(link)) {
        const Eigen::Isometry3d p = pose * s.origin;
        if (s.type == CollisionShape::Type::Sphere) {
          top = std::max(top, p.translation().z() + s.radius);
          continue;
        }
        // Corners of the box, or of the cylinder's bounding box.
        const Eigen::Vector3d half = s.type == CollisionShape::Type::Box
                                         ? Eigen::Vector3d(0.5 * s.size)
                                         : Eigen::Vector3d(s.radius, s.radius, 0.5 * s.length);
        for (int c = 0; c < 8; ++c) {
          const Eigen::Vector3d corner((c & 1 ? 1 : -1) * half.x(), (c & 2 ? 1 : -1) * half.y(),
                                       (c & 4 ? 1 : -1) * half.z());
          top = std::max(top, (p * corner).z());
        }
      }
    }
  }
  return top;
}

OccupancyGrid2D octomapToGrid(const std::string& path, const OctomapSlab& slab) {
  if (!(slab.z_max > slab.z_min)) throw MapLoadError("octomap slab: z_max must be > z_min");
  std::unique_ptr<octomap::AbstractOcTree> abstract;
  std::unique_ptr<octomap::OcTree> tree;
  const bool binary = path.size() >= 3 && path.substr(path.size() - 3) == ".bt";
  if (binary) {
    tree.reset(new octomap::OcTree(0.1));
    if (!tree->readBinary(path)) throw MapLoadError("cannot read OctoMap '" + path + "'");
  } else {
    abstract.reset(octomap::AbstractOcTree::read(path));
    auto* t = dynamic_cast<octomap::OcTree*>(abstract.get());
    if (!t) throw MapLoadError("'" + path + "' is not an OctoMap OcTree (.bt or .ot)");
    abstract.release();
    tree.reset(t);
  }
  if (tree->size() == 0) throw MapLoadError("OctoMap '" + path + "' is empty");
  double x0, y0, z0, x1, y1, z1;
  tree->getMetricMin(x0, y0, z0);
  tree->getMetricMax(x1, y1, z1);
  OccupancyGrid2D g;
  g.resolution = slab.resolution > 0 ? slab.resolution : tree->getResolution();
  g.origin = Pose2(std::floor(x0 / g.resolution) * g.resolution, std::floor(y0 / g.resolution) * g.resolution, 0);
  g.width = std::max(1, static_cast<int>(std::ceil((x1 - g.origin.x) / g.resolution)));
  g.height = std::max(1, static_cast<int>(std::ceil((y1 - g.origin.y) / g.resolution)));
  g.data.assign(static_cast<size_t>(g.width) * g.height, -1);
  const octomap::point3d lo(x0, y0, std::max(z0, slab.z_min)), hi(x1, y1, std::min(z1, slab.z_max));
  if (lo.z() >= hi.z()) return g;  // the map has nothing at the robot's height
  for (auto it = tree->begin_leafs_bbx(lo, hi), end = tree->end_leafs_bbx(); it != end; ++it) {
    const double half = 0.5 * it.getSize();
    const octomap::point3d c = it.getCoordinate();
    if (c.z() + half <= slab.z_min || c.z() - half >= slab.z_max) continue;
    const bool occupied = tree->isNodeOccupied(*it);
    // Cells whose square overlaps the voxel's footprint (touching excluded).
    const int i0 = static_cast<int>(std::floor((c.x() - half - g.origin.x) / g.resolution + 1e-9));
    const int i1 = static_cast<int>(std::ceil((c.x() + half - g.origin.x) / g.resolution - 1e-9)) - 1;
    const int j0 = static_cast<int>(std::floor((c.y() - half - g.origin.y) / g.resolution + 1e-9));
    const int j1 = static_cast<int>(std::ceil((c.y() + half - g.origin.y) / g.resolution - 1e-9)) - 1;
    for (int j = std::max(0, j0); j <= std::min(g.height - 1, j1); ++j)
      for (int i = std::max(0, i0); i <= std::min(g.width - 1, i1); ++i) {
        int8_t& v = g.at(i, j);
        if (occupied) v = 100;
        else if (v < 0) v = 0;
      }
  }
  return g;
}

void addObstacles(OccupancyGrid2D& grid, const OccupancyGrid2D& obstacles) {
  const double c = std::cos(grid.origin.yaw), s = std::sin(grid.origin.yaw);
  const double oc = std::cos(obstacles.origin.yaw), os = std::sin(obstacles.origin.yaw);
  for (int j = 0; j < grid.height; ++j)
    for (int i = 0; i < grid.width; ++i) {
      // Cell centre: grid frame -> map -> obstacles' grid frame.
      const double gx = (i + 0.5) * grid.resolution, gy = (j + 0.5) * grid.resolution;
      const double mx = grid.origin.x + c * gx - s * gy, my = grid.origin.y + s * gx + c * gy;
      const double dx = mx - obstacles.origin.x, dy = my - obstacles.origin.y;
      const double ox = oc * dx + os * dy, oy = -os * dx + oc * dy;
      const int oi = static_cast<int>(std::floor(ox / obstacles.resolution));
      const int oj = static_cast<int>(std::floor(oy / obstacles.resolution));
      if (obstacles.inside(oi, oj) && obstacles.at(oi, oj) >= 50) grid.at(i, j) = 100;
    }
}

}  // namespace planning
}  // namespace robobim
