// The one 2D occupancy grid of RoboBIM (simulator raster, planner map, SLAM
// map), in the nav_msgs/OccupancyGrid layout, and the map_server file format
// (PGM + YAML) reader and writer. ROS-free.
#pragma once

#include "robobim/common/geometry.h"

#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace robobim {

// Cell values as nav_msgs/OccupancyGrid: -1 unknown, 0..100 occupancy
// probability in percent. Row-major, row 0 at the origin (bottom of the
// image); cell (i, j) covers [i, i+1) x [j, j+1) * resolution in the grid
// frame, whose pose in the map frame is `origin`.
struct OccupancyGrid2D {
  static constexpr int8_t kFree = 0;
  static constexpr int8_t kOccupied = 100;
  static constexpr int8_t kUnknown = -1;

  int width = 0;            // cells along the grid's x
  int height = 0;           // cells along the grid's y
  double resolution = 0;    // [m/cell]
  Pose2 origin;             // pose of the grid frame (corner of cell (0,0)) in the map frame
  std::vector<int8_t> data; // width * height values

  OccupancyGrid2D() = default;
  // A grid of width x height cells, every cell `fill`.
  OccupancyGrid2D(int width, int height, double resolution, const Pose2& origin, int8_t fill = kUnknown);

  bool inside(int i, int j) const { return i >= 0 && j >= 0 && i < width && j < height; }
  int8_t at(int i, int j) const { return data[static_cast<size_t>(j) * width + i]; }
  int8_t& at(int i, int j) { return data[static_cast<size_t>(j) * width + i]; }
  // Cell containing the map-frame point p, or false when p is outside the grid.
  bool cellOf(const Eigen::Vector2d& p, int* i, int* j) const;
  // Centre of cell (i, j) in the map frame.
  Eigen::Vector2d cellCenter(int i, int j) const;
  size_t countOccupied() const;
  // Throws std::invalid_argument naming what is wrong (size, resolution, data length).
  void validate() const;
};

class MapLoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads a map_server map: the YAML (image, resolution, origin [x, y, yaw],
// negate, occupied_thresh, free_thresh, mode trinary|scale|raw) and its
// PGM image (P2 or P5, 8 or 16 bit). Throws MapLoadError naming the file and
// the problem (missing key, unreadable image, truncated data, ...).
OccupancyGrid2D loadMapServerMap(const std::string& yaml_path);

// Writes PREFIX.pgm (P5) and PREFIX.yaml (image, resolution, origin
// [x, y, yaw], negate 0, occupied_thresh 0.65, free_thresh 0.196) as
// map_server's map_saver does: cells >= 65 occupied (0), 0..25 free (254),
// others and unknown 205. The PGM's first row is the grid's highest y. Both
// files are written atomically, the YAML last, so a reader never finds a YAML
// without its image.
void writeMapServer(const OccupancyGrid2D& grid, const std::string& prefix, const std::string& comment = "");

// A PGM image (P2 ascii or P5 binary) as 8-bit grey values, top row first.
// maxval > 255 is rescaled to 0..255. Throws MapLoadError.
struct PgmImage {
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;
};
PgmImage readPgm(const std::string& path);
PgmImage parsePgm(const std::string& bytes, const std::string& source_name = "<pgm>");

}  // namespace robobim
