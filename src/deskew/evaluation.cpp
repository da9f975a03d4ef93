#include "robobim/deskew/evaluation.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <random>

namespace robobim {
namespace deskew {

std::vector<TruePlane> findTruePlanes(const std::vector<Eigen::Vector3d>& truth, size_t min_points,
                                      size_t max_planes, double tolerance, bool vertical_only,
                                      std::uint32_t seed) {
  std::vector<TruePlane> planes;
  std::vector<std::uint32_t> left;
  for (std::uint32_t i = 0; i < truth.size(); ++i)
    if (truth[i].allFinite()) left.push_back(i);
  std::mt19937 rng(seed);
  int misses = 0;
  while (planes.size() < max_planes && left.size() >= min_points && misses < 3) {
    std::uniform_int_distribution<size_t> pick(0, left.size() - 1);
    TruePlane best;
    size_t best_count = 0;
    for (int it = 0; it < 200; ++it) {
      const Eigen::Vector3d a = truth[left[pick(rng)]], b = truth[left[pick(rng)]], c = truth[left[pick(rng)]];
      Eigen::Vector3d n = (b - a).cross(c - a);
      if (n.norm() < 1e-6) continue;
      n.normalize();
      if (vertical_only && std::abs(n.z()) > 0.1) continue;
      const double d = n.dot(a);
      size_t count = 0;
      for (std::uint32_t i : left) count += std::abs(n.dot(truth[i]) - d) < tolerance;
      if (count > best_count) best_count = count, best.normal = n, best.d = d;
    }
    if (best_count < min_points) {
      ++misses;
      continue;
    }
    std::vector<std::uint32_t> rest;
    for (std::uint32_t i : left) {
      if (std::abs(best.normal.dot(truth[i]) - best.d) < tolerance) best.indices.push_back(i);
      else rest.push_back(i);
    }
    left.swap(rest);
    planes.push_back(std::move(best));
  }
  std::sort(planes.begin(), planes.end(),
            [](const TruePlane& a, const TruePlane& b) { return a.indices.size() > b.indices.size(); });
  return planes;
}

double planeRms(const std::vector<Eigen::Vector3d>& points, const std::vector<std::uint32_t>& indices,
                size_t* used) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  size_t n = 0;
  for (std::uint32_t i : indices)
    if (i < points.size() && points[i].allFinite()) mean += points[i], ++n;
  if (used) *used = n;
  if (n < 3) return std::numeric_limits<double>::quiet_NaN();
  mean /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::uint32_t i : indices)
    if (i < points.size() && points[i].allFinite()) {
      const Eigen::Vector3d d = points[i] - mean;
      cov += d * d.transpose();
    }
  // Smallest eigenvalue of the scatter = sum of squared distances to the best plane.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  return std::sqrt(std::max(0.0, es.eigenvalues()(0)) / static_cast<double>(n));
}

PointErrorStats errorStats(std::vector<double>* errors) {
  std::vector<double>& d = *errors;
  PointErrorStats s;
  s.n = d.size();
  if (d.empty()) return s;
  double sum = 0;
  for (double e : d) sum += e * e;
  s.rms = std::sqrt(sum / d.size());
  const size_t k = std::min(d.size() - 1, static_cast<size_t>(std::ceil(0.99 * d.size())) - 1);
  std::nth_element(d.begin(), d.begin() + k, d.end());
  s.p99 = d[k];
  s.max = *std::max_element(d.begin(), d.end());
  return s;
}

PointErrorStats pointErrors(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  std::vector<double> d;
  d.reserve(std::min(a.size(), b.size()));
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    if (!a[i].allFinite() || !b[i].allFinite()) continue;
    d.push_back((a[i] - b[i]).norm());
  }
  return errorStats(&d);
}

}  // namespace deskew
}  // namespace robobim
