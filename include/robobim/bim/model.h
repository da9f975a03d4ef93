// Building elements extracted from a run's point cloud (issue 16): floor and
// ceiling slabs, wall faces, walls (two faces paired, or one face with the
// default thickness), openings (doors, windows) and columns, in the run's map
// frame, metres. ROS-free; PCL stays in the .cpp files (plane segmentation by
// PCL region growing on a voxel-thinned copy, refined on every point).
//
// Pipeline (extractModel):
//   1. segmentPlanes: normals + region growing -> planar segments, refit by
//      PCA on the full cloud; horizontal -> slab candidates, vertical -> faces.
//   2. slabs: the floor (the largest low horizontal plane) and ceilings
//      (horizontal planes above the sensor), height and outline.
//   3. faces: vertical segments, coplanar ones merged (also across gaps such
//      as a door reaching the ceiling), normals oriented toward the sensor
//      that saw them, filtered by size and by reaching the ceiling.
//   4. pairFaces: anti-parallel faces 0.05-0.5 m apart that overlap along the
//      wall -> one wall (centreline midway, thickness = their distance);
//      other faces -> walls of the default thickness behind the face,
//      flagged one_sided. Ends snapped to the neighbour's centreline.
//   5. findOpenings: per face, cells without points that the scan could have
//      seen (a free line of sight from the sensor path, VisibilityMap) are
//      holes; those the sensor could not see are occlusions. Holes ->
//      rectangles refined on the surrounding points: doors reach the floor,
//      windows have a sill.
//   6. findColumns: off-wall vertical structures from floor to ceiling with a
//      small footprint: circle fit (cylinder) or oriented rectangle (box).
#pragma once

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace robobim {
namespace bim {

struct BimParams {
  // Segmentation
  double segmentation_voxel = 0.05;   // [m] region growing runs on this voxel grid
  int normal_neighbours = 24;
  int region_neighbours = 12;
  double smoothness_deg = 6.0;        // region growing: max normal angle between neighbours
  double curvature_threshold = 0.15;
  int min_segment_points = 40;        // on the voxel grid
  double plane_distance = 0.03;       // [m] full-cloud inliers of a segment's plane
  double vertical_tolerance_deg = 5;  // |n.z| < sin: vertical face; > cos: horizontal
  // Slabs
  double min_slab_area = 0.5;         // [m^2]
  double slab_thickness = 0.2;        // [m] of the IFC slabs (not measured)
  // Faces and walls
  double coplanar_angle_deg = 2.0;
  double coplanar_distance = 0.03;    // [m]
  double merge_gap = 3.0;             // [m] coplanar faces this close along the line are one face
  double extend_gap = 0.3;            // [m] a face grows along its plane's points across gaps this long
  int merge_stacked = 0;              // 1: coplanar faces one above the other (0.3 m along-wall overlap) merge too
  double min_face_length = 0.5;       // [m]
  double min_face_height = 1.2;       // [m]
  double ceiling_reach = 0.3;         // [m] a wall face's top is at most this far below the ceiling
  double min_wall_thickness = 0.05;   // [m] paired faces this far apart at least
  double max_wall_thickness = 0.5;    // [m] and at most
  double min_pair_overlap = 0.3;      // [m] along the wall
  double default_thickness = 0.2;     // [m] of one-sided walls
  double junction_tolerance = 0.15;   // [m] beyond the two half thicknesses
  // Openings
  double opening_cell = 0.05;         // [m] coverage grid on a face
  double visibility_voxel = 0.05;     // [m] occupancy voxels for the line-of-sight test
  double max_range = 20.0;            // [m] sensor to cell
  double max_incidence_deg = 78.0;    // rays flatter than this to the face do not count
  int rays_per_cell = 10;             // sensor positions tried per empty cell
  double min_opening_width = 0.3;     // [m]
  double min_opening_height = 0.3;    // [m]
  double min_hole_fill = 0.6;         // visible-empty share of the opening's rectangle
  double door_floor_gap = 0.12;       // [m] an opening starting this close to the floor is a door
  int opening_edge_density = 0;       // edges: 0 = innermost point beside the hole (median over rows /
                                      // columns), 1 = where the point density falls off (docs/bim.md)
  // Columns
  double column_cell = 0.05;          // [m]
  double max_column_size = 1.2;       // [m] footprint
  double column_ceiling_reach = 0.3;  // [m]
  double column_min_fill = 0.5;       // share of the height bins with points
};

template <class V>
void forEachParameter(BimParams& c, V&& v) {
  v("segmentation_voxel", c.segmentation_voxel);
  v("normal_neighbours", c.normal_neighbours);
  v("region_neighbours", c.region_neighbours);
  v("smoothness_deg", c.smoothness_deg);
  v("curvature_threshold", c.curvature_threshold);
  v("min_segment_points", c.min_segment_points);
  v("plane_distance", c.plane_distance);
  v("vertical_tolerance_deg", c.vertical_tolerance_deg);
  v("min_slab_area", c.min_slab_area);
  v("slab_thickness", c.slab_thickness);
  v("coplanar_angle_deg", c.coplanar_angle_deg);
  v("coplanar_distance", c.coplanar_distance);
  v("merge_gap", c.merge_gap);
  v("extend_gap", c.extend_gap);
  v("merge_stacked", c.merge_stacked);
  v("min_face_length", c.min_face_length);
  v("min_face_height", c.min_face_height);
  v("ceiling_reach", c.ceiling_reach);
  v("min_wall_thickness", c.min_wall_thickness);
  v("max_wall_thickness", c.max_wall_thickness);
  v("min_pair_overlap", c.min_pair_overlap);
  v("default_thickness", c.default_thickness);
  v("junction_tolerance", c.junction_tolerance);
  v("opening_cell", c.opening_cell);
  v("visibility_voxel", c.visibility_voxel);
  v("max_range", c.max_range);
  v("max_incidence_deg", c.max_incidence_deg);
  v("rays_per_cell", c.rays_per_cell);
  v("min_opening_width", c.min_opening_width);
  v("min_opening_height", c.min_opening_height);
  v("min_hole_fill", c.min_hole_fill);
  v("door_floor_gap", c.door_floor_gap);
  v("opening_edge_density", c.opening_edge_density);
  v("column_cell", c.column_cell);
  v("max_column_size", c.max_column_size);
  v("column_ceiling_reach", c.column_ceiling_reach);
  v("column_min_fill", c.column_min_fill);
}

// A planar segment of the cloud: n . p = d, |n| = 1; point indices into the
// full cloud.
struct PlaneSegment {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double d = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  std::vector<int> indices;
  double rms = 0;  // [m] of the inliers' distances
};

struct Slab {
  std::string kind;                     // "floor" or "ceiling"
  double height = 0;                    // [m] z of the surface
  std::vector<Eigen::Vector2d> outline; // counter-clockwise (convex hull of its points)
  double area = 0;                      // [m^2] covered by points (cells)
  size_t points = 0;
  double rms = 0;
};

// A vertical face: points p with n . p = d (n horizontal, pointing to the
// side the sensor saw it from); u = (-n.y, n.x) runs along it.
struct WallFace {
  Eigen::Vector2d normal = Eigen::Vector2d::UnitX();
  double d = 0;
  double u_min = 0, u_max = 0;          // extent along u [m]
  double z_min = 0, z_max = 0;
  size_t points = 0;
  double rms = 0;
  std::vector<int> indices;             // into the full cloud
  Eigen::Vector2d u() const { return Eigen::Vector2d(-normal.y(), normal.x()); }
  Eigen::Vector2d at(double s) const { return normal * d + u() * s; }
};

struct Opening {
  std::string kind;                     // "door" or "window"
  double along = 0;                     // [m] centre, from the wall's start
  double width = 0, bottom = 0, top = 0;  // [m] bottom/top above the floor slab
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // in the map frame (on the centreline)
  double visible_fill = 0;              // share of its rectangle seen empty
  int face = -1;
};

struct Wall {
  Eigen::Vector2d start = Eigen::Vector2d::Zero(), end = Eigen::Vector2d::Zero();  // centreline
  double thickness = 0;
  double base = 0, height = 0;          // [m] bottom z and height
  bool one_sided = false;               // thickness is the default: one face seen
  bool start_joined = false, end_joined = false;  // snapped to another wall's centreline
  int face_a = -1, face_b = -1;         // indices into Model::faces (b = -1 when one-sided)
  std::vector<Opening> openings;
  double length() const { return (end - start).norm(); }
};

struct Column {
  std::string shape;                    // "cylinder" or "box"
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 0;                    // cylinder
  Eigen::Vector2d size = Eigen::Vector2d::Zero();  // box edges along its yaw and across
  double yaw = 0;                       // [rad] box
  double base = 0, height = 0;
  double rms = 0;                       // [m] of the fit
  size_t points = 0;
};

struct Model {
  std::vector<Slab> slabs;
  std::vector<WallFace> faces;
  std::vector<Wall> walls;
  std::vector<Column> columns;
  double floor_z = 0;
  size_t points = 0, segments = 0;
  std::vector<std::pair<std::string, double>> timing;  // stage -> seconds
};

// Where the sensor was: positions along the path [map], optionally with
// times (sorted) for looking up the origin of a point from its time.
struct SensorPath {
  std::vector<double> times;
  std::vector<Eigen::Vector3d> positions;
  // Position at time t (linear interpolation, clamped); requires times.
  Eigen::Vector3d at(double t) const;
  bool empty() const { return positions.empty(); }
};

// Occupancy voxels of the whole cloud for the line-of-sight test (hashed).
class VisibilityMap {
 public:
  VisibilityMap(const std::vector<Eigen::Vector3f>& points, double voxel);
  ~VisibilityMap();
  VisibilityMap(const VisibilityMap&) = delete;
  VisibilityMap& operator=(const VisibilityMap&) = delete;
  bool occupied(const Eigen::Vector3d& p) const;
  // True when no occupied voxel lies on the segment a -> b (sampled at half
  // a voxel).
  bool free(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// --- stages (each unit-tested) ---

// Planar segments (region growing on the voxel grid, refit on all points).
std::vector<PlaneSegment> segmentPlanes(const std::vector<Eigen::Vector3f>& points, const BimParams& params);

// Vertical segments -> oriented, merged, filtered faces. `ceiling_z` is the
// highest ceiling (NaN when none was found); faces must reach within
// params.ceiling_reach of the ceiling above them.
std::vector<WallFace> buildFaces(const std::vector<Eigen::Vector3f>& points, const std::vector<PlaneSegment>& segs,
                                 const SensorPath& path, const std::vector<double>& times,
                                 const std::vector<Slab>& slabs, double floor_z, const BimParams& params);

// Faces -> walls (pairs and one-sided), ends snapped at junctions.
std::vector<Wall> pairFaces(const std::vector<WallFace>& faces, double floor_z, const BimParams& params);

// Openings of one face (in the face's u / z coordinates turned into the
// wall's), using the face's points and the line-of-sight test.
std::vector<Opening> findOpenings(const std::vector<Eigen::Vector3f>& points, const WallFace& face,
                                  const SensorPath& path, const VisibilityMap& vis, double floor_z,
                                  const BimParams& params);

// Columns among the points that are not on a face or slab.
std::vector<Column> findColumns(const std::vector<Eigen::Vector3f>& points, const std::vector<bool>& on_surface,
                                const std::vector<Slab>& slabs, double floor_z, const BimParams& params);

// The whole pipeline. `times` per point (may be empty: normals are then
// oriented toward the nearest path position).
Model extractModel(const std::vector<Eigen::Vector3f>& points, const std::vector<double>& times,
                   const SensorPath& path, const BimParams& params);

// model.json (schema: docs/bim.md).
std::string modelJson(const Model& model, const BimParams& params, const std::string& source);

}  // namespace bim
}  // namespace robobim
