// Sub-cell surfaces of a submap and point-to-line refinement against them.
#include "robobim/slam/scan_matching.h"

#include <Eigen/Dense>

#include <cmath>

namespace robobim {
namespace slam {

void SurfaceMap::insert(const PointCloud2D& points) {
  for (const auto& p : points) {
    const int i = static_cast<int>(std::floor(p.x() / cell_)), j = static_cast<int>(std::floor(p.y() / cell_));
    Acc& a = cells_[key(i, j)];
    a.sx += static_cast<float>(p.x());
    a.sy += static_cast<float>(p.y());
    ++a.n;
  }
}

const SurfaceMap::Acc* SurfaceMap::find(int i, int j) const {
  const auto it = cells_.find(key(i, j));
  return it == cells_.end() ? nullptr : &it->second;
}

bool SurfaceMap::line(const Eigen::Vector2d& q, Eigen::Vector2d* point, Eigen::Vector2d* normal, int reach) const {
  const int qi = static_cast<int>(std::floor(q.x() / cell_)), qj = static_cast<int>(std::floor(q.y() / cell_));
  double best = std::numeric_limits<double>::infinity();
  int bi = 0, bj = 0;
  Eigen::Vector2d bp = Eigen::Vector2d::Zero();
  for (int dj = -reach; dj <= reach; ++dj)
    for (int di = -reach; di <= reach; ++di) {
      const Acc* a = find(qi + di, qj + dj);
      if (!a) continue;
      const Eigen::Vector2d m(a->sx / a->n, a->sy / a->n);
      const double d = (m - q).squaredNorm();
      if (d < best) best = d, bi = qi + di, bj = qj + dj, bp = m;
    }
  if (!std::isfinite(best)) return false;
  // Line through the means around the nearest one (weighted by their hit counts).
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  double w = 0;
  int n = 0;
  for (int dj = -2; dj <= 2; ++dj)
    for (int di = -2; di <= 2; ++di) {
      const Acc* a = find(bi + di, bj + dj);
      if (!a) continue;
      const Eigen::Vector2d m(a->sx / a->n, a->sy / a->n);
      mean += a->n * m;
      cov += a->n * m * m.transpose();
      w += a->n;
      ++n;
    }
  if (n < 3) return false;
  mean /= w;
  cov = cov / w - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  const Eigen::Vector2d ev = es.eigenvalues();
  if (ev(1) <= 0 || ev(0) > 0.1 * ev(1)) return false;  // a corner or a blob: no line
  *normal = es.eigenvectors().col(0);
  *point = bp;
  return true;
}

MatchResult refineToSurfaces(const SurfaceMap& map, const PointCloud2D& points, const Pose2& initial,
                             const Pose2& prior, const SurfaceMatchOptions& o) {
  MatchResult r;
  r.pose = initial;
  if (points.empty()) return r;
  Pose2 x = initial;
  const double pyaw = initial.yaw + wrapAngle(prior.yaw - initial.yaw);
  int matched = 0;
  for (int it = 0; it < o.iterations; ++it) {
    const double c = std::cos(x.yaw), s = std::sin(x.yaw);
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    matched = 0;
    for (const auto& p : points) {
      const Eigen::Vector2d q(x.x + c * p.x() - s * p.y(), x.y + s * p.x() + c * p.y());
      Eigen::Vector2d m, n;
      if (!map.line(q, &m, &n)) continue;
      const double e = n.dot(q - m);
      if (std::abs(e) > o.max_distance) continue;
      ++matched;
      // d q / d yaw = R' p
      const Eigen::Vector2d dq(-s * p.x() - c * p.y(), c * p.x() - s * p.y());
      const Eigen::Vector3d J(n.x(), n.y(), n.dot(dq));
      const double wgt = std::abs(e) <= o.huber ? 1.0 : o.huber / std::abs(e);
      H += wgt * J * J.transpose();
      g += wgt * J * e;
    }
    if (matched < 10) break;
    // Priors, scaled like the grid cost (per point): weight^2 * N.
    const double wt = o.translation_weight * o.translation_weight * matched * 1e-4;
    const double wr = o.rotation_weight * o.rotation_weight * matched * 1e-4;
    H(0, 0) += wt, H(1, 1) += wt, H(2, 2) += wr;
    g(0) += wt * (x.x - prior.x), g(1) += wt * (x.y - prior.y), g(2) += wr * (x.yaw - pyaw);
    const Eigen::Vector3d dx = H.ldlt().solve(-g);
    if (!dx.allFinite()) break;
    x = Pose2(x.x + dx(0), x.y + dx(1), x.yaw + dx(2));
    r.iterations = it + 1;
    if (dx.head<2>().norm() < 1e-5 && std::abs(dx(2)) < 1e-6) {
      r.converged = true;
      break;
    }
  }
  r.pose = Pose2(x.x, x.y, wrapAngle(x.yaw));
  r.score = static_cast<double>(matched) / points.size();
  return r;
}

}  // namespace slam
}  // namespace robobim
