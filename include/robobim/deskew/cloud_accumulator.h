// Accumulates deskewed sweeps into one voxel-thinned point cloud with bounded
// memory, and writes it as PLY (binary little-endian, float x y z intensity)
// and PCD (binary, same fields) — the out/<run>/cloud.{ply,pcd} of a run
// (common/cloud_io.h writes and reads them).
// One point per voxel: the running mean of the points that fell into it
// (averages range noise, keeps the density uniform). When the clouds carry
// them (add() with a time / ring offset), each voxel also keeps the time
// (double, seconds: stamp + the point's time field) and ring of the first
// point that fell into it, written as the extra fields `double time` and
// `ushort ring` after x y z intensity (the survey exporters' GPS time and
// laser index, docs/bim.md). ROS-free.
#pragma once

#include "robobim/common/cloud_io.h"

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace robobim {
namespace deskew {

class CloudAccumulator {
 public:
  using Point = PointXYZI;

  // voxel [m] > 0; max_points bounds memory: once reached, points in new
  // voxels are refused (counted), existing voxels still refine.
  CloudAccumulator(double voxel, size_t max_points);

  // Adds points (x y z intensity, float32 at the given offsets of each
  // record) transformed by map_T_cloud; non-finite points are skipped.
  // Returns the number of points that created a new voxel.
  size_t add(const std::uint8_t* records, size_t count, size_t step, std::uint32_t x_offset,
             std::uint32_t y_offset, std::uint32_t z_offset, int intensity_offset,
             const Eigen::Isometry3d& map_T_cloud);
  // Same, also recording per voxel the first point's time (stamp + the
  // float32 time field at time_offset, seconds) and ring (uint16 at
  // ring_offset); an offset < 0 means the cloud lacks the field.
  size_t add(const std::uint8_t* records, size_t count, size_t step, std::uint32_t x_offset,
             std::uint32_t y_offset, std::uint32_t z_offset, int intensity_offset, int time_offset,
             int ring_offset, double stamp, const Eigen::Isometry3d& map_T_cloud);

  size_t size() const { return points_.size(); }
  size_t added() const { return added_; }       // points merged into the map
  size_t refused() const { return refused_; }   // points refused because the map was full
  bool full() const { return points_.size() >= max_points_; }
  double voxel() const { return voxel_; }
  std::vector<Point> points() const;            // voxel means
  // Per voxel (same order as points()): time of its first point [s], NaN
  // when it came without time; its ring (0 without). hasTime()/hasRing():
  // some cloud added so far carried the field (then the files have it).
  std::vector<double> times() const;
  std::vector<std::uint16_t> rings() const;
  bool hasTime() const { return has_time_; }
  bool hasRing() const { return has_ring_; }
  void clear();

  // The file's content: points, and times/rings when hasTime()/hasRing().
  CloudFile file() const;
  // Throw std::runtime_error naming the file when it cannot be written.
  void writePly(const std::string& path) const;
  void writePcd(const std::string& path) const;

 private:
  struct Cell {
    double x, y, z, intensity;  // sums
    std::uint32_t n;
    double time;                // first point's, NaN if none
    std::uint16_t ring;
  };
  static std::uint64_t key(std::int64_t i, std::int64_t j, std::int64_t k);

  double voxel_, inv_voxel_;
  size_t max_points_;
  std::unordered_map<std::uint64_t, std::uint32_t> index_;
  std::vector<Cell> points_;
  size_t added_ = 0, refused_ = 0;
  bool has_time_ = false, has_ring_ = false;
};

}  // namespace deskew
}  // namespace robobim
