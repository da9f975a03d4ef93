// Helpers shared by the bim core's .cpp files (not installed).
#pragma once

#include "robobim/bim/model.h"

#include <Eigen/Core>

#include <vector>

namespace robobim {
namespace bim {

// PCA plane of points[idx] into seg (normal, d, centroid, rms).
void fitPlane(const std::vector<Eigen::Vector3f>& points, const std::vector<int>& idx, PlaneSegment* seg);

// 2D line of the xy of points[idx]: unit normal n and d with n . p = d.
void fitLine2D(const std::vector<Eigen::Vector3f>& points, const std::vector<int>& idx, Eigen::Vector2d* n,
               double* d, double* rms);

// Robust extent of values: the outermost values that have at least
// `support` values within `window` of them (drops isolated stragglers).
void robustExtent(std::vector<double> v, double window, int support, double* lo, double* hi);

// Convex hull, counter-clockwise.
std::vector<Eigen::Vector2d> hull2D(std::vector<Eigen::Vector2d> pts);
bool insideConvex(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p);

// Sensor positions spaced at least `spacing` apart along the path.
std::vector<Eigen::Vector3d> thinPath(const SensorPath& path, double spacing);

}  // namespace bim
}  // namespace robobim
