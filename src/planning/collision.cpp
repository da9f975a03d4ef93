#include "robobim/planning/collision.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "robobim/common/robot_model.h"

namespace robobim {
namespace planning {

namespace {

constexpr double kHalfDiagonal = 0.70710678118654752;  // of a unit cell

Eigen::Vector2d rotate(double yaw, const Eigen::Vector2d& v) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

// Distance from point p to the axis-aligned square [x0, x0+res] x [y0, y0+res].
double pointToSquare(const Eigen::Vector2d& p, double x0, double y0, double res) {
  const double dx = std::max({x0 - p.x(), 0.0, p.x() - (x0 + res)});
  const double dy = std::max({y0 - p.y(), 0.0, p.y() - (y0 + res)});
  return std::hypot(dx, dy);
}

}  // namespace

// ---------------------------------------------------------------- Footprint

Footprint::Footprint(const std::vector<Eigen::Vector2d>& points, double cover_tolerance)
    : cover_tolerance_(cover_tolerance) {
  polygon_ = convexHull(points);
  if (polygon_.size() < 3) throw std::invalid_argument("footprint polygon has no area");
  if (polygon_.size() > 32) throw std::invalid_argument("footprint polygon has more than 32 vertices");
  double area = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (size_t k = 0; k < polygon_.size(); ++k) {
    const auto& a = polygon_[k];
    const auto& b = polygon_[(k + 1) % polygon_.size()];
    const double cr = a.x() * b.y() - b.x() * a.y();
    area += cr;
    centroid += (a + b) * cr;
  }
  if (std::abs(area) < 1e-9) throw std::invalid_argument("footprint polygon has no area");
  centroid /= (3.0 * area);
  max_radius_ = 0;
  for (const auto& p : polygon_) max_radius_ = std::max(max_radius_, p.norm());

  // Inscribed disk at the centroid.
  double r_in = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < polygon_.size(); ++k) {
    const auto& a = polygon_[k];
    const auto& b = polygon_[(k + 1) % polygon_.size()];
    const Eigen::Vector2d e = (b - a).normalized();
    const Eigen::Vector2d n(e.y(), -e.x());  // outward for CCW
    r_in = std::min(r_in, n.dot(a - centroid));
  }
  inscribed_.center = centroid;
  inscribed_.radius = std::max(0.0, r_in);

  // Minimum-area bounding rectangle (an edge of it lies on a hull edge),
  // covered by n equal circles along its long axis.
  double best_area = std::numeric_limits<double>::infinity();
  Eigen::Vector2d axis_u(1, 0), box_center = Eigen::Vector2d::Zero();
  double len_u = 0, len_v = 0;
  for (size_t k = 0; k < polygon_.size(); ++k) {
    const Eigen::Vector2d u = (polygon_[(k + 1) % polygon_.size()] - polygon_[k]).normalized();
    const Eigen::Vector2d v(-u.y(), u.x());
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    for (const auto& p : polygon_) {
      umin = std::min(umin, p.dot(u));
      umax = std::max(umax, p.dot(u));
      vmin = std::min(vmin, p.dot(v));
      vmax = std::max(vmax, p.dot(v));
    }
    const double a = (umax - umin) * (vmax - vmin);
    if (a < best_area - 1e-12) {
      best_area = a;
      len_u = umax - umin;
      len_v = vmax - vmin;
      axis_u = u;
      box_center = u * 0.5 * (umin + umax) + v * 0.5 * (vmin + vmax);
    }
  }
  if (len_v > len_u) {
    std::swap(len_u, len_v);
    axis_u = Eigen::Vector2d(-axis_u.y(), axis_u.x());
  }
  const double half_w = 0.5 * len_v;
  int n = 1;
  while (n < 64 && std::hypot(half_w, 0.5 * len_u / n) - half_w > cover_tolerance_) ++n;
  const double r = std::hypot(half_w, 0.5 * len_u / n);
  circles_.clear();
  for (int k = 0; k < n; ++k) {
    Circle c;
    c.center = box_center + axis_u * (-0.5 * len_u + (k + 0.5) * len_u / n);
    c.radius = r;
    circles_.push_back(c);
  }
}

Footprint Footprint::fromRobotModel(const RobotModel& model, double cover_tolerance) {
  return Footprint(model.footprintPolygon(), cover_tolerance);
}

Footprint Footprint::inflated(double margin) const {
  std::vector<Eigen::Vector2d> out;
  const size_t n = polygon_.size();
  for (size_t k = 0; k < n; ++k) {
    const auto& prev = polygon_[(k + n - 1) % n];
    const auto& cur = polygon_[k];
    const auto& next = polygon_[(k + 1) % n];
    const Eigen::Vector2d e1 = (cur - prev).normalized(), e2 = (next - cur).normalized();
    const Eigen::Vector2d n1(e1.y(), -e1.x()), n2(e2.y(), -e2.x());
    out.push_back(cur + margin * (n1 + n2) / (1.0 + n1.dot(n2)));
  }
  return Footprint(out, cover_tolerance_);
}

// ------------------------------------------------------------ DistanceField

DistanceField::DistanceField(int width, int height, double resolution,
                             const std::vector<uint8_t>& obstacle)
    : width_(width), height_(height), resolution_(resolution) {
  const int W = width + 2, H = height + 2;  // one ring of obstacle cells around the grid
  auto padded_obstacle = [&](int x, int y) {
    if (x == 0 || y == 0 || x == W - 1 || y == H - 1) return true;
    return obstacle[static_cast<size_t>(y - 1) * width + (x - 1)] != 0;
  };
  // Pass 1: per column, nearest obstacle row (two linear sweeps).
  std::vector<int32_t> col_row(static_cast<size_t>(W) * H);
  std::vector<double> g2(static_cast<size_t>(W) * H);
  for (int x = 0; x < W; ++x) {
    int last = -1;
    for (int y = 0; y < H; ++y) {
      if (padded_obstacle(x, y)) last = y;
      col_row[static_cast<size_t>(y) * W + x] = last;
    }
    last = -1;
    for (int y = H - 1; y >= 0; --y) {
      if (padded_obstacle(x, y)) last = y;
      int32_t& best = col_row[static_cast<size_t>(y) * W + x];
      if (last >= 0 && (best < 0 || last - y < y - best)) best = last;
      const double d = static_cast<double>(y - best);
      g2[static_cast<size_t>(y) * W + x] = d * d;
    }
  }
  // Pass 2: per row, lower envelope of parabolas (Felzenszwalb & Huttenlocher).
  dist_.assign(static_cast<size_t>(width) * height, 0.f);
  nearest_.assign(static_cast<size_t>(width) * height, 0);
  std::vector<int> v(W);
  std::vector<double> z(W + 1);
  max_distance_ = 0;
  for (int y = 1; y < H - 1; ++y) {
    const double* f = &g2[static_cast<size_t>(y) * W];
    int k = 0;
    v[0] = 0;
    z[0] = -1e300;
    z[1] = 1e300;
    auto intersect = [f](int q, int p) {
      return ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * (q - p));
    };
    for (int q = 1; q < W; ++q) {
      double s = intersect(q, v[k]);
      while (s <= z[k]) s = intersect(q, v[--k]);  // z[0] = -inf ends the loop
      ++k;
      v[k] = q;
      z[k] = s;
      z[k + 1] = 1e300;
    }
    k = 0;
    for (int q = 1; q < W - 1; ++q) {
      while (z[k + 1] < q) ++k;
      const int p = v[k];
      const double d2 = double(q - p) * (q - p) + f[p];
      const size_t out = static_cast<size_t>(y - 1) * width + (q - 1);
      dist_[out] = static_cast<float>(std::sqrt(d2) * resolution);
      nearest_[out] = col_row[static_cast<size_t>(y) * W + p] * W + p;
      max_distance_ = std::max(max_distance_, dist_[out]);
    }
  }
}

Eigen::Vector2i DistanceField::nearestObstacle(int i, int j) const {
  i = std::clamp(i, 0, width_ - 1);
  j = std::clamp(j, 0, height_ - 1);
  const int32_t p = nearest_[idx(i, j)];
  const int W = width_ + 2;
  return {p % W - 1, p / W - 1};
}

// ------------------------------------------------------------- rasterising

namespace {

// Row by row: the x-extent of a convex polygon within the band of row j is
// exactly the set of cells of that row that the polygon touches. Calls
// f(j, i0, i1) per row; stops when f returns false.
template <class F>
bool scanConvexPolygon(const Eigen::Vector2d* poly, size_t n, double res, F&& f) {
  double ymin = 1e300, ymax = -1e300;
  for (size_t k = 0; k < n; ++k) {
    ymin = std::min(ymin, poly[k].y());
    ymax = std::max(ymax, poly[k].y());
  }
  const int j0 = static_cast<int>(std::floor(ymin / res));
  const int j1 = static_cast<int>(std::floor(ymax / res));
  for (int j = j0; j <= j1; ++j) {
    const double yb = j * res, yt = (j + 1) * res;
    double xmin = 1e300, xmax = -1e300;
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d& a = poly[k];
      const Eigen::Vector2d& b = poly[(k + 1) % n];
      if (a.y() >= yb && a.y() <= yt) {
        xmin = std::min(xmin, a.x());
        xmax = std::max(xmax, a.x());
      }
      for (const double yl : {yb, yt}) {
        if ((a.y() - yl) * (b.y() - yl) < 0) {
          const double x = a.x() + (yl - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
          xmin = std::min(xmin, x);
          xmax = std::max(xmax, x);
        }
      }
    }
    if (xmin > xmax) continue;
    if (!f(j, static_cast<int>(std::floor(xmin / res)), static_cast<int>(std::floor(xmax / res))))
      return false;
  }
  return true;
}

}  // namespace

bool forEachCellInConvexPolygon(const std::vector<Eigen::Vector2d>& poly, double res,
                                const std::function<bool(int, int)>& f) {
  return scanConvexPolygon(poly.data(), poly.size(), res, [&f](int j, int i0, int i1) {
    for (int i = i0; i <= i1; ++i)
      if (!f(i, j)) return false;
    return true;
  });
}

// --------------------------------------------------------- CollisionChecker

CollisionChecker::CollisionChecker(const OccupancyGrid2D& grid, const Footprint& footprint,
                                   const CollisionOptions& options)
    : grid_(grid), footprint_(footprint), options_(options) {
  grid_.validate();
  if (!(options_.margin > 0) || !std::isfinite(options_.margin))
    throw std::invalid_argument("collision margin must be > 0 (got " +
                                std::to_string(options_.margin) + ")");
  if (footprint_.polygon().size() < 3) throw std::invalid_argument("footprint is empty");
  inflated_ = footprint_.inflated(options_.margin);
  obstacle_.resize(grid_.data.size());
  for (size_t k = 0; k < grid_.data.size(); ++k) {
    const int v = grid_.data[k];
    obstacle_[k] = (v < 0) ? (options_.unknown_is_obstacle ? 1 : 0)
                           : (v >= options_.occupied_threshold ? 1 : 0);
  }
  field_ = DistanceField(grid_.width, grid_.height, grid_.resolution, obstacle_);
  row_prefix_.assign(static_cast<size_t>(grid_.width + 1) * grid_.height, 0);
  for (int j = 0; j < grid_.height; ++j) {
    int32_t* row = row_prefix_.data() + static_cast<size_t>(j) * (grid_.width + 1);
    const uint8_t* obs = obstacle_.data() + static_cast<size_t>(j) * grid_.width;
    for (int i = 0; i < grid_.width; ++i) row[i + 1] = row[i] + obs[i];
  }
  cos_o_ = std::cos(grid_.origin.yaw);
  sin_o_ = std::sin(grid_.origin.yaw);
}

Pose2 CollisionChecker::toGrid(const Pose2& p) const {
  const double dx = p.x - grid_.origin.x, dy = p.y - grid_.origin.y;
  return {cos_o_ * dx + sin_o_ * dy, -sin_o_ * dx + cos_o_ * dy, wrapAngle(p.yaw - grid_.origin.yaw)};
}

Pose2 CollisionChecker::toMap(const Pose2& g) const {
  return {grid_.origin.x + cos_o_ * g.x - sin_o_ * g.y, grid_.origin.y + sin_o_ * g.x + cos_o_ * g.y,
          wrapAngle(g.yaw + grid_.origin.yaw)};
}

Eigen::Vector2i CollisionChecker::cellOf(const Pose2& map_pose) const {
  const Pose2 g = toGrid(map_pose);
  return {static_cast<int>(std::floor(g.x / grid_.resolution)),
          static_cast<int>(std::floor(g.y / grid_.resolution))};
}

double CollisionChecker::circleLowerBound(const Circle& c, const Pose2& pg, double cs,
                                          double sn) const {
  const double res = grid_.resolution;
  const double x = pg.x + cs * c.center.x() - sn * c.center.y();
  const double y = pg.y + sn * c.center.x() + cs * c.center.y();
  const int i = static_cast<int>(std::floor(x / res));
  const int j = static_cast<int>(std::floor(y / res));
  const double dx = x - (i + 0.5) * res, dy = y - (j + 0.5) * res;
  return field_.distance(i, j) - std::sqrt(dx * dx + dy * dy) - kHalfDiagonal * res - c.radius;
}

bool CollisionChecker::polygonFree(const std::vector<Eigen::Vector2d>& polygon,
                                   const Pose2& pg) const {
  Eigen::Vector2d world[32];
  const size_t n = std::min<size_t>(polygon.size(), 32);
  const double c = std::cos(pg.yaw), s = std::sin(pg.yaw);
  for (size_t k = 0; k < n; ++k)
    world[k] = Eigen::Vector2d(pg.x + c * polygon[k].x() - s * polygon[k].y(),
                               pg.y + s * polygon[k].x() + c * polygon[k].y());
  return scanConvexPolygon(world, n, grid_.resolution,
                           [this](int j, int i0, int i1) { return isRowFree(j, i0, i1); });
}

bool CollisionChecker::isFree(const Pose2& pose) const {
  const Pose2 pg = toGrid(pose);
  const double cs = std::cos(pg.yaw), sn = std::sin(pg.yaw);
  bool all_clear = true;
  for (const auto& c : inflated_.coverCircles()) {
    if (circleLowerBound(c, pg, cs, sn) < 0) {
      all_clear = false;
      break;
    }
  }
  if (all_clear) {
    return true;
  }
  return polygonFree(inflated_.polygon(), pg);
}

bool CollisionChecker::isFreeExact(const Pose2& pose, bool inflated) const {
  return polygonFree(inflated ? inflated_.polygon() : footprint_.polygon(), toGrid(pose));
}

double CollisionChecker::clearanceLowerBound(const Pose2& pose) const {
  const Pose2 pg = toGrid(pose);
  const double cs = std::cos(pg.yaw), sn = std::sin(pg.yaw);
  double lb = std::numeric_limits<double>::infinity();
  for (const auto& c : footprint_.coverCircles()) lb = std::min(lb, circleLowerBound(c, pg, cs, sn));
  return lb;
}

double CollisionChecker::clearance(const Pose2& pose) const {
  if (!isFreeExact(pose, false)) return 0.0;
  const Pose2 pg = toGrid(pose);
  const double res = grid_.resolution;
  const auto& poly = footprint_.polygon();
  double best = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < poly.size(); ++k) {
    const Eigen::Vector2d a = Eigen::Vector2d(pg.x, pg.y) + rotate(pg.yaw, poly[k]);
    const Eigen::Vector2d b =
        Eigen::Vector2d(pg.x, pg.y) + rotate(pg.yaw, poly[(k + 1) % poly.size()]);
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / (0.25 * res))));
    for (int s = 0; s < steps; ++s) {
      const Eigen::Vector2d p = a + (b - a) * (double(s) / steps);
      const int i = static_cast<int>(std::floor(p.x() / res));
      const int j = static_cast<int>(std::floor(p.y() / res));
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const Eigen::Vector2i o = field_.nearestObstacle(i + di, j + dj);
          best = std::min(best, pointToSquare(p, o.x() * res, o.y() * res, res));
        }
    }
  }
  return best;
}

double CollisionChecker::exactStep(double max_curvature) const {
  const double gain = 1.0 + footprint_.maxRadius() * std::abs(max_curvature);
  return 0.5 * options_.margin / gain;
}

bool CollisionChecker::isCurveFree(const std::function<Pose2(double)>& pose_at, double length,
                                   double max_curvature) const {
  return freeLength(pose_at, length, max_curvature) >= length;
}

double CollisionChecker::freeLength(const std::function<Pose2(double)>& pose_at, double length,
                                    double max_curvature) const {
  // A footprint point moves at most (1 + max_radius * |curvature|) per metre
  // of base_link travel. From a pose with clearance c the next c - margin/2
  // of that movement keeps margin/2; an exact check of the inflated
  // footprint certifies clearance >= margin at its pose.
  const double gain = 1.0 + footprint_.maxRadius() * std::abs(max_curvature);
  const double margin = options_.margin, half = 0.5 * margin;
  double s = 0, certified = 0;
  while (true) {
    const Pose2 p = pose_at(s);
    const double c = clearanceLowerBound(p);
    double step;
    if (c > margin) {
      step = (c - half) / gain;
    } else {
      if (!isFreeExact(p, true)) return certified;
      step = half / gain;
    }
    if (s >= length) return length;
    certified = s;
    s = std::min(length, s + step);
  }
}

void CollisionChecker::footprintCells(const Pose2& pg, bool inflated,
                                      std::vector<Eigen::Vector2i>& cells) const {
  const auto& poly = inflated ? inflated_.polygon() : footprint_.polygon();
  std::vector<Eigen::Vector2d> world;
  for (const auto& v : poly) world.push_back(Eigen::Vector2d(pg.x, pg.y) + rotate(pg.yaw, v));
  forEachCellInConvexPolygon(world, grid_.resolution, [&cells](int i, int j) {
    cells.emplace_back(i, j);
    return true;
  });
}

void CollisionChecker::footprintRuns(const Pose2& pg, bool inflated,
                                     std::vector<CellRun>& runs) const {
  const auto& poly = inflated ? inflated_.polygon() : footprint_.polygon();
  Eigen::Vector2d world[32];
  const double c = std::cos(pg.yaw), s = std::sin(pg.yaw);
  for (size_t k = 0; k < poly.size(); ++k)
    world[k] = Eigen::Vector2d(pg.x + c * poly[k].x() - s * poly[k].y(),
                               pg.y + s * poly[k].x() + c * poly[k].y());
  scanConvexPolygon(world, poly.size(), grid_.resolution, [&runs](int j, int i0, int i1) {
    runs.push_back({j, i0, i1});
    return true;
  });
}

bool CollisionChecker::hasFreeSpace() const {
  return field_.maxDistance() >=
         footprint_.inscribedCircle().radius - kHalfDiagonal * grid_.resolution;
}

}  // namespace planning
}  // namespace robobim
