// Synthetic scans for the bim tests: a scene of axis-aligned boxes (walls
// split around their openings, floor, ceiling, furniture) seen by a
// spherical LiDAR from positions along a path: the first box every ray hits
// gives a point (so occlusions are real), with Gaussian range noise, then
// thinned to voxel means like the run's accumulator.
#pragma once

#include "robobim/bim/model.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <tuple>
#include <vector>

namespace robobim {
namespace bim {
namespace test {

struct Box {
  Eigen::Vector3d lo, hi;
};

struct Cylinder {
  Eigen::Vector2d c;
  double r, z0, z1;
};

struct Scene {
  std::vector<Box> boxes;
  std::vector<Cylinder> cylinders;
  void cylinder(const Eigen::Vector2d& c, double r, double z0, double z1) { cylinders.push_back({c, r, z0, z1}); }
  void add(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) { boxes.push_back({lo.cwiseMin(hi), lo.cwiseMax(hi)}); }
  // A wall along x (y from y0 to y0 + t) from x0 to x1, height h, with
  // rectangular holes [ax, bx] x [az, bz].
  void wallX(double x0, double x1, double y0, double t, double h,
             const std::vector<std::tuple<double, double, double, double>>& holes = {}) {
    std::vector<std::tuple<double, double, double, double>> hs = holes;
    std::sort(hs.begin(), hs.end());
    double x = x0;
    for (const auto& [ax, bx, az, bz] : hs) {
      if (ax > x) add({x, y0, 0}, {ax, y0 + t, h});
      if (az > 0) add({ax, y0, 0}, {bx, y0 + t, az});
      if (bz < h) add({ax, y0, bz}, {bx, y0 + t, h});
      x = bx;
    }
    if (x < x1) add({x, y0, 0}, {x1, y0 + t, h});
  }
  void wallY(double y0, double y1, double x0, double t, double h) { add({x0, y0, 0}, {x0 + t, y1, h}); }

  // Distance along the unit ray (o, d) to the first box, inf if none.
  double cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    double best = std::numeric_limits<double>::infinity();
    for (const Box& b : boxes) {
      double t0 = 0, t1 = best;
      bool hit = true;
      for (int a = 0; a < 3 && hit; ++a) {
        if (std::abs(d(a)) < 1e-12) {
          if (o(a) < b.lo(a) || o(a) > b.hi(a)) hit = false;
          continue;
        }
        double ta = (b.lo(a) - o(a)) / d(a), tb = (b.hi(a) - o(a)) / d(a);
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta), t1 = std::min(t1, tb);
        if (t0 > t1) hit = false;
      }
      if (hit && t0 > 1e-6 && t0 < best) best = t0;
    }
    for (const Cylinder& c : cylinders) {
      const Eigen::Vector2d q = o.head<2>() - c.c, v = d.head<2>();
      const double a = v.squaredNorm(), b = 2 * q.dot(v), cc = q.squaredNorm() - c.r * c.r;
      const double disc = b * b - 4 * a * cc;
      if (a < 1e-12 || disc < 0) continue;
      const double t = (-b - std::sqrt(disc)) / (2 * a);
      if (t <= 1e-6 || t >= best) continue;
      const double z = o.z() + t * d.z();
      if (z >= c.z0 && z <= c.z1) best = t;
    }
    return best;
  }
};

struct Scan {
  std::vector<Eigen::Vector3f> points;
  std::vector<double> times;
  SensorPath path;
};

// Scans from every position (time = index), rays every `step_deg` in
// azimuth and elevation (-85..85 deg), noise sigma along the ray, then voxel
// means of `voxel` (time of the first point per voxel).
inline Scan scanScene(const Scene& scene, const std::vector<Eigen::Vector3d>& positions, double step_deg = 0.5,
                      double sigma = 0.005, double voxel = 0.02, double max_range = 20.0, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  struct Acc {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    double t = 0;
  };
  std::map<std::tuple<long, long, long>, Acc> vox;
  Scan s;
  const double k = M_PI / 180.0;
  for (size_t pi = 0; pi < positions.size(); ++pi) {
    const Eigen::Vector3d& o = positions[pi];
    s.path.times.push_back(static_cast<double>(pi));
    s.path.positions.push_back(o);
    for (double el = -85; el <= 85; el += step_deg)
      for (double az = 0; az < 360; az += step_deg / std::max(0.2, std::cos(el * k))) {
        const Eigen::Vector3d d(std::cos(el * k) * std::cos(az * k), std::cos(el * k) * std::sin(az * k), std::sin(el * k));
        const double r = scene.cast(o, d);
        if (!(r < max_range)) continue;
        const Eigen::Vector3d p = o + d * (r + noise(rng));
        const auto key = std::make_tuple(std::lround(std::floor(p.x() / voxel)), std::lround(std::floor(p.y() / voxel)),
                                         std::lround(std::floor(p.z() / voxel)));
        Acc& a = vox[key];
        if (a.n == 0) a.t = static_cast<double>(pi);
        a.sum += p, ++a.n;
      }
  }
  for (const auto& kv : vox) {
    s.points.push_back((kv.second.sum / kv.second.n).cast<float>());
    s.times.push_back(kv.second.t);
  }
  return s;
}

}  // namespace test
}  // namespace bim
}  // namespace robobim
