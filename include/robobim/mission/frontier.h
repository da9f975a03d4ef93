// Frontier exploration after the wall-following loop (beyond the thesis):
// frontiers are free cells next to unknown ones (or next to the grid's edge:
// a map that ends is not explored), grouped 8-connected; each gets an
// approach pose in the footprint-free region reachable from the robot from
// which it is in view. A frontier that cannot be approached or planned to,
// or that stays unknown after the robot stood at its approach pose, is
// blacklisted with the reason, so exploration never loops on it and can say
// what it left. ROS-free.
#pragma once

#include "robobim/common/geometry.h"
#include "robobim/mission/grid_analysis.h"

#include <string>
#include <vector>

namespace robobim {
namespace mission {

struct FrontierConfig {
  int min_cells = 6;              // smaller frontier groups are noise
  double approach_range = 2.5;    // [m] the approach pose lies within this of a frontier cell
  double min_goal_distance = 0.4; // [m] a frontier whose approach is the robot's own pose is observed
  double match_distance = 0.6;    // [m] a frontier is the blacklisted one when this close to it
  double size_weight = 0.5;       // [m per m of frontier] selection: geodesic distance - weight * size
  int max_attempts = 2;           // planning/driving failures before a frontier is blacklisted
};

template <class V>
void forEachParameter(FrontierConfig& c, V&& v) {
  v("min_cells", c.min_cells);
  v("approach_range", c.approach_range);
  v("min_goal_distance", c.min_goal_distance);
  v("match_distance", c.match_distance);
  v("size_weight", c.size_weight);
  v("max_attempts", c.max_attempts);
}

struct Frontier {
  std::vector<Cell> cells;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();  // map frame
  double size = 0;                 // [m] cells x resolution
  bool approachable = false;       // an approach pose exists in the robot's reachable region
  Pose2 approach;                  // map frame, facing the frontier
  double path_distance = 0;        // [m] geodesic from the robot to the approach
  std::string reason;              // why not approachable
};

// All frontier groups of the grid (free cells with an unknown 4-neighbour).
std::vector<Frontier> extractFrontiers(const GridAnalysis& a, const FrontierConfig& c);
// Sets approachable / approach / path_distance / reason from the robot's
// pose: the reachable footprint-free cell nearest (geodesically through free
// cells) to the frontier within approach_range, facing the frontier's centroid.
void findApproaches(const GridAnalysis& a, const Pose2& robot, const FrontierConfig& c,
                    std::vector<Frontier>* frontiers);

struct BlacklistEntry {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  double size = 0;
  std::string reason;
  double stamp = 0;
};

class FrontierBlacklist {
 public:
  explicit FrontierBlacklist(double match_distance = 0.6) : match_distance_(match_distance) {}
  void add(const Frontier& f, const std::string& reason, double stamp);
  // The entry matching f (any of its cells within match_distance of a
  // blacklisted centroid, or its centroid within match_distance), or null.
  const BlacklistEntry* match(const Frontier& f, const GridAnalysis& a) const;
  const std::vector<BlacklistEntry>& entries() const { return entries_; }
  void restore(std::vector<BlacklistEntry> e) { entries_ = std::move(e); }
  void clear() { entries_.clear(); }

 private:
  double match_distance_;
  std::vector<BlacklistEntry> entries_;
};

}  // namespace mission
}  // namespace robobim
