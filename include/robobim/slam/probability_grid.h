// The probability grid of the 2D SLAM (one per submap, and the whole-floor
// render): occupancy as a 15-bit probability per cell (0 = unknown), updated
// in odds space with precomputed hit/miss tables so that each cell changes
// at most once per inserted scan (hits win over misses). The grid grows when
// a scan reaches past its edge. ROS-free, Eigen only.
#pragma once

#include "robobim/common/occupancy_grid.h"

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace robobim {
namespace slam {

constexpr float kMinProbability = 0.1f;
constexpr float kMaxProbability = 0.9f;
constexpr uint16_t kUnknownValue = 0;
constexpr uint16_t kMaxValue = 32767;

// Value (1..32767) <-> probability in [kMinProbability, kMaxProbability].
uint16_t probabilityToValue(float p);
float valueToProbability(uint16_t v);

// Lookup tables of one odds update each: value -> value after a hit / miss
// (unknown starts at 0.5). Indices >= 32768 are cells already updated in the
// current insertion: they map to themselves.
struct GridUpdateTables {
  std::vector<uint16_t> hit, miss;
  static GridUpdateTables make(double hit_probability, double miss_probability);
};

class ProbabilityGrid {
 public:
  ProbabilityGrid() = default;
  // An empty (all unknown) grid of 2 * half_cells square cells centred on `center`.
  ProbabilityGrid(double resolution, const Eigen::Vector2d& center, int half_cells = 50);
  // From stored cells (state files); throws std::invalid_argument when the sizes disagree.
  ProbabilityGrid(double resolution, const Eigen::Vector2d& origin, int width, int height,
                  std::vector<uint16_t> cells);

  double resolution() const { return resolution_; }
  // Corner of cell (0, 0) in the grid's frame.
  const Eigen::Vector2d& origin() const { return origin_; }
  int width() const { return width_; }
  int height() const { return height_; }
  bool inside(int i, int j) const { return i >= 0 && j >= 0 && i < width_ && j < height_; }
  uint16_t value(int i, int j) const { return inside(i, j) ? cells_[index(i, j)] : kUnknownValue; }
  bool known(int i, int j) const { return value(i, j) != kUnknownValue; }
  // kMinProbability for unknown cells and outside the grid (the matcher's view).
  float probability(int i, int j) const;
  // Cell containing p (may be outside the grid).
  void cellOf(const Eigen::Vector2d& p, int* i, int* j) const;
  Eigen::Vector2d cellCenter(int i, int j) const;
  const std::vector<uint16_t>& cells() const { return cells_; }

  // Grows (by doubling, keeping every cell) so that the box [lo, hi] lies inside.
  void growToInclude(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi);
  // One scan: `hits` and the sensor `origin` in the grid's frame. Hit cells
  // get the hit update, the cells crossed by each ray before its hit the miss
  // update, every cell at most once (hits first, so a hit is never undone by
  // a neighbouring ray). `misses` are end points of rays without a hit (e.g.
  // a no-return clipped to a length): only their crossed cells are cleared.
  void insert(const std::vector<Eigen::Vector2d>& hits, const Eigen::Vector2d& origin,
              const GridUpdateTables& tables, const std::vector<Eigen::Vector2d>& misses = {});

  // Bounding box of the known cells; false when none is known.
  bool knownBounds(int* i0, int* j0, int* i1, int* j1) const;
  size_t knownCells() const;
  size_t memoryBytes() const { return cells_.capacity() * sizeof(uint16_t) + touched_.capacity() * sizeof(uint32_t); }

 private:
  size_t index(int i, int j) const { return static_cast<size_t>(j) * width_ + i; }
  void applyRay(const Eigen::Vector2d& from, const Eigen::Vector2d& to, bool include_end,
                const std::vector<uint16_t>& table);
  void update(size_t k, const std::vector<uint16_t>& table);

  double resolution_ = 0.05;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  int width_ = 0, height_ = 0;
  std::vector<uint16_t> cells_;
  std::vector<uint32_t> touched_;  // cells updated in the current insertion
};

// The known part of a grid as an OccupancyGrid2D (-1 unknown, else
// 0 .. 100 from the free to the occupied clamp), origin in the frame `frame_pose` of the grid (yaw of the
// grid frame in the output frame; the cells are not resampled).
OccupancyGrid2D toOccupancyGrid(const ProbabilityGrid& grid, const Pose2& frame_pose = Pose2());

}  // namespace slam
}  // namespace robobim
