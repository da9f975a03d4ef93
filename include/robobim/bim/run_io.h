// Reading a run folder for the BIM extraction: the cloud (cloud.ply / .pcd,
// binary, header checked against the file size before anything is
// allocated) and trajectory.tum. Errors are std::runtime_error naming the
// file and what is wrong. ROS-free.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace robobim {
namespace bim {

struct RunCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<double> times;            // empty when the cloud has no `time` field
  std::vector<std::string> fields;      // as in the header
};

// PLY (binary_little_endian) or PCD (DATA binary) by extension; x y z
// required (float), time (double or float) optional.
RunCloud readRunCloud(const std::string& path);

struct TumTrajectory {
  std::vector<double> t;
  std::vector<Eigen::Isometry3d> poses;  // base_link in map
};
// t x y z qx qy qz qw per line, '#' comments; sorted by time on return.
TumTrajectory readTum(const std::string& path);

}  // namespace bim
}  // namespace robobim
