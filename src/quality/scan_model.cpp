#include "robobim/quality/scan_model.h"

#include "robobim/common/geometry.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <stdexcept>
#include <tuple>

namespace robobim {
namespace quality {

double GimbalMotion::period() const {
  if (rate == 0) return 0;
  return 2 * (max - min) / std::fabs(rate);
}

double GimbalMotion::angleAt(double t) const {
  if (rate == 0 || !(max > min)) return rate == 0 ? hold : min;
  const double P = period();
  double u = std::fmod(t / P + phase, 1.0);
  if (u < 0) u += 1;
  const double r = std::fabs(rate);
  return u < 0.5 ? min + r * u * P : max - r * (u - 0.5) * P;
}

namespace {
inline double wrap2Pi(double a) {
  a = std::fmod(a, 2 * M_PI);
  return a < 0 ? a + 2 * M_PI : a;
}
}  // namespace

ScanModel::ScanModel(LidarModel lidar, const RobotModel& robot, ScanModelParams params,
                     const std::string& sensor_link)
    : lidar_(std::move(lidar)), params_(std::move(params)) {
  if (!robot.hasLink(sensor_link)) throw std::invalid_argument("scan model: no link '" + sensor_link + "' in the URDF");
  if (!robot.isOnGimbal(sensor_link))
    throw std::invalid_argument("scan model: link '" + sensor_link + "' is not carried by the gimbal joint");
  if (lidar_.lasers() == 0) throw std::invalid_argument("scan model: the LiDAR has no lasers");
  if (!(params_.wall_height > 0) || !(params_.patch_length > 0))
    throw std::invalid_argument("scan model: wall_height and patch_length must be > 0");
  if (!(params_.max_incidence_deg > 0 && params_.max_incidence_deg < 90))
    throw std::invalid_argument("scan model: max_incidence_deg must be in (0, 90)");
  const GimbalParams& g = robot.gimbal();
  base_T_joint_ = robot.linkPose(g.parent_link) * g.origin;
  joint_T_sensor_ = base_T_joint_.inverse() * robot.linkPose(sensor_link, 0.0);
  axis_ = g.axis.normalized();
  for (int i = 0; i < lidar_.lasers(); ++i) {
    cos_e_.push_back(std::cos(lidar_.vertical_rad[i]));
    sin_e_.push_back(std::sin(lidar_.vertical_rad[i]));
    const double k = lidar_.omega() * lidar_.fireOffset(i) + lidar_.azimuth_offset_rad[i];
    cos_k_.push_back(std::cos(k));
    sin_k_.push_back(std::sin(k));
  }
}

Eigen::Isometry3d ScanModel::baseToSensor(double angle) const {
  Eigen::Isometry3d r = Eigen::Isometry3d::Identity();
  r.linear() = Eigen::AngleAxisd(angle, axis_).toRotationMatrix();
  return base_T_joint_ * r * joint_T_sensor_;
}

WallScan ScanModel::scanWall(const ScanSetting& s, double phase) const {
  if (!(s.speed > 0) || !std::isfinite(s.speed)) throw std::invalid_argument("scan model: speed must be > 0");
  if (!(s.wall_distance > 0)) throw std::invalid_argument("scan model: wall_distance must be > 0");
  const ScanModelParams& p = params_;
  const double d = s.wall_distance, H = p.wall_height, L = p.patch_length;
  const double inc = p.max_incidence_deg * M_PI / 180;
  const double cos_inc = std::cos(inc);
  const double reach = std::min(lidar_.max_range, d / cos_inc) + 0.5;  // slant range limit
  const double along = std::sqrt(std::max(0.0, reach * reach - d * d));
  const double axis_x = base_T_joint_.translation().x();
  // The sensor passes from `along` before the patch to `along` after it.
  const double x0 = -along - axis_x;
  const double T = (L + 2 * along) / s.speed;
  GimbalMotion g = s.gimbal;
  g.phase = phase;

  WallScan out;
  out.window = Window2{0, L, 0, H};
  out.duration = T;
  out.cells_x = std::max(1, static_cast<int>(std::ceil(L / p.coverage_cell - 1e-9)));
  out.cells_z = std::max(1, static_cast<int>(std::ceil(H / p.coverage_cell - 1e-9)));
  out.cell_counts.assign(static_cast<size_t>(out.cells_x) * out.cells_z, 0);
  std::mt19937_64 rng(p.seed + static_cast<std::uint64_t>(phase * 1e6));
  std::normal_distribution<double> noise(0.0, p.range_noise > 0 ? p.range_noise : 1.0);

  const double dt = lidar_.cycle_s;
  const double da = lidar_.omega() * dt;  // head azimuth per cycle
  const long cycles = static_cast<long>(std::floor(T / dt));
  const long window = 90;  // cycles per interval update (~5 ms)
  double max_offset = 0;
  for (double a : lidar_.azimuth_offset_rad) max_offset = std::max(max_offset, std::fabs(a));
  const double margin = max_offset + lidar_.omega() * lidar_.fireOffset(lidar_.lasers() - 1) + 0.02;
  const Eigen::Vector3d corners[4] = {{0, d, 0}, {L, d, 0}, {L, d, H}, {0, d, H}};
  const double inv_cell = 1.0 / p.coverage_cell;
  const double min_r = lidar_.min_range, max_r = lidar_.max_range;

  const Eigen::Matrix3d RA = base_T_joint_.linear(), RB = joint_T_sensor_.linear();
  const Eigen::Vector3d tA = base_T_joint_.translation(), tB = joint_T_sensor_.translation();
  const Eigen::Matrix3d K = (Eigen::Matrix3d() << 0, -axis_.z(), axis_.y(), axis_.z(), 0, -axis_.x(), -axis_.y(),
                             axis_.x(), 0).finished();
  const Eigen::Matrix3d K2 = K * K;
  // world_T_sensor = Trans(x0 + v t) * base_T_joint * Rot(axis, beta(t)) * joint_T_sensor.
  auto pose = [&](double t, Eigen::Matrix3d* R, Eigen::Vector3d* o) {
    const double b = g.angleAt(t);
    const Eigen::Matrix3d Rj = Eigen::Matrix3d::Identity() + std::sin(b) * K + (1 - std::cos(b)) * K2;
    const Eigen::Matrix3d RAj = RA * Rj;
    *R = RAj * RB;
    *o = tA + RAj * tB;
    o->x() += x0 + s.speed * t;
  };

  long cached_cycle = -1;
  Eigen::Matrix3d R;
  Eigen::Vector3d o;
  double ca = 1, sa = 0;
  auto fire = [&](long c, int i) {
    if (c != cached_cycle) {
      cached_cycle = c;
      pose(c * dt, &R, &o);
      const double a = c * da;
      ca = std::cos(a);
      sa = std::sin(a);
    }
    const double cA = ca * cos_k_[i] - sa * sin_k_[i];
    const double sA = sa * cos_k_[i] + ca * sin_k_[i];
    const Eigen::Vector3d ds(cos_e_[i] * cA, -cos_e_[i] * sA, sin_e_[i]);
    const double wy = R.row(1).dot(ds);
    if (wy < cos_inc) return;  // away from the wall or beyond the incidence limit
    double range = (d - o.y()) / wy;
    if (range < min_r || range > max_r) return;
    ++out.rays;
    const double wx = R.row(0).dot(ds), wz = R.row(2).dot(ds);
    if (p.range_noise > 0) range += noise(rng);
    const double x = o.x() + range * wx, z = o.z() + range * wz;
    if (!(x >= 0 && x < L && z >= 0 && z < H)) return;
    ++out.hits;
    const int cx = std::min(out.cells_x - 1, static_cast<int>(x * inv_cell));
    const int cz = std::min(out.cells_z - 1, static_cast<int>(z * inv_cell));
    ++out.cell_counts[static_cast<size_t>(cz) * out.cells_x + cx];
    if (out.sample.size() < p.sample_points) {
      out.sample.emplace_back(x, z);
    } else {
      std::uniform_int_distribution<size_t> pick(0, out.hits - 1);
      const size_t j = pick(rng);
      if (j < p.sample_points) out.sample[j] = Eigen::Vector2d(x, z);
    }
  };

  // Azimuth interval of the patch seen from the sensor at time t; false when
  // the patch surrounds the sensor's spin axis (every azimuth can hit it).
  auto patchAzimuths = [&](double t, double* angles) {
    Eigen::Matrix3d Rt;
    Eigen::Vector3d ot;
    pose(t, &Rt, &ot);
    double xs[4], ys[4];
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d q = Rt.transpose() * (corners[k] - ot);
      xs[k] = q.x();
      ys[k] = q.y();
      angles[k] = std::atan2(-q.y(), q.x());
    }
    int sign = 0;
    for (int k = 0; k < 4; ++k) {
      const int j = (k + 1) % 4;
      const double cross = xs[k] * ys[j] - ys[k] * xs[j];
      const int sg = cross > 0 ? 1 : (cross < 0 ? -1 : 0);
      if (sg == 0) continue;
      if (sign == 0) sign = sg;
      if (sg != sign) return true;  // origin outside the projected quadrilateral
    }
    return false;
  };

  // Pass 1: the cycles whose beams can reach the patch, as ranges.
  std::vector<std::pair<long, long>> ranges;  // [first, last]
  for (long c0 = 0; c0 < cycles; c0 += window) {
    const long c1 = std::min(cycles, c0 + window);
    double ang[8];
    const bool ok_a = patchAzimuths(c0 * dt, ang);
    const bool ok_b = patchAzimuths(c1 * dt, ang + 4);
    double lo = 0, hi = 0;
    bool all = !(ok_a && ok_b);
    if (!all) {
      const double ref = ang[0];
      double mn = 0, mx = 0;
      for (int k = 1; k < 8; ++k) {
        const double r = wrapAngle(ang[k] - ref);
        mn = std::min(mn, r);
        mx = std::max(mx, r);
      }
      if (mx - mn > M_PI) all = true;
      lo = ref + mn - margin;
      hi = ref + mx + margin;
    }
    if (all) {
      ranges.emplace_back(c0, c1 - 1);
      continue;
    }
    // Cycles c in [c0, c1) whose head azimuth c * da lies in [lo, hi] (mod 2 pi).
    const double width = hi - lo;
    const double delta = wrap2Pi(lo - c0 * da);
    for (double base : {delta - 2 * M_PI, delta, delta + 2 * M_PI}) {
      const long first = std::max(c0, c0 + static_cast<long>(std::ceil(base / da)));
      const long last = std::min(c1 - 1, c0 + static_cast<long>(std::floor((base + width) / da)));
      if (first <= last) ranges.emplace_back(first, last);
    }
  }
  size_t candidates = 0;
  for (const auto& r : ranges) candidates += static_cast<size_t>(r.second - r.first + 1);
  const int lasers = lidar_.lasers();
  const double total_rays = static_cast<double>(candidates) * lasers;

  // Pass 2: every candidate ray, or an independent Bernoulli(keep_probability)
  // thinning of them (geometric gaps), which leaves Ripley's K unchanged. The
  // score of a sample depends a little on its size (it is a non-linear
  // function of an estimate), so a thinned pass that kept fewer hits than
  // sample_points is redone with a larger probability: every setting is then
  // scored on samples of the same size.
  auto run = [&](double keep) {
    out.hits = 0;
    out.rays = 0;
    out.sample.clear();
    std::fill(out.cell_counts.begin(), out.cell_counts.end(), 0u);
    out.keep_probability = keep;
    if (keep >= 1.0) {
      out.keep_probability = 1.0;
      for (const auto& r : ranges)
        for (long c = r.first; c <= r.second; ++c)
          for (int i = 0; i < lasers; ++i) fire(c, i);
      return;
    }
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const double log_q = std::log1p(-keep);
    auto gap = [&]() { return static_cast<size_t>(std::floor(std::log(1.0 - unit(rng)) / log_q)); };
    size_t range_index = 0, before = 0;  // rays in ranges before range_index
    size_t next = gap();
    while (range_index < ranges.size()) {
      const auto& r = ranges[range_index];
      const size_t in_range = static_cast<size_t>(r.second - r.first + 1) * lasers;
      if (next >= before + in_range) {
        before += in_range;
        ++range_index;
        continue;
      }
      const size_t k = next - before;
      fire(r.first + static_cast<long>(k / lasers), static_cast<int>(k % lasers));
      next += 1 + gap();
    }
  };
  double keep = (p.ray_budget == 0 || total_rays <= p.ray_budget) ? 1.0 : p.ray_budget / total_rays;
  run(keep);
  while (keep < 1.0 && out.hits < p.sample_points) {
    keep = std::min(1.0, keep * std::max(2.0, 1.5 * p.sample_points / std::max<double>(1.0, out.hits)));
    cached_cycle = -1;
    run(keep);
  }
  return out;
}

ScanEvaluation ScanModel::evaluate(const ScanSetting& s) const {
  ScanEvaluation e;
  e.time_per_metre = 1.0 / s.speed;
  const int phases = s.gimbal.rate == 0 ? 1 : std::max(1, params_.phases);
  double density = 0, coverage = 0, uniformity = 0, points = 0;
  for (int k = 0; k < phases; ++k) {
    // Phases spread over the period (not at a reversal): the robot cannot
    // choose where in its sweep the gimbal is when a stretch of wall comes into view.
    const double phase = s.gimbal.rate == 0 ? 0.0 : std::fmod(s.gimbal.phase + (k + 0.5) / phases, 1.0);
    const WallScan w = scanWall(s, phase);
    // With a ray budget the counts are of a thinned pass: scale them back.
    const double scale = 1.0 / w.keep_probability;
    size_t covered = 0;
    for (unsigned c : w.cell_counts) covered += c * scale >= params_.min_points_per_cell;
    const UniformityResult u = uniformity2D(w.sample, w.window, params_.uniformity);
    density += static_cast<double>(w.hits) * scale / w.window.area();
    coverage += static_cast<double>(covered) / static_cast<double>(w.cell_counts.size());
    uniformity += u.score;
    points += static_cast<double>(w.hits) * scale;
    if (k == 0) {
      e.radii = u.radii;
      e.l_minus_t = u.l_minus_t;
    }
  }
  e.density = density / phases;
  e.coverage = coverage / phases;
  e.uniformity = uniformity / phases;
  e.points = static_cast<size_t>(points / phases);
  return e;
}

filtering::Cloud synthesizeRevolution(const LidarModel& lidar, const BoxRoom& room,
                                      const std::function<Eigen::Isometry3d(double)>& world_T_sensor,
                                      double t0, double range_noise, std::uint64_t seed, bool in_sensor_frame) {
  filtering::Cloud out;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, range_noise > 0 ? range_noise : 1.0);
  const int cycles = lidar.cyclesPerRevolution();
  out.reserve(static_cast<size_t>(cycles) * lidar.lasers());
  const Eigen::Vector3d lo(room.min.x(), room.min.y(), 0.0), hi(room.max.x(), room.max.y(), room.height);
  for (int c = 0; c < cycles; ++c) {
    const double tc = c * lidar.cycle_s;
    const double azimuth = lidar.omega() * tc;
    for (int i = 0; i < lidar.lasers(); ++i) {
      const double t = tc + lidar.fireOffset(i);
      const Eigen::Isometry3d P = world_T_sensor(t0 + t);
      const Eigen::Vector3d ds = lidar.beam(i, azimuth);
      const Eigen::Vector3d dw = P.linear() * ds;
      const Eigen::Vector3d o = P.translation();
      double range = std::numeric_limits<double>::infinity();
      int face = -1;
      for (int a = 0; a < 3; ++a) {
        if (dw[a] > 1e-12) {
          const double r = (hi[a] - o[a]) / dw[a];
          if (r < range) range = r, face = a;
        } else if (dw[a] < -1e-12) {
          const double r = (lo[a] - o[a]) / dw[a];
          if (r < range) range = r, face = a;
        }
      }
      for (const auto& box : room.obstacles) {
        double tmin = 0, tmax = range;
        int f = -1;
        bool hit = true;
        for (int a = 0; a < 3 && hit; ++a) {
          if (std::fabs(dw[a]) < 1e-12) {
            hit = o[a] >= box.min()[a] && o[a] <= box.max()[a];
            continue;
          }
          double ta = (box.min()[a] - o[a]) / dw[a], tb = (box.max()[a] - o[a]) / dw[a];
          if (ta > tb) std::swap(ta, tb);
          if (ta > tmin) tmin = ta, f = a;
          tmax = std::min(tmax, tb);
          hit = tmin <= tmax;
        }
        if (hit && tmin > 0 && tmin < range) range = tmin, face = f;
      }
      if (!(range >= lidar.min_range && range <= lidar.max_range) || face < 0) continue;
      const double cos_inc = std::fabs(dw[face]);
      if (range_noise > 0) range += noise(rng);
      const Eigen::Vector3d q = in_sensor_frame ? Eigen::Vector3d(range * ds) : Eigen::Vector3d(o + range * dw);
      filtering::Point pt;
      pt.x = static_cast<float>(q.x());
      pt.y = static_cast<float>(q.y());
      pt.z = static_cast<float>(q.z());
      pt.intensity = static_cast<float>(std::min(255.0, 40.0 + 200.0 * cos_inc / (1.0 + 0.1 * range)));
      pt.ring = static_cast<std::uint16_t>(lidar.ring[i]);
      pt.time = static_cast<float>(t);
      out.push_back(pt);
    }
  }
  return out;
}

SweepMap sweepMap(const ScanModel& model, double wall_distance, const std::vector<double>& speeds,
                  const std::vector<double>& rates, double sweep_min, double sweep_max,
                  const std::function<void(size_t, size_t)>& progress) {
  SweepMap m;
  m.wall_distance = wall_distance;
  m.sweep_min = sweep_min;
  m.sweep_max = sweep_max;
  m.speeds = speeds;
  m.rates = rates;
  const size_t total = speeds.size() * rates.size();
  for (size_t r = 0; r < rates.size(); ++r)
    for (size_t s = 0; s < speeds.size(); ++s) {
      ScanSetting set;
      set.speed = speeds[s];
      set.wall_distance = wall_distance;
      set.gimbal.rate = rates[r];
      set.gimbal.min = sweep_min;
      set.gimbal.max = sweep_max;
      m.cells.push_back(model.evaluate(set));
      if (progress) progress(m.cells.size(), total);
    }
  return m;
}

OptimizerResult optimizeScanParameters(const ScanModel& model, double d, const OptimizerParams& p) {
  OptimizerResult res;
  if (!(d > 0)) {
    res.message = "wall_distance must be > 0";
    return res;
  }
  if (!(p.max_time_per_metre > 0) || !(p.min_density >= 0) || p.speed_steps < 2 || p.rate_steps < 1 ||
      (p.sweeps.empty() && p.holds.empty())) {
    res.message = "need max_time_per_metre > 0, min_density >= 0, speed_steps >= 2, rate_steps >= 1, and sweeps or holds";
    return res;
  }
  const double v_lo = std::max(p.speed_min, 1.0 / p.max_time_per_metre);
  const double v_hi = p.speed_max;
  if (v_lo > v_hi) {
    res.message = "max_time_per_metre " + std::to_string(p.max_time_per_metre) + " s/m needs a speed above " +
                  std::to_string(v_lo) + " m/s, more than speed_max " + std::to_string(v_hi);
    return res;
  }
  const double r_hi = std::max(0.0, p.rate_max);
  // A candidate: speed and gimbal motion (a sweep at a rate, or a held angle).
  struct Candidate {
    double v;
    GimbalMotion g;
  };
  std::map<std::tuple<long, long, long, long, long>, ScanEvaluation> cache;
  auto eval = [&](const Candidate& c) -> const ScanEvaluation& {
    const auto k = c.g.rate == 0 ? std::make_tuple(std::lround(c.v * 1e6), 0L, std::lround(c.g.hold * 1e6), 0L, 0L)
                                 : std::make_tuple(std::lround(c.v * 1e6), std::lround(c.g.rate * 1e6), 0L,
                                                   std::lround(c.g.min * 1e6), std::lround(c.g.max * 1e6));
    auto it = cache.find(k);
    if (it != cache.end()) return it->second;
    ScanSetting s;
    s.speed = c.v;
    s.wall_distance = d;
    s.gimbal = c.g;
    ++res.evaluations;
    return cache.emplace(k, model.evaluate(s)).first->second;
  };
  bool any = false, best_feasible = false;
  Candidate best{0, GimbalMotion()};
  double best_u = -1, best_density = -1;
  auto consider = [&](const Candidate& c) {
    const ScanEvaluation& e = eval(c);
    const bool feas = e.density >= p.min_density;
    bool better;
    if (!any) better = true;
    else if (feas != best_feasible) better = feas;
    else if (feas) better = e.uniformity > best_u + p.tie_tolerance ||
                            (std::fabs(e.uniformity - best_u) <= p.tie_tolerance && c.v > best.v);
    else better = e.density > best_density;
    if (better) any = true, best_feasible = feas, best = c, best_u = e.uniformity, best_density = e.density;
  };
  double step_v = (v_hi - v_lo) / (p.speed_steps - 1);
  double step_r = p.rate_steps > 1 ? r_hi / (p.rate_steps - 1) : r_hi;
  double step_h = 0;
  for (size_t i = 1; i < p.holds.size(); ++i) step_h = std::max(step_h, std::fabs(p.holds[i] - p.holds[i - 1]));
  for (int i = 0; i < p.speed_steps; ++i) {
    const double v = v_lo + i * step_v;
    for (double h : p.holds) {
      GimbalMotion g;
      g.rate = 0;
      g.hold = h;
      consider(Candidate{v, g});
    }
    for (const auto& sw : p.sweeps)
      for (int j = 0; j < p.rate_steps; ++j) {
        GimbalMotion g;
        g.rate = p.rate_steps > 1 ? j * step_r : r_hi;
        if (g.rate <= 0) continue;  // a sweep at rate 0 is a hold, covered above
        g.min = sw.first;
        g.max = sw.second;
        consider(Candidate{v, g});
      }
  }
  for (int it = 0; it < p.refine_iterations; ++it) {
    step_v *= 0.5;
    step_r *= 0.5;
    step_h *= 0.5;
    const Candidate centre = best;
    for (int i = -1; i <= 1; ++i)
      for (int j = -1; j <= 1; ++j) {
        Candidate c = centre;
        c.v = std::min(v_hi, std::max(v_lo, centre.v + i * step_v));
        if (centre.g.rate == 0) {
          c.g.hold = std::min(p.hold_limit, std::max(-p.hold_limit, centre.g.hold + j * step_h));
        } else {
          c.g.rate = std::min(r_hi, std::max(step_r, centre.g.rate + j * step_r));
        }
        consider(c);
      }
  }
  res.feasible = best_feasible;
  res.setting.speed = best.v;
  res.setting.wall_distance = d;
  res.setting.gimbal = best.g;
  if (best.g.rate == 0) res.setting.gimbal.min = res.setting.gimbal.max = best.g.hold;
  res.evaluation = eval(best);
  if (!best_feasible) {
    res.message = "no setting reaches min_density " + std::to_string(p.min_density) +
                  " points/m^2 within the time limit; the densest gives " + std::to_string(best_density);
  } else {
    res.message = "ok";
  }
  return res;
}

}  // namespace quality
}  // namespace robobim
