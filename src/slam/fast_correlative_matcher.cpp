// Branch-and-bound correlative search over precomputed max grids.
#include "robobim/slam/scan_matching.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace robobim {
namespace slam {

namespace {
uint8_t quantise(float p) {
  return static_cast<uint8_t>(std::lround(255.f * (p - kMinProbability) / (kMaxProbability - kMinProbability)));
}
double dequantiseMean(uint64_t sum, size_t n) {
  return kMinProbability + (kMaxProbability - kMinProbability) * static_cast<double>(sum) / (255.0 * n);
}
}  // namespace

struct FastCorrelativeMatcher::Discretized {
  Pose2 initial;
  int wx = 0, wy = 0;              // half window in cells
  std::vector<double> angles;      // absolute yaw of each rotated scan
  std::vector<std::vector<Eigen::Vector2i>> cells;  // per angle: grid cells of the points at offset 0
  size_t points = 0;
};

struct FastCorrelativeMatcher::Candidate {
  int angle = 0, dx = 0, dy = 0;
  uint64_t sum = 0;
};

FastCorrelativeMatcher::FastCorrelativeMatcher(const ProbabilityGrid& grid, int depth)
    : resolution_(grid.resolution()), origin_(grid.origin()) {
  if (depth < 1 || depth > 12) throw std::invalid_argument("correlative matcher: depth must be 1..12");
  levels_.resize(depth);
  Level& l0 = levels_[0];
  l0.width = grid.width();
  l0.height = grid.height();
  l0.offset = 0;
  l0.cells.resize(static_cast<size_t>(l0.width) * l0.height);
  for (int j = 0; j < l0.height; ++j)
    for (int i = 0; i < l0.width; ++i) l0.cells[static_cast<size_t>(j) * l0.width + i] = quantise(grid.probability(i, j));
  // Level d from d - 1: the 2^d block at (i, j) is four 2^(d-1) blocks.
  for (int d = 1; d < depth; ++d) {
    const Level& p = levels_[d - 1];
    Level& l = levels_[d];
    const int w = 1 << d, h = w / 2;
    l.offset = w - 1;
    l.width = grid.width() + w - 1;
    l.height = grid.height() + w - 1;
    l.cells.resize(static_cast<size_t>(l.width) * l.height);
    for (int j = 0; j < l.height; ++j)
      for (int i = 0; i < l.width; ++i) {
        const int gi = i - l.offset, gj = j - l.offset;
        l.cells[static_cast<size_t>(j) * l.width + i] =
            std::max(std::max(p.at(gi, gj), p.at(gi + h, gj)), std::max(p.at(gi, gj + h), p.at(gi + h, gj + h)));
      }
  }
}

size_t FastCorrelativeMatcher::memoryBytes() const {
  size_t b = 0;
  for (const auto& l : levels_) b += l.cells.capacity();
  return b;
}

FastCorrelativeMatcher::Discretized FastCorrelativeMatcher::discretize(const PointCloud2D& points,
                                                                       const Pose2& initial,
                                                                       const SearchWindow& window,
                                                                       double max_range) const {
  Discretized d;
  d.initial = initial;
  d.points = points.size();
  d.wx = static_cast<int>(std::ceil(window.linear_x / resolution_));
  d.wy = static_cast<int>(std::ceil(window.linear_y / resolution_));
  double r = max_range;
  if (r <= 0)
    for (const auto& p : points) r = std::max(r, p.norm());
  r = std::max(r, 3 * resolution_);
  const double step = std::acos(1.0 - resolution_ * resolution_ / (2 * r * r));
  const int k = window.angular > 0 ? static_cast<int>(std::ceil(window.angular / step)) : 0;
  for (int a = -k; a <= k; ++a) {
    const double yaw = initial.yaw + a * (k ? window.angular / k : 0.0);
    d.angles.push_back(yaw);
    const double c = std::cos(yaw), s = std::sin(yaw);
    std::vector<Eigen::Vector2i> cells;
    cells.reserve(points.size());
    for (const auto& p : points) {
      const double x = initial.x + c * p.x() - s * p.y(), y = initial.y + s * p.x() + c * p.y();
      cells.emplace_back(static_cast<int>(std::floor((x - origin_.x()) / resolution_)),
                         static_cast<int>(std::floor((y - origin_.y()) / resolution_)));
    }
    d.cells.push_back(std::move(cells));
  }
  return d;
}

void FastCorrelativeMatcher::score(const Discretized& d, int level, std::vector<Candidate>* candidates) const {
  const Level& l = levels_[level];
  for (Candidate& c : *candidates) {
    uint64_t sum = 0;
    for (const auto& cell : d.cells[c.angle]) sum += l.at(cell.x() + c.dx, cell.y() + c.dy);
    c.sum = sum;
  }
  std::stable_sort(candidates->begin(), candidates->end(),
                   [](const Candidate& a, const Candidate& b) { return a.sum > b.sum; });
}

bool FastCorrelativeMatcher::excluded(const Discretized& d, const Candidate& c, int level,
                                      const SearchExclusion* ex, bool whole_block) const {
  if (!ex) return false;
  if (std::abs(wrapAngle(d.angles[c.angle] - ex->center.yaw)) > ex->angle) return false;
  const int w = whole_block ? (1 << level) : 1;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      const double x = d.initial.x + (c.dx + a * (w - 1)) * resolution_;
      const double y = d.initial.y + (c.dy + b * (w - 1)) * resolution_;
      if (std::hypot(x - ex->center.x, y - ex->center.y) > ex->radius) return false;
    }
  return true;
}

bool FastCorrelativeMatcher::branchAndBound(const Discretized& d, std::vector<Candidate>& candidates, int level,
                                            double* best_sum, Candidate* best, const SearchExclusion* exclude,
                                            uint64_t* work) const {
  bool found = false;
  for (const Candidate& c : candidates) {
    if (static_cast<double>(c.sum) <= *best_sum) break;  // sorted: nothing better follows
    if (level == 0) {
      if (excluded(d, c, 0, exclude, false)) continue;
      *best_sum = static_cast<double>(c.sum);
      *best = c;
      return true;
    }
    if (excluded(d, c, level, exclude, true)) continue;
    const int h = 1 << (level - 1);
    std::vector<Candidate> children;
    children.reserve(4);
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        Candidate ch = c;
        ch.dx += a * h;
        ch.dy += b * h;
        if (ch.dx > d.wx || ch.dy > d.wy) continue;
        children.push_back(ch);
      }
    *work += children.size();
    score(d, level - 1, &children);
    if (branchAndBound(d, children, level - 1, best_sum, best, exclude, work)) found = true;
  }
  return found;
}

bool FastCorrelativeMatcher::match(const PointCloud2D& points, const Pose2& initial, const SearchWindow& window,
                                   double min_score, CorrelativeResult* result, const SearchExclusion* exclude,
                                   double max_range) const {
  if (points.empty()) return false;
  const Discretized d = discretize(points, initial, window, max_range);
  const int top = depth() - 1, w = 1 << top;
  std::vector<Candidate> candidates;
  for (int a = 0; a < static_cast<int>(d.angles.size()); ++a)
    for (int dx = -d.wx; dx <= d.wx; dx += w)
      for (int dy = -d.wy; dy <= d.wy; dy += w) candidates.push_back({a, dx, dy, 0});
  uint64_t work = candidates.size();
  score(d, top, &candidates);
  // Score as a sum of quantised values: min_score as the same sum.
  const double min_q = (min_score - kMinProbability) / (kMaxProbability - kMinProbability) * 255.0 * d.points;
  double best_sum = min_q;
  Candidate best;
  const bool ok = branchAndBound(d, candidates, top, &best_sum, &best, exclude, &work);
  result->candidates = work;
  if (!ok) return false;
  result->pose = Pose2(initial.x + best.dx * resolution_, initial.y + best.dy * resolution_,
                       wrapAngle(d.angles[best.angle]));
  result->score = dequantiseMean(best.sum, d.points);
  return true;
}

bool FastCorrelativeMatcher::bruteForce(const PointCloud2D& points, const Pose2& initial,
                                        const SearchWindow& window, double min_score, CorrelativeResult* result,
                                        double max_range) const {
  if (points.empty()) return false;
  const Discretized d = discretize(points, initial, window, max_range);
  const Level& l = levels_[0];
  const double min_q = (min_score - kMinProbability) / (kMaxProbability - kMinProbability) * 255.0 * d.points;
  double best_sum = min_q;
  Candidate best;
  bool found = false;
  uint64_t work = 0;
  for (int a = 0; a < static_cast<int>(d.angles.size()); ++a)
    for (int dx = -d.wx; dx <= d.wx; ++dx)
      for (int dy = -d.wy; dy <= d.wy; ++dy) {
        uint64_t sum = 0;
        for (const auto& cell : d.cells[a]) sum += l.at(cell.x() + dx, cell.y() + dy);
        ++work;
        if (static_cast<double>(sum) > best_sum) {
          best_sum = static_cast<double>(sum);
          best = {a, dx, dy, sum};
          found = true;
        }
      }
  result->candidates = work;
  if (!found) return false;
  result->pose = Pose2(initial.x + best.dx * resolution_, initial.y + best.dy * resolution_,
                       wrapAngle(d.angles[best.angle]));
  result->score = dequantiseMean(best.sum, d.points);
  return true;
}

CorrelativeResult realTimeMatch(const ProbabilityGrid& grid, const PointCloud2D& points, const Pose2& initial,
                                const RealTimeSearch& search) {
  CorrelativeResult best;
  best.pose = initial;
  if (points.empty()) return best;
  const size_t stride = std::max<size_t>(1, (points.size() + search.max_points - 1) / std::max<size_t>(1, search.max_points));
  double r = 3 * grid.resolution();
  for (size_t k = 0; k < points.size(); k += stride) r = std::max(r, points[k].norm());
  const double res = grid.resolution();
  const double step = std::max(std::acos(1.0 - res * res / (2 * r * r)), 0.25 * M_PI / 180);
  const int na = search.angular > 0 ? static_cast<int>(std::ceil(search.angular / step)) : 0;
  const int nl = static_cast<int>(std::ceil(search.linear / res));
  const int side = 2 * nl + 1;
  const int w = grid.width(), h = grid.height();
  const uint16_t* cells = grid.cells().data();
  std::vector<Eigen::Vector2i> pc;
  std::vector<uint64_t> sums(static_cast<size_t>(side * side));
  double best_score = -1;
  uint64_t work = 0;
  for (int a = -na; a <= na; ++a) {
    const double yaw = initial.yaw + (na ? a * search.angular / na : 0.0);
    const double c = std::cos(yaw), s = std::sin(yaw);
    pc.clear();
    for (size_t k = 0; k < points.size(); k += stride) {
      const auto& p = points[k];
      int i, j;
      grid.cellOf(Eigen::Vector2d(initial.x + c * p.x() - s * p.y(), initial.y + s * p.x() + c * p.y()), &i, &j);
      pc.emplace_back(i, j);
    }
    std::fill(sums.begin(), sums.end(), 0);
    // Sums of stored values (unknown and outside count as the lowest value, 1).
    for (const auto& cell : pc) {
      const bool inside = cell.x() - nl >= 0 && cell.y() - nl >= 0 && cell.x() + nl < w && cell.y() + nl < h;
      uint64_t* out = sums.data();
      for (int dy = -nl; dy <= nl; ++dy) {
        if (inside) {
          const uint16_t* row = cells + static_cast<size_t>(cell.y() + dy) * w + (cell.x() - nl);
          for (int dx = 0; dx < side; ++dx) *out++ += row[dx] ? row[dx] : 1;
        } else {
          for (int dx = -nl; dx <= nl; ++dx) {
            const uint16_t v = grid.value(cell.x() + dx, cell.y() + dy);
            *out++ += v ? v : 1;
          }
        }
      }
    }
    work += sums.size();
    const double dyaw = yaw - initial.yaw;
    for (int dy = -nl; dy <= nl; ++dy)
      for (int dx = -nl; dx <= nl; ++dx) {
        const double mv = static_cast<double>(sums[static_cast<size_t>((dy + nl) * side + dx + nl)]) / pc.size();
        const double mean = kMinProbability + (kMaxProbability - kMinProbability) * (mv - 1) / (kMaxValue - 1);
        const double t2 = (dx * dx + dy * dy) * res * res;
        const double sc = mean * std::exp(-(search.translation_cost * t2 + search.rotation_cost * dyaw * dyaw));
        if (sc > best_score) {
          best_score = sc;
          best.pose = Pose2(initial.x + dx * res, initial.y + dy * res, wrapAngle(yaw));
          best.score = mean;
        }
      }
  }
  best.candidates = work;
  return best;
}

}  // namespace slam
}  // namespace robobim
