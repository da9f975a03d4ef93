#include "robobim/slam/probability_grid.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace robobim {
namespace slam {

namespace {
constexpr uint16_t kUpdateMarker = 32768;

float odds(float p) { return p / (1.f - p); }
float probabilityFromOdds(float o) { return o / (1.f + o); }
}  // namespace

uint16_t probabilityToValue(float p) {
  p = std::min(kMaxProbability, std::max(kMinProbability, p));
  return static_cast<uint16_t>(1 + std::lround((p - kMinProbability) / (kMaxProbability - kMinProbability) *
                                               (kMaxValue - 1)));
}

float valueToProbability(uint16_t v) {
  if (v == kUnknownValue) return kMinProbability;
  return kMinProbability + (kMaxProbability - kMinProbability) * static_cast<float>(v - 1) / (kMaxValue - 1);
}

GridUpdateTables GridUpdateTables::make(double hit_probability, double miss_probability) {
  if (!(hit_probability > 0.5 && hit_probability < 1.0) || !(miss_probability > 0.0 && miss_probability < 0.5))
    throw std::invalid_argument("grid update: need 0.5 < hit_probability < 1 and 0 < miss_probability < 0.5");
  GridUpdateTables t;
  auto table = [](float p_update) {
    std::vector<uint16_t> tab(65536);
    for (uint32_t v = 0; v < 65536; ++v) {
      if (v >= kUpdateMarker) {
        tab[v] = static_cast<uint16_t>(v);
        continue;
      }
      const float p = v == kUnknownValue ? 0.5f : valueToProbability(static_cast<uint16_t>(v));
      tab[v] = static_cast<uint16_t>(probabilityToValue(probabilityFromOdds(odds(p) * odds(p_update))) + kUpdateMarker);
    }
    return tab;
  };
  t.hit = table(static_cast<float>(hit_probability));
  t.miss = table(static_cast<float>(miss_probability));
  return t;
}

ProbabilityGrid::ProbabilityGrid(double resolution, const Eigen::Vector2d& center, int half_cells)
    : resolution_(resolution) {
  if (!(resolution > 0) || half_cells < 1) throw std::invalid_argument("probability grid: bad resolution or size");
  width_ = height_ = 2 * half_cells;
  origin_ = center - Eigen::Vector2d::Constant(half_cells * resolution);
  cells_.assign(static_cast<size_t>(width_) * height_, kUnknownValue);
}

ProbabilityGrid::ProbabilityGrid(double resolution, const Eigen::Vector2d& origin, int width, int height,
                                 std::vector<uint16_t> cells)
    : resolution_(resolution), origin_(origin), width_(width), height_(height), cells_(std::move(cells)) {
  if (!(resolution > 0) || width < 0 || height < 0 || cells_.size() != static_cast<size_t>(width) * height)
    throw std::invalid_argument("probability grid: " + std::to_string(cells_.size()) + " cells for " +
                                std::to_string(width) + " x " + std::to_string(height));
  for (uint16_t v : cells_)
    if (v > kMaxValue) throw std::invalid_argument("probability grid: cell value out of range");
}

float ProbabilityGrid::probability(int i, int j) const { return valueToProbability(value(i, j)); }

void ProbabilityGrid::cellOf(const Eigen::Vector2d& p, int* i, int* j) const {
  *i = static_cast<int>(std::floor((p.x() - origin_.x()) / resolution_));
  *j = static_cast<int>(std::floor((p.y() - origin_.y()) / resolution_));
}

Eigen::Vector2d ProbabilityGrid::cellCenter(int i, int j) const {
  return origin_ + resolution_ * Eigen::Vector2d(i + 0.5, j + 0.5);
}

void ProbabilityGrid::growToInclude(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  int i0, j0, i1, j1;
  cellOf(lo, &i0, &j0);
  cellOf(hi, &i1, &j1);
  if (inside(i0, j0) && inside(i1, j1)) return;
  int nw = width_, nh = height_, ox = 0, oy = 0;  // new size, offset of the old cells
  while (i0 + ox < 0 || i1 + ox >= nw) {
    if (i0 + ox < 0) ox += nw;  // grow on the left: old cells move right
    nw *= 2;
  }
  while (j0 + oy < 0 || j1 + oy >= nh) {
    if (j0 + oy < 0) oy += nh;
    nh *= 2;
  }
  std::vector<uint16_t> n(static_cast<size_t>(nw) * nh, kUnknownValue);
  for (int j = 0; j < height_; ++j)
    std::copy(cells_.begin() + index(0, j), cells_.begin() + index(0, j) + width_,
              n.begin() + static_cast<size_t>(j + oy) * nw + ox);
  cells_.swap(n);
  origin_ -= resolution_ * Eigen::Vector2d(ox, oy);
  width_ = nw;
  height_ = nh;
}

void ProbabilityGrid::update(size_t k, const std::vector<uint16_t>& table) {
  const uint16_t v = cells_[k];
  if (v >= kUpdateMarker) return;
  cells_[k] = table[v];
  touched_.push_back(static_cast<uint32_t>(k));
}

// Cells crossed by the segment from -> to (Amanatides & Woo), without the
// cell of `to` unless include_end.
void ProbabilityGrid::applyRay(const Eigen::Vector2d& from, const Eigen::Vector2d& to, bool include_end,
                               const std::vector<uint16_t>& table) {
  int i, j, ie, je;
  cellOf(from, &i, &j);
  cellOf(to, &ie, &je);
  const Eigen::Vector2d d = to - from;
  const int si = d.x() > 0 ? 1 : -1, sj = d.y() > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const Eigen::Vector2d c = origin_ + resolution_ * Eigen::Vector2d(i, j);  // lower-left corner of the start cell
  double tmx = d.x() != 0 ? ((si > 0 ? c.x() + resolution_ : c.x()) - from.x()) / d.x() : inf;
  double tmy = d.y() != 0 ? ((sj > 0 ? c.y() + resolution_ : c.y()) - from.y()) / d.y() : inf;
  const double tdx = d.x() != 0 ? resolution_ / std::abs(d.x()) : inf;
  const double tdy = d.y() != 0 ? resolution_ / std::abs(d.y()) : inf;
  const int max_steps = std::abs(ie - i) + std::abs(je - j) + 1;
  for (int s = 0; s <= max_steps; ++s) {
    const bool end = i == ie && j == je;
    if (end && !include_end) return;
    if (inside(i, j)) update(index(i, j), table);
    if (end) return;
    if (tmx < tmy) {
      tmx += tdx;
      i += si;
    } else {
      tmy += tdy;
      j += sj;
    }
  }
}

void ProbabilityGrid::insert(const std::vector<Eigen::Vector2d>& hits, const Eigen::Vector2d& origin,
                             const GridUpdateTables& tables, const std::vector<Eigen::Vector2d>& misses) {
  Eigen::Vector2d lo = origin, hi = origin;
  for (const auto& p : hits) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  for (const auto& p : misses) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  growToInclude(lo - Eigen::Vector2d::Constant(resolution_), hi + Eigen::Vector2d::Constant(resolution_));
  touched_.clear();
  for (const auto& p : hits) {
    int i, j;
    cellOf(p, &i, &j);
    if (inside(i, j)) update(index(i, j), tables.hit);
  }
  for (const auto& p : hits) applyRay(origin, p, false, tables.miss);
  for (const auto& p : misses) applyRay(origin, p, true, tables.miss);
  for (uint32_t k : touched_) cells_[k] = static_cast<uint16_t>(cells_[k] - kUpdateMarker);
  touched_.clear();
  touched_.shrink_to_fit();
}

bool ProbabilityGrid::knownBounds(int* i0, int* j0, int* i1, int* j1) const {
  *i0 = width_, *j0 = height_, *i1 = -1, *j1 = -1;
  for (int j = 0; j < height_; ++j)
    for (int i = 0; i < width_; ++i)
      if (cells_[index(i, j)] != kUnknownValue) {
        *i0 = std::min(*i0, i), *i1 = std::max(*i1, i);
        *j0 = std::min(*j0, j), *j1 = std::max(*j1, j);
      }
  return *i1 >= 0;
}

size_t ProbabilityGrid::knownCells() const {
  return static_cast<size_t>(std::count_if(cells_.begin(), cells_.end(), [](uint16_t v) { return v != 0; }));
}

OccupancyGrid2D toOccupancyGrid(const ProbabilityGrid& grid, const Pose2& frame_pose) {
  int i0, j0, i1, j1;
  if (!grid.knownBounds(&i0, &j0, &i1, &j1)) return OccupancyGrid2D(1, 1, grid.resolution(), frame_pose);
  const Eigen::Vector2d corner = grid.origin() + grid.resolution() * Eigen::Vector2d(i0, j0);
  const Pose2 origin = compose(frame_pose, Pose2(corner.x(), corner.y(), 0.0));
  OccupancyGrid2D out(i1 - i0 + 1, j1 - j0 + 1, grid.resolution(), origin);
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i) {
      const uint16_t v = grid.value(i, j);
      // 0 at the free clamp, 100 at the occupied clamp (map_server: >= 65 occupied, <= 19.6 free).
      out.at(i - i0, j - j0) =
          v == kUnknownValue ? OccupancyGrid2D::kUnknown
                             : static_cast<int8_t>(std::lround(100.f * (valueToProbability(v) - kMinProbability) /
                                                               (kMaxProbability - kMinProbability)));
    }
  return out;
}

}  // namespace slam
}  // namespace robobim
