#include "robobim/odometry/nav_lidar_odometry.h"

#include "robobim/common/geometry.h"

#include <ceres/ceres.h>
#include <nanoflann.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <unordered_map>

namespace robobim {
namespace odometry {

Eigen::Vector3d expSE2(const Eigen::Vector3d& xi) {
  const double w = xi.z();
  if (std::abs(w) < 1e-9) return {xi.x() - 0.5 * w * xi.y(), xi.y() + 0.5 * w * xi.x(), w};
  const double s = std::sin(w), c = std::cos(w);
  return {(s * xi.x() - (1 - c) * xi.y()) / w, ((1 - c) * xi.x() + s * xi.y()) / w, w};
}

Eigen::Vector3d logSE2(const Eigen::Vector3d& p) {
  const double w = p.z();
  if (std::abs(w) < 1e-9) return {p.x() + 0.5 * w * p.y(), p.y() - 0.5 * w * p.x(), w};
  const double s = std::sin(w), c = std::cos(w);
  // Inverse of [[s, -(1-c)], [1-c, s]] / w.
  const double a = s / w, b = (1 - c) / w, det = a * a + b * b;
  return {(a * p.x() + b * p.y()) / det, (-b * p.x() + a * p.y()) / det, w};
}

namespace {

Eigen::Vector2d apply(const Eigen::Vector3d& T, const Eigen::Vector2d& p) {
  const double c = std::cos(T.z()), s = std::sin(T.z());
  return {T.x() + c * p.x() - s * p.y(), T.y() + s * p.x() + c * p.y()};
}

struct Cloud2 {
  std::vector<Eigen::Vector2d> pts;
  size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(size_t i, size_t d) const { return pts[i][static_cast<int>(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using KdTree2 = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud2>, Cloud2, 2>;

std::vector<Eigen::Vector2d> voxelFilter(const std::vector<Eigen::Vector2d>& in, double voxel) {
  struct Acc {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int n = 0;
  };
  std::unordered_map<int64_t, Acc> cells;
  cells.reserve(in.size());
  for (const auto& p : in) {
    const int64_t ix = static_cast<int64_t>(std::floor(p.x() / voxel));
    const int64_t iy = static_cast<int64_t>(std::floor(p.y() / voxel));
    Acc& a = cells[(ix << 32) ^ (iy & 0xffffffff)];
    a.sum += p;
    ++a.n;
  }
  std::vector<Eigen::Vector2d> out;
  out.reserve(cells.size());
  for (const auto& kv : cells) out.push_back(kv.second.sum / kv.second.n);
  // Deterministic order (unordered_map iteration order is not).
  std::sort(out.begin(), out.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  return out;
}

// Submap: points of the keyframes in the odom frame, their normals, a k-d
// tree and a likelihood grid for the correlative search.
struct Submap {
  Cloud2 cloud;
  std::vector<Eigen::Vector2d> normals;
  std::vector<bool> has_normal;
  std::unique_ptr<KdTree2> tree;
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  int nx = 0, ny = 0;
  double res = 0.025;
  std::vector<float> grid;

  float likelihood(const Eigen::Vector2d& p) const {
    const int ix = static_cast<int>((p.x() - origin.x()) / res), iy = static_cast<int>((p.y() - origin.y()) / res);
    if (ix < 0 || iy < 0 || ix >= nx || iy >= ny) return 0.f;
    return grid[static_cast<size_t>(iy) * nx + ix];
  }

  void build(const std::vector<Eigen::Vector2d>& points, double voxel, double resolution, double sigma) {
    cloud.pts = voxelFilter(points, voxel);
    tree = std::make_unique<KdTree2>(2, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    tree->buildIndex();
    normals.assign(cloud.pts.size(), Eigen::Vector2d::Zero());
    has_normal.assign(cloud.pts.size(), false);
    const size_t k = 7;
    std::vector<uint32_t> idx(k);
    std::vector<double> d2(k);
    for (size_t i = 0; i < cloud.pts.size(); ++i) {
      const size_t n = tree->knnSearch(cloud.pts[i].data(), k, idx.data(), d2.data());
      if (n < 4) continue;
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      int m = 0;
      for (size_t j = 0; j < n; ++j)
        if (d2[j] < 0.2 * 0.2) mean += cloud.pts[idx[j]], ++m;
      if (m < 4) continue;
      mean /= m;
      Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
      for (size_t j = 0; j < n; ++j)
        if (d2[j] < 0.2 * 0.2) C += (cloud.pts[idx[j]] - mean) * (cloud.pts[idx[j]] - mean).transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C);
      // A line, not a blob: the spread across it well below the spread along it.
      if (es.eigenvalues()[0] > 0.1 * es.eigenvalues()[1]) continue;
      normals[i] = es.eigenvectors().col(0);
      has_normal[i] = true;
    }
    // Likelihood grid: each point splats a Gaussian (max over points).
    res = resolution;
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    for (const auto& p : cloud.pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    const double margin = 4 * sigma + 0.2;
    origin = lo - Eigen::Vector2d::Constant(margin);
    nx = static_cast<int>((hi.x() - lo.x() + 2 * margin) / res) + 1;
    ny = static_cast<int>((hi.y() - lo.y() + 2 * margin) / res) + 1;
    grid.assign(static_cast<size_t>(nx) * ny, 0.f);
    const int r = static_cast<int>(std::ceil(3 * sigma / res));
    for (const auto& p : cloud.pts) {
      const int cx = static_cast<int>((p.x() - origin.x()) / res), cy = static_cast<int>((p.y() - origin.y()) / res);
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          const int x = cx + dx, y = cy + dy;
          if (x < 0 || y < 0 || x >= nx || y >= ny) continue;
          const Eigen::Vector2d c = origin + Eigen::Vector2d((x + 0.5) * res, (y + 0.5) * res);
          const float v = static_cast<float>(std::exp(-(c - p).squaredNorm() / (2 * sigma * sigma)));
          float& g = grid[static_cast<size_t>(y) * nx + x];
          g = std::max(g, v);
        }
    }
  }
};

// Weak pull towards the constant-velocity prediction: it only matters in
// directions the scan does not constrain (a featureless corridor).
struct PredictionPrior {
  PredictionPrior(const Eigen::Vector3d& pred, const Eigen::Vector3d& weight) : p_(pred), w_(weight) {}
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = T(w_[i]) * (x[i] - T(p_[i]));
    return true;
  }
  Eigen::Vector3d p_, w_;
};

struct PointToLine {
  PointToLine(const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& n) : p_(p), q_(q), n_(n) {}
  template <typename T>
  bool operator()(const T* x, T* r) const {
    using std::cos;
    using std::sin;
    const T c = cos(x[2]), s = sin(x[2]);
    const T px = x[0] + c * T(p_.x()) - s * T(p_.y()) - T(q_.x());
    const T py = x[1] + s * T(p_.x()) + c * T(p_.y()) - T(q_.y());
    r[0] = T(n_.x()) * px + T(n_.y()) * py;
    return true;
  }
  Eigen::Vector2d p_, q_, n_;
};

}  // namespace

std::vector<Eigen::Vector2d> scanToPoints(const LaserScan2D& scan, double min_range, double max_range,
                                          const Eigen::Vector3d& v, bool deskew) {
  return scanToPoints(scan, min_range, max_range, v, Eigen::Vector3d::Zero(), deskew);
}

std::vector<Eigen::Vector2d> scanToPoints(const LaserScan2D& scan, double min_range, double max_range,
                                          const Eigen::Vector3d& v, const Eigen::Vector3d& acc, bool deskew) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(scan.ranges.size());
  const double lo = std::max(min_range, static_cast<double>(scan.range_min));
  const double hi = std::min(max_range, scan.range_max > 0 ? static_cast<double>(scan.range_max) : max_range);
  for (size_t i = 0; i < scan.ranges.size(); ++i) {
    const double r = scan.ranges[i];
    if (!std::isfinite(r) || r < lo || r > hi) continue;
    const double a = scan.angle_min + static_cast<double>(i) * scan.angle_increment;
    Eigen::Vector2d p(r * std::cos(a), r * std::sin(a));
    if (deskew && scan.time_increment > 0) {
      const double t = static_cast<double>(i) * scan.time_increment;
      p = apply(expSE2(v * t + acc * (0.5 * t * t)), p);
    }
    out.push_back(p);
  }
  return out;
}

struct NavLidarOdometry::Impl {
  NavOdometryOptions o;
  bool initialized = false;
  double last_stamp = 0;
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  struct Keyframe {
    Eigen::Vector3d pose;
    std::vector<Eigen::Vector2d> points;
  };
  std::deque<Keyframe> keyframes;
  Submap submap;
  std::vector<Eigen::Vector2d> last_points;

  void rebuildSubmap() {
    std::vector<Eigen::Vector2d> all;
    for (const auto& k : keyframes)
      for (const auto& p : k.points) all.push_back(apply(k.pose, p));
    submap.build(all, o.voxel, o.grid_resolution, o.likelihood_sigma);
  }

  Eigen::Vector3d correlativeSearch(const std::vector<Eigen::Vector2d>& pts, const Eigen::Vector3d& guess) const {
    double best = -1;
    Eigen::Vector3d best_pose = guess;
    const int nxy = static_cast<int>(std::round(o.search_xy / o.grid_resolution));
    const int nyaw = static_cast<int>(std::round(o.search_yaw / o.yaw_step));
    // Subsample for the search (the refinement uses every point).
    const size_t stride = std::max<size_t>(1, pts.size() / 400);
    std::vector<Eigen::Vector2d> rotated;
    for (int iy = -nyaw; iy <= nyaw; ++iy) {
      const double yaw = guess.z() + iy * o.yaw_step;
      const double c = std::cos(yaw), s = std::sin(yaw);
      rotated.clear();
      for (size_t i = 0; i < pts.size(); i += stride)
        rotated.emplace_back(c * pts[i].x() - s * pts[i].y(), s * pts[i].x() + c * pts[i].y());
      for (int ix = -nxy; ix <= nxy; ++ix)
        for (int jy = -nxy; jy <= nxy; ++jy) {
          const Eigen::Vector2d t(guess.x() + ix * o.grid_resolution, guess.y() + jy * o.grid_resolution);
          double score = 0;
          for (const auto& p : rotated) score += submap.likelihood(p + t);
          // Tie-break towards the prediction.
          score -= 1e-3 * (std::abs(ix) + std::abs(jy) + std::abs(iy));
          if (score > best) best = score, best_pose = Eigen::Vector3d(t.x(), t.y(), yaw);
        }
    }
    return best_pose;
  }
};

NavLidarOdometry::NavLidarOdometry(const NavOdometryOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->o = options;
}
NavLidarOdometry::~NavLidarOdometry() = default;
NavLidarOdometry::NavLidarOdometry(NavLidarOdometry&&) noexcept = default;
NavLidarOdometry& NavLidarOdometry::operator=(NavLidarOdometry&&) noexcept = default;
const NavOdometryOptions& NavLidarOdometry::options() const { return impl_->o; }
const std::vector<Eigen::Vector2d>& NavLidarOdometry::lastPoints() const { return impl_->last_points; }

void NavLidarOdometry::reset() {
  const NavOdometryOptions o = impl_->o;
  impl_ = std::make_unique<Impl>();
  impl_->o = o;
}

// Fewer matched points than this share of the scan: the match failed. With
// the S2's 2 cm range noise a good match pairs only 25-50 % of the points
// with a submap line (corners, clutter and noise have no normal).
constexpr double kMinInlierRatio = 0.1;

NavOdometryResult NavLidarOdometry::process(const LaserScan2D& scan) { return processScan(scan, nullptr); }

NavOdometryResult NavLidarOdometry::process(const LaserScan2D& scan, const ScanMotionHint& hint) {
  return processScan(scan, &hint);
}

NavOdometryResult NavLidarOdometry::processScan(const LaserScan2D& scan, const ScanMotionHint* hint) {
  Impl& m = *impl_;
  const NavOdometryOptions& o = m.o;
  NavOdometryResult res;
  res.stamp = scan.stamp;
  if (!std::isfinite(scan.stamp) || (m.initialized && scan.stamp <= m.last_stamp)) {
    res.message = "scan stamp not after the previous one";
    return res;
  }
  const double dt = m.initialized ? scan.stamp - m.last_stamp : 0.0;
  // A long gap: the constant-velocity model no longer holds.
  if (dt > 0.5) m.velocity.setZero();
  std::vector<Eigen::Vector2d> pts =
      hint ? voxelFilter(scanToPoints(scan, o.min_range, o.max_range, hint->velocity, hint->acceleration, o.deskew), o.voxel)
           : voxelFilter(scanToPoints(scan, o.min_range, o.max_range, m.velocity, o.deskew), o.voxel);
  res.points = static_cast<int>(pts.size());
  if (static_cast<int>(pts.size()) < o.min_points) {
    res.message = "only " + std::to_string(pts.size()) + " usable returns (need " + std::to_string(o.min_points) + ")";
    return res;
  }
  m.last_points = pts;
  if (!m.initialized) {
    m.initialized = true;
    m.last_stamp = scan.stamp;
    m.keyframes.push_back({m.pose, pts});
    m.rebuildSubmap();
    res.ok = true;
    res.keyframe = true;
    res.pose = m.pose;
    res.covariance = Eigen::Matrix3d::Zero();
    return res;
  }
  const Eigen::Vector3d predicted =
      hint && hint->has_increment ? composePlanar(m.pose, hint->increment) : composePlanar(m.pose, expSE2(m.velocity * dt));
  Eigen::Vector3d x = predicted;

  // Point-to-line refinement, correspondences re-found each round with a
  // shrinking gate.
  std::vector<uint32_t> idx(1);
  std::vector<double> d2(1);
  int inliers = 0;
  double rms = 0;
  // Prior on the prediction, in units of a typical point residual (2 cm).
  const double kResidualScale = 0.02;
  const Eigen::Vector3d prior_sigma(o.prediction_sigma_xy, o.prediction_sigma_xy, o.prediction_sigma_yaw);
  const Eigen::Vector3d prior_weight = kResidualScale * prior_sigma.cwiseInverse();
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  double wsum = 0, wr2 = 0;
  // Deskewing with the last increment's velocity alone feeds a velocity
  // error back into the next scan (a sawtooth along the track): after the
  // first match the scan is deskewed again with the velocity over the
  // interval that ends at this scan, and matched once more.
  // With the motion given from outside the first deskew is already the best.
  const int passes = (!hint && o.deskew && scan.time_increment > 0) ? 2 : 1;
  for (int pass = 0; pass < passes; ++pass) {
    if (pass > 0) {
      const Eigen::Vector3d v = logSE2(composePlanar(inversePlanar(m.pose), x)) / dt;
      pts = voxelFilter(scanToPoints(scan, o.min_range, o.max_range, v, o.deskew), o.voxel);
      if (static_cast<int>(pts.size()) < o.min_points) break;
    }
    if (!(hint && hint->has_increment)) x = m.correlativeSearch(pts, x);
    for (int it = 0; it < o.max_iterations; ++it) {
      const double gate = std::max(o.max_correspondence / 3.0,
                                   o.max_correspondence * (1.0 - static_cast<double>(it) / 4.0));
      ceres::Problem::Options po;
      ceres::Problem problem(po);
      double xv[3] = {x.x(), x.y(), x.z()};
      inliers = 0;
      for (const auto& p : pts) {
        const Eigen::Vector2d q = apply(x, p);
        if (m.submap.tree->knnSearch(q.data(), 1, idx.data(), d2.data()) < 1) continue;
        if (d2[0] > gate * gate || !m.submap.has_normal[idx[0]]) continue;
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PointToLine, 1, 3>(
                                     new PointToLine(p, m.submap.cloud.pts[idx[0]], m.submap.normals[idx[0]])),
                                 new ceres::HuberLoss(o.huber), xv);
        ++inliers;
      }
      if (inliers < o.min_points / 2) break;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PredictionPrior, 3, 3>(
                                   new PredictionPrior(predicted, prior_weight)),
                               nullptr, xv);
      ceres::Solver::Options so;
      so.linear_solver_type = ceres::DENSE_QR;
      so.max_num_iterations = 10;
      so.num_threads = 1;
      ceres::Solver::Summary sum;
      ceres::Solve(so, &problem, &sum);
      const Eigen::Vector3d nx(xv[0], xv[1], xv[2]);
      const double dxy = (nx.head<2>() - x.head<2>()).norm(), dyaw = std::abs(wrapAngle(nx.z() - x.z()));
      x = nx;
      if (it >= 2 && dxy < 1e-5 && dyaw < 1e-6) break;
    }
  }
  // Hessian and residual variance at the solution (Huber weights).
  for (const auto& p : pts) {
    const Eigen::Vector2d q = apply(x, p);
    if (m.submap.tree->knnSearch(q.data(), 1, idx.data(), d2.data()) < 1) continue;
    const double gate = o.max_correspondence / 3.0;
    if (d2[0] > gate * gate || !m.submap.has_normal[idx[0]]) continue;
    const Eigen::Vector2d& n = m.submap.normals[idx[0]];
    const double r = n.dot(q - m.submap.cloud.pts[idx[0]]);
    const double w = std::abs(r) <= o.huber ? 1.0 : o.huber / std::abs(r);
    const double c = std::cos(x.z()), s = std::sin(x.z());
    const Eigen::Vector2d dq_dyaw(-s * p.x() - c * p.y(), c * p.x() - s * p.y());
    const Eigen::Vector3d J(n.x(), n.y(), n.dot(dq_dyaw));
    H += w * J * J.transpose();
    wsum += w;
    wr2 += w * r * r;
    rms += r * r;
  }
  const int used = static_cast<int>(std::round(wsum));
  res.inlier_ratio = static_cast<double>(inliers) / static_cast<double>(pts.size());
  res.rms = used > 0 ? std::sqrt(rms / std::max(1, used)) : 0;
  if (inliers < o.min_points / 2 || res.inlier_ratio < kMinInlierRatio || !H.allFinite()) {
    // Lost: keep going on the prediction, and say so.
    res.message = "match failed (" + std::to_string(inliers) + " of " + std::to_string(pts.size()) +
                  " points matched)";
    m.pose = predicted;
    m.last_stamp = scan.stamp;
    res.pose = predicted;
    res.covariance = Eigen::Vector3d(1.0, 1.0, 1.0).asDiagonal();
    res.velocity = m.velocity;
    return res;
  }
  const double sigma2 = std::max(wr2 / std::max(1.0, wsum - 3.0), 1e-8);
  // Covariance of (x, y, yaw) in the odom frame (scan information plus the
  // prediction prior), expressed as a right perturbation of the increment
  // (in the current scan's frame).
  const Eigen::Matrix3d info = H / sigma2 + prior_sigma.cwiseAbs2().cwiseInverse().asDiagonal().toDenseMatrix();
  Eigen::Matrix3d S = info.inverse();
  const double c0 = std::cos(x.z()), s0 = std::sin(x.z());
  Eigen::Matrix3d Rt = Eigen::Matrix3d::Identity();
  Rt.topLeftCorner<2, 2>() << c0, s0, -s0, c0;
  S = Rt * S * Rt.transpose();
  S(0, 0) += 1e-6, S(1, 1) += 1e-6, S(2, 2) += 1e-8;  // floor: 1 mm, 0.006 deg

  const Eigen::Vector3d increment = composePlanar(inversePlanar(m.pose), x);
  m.velocity = logSE2(increment) / dt;
  m.pose = x;
  m.last_stamp = scan.stamp;
  res.ok = true;
  res.pose = x;
  res.covariance = S;
  res.velocity = m.velocity;
  // New keyframe when far enough from the last one.
  const Eigen::Vector3d from_kf = composePlanar(inversePlanar(m.keyframes.back().pose), x);
  if (from_kf.head<2>().norm() > o.keyframe_distance || std::abs(wrapAngle(from_kf.z())) > o.keyframe_angle) {
    m.keyframes.push_back({x, pts});
    while (static_cast<int>(m.keyframes.size()) > o.submap_keyframes) m.keyframes.pop_front();
    m.rebuildSubmap();
    res.keyframe = true;
  }
  return res;
}

}  // namespace odometry
}  // namespace robobim
