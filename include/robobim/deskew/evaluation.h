// Accuracy measures of a deskewed sweep against ground truth (benchmarks and
// the simulator rostest; static lib robobim_deskew_testing). ROS-free.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace robobim {
namespace deskew {

// Planes found in the TRUE hit points: each with the indices of the points
// that lie on it (within `tolerance`). RANSAC on exact data; largest first.
struct TruePlane {
  Eigen::Vector3d normal;
  double d = 0;  // normal . x = d
  std::vector<std::uint32_t> indices;
};
// vertical_only: keep planes whose normal is horizontal (walls), |n_z| < 0.1.
std::vector<TruePlane> findTruePlanes(const std::vector<Eigen::Vector3d>& truth, size_t min_points,
                                      size_t max_planes, double tolerance, bool vertical_only,
                                      std::uint32_t seed = 1);

// Thickness of a surface: RMS distance of `points[indices]` to their own
// least-squares plane (PCA). NaN points are skipped. Also returns the count.
double planeRms(const std::vector<Eigen::Vector3d>& points, const std::vector<std::uint32_t>& indices,
                size_t* used = nullptr);

struct PointErrorStats {
  double rms = 0, p99 = 0, max = 0;
  size_t n = 0;
};
// RMS, 99th percentile and maximum of point errors [m]; reorders *errors.
PointErrorStats errorStats(std::vector<double>* errors);
// |a_i - b_i| over the pairs where both are finite.
PointErrorStats pointErrors(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b);

}  // namespace deskew
}  // namespace robobim
