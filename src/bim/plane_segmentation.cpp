// Planar segments of a building cloud: a voxel-thinned copy, PCL normals and
// PCL region growing on it, each region refit (PCA) on the full-resolution
// points of its voxels within params.plane_distance. PCL only here.
#include "robobim/bim/model.h"
#include "internal.h"

#include <pcl/features/normal_3d.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/region_growing.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <limits>
#include <unordered_map>

namespace robobim {
namespace bim {

namespace {

struct VoxelKey {
  static std::uint64_t of(const Eigen::Vector3f& p, double inv) {
    const auto q = [&](float v) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v * inv)) & ((1 << 21) - 1));
    };
    return q(p.x()) | (q(p.y()) << 21) | (q(p.z()) << 42);
  }
};

}  // namespace

// PCA plane through points (normal = smallest eigenvector).
void fitPlane(const std::vector<Eigen::Vector3f>& points, const std::vector<int>& idx, PlaneSegment* seg) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i : idx) c += points[i].cast<double>();
  c /= std::max<size_t>(idx.size(), 1);
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (int i : idx) {
    const Eigen::Vector3d d = points[i].cast<double>() - c;
    C += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  seg->normal = es.eigenvectors().col(0).normalized();
  seg->centroid = c;
  seg->d = seg->normal.dot(c);
  seg->rms = idx.empty() ? 0 : std::sqrt(std::max(0.0, es.eigenvalues()(0)) / idx.size());
}

std::vector<PlaneSegment> segmentPlanes(const std::vector<Eigen::Vector3f>& points, const BimParams& params) {
  std::vector<PlaneSegment> out;
  if (points.empty()) return out;
  // Voxel means, remembering each point's voxel.
  const double inv = 1.0 / params.segmentation_voxel;
  std::unordered_map<std::uint64_t, int> index;
  index.reserve(points.size() / 4);
  std::vector<int> voxel_of(points.size());
  std::vector<Eigen::Vector3d> sum;
  std::vector<int> count;
  for (size_t i = 0; i < points.size(); ++i) {
    const auto k = VoxelKey::of(points[i], inv);
    auto it = index.find(k);
    if (it == index.end()) {
      it = index.emplace(k, static_cast<int>(sum.size())).first;
      sum.emplace_back(Eigen::Vector3d::Zero());
      count.push_back(0);
    }
    sum[it->second] += points[i].cast<double>();
    ++count[it->second];
    voxel_of[i] = it->second;
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->resize(sum.size());
  for (size_t v = 0; v < sum.size(); ++v) {
    const Eigen::Vector3d m = sum[v] / count[v];
    (*cloud)[v] = pcl::PointXYZ(static_cast<float>(m.x()), static_cast<float>(m.y()), static_cast<float>(m.z()));
  }
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(cloud);
  ne.setSearchMethod(tree);
  ne.setKSearch(params.normal_neighbours);
  ne.compute(*normals);

  pcl::RegionGrowing<pcl::PointXYZ, pcl::Normal> rg;
  rg.setMinClusterSize(params.min_segment_points);
  rg.setMaxClusterSize(std::numeric_limits<int>::max());
  rg.setSearchMethod(tree);
  rg.setNumberOfNeighbours(params.region_neighbours);
  rg.setInputCloud(cloud);
  rg.setInputNormals(normals);
  rg.setSmoothnessThreshold(static_cast<float>(params.smoothness_deg * M_PI / 180.0));
  rg.setCurvatureThreshold(static_cast<float>(params.curvature_threshold));
  std::vector<pcl::PointIndices> clusters;
  rg.extract(clusters);

  // Full-resolution members of each cluster: the points of its voxels.
  std::vector<int> cluster_of_voxel(sum.size(), -1);
  for (size_t c = 0; c < clusters.size(); ++c)
    for (int v : clusters[c].indices) cluster_of_voxel[v] = static_cast<int>(c);
  std::vector<std::vector<int>> members(clusters.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const int c = cluster_of_voxel[voxel_of[i]];
    if (c >= 0) members[c].push_back(static_cast<int>(i));
  }
  for (auto& m : members) {
    if (m.size() < 3) continue;
    PlaneSegment seg;
    fitPlane(points, m, &seg);
    // Two robust refits: keep the points within the plane distance.
    for (int it = 0; it < 2; ++it) {
      std::vector<int> in;
      in.reserve(m.size());
      for (int i : m)
        if (std::abs(seg.normal.dot(points[i].cast<double>()) - seg.d) < params.plane_distance) in.push_back(i);
      if (in.size() < 3) break;
      fitPlane(points, in, &seg);
      seg.indices = std::move(in);
    }
    if (seg.indices.empty()) continue;
    out.push_back(std::move(seg));
  }
  return out;
}

}  // namespace bim
}  // namespace robobim
