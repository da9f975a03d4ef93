// The run's cloud files: binary little-endian PLY and binary PCD of float
// x y z intensity, the format of out/<run>/cloud.ply and cloud.pcd. Writers
// are atomic (common/file_io.h); readers check the header against the file's
// real size before allocating, and name the file and the problem. ROS-free.
#pragma once

#include <string>
#include <vector>

namespace robobim {

struct PointXYZI {
  float x, y, z, intensity;
};
static_assert(sizeof(PointXYZI) == 16, "x y z intensity float32, packed");

// `comment` goes into the header (one line, e.g. the frame and voxel size).
void writePlyXYZI(const std::string& path, const std::vector<PointXYZI>& points, const std::string& comment);
void writePcdXYZI(const std::string& path, const std::vector<PointXYZI>& points, const std::string& comment);

// Reads the files the writers above produce (and the same layouts from
// other tools). Throws std::runtime_error naming the file: missing, not a
// PLY/PCD, another layout than float x y z intensity, or a header that
// claims more points than the file holds.
std::vector<PointXYZI> readPlyXYZI(const std::string& path);
std::vector<PointXYZI> readPcdXYZI(const std::string& path);

}  // namespace robobim
