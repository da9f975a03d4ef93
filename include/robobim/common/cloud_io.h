// The run's cloud files: binary little-endian PLY and binary PCD, the format
// of out/<run>/cloud.ply and cloud.pcd: float x y z intensity, then, when the
// cloud carries them, double `time` (ROS time [s]) and ushort `ring`. One
// writer and one reader for both formats (deskew's CloudAccumulator writes,
// the BIM extraction, tests and tools read). Writers are atomic
// (common/file_io.h); the reader checks the header against the file's real
// size before allocating and names the file and the problem. ROS-free.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace robobim {

struct PointXYZI {
  float x, y, z, intensity;
};
static_assert(sizeof(PointXYZI) == 16, "x y z intensity float32, packed");

struct CloudFile {
  std::vector<PointXYZI> points;     // intensity 0 when the file has none
  std::vector<double> times;         // one per point, or empty: no `time` field
  std::vector<std::uint16_t> rings;  // one per point, or empty: no `ring` field
  std::vector<std::string> fields;   // read: the field names as in the header
};

// `comment` goes into the header (one line, e.g. the frame and voxel size).
// times/rings must be empty or hold one value per point (else throws).
void writeCloudPly(const std::string& path, const CloudFile& cloud, const std::string& comment);
void writeCloudPcd(const std::string& path, const CloudFile& cloud, const std::string& comment);

// Reads PLY (.ply: binary little/big-endian or ascii) or PCD (.pcd: DATA
// binary or ascii) by extension, with x y z and any further fields of any
// numeric type (intensity, time (float or double) and ring are kept; other
// tools' files too). Throws std::runtime_error naming the file: missing, not
// a PLY/PCD, binary_compressed data, no x y z, a header that claims more
// points than the file holds ("truncated") or bytes after the announced
// points.
CloudFile readCloudFile(const std::string& path);
CloudFile readCloudPly(const std::string& path);
CloudFile readCloudPcd(const std::string& path);

// x y z intensity only (the common case of tests and tools).
void writePlyXYZI(const std::string& path, const std::vector<PointXYZI>& points, const std::string& comment);
void writePcdXYZI(const std::string& path, const std::vector<PointXYZI>& points, const std::string& comment);
std::vector<PointXYZI> readPlyXYZI(const std::string& path);
std::vector<PointXYZI> readPcdXYZI(const std::string& path);

}  // namespace robobim
