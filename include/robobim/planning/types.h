// Basic planar types of the planning core (ROS-free, OMPL-free). Poses are
// robobim::Pose2 (common/geometry.h: compose, relative, wrapAngle).
#pragma once

#include <vector>

#include "robobim/common/geometry.h"

namespace robobim {
namespace planning {

// One sample of a driven path: the pose, the signed curvature of the path
// [1/m] (positive = turning left), the direction of travel (+1 forward,
// -1 reverse) and the arc length from the path start [m].
struct PathPoint {
  Pose2 pose;
  double curvature = 0;
  int direction = 1;
  double s = 0;
};
using Path = std::vector<PathPoint>;

// Number of direction changes (cusps) along a path.
int countCusps(const Path& path);
// Total driven length (sum of distances between samples, >= 0).
double pathLength(const Path& path);

}  // namespace planning
}  // namespace robobim
