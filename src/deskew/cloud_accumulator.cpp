#include "robobim/deskew/cloud_accumulator.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace robobim {
namespace deskew {

CloudAccumulator::CloudAccumulator(double voxel, size_t max_points)
    : voxel_(voxel), inv_voxel_(1.0 / voxel), max_points_(max_points) {
  if (!(voxel > 0)) throw std::runtime_error("CloudAccumulator: voxel size must be > 0");
  index_.reserve(std::min<size_t>(max_points, 1u << 20));
}

std::uint64_t CloudAccumulator::key(std::int64_t i, std::int64_t j, std::int64_t k) {
  // 21 bits per axis (two's complement): +/- 1 048 576 voxels, 20 km at 2 cm.
  const std::uint64_t m = (1ull << 21) - 1;
  return (static_cast<std::uint64_t>(i) & m) | ((static_cast<std::uint64_t>(j) & m) << 21) |
         ((static_cast<std::uint64_t>(k) & m) << 42);
}

size_t CloudAccumulator::add(const std::uint8_t* records, size_t count, size_t step,
                             std::uint32_t xo, std::uint32_t yo, std::uint32_t zo, int io,
                             const Eigen::Isometry3d& map_T_cloud) {
  return add(records, count, step, xo, yo, zo, io, -1, -1, 0.0, map_T_cloud);
}

size_t CloudAccumulator::add(const std::uint8_t* records, size_t count, size_t step,
                             std::uint32_t xo, std::uint32_t yo, std::uint32_t zo, int io, int to, int ro,
                             double stamp, const Eigen::Isometry3d& map_T_cloud) {
  size_t created = 0;
  if (to >= 0 && count > 0) has_time_ = true;
  if (ro >= 0 && count > 0) has_ring_ = true;
  const Eigen::Matrix3d R = map_T_cloud.linear();
  const Eigen::Vector3d t = map_T_cloud.translation();
  for (size_t n = 0; n < count; ++n) {
    const std::uint8_t* p = records + n * step;
    float x, y, z, in = 0;
    std::memcpy(&x, p + xo, 4);
    std::memcpy(&y, p + yo, 4);
    std::memcpy(&z, p + zo, 4);
    if (io >= 0) std::memcpy(&in, p + io, 4);
    if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z))) continue;
    const Eigen::Vector3d q = R * Eigen::Vector3d(x, y, z) + t;
    const std::uint64_t k = key(static_cast<std::int64_t>(std::floor(q.x() * inv_voxel_)),
                                static_cast<std::int64_t>(std::floor(q.y() * inv_voxel_)),
                                static_cast<std::int64_t>(std::floor(q.z() * inv_voxel_)));
    auto it = index_.find(k);
    if (it == index_.end()) {
      if (points_.size() >= max_points_) {
        ++refused_;
        continue;
      }
      index_.emplace(k, static_cast<std::uint32_t>(points_.size()));
      double t = std::numeric_limits<double>::quiet_NaN();
      std::uint16_t ring = 0;
      if (to >= 0) {
        float dt;
        std::memcpy(&dt, p + to, 4);
        t = stamp + dt;
      }
      if (ro >= 0) std::memcpy(&ring, p + ro, 2);
      points_.push_back({q.x(), q.y(), q.z(), std::isfinite(in) ? in : 0.0, 1, t, ring});
      ++created;
    } else {
      Cell& c = points_[it->second];
      c.x += q.x(), c.y += q.y(), c.z += q.z(), c.intensity += std::isfinite(in) ? in : 0.0;
      ++c.n;
    }
    ++added_;
  }
  return created;
}

std::vector<CloudAccumulator::Point> CloudAccumulator::points() const {
  std::vector<Point> out;
  out.reserve(points_.size());
  for (const Cell& c : points_)
    out.push_back({static_cast<float>(c.x / c.n), static_cast<float>(c.y / c.n),
                   static_cast<float>(c.z / c.n), static_cast<float>(c.intensity / c.n)});
  return out;
}

std::vector<double> CloudAccumulator::times() const {
  std::vector<double> out;
  out.reserve(points_.size());
  for (const Cell& c : points_) out.push_back(c.time);
  return out;
}

std::vector<std::uint16_t> CloudAccumulator::rings() const {
  std::vector<std::uint16_t> out;
  out.reserve(points_.size());
  for (const Cell& c : points_) out.push_back(c.ring);
  return out;
}

void CloudAccumulator::clear() {
  index_.clear();
  points_.clear();
  added_ = refused_ = 0;
  has_time_ = has_ring_ = false;
}

CloudFile CloudAccumulator::file() const {
  CloudFile c;
  c.points = points();
  if (has_time_) c.times = times();
  if (has_ring_) c.rings = rings();
  return c;
}

void CloudAccumulator::writePly(const std::string& path) const {
  writeCloudPly(path, file(), "RoboBIM accumulated deskewed cloud, frame map, voxel " + std::to_string(voxel_) + " m");
}

void CloudAccumulator::writePcd(const std::string& path) const {
  writeCloudPcd(path, file(), "RoboBIM accumulated deskewed cloud (frame map)");
}

}  // namespace deskew
}  // namespace robobim
