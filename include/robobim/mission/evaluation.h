// Scores a run folder against its simulator world (`robobim evaluate`):
// point-to-surface accuracy of the cloud (median, p95), completeness (share
// of the observable wall, floor, ceiling and obstacle area with a point
// within 2 cm; observable = visible, within the LiDAR's range and below a
// grazing incidence, from the free space the footprint reaches from the
// start, at the LiDAR's height), Table 5.2-style measurements (distances
// between opposite walls along lines, automatic or from a truth file),
// explored share of the reachable free area (from the run's 2D map), path
// length, trajectory error, mission time. Everything in the robot's map
// frame (the world's start pose). Library robobim_mission_eval (links the
// simulator's world, mesh and ray caster). ROS-free.
#pragma once

#include "robobim/common/geometry.h"
#include "robobim/common/occupancy_grid.h"

#include <Eigen/Core>
#include <string>
#include <vector>

namespace robobim {
namespace sim {
struct World;
}  // namespace sim
namespace mission {

struct EvaluationConfig {
  double completeness_distance = 0.02;  // [m] a surface sample is covered with a point this close
  double sample_spacing = 0.05;         // [m] surface samples for completeness
  double lidar_height = 1.0;            // [m] LiDAR above the floor at the viewpoints (tool: from the URDF)
  double lidar_range = 12.0;            // [m] observable within this range
  double lidar_min_range = 0.5;         // [m]
  double max_incidence_deg = 80;        // steeper views do not make a surface observable
  double viewpoint_spacing = 0.5;       // [m] viewpoints on the reachable free space
  int max_view_tests = 600;             // ray tests per sample at most (nearest viewpoints first)
  double robot_radius = 0.36;           // [m] footprint half width + margin (reachability)
  double raster_z_max = 1.4;            // [m] the truth grid's slab (robot height)
  double outlier_distance = 0.25;       // [m] points farther from every surface are outliers
  double line_height = 1.2;             // [m] automatic measurement lines at this height
  double line_band = 0.25;              // [m] points within this of a line measure it (the patch of
                                        // end surface a plane is fitted to)
  double line_end_window = 0.15;        // [m] points within this of a truth end (along the line) belong to it
  double line_min_length = 1.0;         // [m]
  int max_lines = 12;
  int threads = 2;
};

struct MeasurementLine {
  std::string name;
  Eigen::Vector3d from = Eigen::Vector3d::Zero(), to = Eigen::Vector3d::Zero();  // map frame, truth ends
  double truth = 0;                 // [m]
  double measured = NAN;            // [m] NaN when too few points at an end
  double error = NAN;               // [m] measured - truth
  double error_pct = NAN;           // |error| / truth * 100
  int points_from = 0, points_to = 0;
  std::string note;
};

struct SurfaceScore {
  double observable_area = 0;  // [m^2]
  double covered_area = 0;     // [m^2]
  double completeness() const { return observable_area > 0 ? covered_area / observable_area : NAN; }
};

struct TrajectorySample {
  double t = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

struct EvaluationInputs {
  std::vector<Eigen::Vector3f> cloud;          // map frame
  std::vector<TrajectorySample> trajectory;    // the run's estimate (map frame)
  std::vector<TrajectorySample> truth;         // ground truth (map frame)
  bool has_map = false;
  OccupancyGrid2D map;                         // the run's 2D map (map frame)
  std::vector<MeasurementLine> lines;          // from a truth file (map frame); empty: automatic
};

struct EvaluationResult {
  size_t points = 0, outliers = 0;
  double accuracy_median = NAN, accuracy_p95 = NAN, accuracy_mean = NAN;  // [m] |point - nearest surface|
  SurfaceScore wall, floor, ceiling, obstacle, total;
  double completeness = NAN;                   // total
  std::vector<MeasurementLine> lines;
  double measurement_err_pct_max = NAN;
  double reachable_free_area = NAN;            // [m^2] truth
  double explored_share = NAN;                 // [0, 1] of it free in the run's map
  double path_length = NAN, truth_path_length = NAN;  // [m]
  double ate_rmse = NAN;                       // [m] run trajectory vs truth (time-matched)
  double mission_time = NAN;                   // [s] trajectory span
  double seconds = 0;                          // evaluation wall time
  std::vector<std::string> notes;
  std::string toJson() const;
  std::string table() const;                   // readable summary
};

EvaluationResult evaluateRun(const EvaluationInputs& in, const sim::World& world, const EvaluationConfig& c);

// Readers of the run folder's files (throw std::runtime_error naming the file).
// The cloud (PLY or PCD, any layout common/cloud_io.h reads): its x y z.
std::vector<Eigen::Vector3f> readCloudXyz(const std::string& path);
// TUM: "t x y z qx qy qz qw" per line, '#' comments.
std::vector<TrajectorySample> readTum(const std::string& path);
// Truth lines (YAML): lines: [{name, from: [x, y, z], to: [x, y, z], truth: m}]
// in the world frame (converted to the map frame with the world's start);
// truth optional (default: the world's surfaces along the line).
std::vector<MeasurementLine> readMeasurementLines(const std::string& path, const sim::World& world);

}  // namespace mission
}  // namespace robobim
