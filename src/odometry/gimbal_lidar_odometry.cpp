#include "robobim/odometry/gimbal_lidar_odometry.h"

#include <nanoflann.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <ctime>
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
  // Sort (cell key, index) pairs instead of a hash map of cells: no
  // allocation per cell, ~2x faster on a 57k-point sweep.
  std::vector<std::pair<uint64_t, uint32_t>> keyed;
  keyed.reserve(in.size());
  const double inv = 1.0 / voxel;
  for (size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector3d& p = in[i];
    // 21 bits per axis (+-1e6 cells): beyond that the key wraps, harmless
    // (two far-apart cells merge only if 2e6 voxels apart on every axis).
    const uint64_t ix = static_cast<uint64_t>(static_cast<int64_t>(std::floor(p.x() * inv)) + (1 << 20)) & 0x1FFFFF;
    const uint64_t iy = static_cast<uint64_t>(static_cast<int64_t>(std::floor(p.y() * inv)) + (1 << 20)) & 0x1FFFFF;
    const uint64_t iz = static_cast<uint64_t>(static_cast<int64_t>(std::floor(p.z() * inv)) + (1 << 20)) & 0x1FFFFF;
    keyed.emplace_back((ix << 42) | (iy << 21) | iz, static_cast<uint32_t>(i));
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<Eigen::Vector3d> out;
  out.reserve(keyed.size() / 2 + 1);
  for (size_t a = 0; a < keyed.size();) {
    size_t b = a;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    while (b < keyed.size() && keyed[b].first == keyed[a].first) sum += in[keyed[b++].second];
    const Eigen::Vector3d c = sum / static_cast<double>(b - a);
    if (mean) {
      out.push_back(c);
    } else {
      // The measured point nearest the centroid (always on a surface).
      size_t best = a;
      for (size_t k = a + 1; k < b; ++k)
        if ((in[keyed[k].second] - c).squaredNorm() < (in[keyed[best].second] - c).squaredNorm()) best = k;
      out.push_back(in[keyed[best].second]);
    }
    a = b;
  }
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
  return processSweep(stamp, points, nullptr);
}

GimbalOdometryResult GimbalLidarOdometry::process(double stamp, const std::vector<Eigen::Vector4f>& points,
                                                  const Eigen::Isometry3d& predicted_increment) {
  return processSweep(stamp, points, &predicted_increment);
}

GimbalOdometryResult GimbalLidarOdometry::processSweep(double stamp, const std::vector<Eigen::Vector4f>& points,
                                                       const Eigen::Isometry3d* predicted_increment) {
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
  // Profile in CPU time of this thread (a loaded machine preempts the
  // wall clock by 2x; this is what the work costs).
  struct Clock {
    static double now() {
      timespec ts;
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
      return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    }
  };
  auto since = [](double t0) { return 1e3 * (Clock::now() - t0); };
  std::vector<int> bin_of;            // deskew cache: bin -> slot in bin_T (-1: not computed)
  std::vector<Eigen::Isometry3d> bin_T;
  auto deskew = [&](const Eigen::Matrix<double, 6, 1>& v) {
    const auto t0 = Clock::now();
    m.deskewed.clear();
    m.deskewed.reserve(points.size());
    const bool binned = o.deskew_time_bin > 0;
    bin_of.clear();
    bin_T.clear();
    for (const auto& p : points) {
      const Eigen::Vector3d q(p.x(), p.y(), p.z());
      const double r2 = q.squaredNorm();
      if (!q.allFinite() || r2 < lo2 || r2 > hi2) continue;
      if (o.deskew && p.w() > 0 && m.initialized && std::isfinite(p.w())) {
        if (!binned) {
          m.deskewed.push_back(expSE3(v * static_cast<double>(p.w())) * q);
          continue;
        }
        const size_t b = static_cast<size_t>(std::lround(static_cast<double>(p.w()) / o.deskew_time_bin));
        if (b >= bin_of.size()) {
          if (b > 1000000) {  // a time field far off the sweep: exact
            m.deskewed.push_back(expSE3(v * static_cast<double>(p.w())) * q);
            continue;
          }
          bin_of.resize(b + 1, -1);
        }
        if (bin_of[b] < 0) {
          bin_of[b] = static_cast<int>(bin_T.size());
          bin_T.push_back(expSE3(v * (static_cast<double>(b) * o.deskew_time_bin)));
        }
        m.deskewed.push_back(bin_T[bin_of[b]] * q);
      } else {
        m.deskewed.push_back(q);
      }
    }
    std::vector<Eigen::Vector3d> out = voxelFilter(m.deskewed, o.voxel);
    res.ms_deskew += since(t0);
    return out;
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
    const auto t0 = Clock::now();
    m.keyframes.push_back({m.pose, voxelFilter(m.deskewed, o.map_voxel)});
    m.rebuild();
    res.ms_submap = since(t0);
    res.ok = true;
    res.keyframe = true;
    res.pose = m.pose;
    return res;
  }
  const Eigen::Isometry3d predicted =
      predicted_increment ? m.pose * *predicted_increment : m.pose * expSE3(m.velocity * dt);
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
  double ms_register = 0;
  for (int pass = 0; pass < (two_pass ? 2 : 1); ++pass) {
    if (pass > 0) {
      src = deskew(logSE3(m.pose.inverse() * T) / dt);
      if (static_cast<int>(src.size()) < o.min_points) break;
    }
    const auto t_reg = Clock::now();
    for (it = 0; it < o.max_iterations; ++it) {
      ++res.total_iterations;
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
    ms_register += since(t_reg);
  }
  res.ms_register = ms_register;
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
    const auto t0 = Clock::now();
    m.keyframes.push_back({T, voxelFilter(m.deskewed, o.map_voxel)});
    while (static_cast<int>(m.keyframes.size()) > o.submap_keyframes) m.keyframes.pop_front();
    m.rebuild();
    res.ms_submap = since(t0);
    res.keyframe = true;
  }
  return res;
}

}  // namespace odometry
}  // namespace robobim
