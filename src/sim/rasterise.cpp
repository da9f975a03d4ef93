#include "robobim/sim/rasterise.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace robobim {
namespace sim {

namespace {

using Poly3 = std::vector<Eigen::Vector3d>;

// Sutherland-Hodgman clip of a convex polygon against z >= z0 (keep_above)
// or z <= z0.
Poly3 clipZ(const Poly3& in, double z0, bool keep_above) {
  Poly3 out;
  const size_t n = in.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& a = in[i];
    const Eigen::Vector3d& b = in[(i + 1) % n];
    const bool ia = keep_above ? a.z() >= z0 : a.z() <= z0;
    const bool ib = keep_above ? b.z() >= z0 : b.z() <= z0;
    if (ia) out.push_back(a);
    if (ia != ib) {
      const double t = (z0 - a.z()) / (b.z() - a.z());
      out.push_back(a + t * (b - a));
    }
  }
  return out;
}

// Separating-axis test between a convex 2D polygon (possibly degenerate to a
// segment or a point) and an axis-aligned square. Touching counts as overlap.
bool overlaps(const std::vector<Eigen::Vector2d>& poly, const std::vector<Eigen::Vector2d>& axes,
              const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  // Axes x and y are covered by the caller's bounding-box loop.
  const Eigen::Vector2d corners[4] = {lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}};
  for (const auto& ax : axes) {
    double pmin = 1e300, pmax = -1e300, bmin = 1e300, bmax = -1e300;
    for (const auto& p : poly) {
      const double d = ax.dot(p);
      pmin = std::min(pmin, d);
      pmax = std::max(pmax, d);
    }
    for (const auto& c : corners) {
      const double d = ax.dot(c);
      bmin = std::min(bmin, d);
      bmax = std::max(bmax, d);
    }
    if (pmax < bmin - 1e-12 || bmax < pmin - 1e-12) return false;
  }
  return true;
}

OccupancyGrid2D emptyGrid(const TriangleMesh& mesh, const Eigen::Isometry3d& frame_T_mesh,
                          const RasterOptions& o) {
  if (!(o.resolution > 0)) throw std::runtime_error("rasterise: resolution must be > 0");
  if (!(o.z_max > o.z_min)) throw std::runtime_error("rasterise: z_max must be above z_min");
  if (!(o.margin >= 0)) throw std::runtime_error("rasterise: margin must be >= 0");
  // Bounds of the whole mesh in the target frame (floor included, so the grid
  // covers the building even where nothing blocks).
  Eigen::AlignedBox2d box;
  for (const auto& v : mesh.vertices) box.extend((frame_T_mesh * v.cast<double>()).head<2>());
  if (box.isEmpty()) throw std::runtime_error("rasterise: the mesh is empty");
  OccupancyGrid2D g;
  g.resolution = o.resolution;
  // Snap the origin to the resolution so that grids of one world line up.
  const Eigen::Vector2d origin = ((box.min().array() - o.margin) / o.resolution).floor() * o.resolution;
  g.origin = Pose2(origin.x(), origin.y(), 0.0);
  const Eigen::Vector2d extent = box.max() + Eigen::Vector2d::Constant(o.margin) - origin;
  g.width = static_cast<int>(std::ceil(extent.x() / o.resolution));
  g.height = static_cast<int>(std::ceil(extent.y() / o.resolution));
  if (static_cast<double>(g.width) * g.height > 4e8)
    throw std::runtime_error("rasterise: grid of " + std::to_string(g.width) + " x " +
                             std::to_string(g.height) + " cells is too large; raise the resolution");
  g.data.assign(static_cast<size_t>(g.width) * g.height, OccupancyGrid2D::kFree);
  return g;
}

// Marks every cell whose square overlaps the convex polygon `poly`.
void markConvex(OccupancyGrid2D& g, const std::vector<Eigen::Vector2d>& poly) {
  if (poly.empty()) return;
  Eigen::AlignedBox2d pb;
  for (const auto& q : poly) pb.extend(q);
  std::vector<Eigen::Vector2d> axes;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d e = poly[(i + 1) % poly.size()] - poly[i];
    const double len = e.norm();
    if (len > 1e-12) axes.emplace_back(-e.y() / len, e.x() / len);
  }
  const Eigen::Vector2d origin(g.origin.x, g.origin.y);  // the raster's grids have yaw 0
  const int x0 = std::max(0, static_cast<int>(std::floor((pb.min().x() - origin.x()) / g.resolution)));
  const int y0 = std::max(0, static_cast<int>(std::floor((pb.min().y() - origin.y()) / g.resolution)));
  const int x1 = std::min(g.width - 1, static_cast<int>(std::floor((pb.max().x() - origin.x()) / g.resolution)));
  const int y1 = std::min(g.height - 1, static_cast<int>(std::floor((pb.max().y() - origin.y()) / g.resolution)));
  for (int iy = y0; iy <= y1; ++iy)
    for (int ix = x0; ix <= x1; ++ix) {
      int8_t& cell = g.at(ix, iy);
      if (cell == OccupancyGrid2D::kOccupied) continue;
      const Eigen::Vector2d lo = origin + g.resolution * Eigen::Vector2d(ix, iy);
      const Eigen::Vector2d hi = lo + Eigen::Vector2d::Constant(g.resolution);
      if (overlaps(poly, axes, lo, hi)) cell = OccupancyGrid2D::kOccupied;
    }
}

void markSurfaces(OccupancyGrid2D& g, const TriangleMesh& mesh, const Eigen::Isometry3d& frame_T_mesh,
                  const RasterOptions& o) {
  std::vector<Eigen::Vector2d> poly;
  for (const auto& t : mesh.triangles) {
    Poly3 p{frame_T_mesh * mesh.vertices[t[0]].cast<double>(),
            frame_T_mesh * mesh.vertices[t[1]].cast<double>(),
            frame_T_mesh * mesh.vertices[t[2]].cast<double>()};
    p = clipZ(p, o.z_min, true);
    if (p.empty()) continue;
    p = clipZ(p, o.z_max, false);
    if (p.empty()) continue;
    poly.clear();
    for (const auto& q : p) poly.push_back(q.head<2>());
    markConvex(g, poly);
  }
}

std::vector<Eigen::Vector2d> transformed(const Eigen::Isometry3d& t,
                                         const std::vector<Eigen::Vector2d>& pts) {
  std::vector<Eigen::Vector2d> out;
  for (const auto& p : pts) out.push_back((t * Eigen::Vector3d(p.x(), p.y(), 0)).head<2>());
  return out;
}

}  // namespace

OccupancyGrid2D rasterise(const TriangleMesh& mesh, const Eigen::Isometry3d& frame_T_mesh,
                          const RasterOptions& o) {
  OccupancyGrid2D g = emptyGrid(mesh, frame_T_mesh, o);
  markSurfaces(g, mesh, frame_T_mesh, o);
  return g;
}

OccupancyGrid2D rasteriseWorld(const World& w, const Eigen::Isometry3d& frame_T_world,
                               const RasterOptions& o) {
  OccupancyGrid2D g = emptyGrid(w.mesh, frame_T_world, o);
  markSurfaces(g, w.mesh, frame_T_world, o);
  // Solid interiors: the footprints of walls (less the openings that clear
  // the whole slab), boxes and cylinders that reach into the slab.
  for (size_t i = 0; i < w.walls.size(); ++i) {
    const WallSpec& wall = w.walls[i];
    if (wall.height < o.z_min) continue;
    const double len = wall.length();
    const Eigen::Vector2d dir = (wall.to - wall.from) / len, nrm(-dir.y(), dir.x());
    const double h = 0.5 * wall.thickness;
    std::vector<std::pair<double, double>> gaps;
    for (const auto& op : w.openings)
      if (op.wall == static_cast<int>(i) && op.bottom <= o.z_min && op.top >= o.z_max)
        gaps.emplace_back(op.at - 0.5 * op.width, op.at + 0.5 * op.width);
    std::sort(gaps.begin(), gaps.end());
    double u = -h;
    auto piece = [&](double u0, double u1) {
      if (u1 <= u0) return;
      const Eigen::Vector2d a = wall.from + u0 * dir, b = wall.from + u1 * dir;
      markConvex(g, transformed(frame_T_world, {a - h * nrm, b - h * nrm, b + h * nrm, a + h * nrm}));
    };
    for (const auto& gap : gaps) {
      piece(u, gap.first);
      u = gap.second;
    }
    piece(u, len + h);
  }
  for (const auto& b : w.boxes) {
    if (b.center.z() + 0.5 * b.size.z() < o.z_min || b.center.z() - 0.5 * b.size.z() > o.z_max)
      continue;
    const Eigen::Rotation2Dd r(b.yaw);
    std::vector<Eigen::Vector2d> c;
    for (const auto& s : {Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, -1), Eigen::Vector2d(1, 1),
                          Eigen::Vector2d(-1, 1)})
      c.push_back(b.center.head<2>() + r * Eigen::Vector2d(0.5 * s.x() * b.size.x(), 0.5 * s.y() * b.size.y()));
    markConvex(g, transformed(frame_T_world, c));
  }
  for (const auto& cy : w.cylinders) {
    if (cy.bottom + cy.height < o.z_min || cy.bottom > o.z_max) continue;
    const int n = cylinderSegments(cy.radius);
    std::vector<Eigen::Vector2d> c;
    for (int k = 0; k < n; ++k)
      c.push_back(cy.center + cy.radius * Eigen::Vector2d(std::cos(2 * M_PI * k / n),
                                                          std::sin(2 * M_PI * k / n)));
    markConvex(g, transformed(frame_T_world, c));
  }
  return g;
}

}  // namespace sim
}  // namespace robobim
