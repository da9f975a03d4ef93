#include "robobim/odometry/gimbal_lidar_odometry.h"

#include <nanoflann.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <unordered_map>

namespace robobim {
namespace odometry {
namespace {

Eigen::Matrix3d hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

struct Cloud3 {
  std::vector<Eigen::Vector3d> pts;
  size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(size_t i, size_t d) const { return pts[i][static_cast<int>(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using KdTree3 = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud3>, Cloud3, 3>;

// One point per voxel: the centroid (mean = true; off the surface where a
// voxel holds an edge or two surfaces) or the measured point nearest to it
// (always on a surface).
std::vector<Eigen::Vector3d> voxelFilter(const std::vector<Eigen::Vector3d>& in, double voxel, bool mean = true) {
  struct Acc {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    int best = -1;
    double best_d2 = 0;
  };
  std::unordered_map<uint64_t, Acc> cells;
  cells.reserve(in.size());
  std::vector<Acc*> cell_of(in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector3d& p = in[i];
    const int64_t ix = static_cast<int64_t>(std::floor(p.x() / voxel));
    const int64_t iy = static_cast<int64_t>(std::floor(p.y() / voxel));
    const int64_t iz = static_cast<int64_t>(std::floor(p.z() / voxel));
    const uint64_t key = (static_cast<uint64_t>(ix) * 73856093u) ^ (static_cast<uint64_t>(iy) * 19349669u) ^
                         (static_cast<uint64_t>(iz) * 83492791u);
    Acc& a = cells[key];
    a.sum += p;
    ++a.n;
    cell_of[i] = &a;
  }
  std::vector<Eigen::Vector3d> out;
  out.reserve(cells.size());
  if (mean) {
    for (const auto& kv : cells) out.push_back(kv.second.sum / kv.second.n);
  } else {
    for (size_t i = 0; i < in.size(); ++i) {
      Acc& a = *cell_of[i];
      const double d2 = (in[i] - a.sum / a.n).squaredNorm();
      if (a.best < 0 || d2 < a.best_d2) a.best = static_cast<int>(i), a.best_d2 = d2;
    }
    for (const auto& kv : cells) out.push_back(in[kv.second.best]);
  }
  std::sort(out.begin(), out.end(), [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return a.x() < b.x() || (a.x() == b.x() && (a.y() < b.y() || (a.y() == b.y() && a.z() < b.z())));
  });
  return out;
}

struct Submap {
  Cloud3 cloud;
  std::vector<Eigen::Vector3d> normals;
  // The mean of each point's neighbourhood: the point of its local plane
  // (less noisy than the point, and not biased toward the query by the
  // nearest-neighbour choice).
  std::vector<Eigen::Vector3d> centers;
  std::vector<bool> has_normal;
  std::unique_ptr<KdTree3> tree;

  void build(const std::vector<Eigen::Vector3d>& pts, double voxel) {
    cloud.pts = voxelFilter(pts, voxel);
    tree = std::make_unique<KdTree3>(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    tree->buildIndex();
    normals.assign(cloud.pts.size(), Eigen::Vector3d::Zero());
    centers = cloud.pts;
    has_normal.assign(cloud.pts.size(), false);
    const size_t k = 10;
    std::vector<uint32_t> idx(k);
    std::vector<double> d2(k);
    const double r2 = std::pow(6 * voxel, 2);
    for (size_t i = 0; i < cloud.pts.size(); ++i) {
      const size_t n = tree->knnSearch(cloud.pts[i].data(), k, idx.data(), d2.data());
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      int m = 0;
      for (size_t j = 0; j < n; ++j)
        if (d2[j] < r2) mean += cloud.pts[idx[j]], ++m;
      if (m < 6) continue;
      mean /= m;
      Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
      for (size_t j = 0; j < n; ++j)
        if (d2[j] < r2) C += (cloud.pts[idx[j]] - mean) * (cloud.pts[idx[j]] - mean).transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
      if (es.eigenvalues()[0] > 0.1 * es.eigenvalues()[1]) continue;  // not a plane
      normals[i] = es.eigenvectors().col(0);
      centers[i] = mean;
      has_normal[i] = true;
    }
  }
};

}  // namespace

size_t gimbalSweepToMountFrame(size_t n, const std::function<Eigen::Vector4f(size_t)>& point, double stamp,
                               const std::function<bool(double, double*)>& angle_at,
                               const std::function<Eigen::Isometry3d(double)>& mount_T_sensor,
                               std::vector<Eigen::Vector4f>* out) {
  out->clear();
  out->reserve(n);
  size_t dropped = 0;
  float last_time = std::numeric_limits<float>::quiet_NaN();
  bool last_ok = false;
  Eigen::Matrix3f R = Eigen::Matrix3f::Identity();
  Eigen::Vector3f t = Eigen::Vector3f::Zero();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector4f p = point(i);
    if (!(p.w() == last_time)) {  // points of one firing share the transform
      last_time = p.w();
      double a = 0;
      last_ok = std::isfinite(p.w()) && angle_at(stamp + static_cast<double>(p.w()), &a) && std::isfinite(a);
      if (last_ok) {
        const Eigen::Isometry3d T = mount_T_sensor(a);
        R = T.linear().cast<float>();
        t = T.translation().cast<float>();
      }
    }
    if (!last_ok) {
      ++dropped;
      continue;
    }
    const Eigen::Vector3f q = R * p.head<3>() + t;
    out->emplace_back(q.x(), q.y(), q.z(), p.w());
  }
  return dropped;
}

Eigen::Isometry3d expSE3(const Eigen::Matrix<double, 6, 1>& xi) {
  const Eigen::Vector3d v = xi.head<3>(), w = xi.tail<3>();
  const double th = w.norm();
  Eigen::Matrix3d R, V;
  const Eigen::Matrix3d W = hat(w);
  if (th < 1e-8) {
    R = Eigen::Matrix3d::Identity() + W;
    V = Eigen::Matrix3d::Identity() + 0.5 * W;
  } else {
    R = Eigen::AngleAxisd(th, w / th).toRotationMatrix();
    V = Eigen::Matrix3d::Identity() + (1 - std::cos(th)) / (th * th) * W +
        (th - std::sin(th)) / (th * th * th) * W * W;
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = V * v;
  return T;
}

Eigen::Matrix<double, 6, 1> logSE3(const Eigen::Isometry3d& T) {
  const Eigen::AngleAxisd aa(T.linear());
  double th = aa.angle();
  Eigen::Vector3d axis = aa.axis();
  if (th > M_PI) th = 2 * M_PI - th, axis = -axis;
  const Eigen::Vector3d w = th * axis;
  const Eigen::Matrix3d W = hat(w);
  Eigen::Matrix3d Vinv = Eigen::Matrix3d::Identity() - 0.5 * W;
  if (th > 1e-8) Vinv += (1 - th / 2 * std::cos(th / 2) / std::sin(th / 2)) / (th * th) * W * W;
  Eigen::Matrix<double, 6, 1> xi;
  xi.head<3>() = Vinv * T.translation();
  xi.tail<3>() = w;
  return xi;
}

struct GimbalLidarOdometry::Impl {
  GimbalOdometryOptions o;
  bool initialized = false;
  double last_stamp = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, 1> velocity = Eigen::Matrix<double, 6, 1>::Zero();
  struct Keyframe {
    Eigen::Isometry3d pose;
    std::vector<Eigen::Vector3d> points;  // map_voxel-filtered, sensor frame
  };
  std::deque<Keyframe> keyframes;
  Submap submap;
  std::vector<Eigen::Vector3d> deskewed;

  void rebuild() {
    std::vector<Eigen::Vector3d> all;
    for (const auto& k : keyframes)
      for (const auto& p : k.points) all.push_back(k.pose * p);
    submap.build(all, o.map_voxel);
  }
};

GimbalLidarOdometry::GimbalLidarOdometry(const GimbalOdometryOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->o = options;
}
GimbalLidarOdometry::~GimbalLidarOdometry() = default;
GimbalLidarOdometry::GimbalLidarOdometry(GimbalLidarOdometry&&) noexcept = default;
GimbalLidarOdometry& GimbalLidarOdometry::operator=(GimbalLidarOdometry&&) noexcept = default;
const GimbalOdometryOptions& GimbalLidarOdometry::options() const { return impl_->o; }
const std::vector<Eigen::Vector3d>& GimbalLidarOdometry::lastDeskewed() const { return impl_->deskewed; }

void GimbalLidarOdometry::reset() {
  const GimbalOdometryOptions o = impl_->o;
  impl_ = std::make_unique<Impl>();
  impl_->o = o;
}

GimbalOdometryResult GimbalLidarOdometry::process(double stamp, const std::vector<Eigen::Vector4f>& points) {
  Impl& m = *impl_;
  const GimbalOdometryOptions& o = m.o;
  GimbalOdometryResult res;
  res.stamp = stamp;
  if (!std::isfinite(stamp) || (m.initialized && stamp <= m.last_stamp)) {
    res.message = "sweep stamp not after the previous one";
    return res;
  }
  const double dt = m.initialized ? stamp - m.last_stamp : 0.0;
  if (dt > 0.5) m.velocity.setZero();
  // Deskew every point in range to the stamp (the sweep's first firing).
  const double lo2 = o.min_range * o.min_range, hi2 = o.max_range * o.max_range;
  auto deskew = [&](const Eigen::Matrix<double, 6, 1>& v) {
    m.deskewed.clear();
    m.deskewed.reserve(points.size());
    for (const auto& p : points) {
      const Eigen::Vector3d q(p.x(), p.y(), p.z());
      const double r2 = q.squaredNorm();
      if (!q.allFinite() || r2 < lo2 || r2 > hi2) continue;
      if (o.deskew && p.w() > 0 && m.initialized)
        m.deskewed.push_back(expSE3(v * static_cast<double>(p.w())) * q);
      else
        m.deskewed.push_back(q);
    }
    return voxelFilter(m.deskewed, o.voxel);
  };
  std::vector<Eigen::Vector3d> src = deskew(m.velocity);
  res.points = static_cast<int>(src.size());
  if (static_cast<int>(src.size()) < o.min_points) {
    res.message = "only " + std::to_string(src.size()) + " points in range after downsampling (need " +
                  std::to_string(o.min_points) + ")";
    return res;
  }
  if (!m.initialized) {
    m.initialized = true;
    m.last_stamp = stamp;
    m.keyframes.push_back({m.pose, voxelFilter(m.deskewed, o.map_voxel)});
    m.rebuild();
    res.ok = true;
    res.keyframe = true;
    res.pose = m.pose;
    return res;
  }
  const Eigen::Isometry3d predicted = m.pose * expSE3(m.velocity * dt);
  Eigen::Isometry3d T = predicted;
  std::vector<uint32_t> idx(1);
  std::vector<double> d2(1);
  Eigen::Matrix<double, 6, 6> H;
  double wsum = 0, wr2 = 0, r2sum = 0;
  int inliers = 0, it = 0;
  // Deskewed with the last increment's velocity alone, a velocity error
  // feeds back into the next sweep (a sawtooth along the track): after the
  // first registration the sweep is deskewed again with the velocity over
  // the interval ending at this sweep, and registered once more.
  const bool two_pass = o.deskew;
  for (int pass = 0; pass < (two_pass ? 2 : 1); ++pass) {
    if (pass > 0) {
      src = deskew(logSE3(m.pose.inverse() * T) / dt);
      if (static_cast<int>(src.size()) < o.min_points) break;
    }
    for (it = 0; it < o.max_iterations; ++it) {
      // The gate shrinks over the first iterations; the second pass starts
      // from the first one's result (a few mm off at most) at the small gate.
      const double gate = pass > 0 ? o.min_correspondence
                                   : std::max(o.min_correspondence,
                                              o.max_correspondence * (1.0 - static_cast<double>(it) / 5.0));
      H.setZero();
      Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
      wsum = wr2 = r2sum = 0;
      inliers = 0;
      const Eigen::Matrix3d R = T.linear();
      for (const auto& p : src) {
        const Eigen::Vector3d q = T * p;
        if (m.submap.tree->knnSearch(q.data(), 1, idx.data(), d2.data()) < 1) continue;
        if (d2[0] > gate * gate || !m.submap.has_normal[idx[0]]) continue;
        const Eigen::Vector3d& n = m.submap.normals[idx[0]];
        const double r = n.dot(q - m.submap.centers[idx[0]]);
        const double w = std::abs(r) <= o.huber ? 1.0 : o.huber / std::abs(r);
        Eigen::Matrix<double, 1, 6> J;
        const Eigen::RowVector3d nR = n.transpose() * R;
        J.head<3>() = nR;
        J.tail<3>() = -nR * hat(p);
        H += w * J.transpose() * J;
        g += w * J.transpose() * r;
        wsum += w;
        wr2 += w * r * r;
        r2sum += r * r;
        ++inliers;
      }
      if (inliers < o.min_points / 2) break;
      const Eigen::Matrix<double, 6, 1> delta = -H.ldlt().solve(g);
      if (!delta.allFinite()) break;
      T = T * expSE3(delta);
      if ((pass > 0 || it >= 5) && delta.head<3>().norm() < o.converged_translation &&
          delta.tail<3>().norm() < o.converged_rotation)
        break;
    }
  }
  res.iterations = it + 1;
  res.inlier_ratio = static_cast<double>(inliers) / static_cast<double>(src.size());
  res.rms = inliers > 0 ? std::sqrt(r2sum / inliers) : 0;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(H);
  if (inliers < o.min_points / 2 || res.inlier_ratio < 0.2 || !(es.eigenvalues()[0] > 1e-9)) {
    res.message = "registration failed (" + std::to_string(inliers) + " of " + std::to_string(src.size()) +
                  " points matched)";
    m.pose = predicted;
    m.last_stamp = stamp;
    res.pose = predicted;
    res.covariance = Eigen::Matrix<double, 6, 6>::Identity();
    res.velocity = m.velocity;
    return res;
  }
  const double sigma2 = wr2 / std::max(1.0, wsum - 6.0);
  res.covariance = sigma2 * H.inverse();
  for (int i = 0; i < 3; ++i) res.covariance(i, i) += 0.5e-3 * 0.5e-3;      // floors: 0.5 mm,
  for (int i = 3; i < 6; ++i) res.covariance(i, i) += 1.5e-4 * 1.5e-4;      // 0.01 deg
  m.velocity = logSE3(m.pose.inverse() * T) / dt;
  m.pose = T;
  m.last_stamp = stamp;
  res.ok = true;
  res.pose = T;
  res.velocity = m.velocity;
  const Eigen::Isometry3d from_kf = m.keyframes.back().pose.inverse() * T;
  if (from_kf.translation().norm() > o.keyframe_distance ||
      Eigen::AngleAxisd(from_kf.linear()).angle() > o.keyframe_angle) {
    m.keyframes.push_back({T, voxelFilter(m.deskewed, o.map_voxel)});
    while (static_cast<int>(m.keyframes.size()) > o.submap_keyframes) m.keyframes.pop_front();
    m.rebuild();
    res.keyframe = true;
  }
  return res;
}

}  // namespace odometry
}  // namespace robobim
