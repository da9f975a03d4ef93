// 2D pose-graph SLAM: local SLAM, loop closure, optimisation, outputs.
#include "robobim/slam/slam.h"

#include "robobim/common/file_io.h"
#include "robobim/slam/motion_prior.h"
#include "robobim/slam/pose_graph.h"
#include "robobim/slam/probability_grid.h"
#include "robobim/slam/scan_matching.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace robobim {
namespace slam {

void validate(const SlamConfig& c) {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("slam config: ") + what);
  };
  need(std::isfinite(c.scan_time_offset), "scan_time_offset must be finite");
  need(c.min_range >= 0 && c.max_range > c.min_range, "need 0 <= min_range < max_range");
  need(c.max_nan_fraction >= 0 && c.max_nan_fraction <= 1, "max_nan_fraction must be in [0, 1]");
  need(c.min_points >= 3, "min_points must be >= 3");
  need(c.max_odometry_gap >= 0, "max_odometry_gap must be >= 0");
  need(c.resolution > 0.005 && c.resolution <= 1.0, "resolution must be in (0.005, 1] m");
  need(c.hit_probability > 0.5 && c.hit_probability < 1, "hit_probability must be in (0.5, 1)");
  need(c.miss_probability > 0 && c.miss_probability < 0.5, "miss_probability must be in (0, 0.5)");
  need(c.insert_voxel > 0 && c.match_voxel > 0, "voxel sizes must be > 0");
  need(c.match_max_points >= 10, "match_max_points must be >= 10");
  need(c.translation_weight >= 0 && c.rotation_weight >= 0 && c.occupied_space_weight > 0,
       "matching weights must be >= 0 (occupied_space_weight > 0)");
  need(c.match_max_iterations >= 1, "match_max_iterations must be >= 1");
  need(c.realtime_search_linear >= 0 && c.realtime_search_angular >= 0, "realtime search windows must be >= 0");
  need(c.motion_filter_distance >= 0 && c.motion_filter_angle >= 0 && c.motion_filter_time >= 0,
       "motion filter thresholds must be >= 0");
  need(c.submap_scans >= 2, "submap_scans must be >= 2");
  need(c.intra_sigma_xy > 0 && c.intra_sigma_yaw > 0 && c.loop_sigma_xy > 0 && c.loop_sigma_yaw > 0 &&
           c.odometry_sigma_xy > 0 && c.odometry_sigma_yaw > 0,
       "constraint sigmas must be > 0");
  need(c.huber_scale > 0, "huber_scale must be > 0");
  need(c.optimize_every_n_nodes >= 1 && c.optimization_iterations >= 1, "optimisation counts must be >= 1");
  need(c.loop_voxel > 0 && c.loop_max_points >= 10, "loop_voxel must be > 0, loop_max_points >= 10");
  need(c.loop_search_every_n_nodes >= 1 && c.loop_max_submaps >= 1, "loop search counts must be >= 1");
  need(c.branch_and_bound_depth >= 1 && c.branch_and_bound_depth <= 10, "branch_and_bound_depth must be 1..10");
  need(c.loop_window_xy > 0 && c.loop_window_yaw > 0 && c.loop_window_max_xy >= c.loop_window_xy &&
           c.loop_window_max_yaw >= c.loop_window_yaw,
       "loop windows: need 0 < minimum <= maximum");
  need(c.loop_min_score > kMinProbability && c.loop_min_score < kMaxProbability, "loop_min_score must be in (0.1, 0.9)");
  need(c.loop_ambiguity_ratio > 0 && c.loop_ambiguity_ratio <= 1, "loop_ambiguity_ratio must be in (0, 1]");
  need(c.loop_confirmations >= 1, "loop_confirmations must be >= 1");
  need(c.loop_max_residual > 0, "loop_max_residual must be > 0");
}

namespace {

using Cloud2f = std::vector<Eigen::Vector2f>;

double nowCpu() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Pose2 interpolatePose(const Pose2& a, const Pose2& b, double f) {
  return Pose2(a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), wrapAngle(a.yaw + f * wrapAngle(b.yaw - a.yaw)));
}

PointCloud2D toDouble(const Cloud2f& c) {
  PointCloud2D out;
  out.reserve(c.size());
  for (const auto& p : c) out.emplace_back(p.x(), p.y());
  return out;
}

struct Node {
  int id = -1;
  double stamp = 0;
  Pose2 local, odom, prior;
  double travel = 0;
  std::shared_ptr<const Cloud2f> points;  // base_link, as inserted
};

struct Submap {
  int id = -1;
  Pose2 local;
  ProbabilityGrid grid;
  SurfaceMap surfaces;
  int scans = 0;
  bool finished = false;
  std::vector<int> nodes;
  double last_travel = 0;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // centre of the known cells, submap frame
  std::unique_ptr<FastCorrelativeMatcher> matcher;
};

struct Pending {
  Constraint c;
  LoopClosureEvent event;
  Pose2 node_before;  // node's global pose when found
};

struct Candidate {  // waiting for confirmation
  Constraint c;
  LoopClosureEvent event;
  Pose2 correction;  // implied global pose of the node o current^-1 (map frame)
  int node = -1;
};

// Binary writer / reader of the state file.
struct Writer {
  std::ostream& o;
  template <typename T>
  void put(const T& v) {
    o.write(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void pose(const Pose2& p) { put(p.x), put(p.y), put(p.yaw); }
};

struct Reader {
  const std::string& s;
  size_t at = 0;
  std::string path;
  template <typename T>
  T get(const char* what) {
    if (at + sizeof(T) > s.size())
      throw std::runtime_error("slam state '" + path + "': truncated at byte " + std::to_string(at) + " (" + what + ")");
    T v;
    std::memcpy(&v, s.data() + at, sizeof(T));
    at += sizeof(T);
    return v;
  }
  double num(const char* what) {
    const double v = get<double>(what);
    if (!std::isfinite(v)) throw std::runtime_error("slam state '" + path + "': non-finite " + what);
    return v;
  }
  Pose2 pose(const char* what) {
    Pose2 p;
    p.x = num(what), p.y = num(what), p.yaw = num(what);
    return p;
  }
  uint32_t count(const char* what, uint64_t max) {
    const uint32_t n = get<uint32_t>(what);
    if (n > max) throw std::runtime_error("slam state '" + path + "': implausible " + what + " count " + std::to_string(n));
    return n;
  }
};

constexpr char kMagic[8] = {'R', 'B', 'S', 'L', 'A', 'M', '0', '1'};
constexpr uint32_t kEndMarker = 0x454E4431;  // "END1"

}  // namespace

struct Slam::Impl {
  SlamConfig cfg;
  Eigen::Isometry3d laser;  // nav_laser in base_link
  GridUpdateTables tables;
  MotionPrior prior;
  mutable std::mutex mu;

  // Local SLAM.
  std::vector<Node> nodes;
  std::vector<std::unique_ptr<Submap>> submaps;
  std::vector<int> active;  // ids of the active submaps, oldest first
  bool have_scan = false;
  double last_stamp = 0, last_scan_stamp = -std::numeric_limits<double>::infinity();
  size_t beams = 0;
  Pose2 last_local, last_prior, last_odom, current;
  Pose2 global_from_local;
  double travel = 0;
  double scan_rate = 0;

  // Global SLAM.
  PoseGraph graph;
  std::vector<Pending> pending;
  std::vector<Candidate> unconfirmed;
  int nodes_since_pending = 0;
  bool optimize_now = false;
  double travel_at_closure = 0;
  std::vector<LoopClosureEvent> closures;
  std::atomic<uint64_t> version{0};
  std::function<void(uint64_t)> graph_cb;
  std::function<void(const LoopClosureEvent&)> loop_cb;
  SlamStats st;

  // Optimisation thread.
  std::thread worker;
  std::condition_variable cv, idle_cv;
  bool stop = false, work_requested = false, busy = false;

  // Localisation-only mode.
  bool localization = false;
  std::unique_ptr<ProbabilityGrid> loc_grid;
  std::unique_ptr<FastCorrelativeMatcher> loc_matcher;
  std::unique_ptr<SurfaceMap> loc_surfaces;
  bool loc_lost = true;
  Pose2 loc_pose;

  // Render cache of the whole-floor map.
  mutable std::mutex render_mu;
  mutable std::unique_ptr<ProbabilityGrid> render;
  mutable uint64_t render_version = ~0ull;
  mutable size_t render_nodes = 0;

  Impl(const SlamConfig& c, const Eigen::Isometry3d& l, const Eigen::Isometry3d& imu)
      : cfg(c), laser(l), tables(GridUpdateTables::make(c.hit_probability, c.miss_probability)),
        prior(imu, c.use_imu) {}

  Eigen::Vector2d laserOrigin() const { return laser.translation().head<2>(); }

  void waitIdleUnlocked() {
    std::unique_lock<std::mutex> lk(mu);
    idle_cv.wait(lk, [&] { return !busy && !work_requested; });
  }

  // ---- local SLAM helpers -------------------------------------------------
  std::string checkScan(const LaserScan2D& s) const {
    std::ostringstream m;
    if (!std::isfinite(s.stamp) || !std::isfinite(s.angle_min) || !std::isfinite(s.angle_increment) ||
        !std::isfinite(s.time_increment) || !std::isfinite(s.range_min) || !std::isfinite(s.range_max))
      return "scan header has a non-finite field";
    if (s.ranges.empty()) return "scan has no ranges";
    if (s.angle_increment == 0) return "scan angle_increment is 0";
    if (s.time_increment < 0 || s.time_increment * s.ranges.size() > 1.0)
      return "scan time_increment is negative or the scan lasts over 1 s";
    if (beams && s.ranges.size() != beams) {
      m << "scan has " << s.ranges.size() << " beams, earlier scans " << beams;
      return m.str();
    }
    if (s.stamp <= last_scan_stamp) {
      m << "scan time went backwards (" << s.stamp << " s, previous " << last_scan_stamp << " s)";
      return m.str();
    }
    size_t nan = 0;
    for (float r : s.ranges) nan += std::isnan(r) ? 1 : 0;
    if (nan > cfg.max_nan_fraction * s.ranges.size()) {
      m << nan << " of " << s.ranges.size() << " ranges are NaN";
      return m.str();
    }
    return "";
  }

  // Deskewed points in base_link at time t (node time).
  std::string scanPoints(const LaserScan2D& s, double t, PointCloud2D* out) const {
    const double t_end = t + s.time_increment * (s.ranges.size() - 1);
    if (prior.empty()) return "no wheel odometry yet";
    if (t < prior.oldestTime()) return "scan is older than the odometry history";
    Pose2 p0, pe;
    if (!prior.poseAt(t, &p0, cfg.max_odometry_gap) || !prior.poseAt(t_end, &pe, cfg.max_odometry_gap)) {
      std::ostringstream m;
      m << "no wheel odometry for the scan (scan ends at " << t_end << " s, latest odometry " << prior.latestTime()
        << " s)";
      return m.str();
    }
    // The base pose at the sample times: interpolate the prior in 16 bins.
    const int bins = 16;
    std::vector<Pose2> rel(bins + 1);
    for (int b = 0; b <= bins; ++b) {
      Pose2 pb;
      prior.poseAt(t + (t_end - t) * b / bins, &pb, cfg.max_odometry_gap);
      rel[b] = relative(p0, pb);
    }
    const double lo = std::max<double>(s.range_min, cfg.min_range);
    const double hi = std::min<double>(s.range_max > 0 ? s.range_max : cfg.max_range, cfg.max_range);
    const Eigen::Matrix3d R = laser.linear();
    const Eigen::Vector3d T = laser.translation();
    out->clear();
    out->reserve(s.ranges.size());
    const size_t n = s.ranges.size();
    for (size_t i = 0; i < n; ++i) {
      const float r = s.ranges[i];
      if (!std::isfinite(r) || r < lo || r > hi) continue;
      const double a = s.angle_min + s.angle_increment * i;
      const Eigen::Vector3d q = R * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0) + T;
      const double f = n > 1 ? static_cast<double>(i) / (n - 1) * bins : 0;
      const int b = std::min(bins - 1, static_cast<int>(f));
      const Pose2 m = interpolatePose(rel[b], rel[b + 1], f - b);
      const double c = std::cos(m.yaw), sn = std::sin(m.yaw);
      out->emplace_back(m.x + c * q.x() - sn * q.y(), m.y + sn * q.x() + c * q.y());
    }
    if (static_cast<int>(out->size()) < cfg.min_points) {
      std::ostringstream m;
      m << "scan has only " << out->size() << " usable returns (min_points " << cfg.min_points << ")";
      return m.str();
    }
    return "";
  }

  Pose2 sigmaSinceClosure() const {
    const double d = travel - travel_at_closure;
    return Pose2(cfg.drift_xy_per_m * d, 0, cfg.drift_yaw_per_m * d);
  }

  int newSubmap(const Pose2& local) {
    auto s = std::make_unique<Submap>();
    s->id = graph.addSubmap(compose(global_from_local, local));
    s->local = local;
    s->grid = ProbabilityGrid(cfg.resolution, Eigen::Vector2d::Zero(), 100);
    s->surfaces = SurfaceMap(cfg.resolution);
    submaps.push_back(std::move(s));
    active.push_back(submaps.back()->id);
    ++st.submaps;
    return submaps.back()->id;
  }

  void finishSubmap(Submap& s) {
    s.finished = true;
    int i0, j0, i1, j1;
    if (s.grid.knownBounds(&i0, &j0, &i1, &j1))
      s.center = 0.5 * (s.grid.cellCenter(i0, j0) + s.grid.cellCenter(i1, j1));
    s.matcher = std::make_unique<FastCorrelativeMatcher>(s.grid, cfg.branch_and_bound_depth);
  }

  void insertNode(double t, const Pose2& local, const Pose2& odom, const Pose2& pri, const PointCloud2D& insert_pts,
                  const PointCloud2D& match_pts) {
    Node n;
    n.stamp = t;
    n.local = local;
    n.odom = odom;
    n.prior = pri;
    const bool has_prev = !nodes.empty();
    const Node prev_copy = has_prev ? nodes.back() : Node();
    const Node* prev = has_prev ? &prev_copy : nullptr;
    const double step = prev ? std::hypot(local.x - prev->local.x, local.y - prev->local.y) : 0.0;
    travel += step;
    n.travel = travel;
    auto pts = std::make_shared<Cloud2f>();
    pts->reserve(insert_pts.size());
    for (const auto& p : insert_pts) pts->emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
    n.points = pts;
    n.id = graph.addNode(compose(global_from_local, local));
    nodes.push_back(n);
    ++st.nodes;
    if (active.empty() || submaps[active.back()]->scans >= cfg.submap_scans / 2) newSubmap(local);
    const PointCloud2D ins = toDouble(*pts);
    for (int sid : active) {
      Submap& s = *submaps[sid];
      const Pose2 in_sub = relative(s.local, local);
      const PointCloud2D in_s = transformPoints(ins, in_sub);
      s.grid.insert(in_s, transformPoints({laserOrigin()}, in_sub)[0], tables);
      s.surfaces.insert(in_s);
      ++s.scans;
      s.nodes.push_back(n.id);
      s.last_travel = travel;
      Constraint c;
      c.type = Constraint::kIntraSubmap;
      c.from = sid;
      c.node = n.id;
      c.relative = in_sub;
      c.sigma_xy = cfg.intra_sigma_xy;
      c.sigma_yaw = cfg.intra_sigma_yaw;
      graph.addConstraint(c);
    }
    if (submaps[active.front()]->scans >= cfg.submap_scans) {
      finishSubmap(*submaps[active.front()]);
      active.erase(active.begin());
    }
    if (prev) {
      Constraint c;
      c.type = Constraint::kOdometry;
      c.from = prev->id;
      c.node = n.id;
      c.relative = relative(prev->prior, pri);
      c.sigma_xy = 0.001 + cfg.odometry_sigma_xy * step;
      c.sigma_yaw = 0.001 + cfg.odometry_sigma_yaw * step;
      graph.addConstraint(c);
    }
    if (n.id % cfg.loop_search_every_n_nodes == 0)
      searchLoops(n, adaptiveVoxelFilter(match_pts, cfg.loop_voxel, cfg.loop_max_points));
    if (!pending.empty()) ++nodes_since_pending;
  }

  // Sub-cell refinement against a submap's surfaces; the grid result when it
  // finds too few correspondences or moves implausibly far from it.
  MatchResult refine(const SurfaceMap& map, const PointCloud2D& pts, const Pose2& from, const Pose2& prior) const {
    MatchResult out;
    out.pose = from;
    if (!cfg.surface_refinement) return out;
    SurfaceMatchOptions so;
    so.translation_weight = cfg.translation_weight;
    so.rotation_weight = cfg.rotation_weight;
    const MatchResult r = refineToSurfaces(map, pts, from, prior, so);
    const Pose2 d = relative(from, r.pose);
    if (r.score < 0.3 || std::hypot(d.x, d.y) > 1.5 * cfg.resolution || std::abs(d.yaw) > 0.02) return out;
    return r;
  }

  // ---- loop closure ------------------------------------------------------
  void searchLoops(const Node& n, const PointCloud2D& pts) {
    const Pose2 g = graph.node(n.id);
    struct Cand {
      double dist;
      int sid;
    };
    std::vector<Cand> cands;
    const Pose2 sig = sigmaSinceClosure();
    const double wxy = std::min(cfg.loop_window_max_xy, std::max(cfg.loop_window_xy, cfg.loop_window_sigmas * sig.x));
    const double wyaw =
        std::min(cfg.loop_window_max_yaw, std::max(cfg.loop_window_yaw, cfg.loop_window_sigmas * sig.yaw));
    for (const auto& sp : submaps) {
      const Submap& s = *sp;
      if (!s.finished || n.travel - s.last_travel < cfg.loop_min_travel) continue;
      // Distance to where the submap was recorded (its nodes).
      double d = std::numeric_limits<double>::infinity();
      for (size_t k = 0; k < s.nodes.size(); k += 4) {
        const Pose2& q = graph.node(s.nodes[k]);
        d = std::min(d, std::hypot(q.x - g.x, q.y - g.y));
      }
      if (d <= cfg.loop_max_distance + wxy) cands.push_back({d, s.id});
    }
    std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) { return a.dist < b.dist; });
    if (static_cast<int>(cands.size()) > cfg.loop_max_submaps) cands.resize(cfg.loop_max_submaps);
    for (const Cand& c : cands) tryLoop(n, pts, *submaps[c.sid], wxy, wyaw, sig);
  }

  void tryLoop(const Node& n, const PointCloud2D& pts, const Submap& s, double wxy, double wyaw, const Pose2& sig) {
    ++st.loop_searches;
    const Pose2 gs = graph.submap(s.id), gn = graph.node(n.id);
    const Pose2 rel0 = relative(gs, gn);
    SearchWindow w;
    w.linear_x = w.linear_y = wxy;
    w.angular = wyaw;
    CorrelativeResult best;
    const bool dbg = std::getenv("SLAM_DEBUG") != nullptr;
    if (!s.matcher->match(pts, rel0, w, cfg.loop_min_score, &best, nullptr, cfg.max_range)) {
      if (dbg) {
        CorrelativeResult b2;
        s.matcher->match(pts, rel0, w, 0.11, &b2, nullptr, cfg.max_range);
        const Pose2 dd = relative(rel0, b2.pose);
        fprintf(stderr, "loop n%d s%d: no match (win %.2f %.2f) best %.3f at %.2f %.2f %.2f npts %zu\n", n.id, s.id, wxy, wyaw, b2.score, dd.x, dd.y, dd.yaw, pts.size());
      }
      return;
    }
    if (dbg) fprintf(stderr, "loop n%d s%d: bb score %.3f cand %lu\n", n.id, s.id, best.score, (unsigned long)best.candidates);
    CeresMatchOptions mo;
    mo.occupied_space_weight = 20.0;
    mo.translation_weight = 10.0;
    mo.rotation_weight = 1.0;
    mo.max_iterations = 10;
    MatchResult refined = matchScan(s.grid, pts, best.pose, best.pose, mo);
    if (refined.score < cfg.loop_min_score) return;
    {
      const MatchResult sr = refine(s.surfaces, pts, refined.pose, refined.pose);
      if (sr.iterations > 0) refined.pose = sr.pose;
    }
    ++st.loop_candidates;
    // (2) a distinct second peak nearly as good: ambiguous (symmetric corridor).
    SearchExclusion ex;
    ex.center = best.pose;
    ex.radius = cfg.loop_ambiguity_radius;
    ex.angle = std::max(0.1, 2 * wyaw);  // near the best position every angle is the same peak
    CorrelativeResult second;
    const bool ambiguous = s.matcher->match(pts, rel0, w, kMinProbability + cfg.loop_ambiguity_ratio * (best.score - kMinProbability),
                                            &second, &ex, cfg.max_range);
    LoopClosureEvent e;
    e.stamp = n.stamp;
    e.node_id = n.id;
    e.submap_id = s.id;
    e.submap_node_id = s.nodes.empty() ? -1 : s.nodes.front();
    e.relative = refined.pose;
    e.score = best.score;
    e.second_score = ambiguous ? second.score : 0.0;
    e.travelled = n.travel - s.last_travel;
    if (dbg) fprintf(stderr, "   refined %.3f ambiguous %d second %.3f d %.3f %.3f %.3f\n", refined.score, ambiguous, second.score, relative(gn, compose(gs, refined.pose)).x, relative(gn, compose(gs, refined.pose)).y, relative(gn, compose(gs, refined.pose)).yaw);
    if (ambiguous) {
      ++st.loops_rejected;
      return;
    }
    // (3) the correction must fit the uncertainty accumulated since the last closure.
    const Pose2 implied = compose(gs, refined.pose);
    const Pose2 d = relative(gn, implied);
    const double kk = cfg.loop_window_sigmas;
    if (std::hypot(d.x, d.y) > kk * sig.x + cfg.loop_gate_margin_xy ||
        std::abs(d.yaw) > kk * sig.yaw + cfg.loop_gate_margin_yaw) {
      ++st.loops_rejected;
      return;
    }
    Constraint c;
    c.type = Constraint::kLoopClosure;
    c.from = s.id;
    c.node = n.id;
    c.relative = refined.pose;
    c.sigma_xy = cfg.loop_sigma_xy;
    c.sigma_yaw = cfg.loop_sigma_yaw;
    c.score = refined.score;
    // (4) after a long stretch, a second consistent candidate confirms the first.
    if (travel - travel_at_closure >= cfg.loop_confirm_after && cfg.loop_confirmations > 1) {
      const Pose2 correction = compose(implied, relative(gn, Pose2()));  // implied o gn^-1
      // Drop stale candidates (older than 30 nodes).
      unconfirmed.erase(std::remove_if(unconfirmed.begin(), unconfirmed.end(),
                                       [&](const Candidate& u) { return n.id - u.node > 30; }),
                        unconfirmed.end());
      std::vector<size_t> agree;
      for (size_t k = 0; k < unconfirmed.size(); ++k) {
        const Pose2 dd = relative(unconfirmed[k].correction, correction);
        if (unconfirmed[k].node != n.id && std::hypot(dd.x, dd.y) <= cfg.loop_confirm_xy &&
            std::abs(dd.yaw) <= cfg.loop_confirm_yaw)
          agree.push_back(k);
      }
      if (static_cast<int>(agree.size()) + 1 < cfg.loop_confirmations) {
        unconfirmed.push_back({c, e, correction, n.id});
        return;
      }
      for (size_t k : agree) addPending(unconfirmed[k].c, unconfirmed[k].event);
      unconfirmed.clear();
      optimize_now = true;
    }
    addPending(c, e);
  }

  void addPending(const Constraint& c, const LoopClosureEvent& e) {
    graph.addConstraint(c);
    pending.push_back({c, e, graph.node(c.node)});
  }

  // ---- optimisation ------------------------------------------------------
  bool optimizationDue() const {
    return !pending.empty() && (optimize_now || nodes_since_pending >= cfg.optimize_every_n_nodes);
  }

  // Runs with `lk` held on entry and exit; unlocks while solving.
  void runOptimization(std::unique_lock<std::mutex>& lk) {
    if (pending.empty()) return;
    PoseGraph g = graph;
    std::vector<Pending> batch;
    batch.swap(pending);
    nodes_since_pending = 0;
    optimize_now = false;
    busy = true;
    lk.unlock();
    PoseGraph::Options o;
    o.max_iterations = cfg.optimization_iterations;
    o.huber_scale = cfg.huber_scale;
    const double t0 = nowCpu();
    OptimizationResult r = g.optimize(o);
    // (5) a new closure the graph cannot satisfy is dropped, and the graph solved again.
    std::set<std::pair<int, int>> rejected;
    for (const Pending& p : batch)
      if (g.normalizedResidual(p.c) > cfg.loop_max_residual) rejected.insert({p.c.from, p.c.node});
    if (!rejected.empty()) {
      g = graph;  // from the poses before, without the rejected constraints
      g.removeConstraints([&](const Constraint& c) {
        return c.type == Constraint::kLoopClosure && rejected.count({c.from, c.node});
      });
      r = g.optimize(o);
    }
    const double secs = nowCpu() - t0;
    lk.lock();
    busy = false;
    if (!rejected.empty())
      graph.removeConstraints([&](const Constraint& c) {
        return c.type == Constraint::kLoopClosure && rejected.count({c.from, c.node});
      });
    // Apply: poses solved; nodes and submaps added meanwhile follow their submap.
    const int nn = g.nodeCount(), ns = g.submapCount();
    for (int i = 0; i < nn; ++i) graph.setNode(i, g.node(i));
    for (int i = 0; i < ns; ++i) graph.setSubmap(i, g.submap(i));
    const Submap& last = *submaps[ns - 1];
    global_from_local = compose(g.submap(ns - 1), relative(last.local, Pose2()));
    for (int i = nn; i < graph.nodeCount(); ++i) graph.setNode(i, compose(global_from_local, nodes[i].local));
    for (int i = ns; i < graph.submapCount(); ++i) graph.setSubmap(i, compose(global_from_local, submaps[i]->local));
    current = compose(global_from_local, last_local);
    ++st.optimizations;
    st.last_optimization_seconds = secs;
    std::vector<LoopClosureEvent> events;
    for (const Pending& p : batch) {
      if (rejected.count({p.c.from, p.c.node})) {
        ++st.loops_rejected;
        continue;
      }
      LoopClosureEvent e = p.event;
      const Pose2 after = graph.node(p.c.node);
      e.correction = Pose2(after.x - p.node_before.x, after.y - p.node_before.y, wrapAngle(after.yaw - p.node_before.yaw));
      double best = std::numeric_limits<double>::infinity();
      for (int nid : submaps[p.c.from]->nodes) {
        const Pose2& q = graph.node(nid);
        best = std::min(best, std::hypot(q.x - after.x, q.y - after.y));
      }
      e.distance_to_earlier = best;
      e.near_earlier_pose = best <= cfg.near_earlier_distance;
      ++st.loops_accepted;
      st.last_closure_stamp = e.stamp;
      travel_at_closure = std::max(travel_at_closure, nodes[p.c.node].travel);
      closures.push_back(e);
      events.push_back(e);
    }
    const uint64_t v = ++version;
    auto gcb = graph_cb;
    auto lcb = loop_cb;
    lk.unlock();
    for (const auto& e : events)
      if (lcb) lcb(e);
    if (gcb) gcb(v);
    lk.lock();
    idle_cv.notify_all();
  }

  void workerLoop() {
    std::unique_lock<std::mutex> lk(mu);
    while (true) {
      cv.wait(lk, [&] { return stop || work_requested; });
      if (stop) return;
      work_requested = false;
      runOptimization(lk);
    }
  }

  void maybeOptimize(std::unique_lock<std::mutex>& lk) {
    if (!optimizationDue()) return;
    if (cfg.background_optimization) {
      if (!worker.joinable()) worker = std::thread([this] { workerLoop(); });
      if (!busy) {
        work_requested = true;
        cv.notify_one();
      }
    } else {
      runOptimization(lk);
    }
  }

  // ---- localisation -------------------------------------------------------
  ScanResult localize(double t, const Pose2& pri, const Pose2& odom, const PointCloud2D& pts, ScanResult r) {
    Pose2 pred = have_scan ? compose(loc_pose, relative(last_prior, pri)) : loc_pose;
    if (loc_lost) {
      SearchWindow w;
      w.linear_x = w.linear_y = cfg.loop_window_xy;
      w.angular = cfg.loop_window_yaw;
      CorrelativeResult cr;
      if (loc_matcher->match(pts, pred, w, cfg.localization_min_score, &cr, nullptr, cfg.max_range)) {
        pred = cr.pose;
        loc_lost = false;
      }
    }
    CeresMatchOptions mo;
    mo.occupied_space_weight = cfg.occupied_space_weight;
    mo.translation_weight = cfg.translation_weight;
    mo.rotation_weight = cfg.rotation_weight;
    mo.max_iterations = cfg.match_max_iterations;
    MatchResult m = matchScan(*loc_grid, pts, pred, pred, mo);
    r.match_score = m.score;
    if (m.score >= cfg.localization_min_score) m.pose = refine(*loc_surfaces, pts, m.pose, pred).pose;
    if (!loc_lost && m.score >= cfg.localization_min_score) {
      loc_pose = m.pose;
      r.localized = true;
    } else {
      loc_pose = pred;
      loc_lost = true;
      r.message = "localisation: match score " + std::to_string(m.score) + " below localization_min_score";
    }
    last_prior = pri;
    last_odom = odom;
    current = loc_pose;
    r.pose = loc_pose;
    r.stamp = t;
    return r;
  }

  // ---- rendering -----------------------------------------------------------
  struct RenderItem {
    Pose2 pose;
    std::shared_ptr<const Cloud2f> points;
  };
  std::vector<RenderItem> renderItems(size_t from) const {
    std::vector<RenderItem> items;
    for (size_t i = from; i < nodes.size(); ++i) items.push_back({graph.node(static_cast<int>(i)), nodes[i].points});
    return items;
  }
  void renderInto(ProbabilityGrid& g, const std::vector<RenderItem>& items, SurfaceMap* surfaces = nullptr) const {
    for (const auto& it : items) {
      const PointCloud2D pts = transformPoints(toDouble(*it.points), it.pose);
      g.insert(pts, transformPoints({laserOrigin()}, it.pose)[0], tables);
      if (surfaces) surfaces->insert(pts);
    }
  }

  size_t memoryBytes() const {
    size_t b = 0;
    for (const auto& s : submaps)
      b += s->grid.memoryBytes() + s->surfaces.memoryBytes() + (s->matcher ? s->matcher->memoryBytes() : 0);
    if (loc_surfaces) b += loc_surfaces->memoryBytes();
    for (const auto& n : nodes) b += sizeof(Node) + n.points->capacity() * sizeof(Eigen::Vector2f);
    b += graph.constraints().capacity() * sizeof(Constraint);
    if (loc_grid) b += loc_grid->memoryBytes();
    if (loc_matcher) b += loc_matcher->memoryBytes();
    return b;
  }
};

Slam::Slam(const SlamConfig& config, const Eigen::Isometry3d& laser_in_base, const Eigen::Isometry3d& imu_in_base) {
  validate(config);
  if (!laser_in_base.matrix().allFinite()) throw std::invalid_argument("slam: nav_laser mount is not finite");
  impl_ = std::make_unique<Impl>(config, laser_in_base, imu_in_base);
  impl_->localization = config.localization_only;
}

Slam::~Slam() {
  {
    std::lock_guard<std::mutex> lk(impl_->mu);
    impl_->stop = true;
  }
  impl_->cv.notify_all();
  if (impl_->worker.joinable()) impl_->worker.join();
}

std::string Slam::addOdometry(double stamp, const Pose2& pose) {
  std::lock_guard<std::mutex> lk(impl_->mu);
  const std::string e = impl_->prior.addOdometry(stamp, pose);
  if (!e.empty()) ++impl_->st.refused, impl_->st.last_refusal = e;
  return e;
}

std::string Slam::addImu(double stamp, const Eigen::Vector3d& w) {
  std::lock_guard<std::mutex> lk(impl_->mu);
  const std::string e = impl_->prior.addImu(stamp, w);
  if (!e.empty()) ++impl_->st.refused, impl_->st.last_refusal = e;
  return e;
}

ScanResult Slam::addScan(const LaserScan2D& scan) {
  Impl& m = *impl_;
  std::unique_lock<std::mutex> lk(m.mu);
  ScanResult r;
  ++m.st.scans;
  r.message = m.checkScan(scan);
  const double t = scan.stamp - m.cfg.scan_time_offset;
  PointCloud2D pts;
  if (r.message.empty()) r.message = m.scanPoints(scan, t, &pts);
  if (!r.message.empty()) {
    ++m.st.refused;
    m.st.last_refusal = r.message;
    return r;
  }
  Pose2 pri, odom;
  m.prior.poseAt(t, &pri, m.cfg.max_odometry_gap);
  m.prior.odometryAt(t, &odom, m.cfg.max_odometry_gap);
  if (m.have_scan && scan.stamp - m.last_scan_stamp > m.cfg.max_scan_gap)
    r.message = "gap of " + std::to_string(scan.stamp - m.last_scan_stamp) + " s since the previous scan";
  if (m.have_scan && scan.stamp > m.last_scan_stamp) {
    const double rate = 1.0 / (scan.stamp - m.last_scan_stamp);
    m.scan_rate = m.scan_rate > 0 ? 0.9 * m.scan_rate + 0.1 * rate : rate;
  }
  m.beams = scan.ranges.size();
  m.last_scan_stamp = scan.stamp;
  r.ok = true;
  const PointCloud2D match_pts = adaptiveVoxelFilter(pts, m.cfg.match_voxel, m.cfg.match_max_points);
  if (m.localization) {
    r = m.localize(t, pri, odom, match_pts, r);
    m.have_scan = true;
    m.last_stamp = t;
    m.st.last_match_score = r.match_score;
    return r;
  }
  // Predict, match against the older active submap, filter, insert.
  Pose2 local = m.have_scan ? compose(m.last_local, relative(m.last_prior, pri)) : Pose2();
  bool still = false;
  if (!m.nodes.empty()) {
    // Standing still (the odometry has not moved since the last node): the
    // node's pose, no matching (no random walk, no CPU).
    const Pose2 d = relative(m.nodes.back().odom, odom);
    still = std::hypot(d.x, d.y) < 1e-4 && std::abs(d.yaw) < 1e-4;
    if (still) local = m.nodes.back().local;
  }
  if (still) {
    r.match_score = m.st.last_match_score;
  } else if (!m.active.empty() && m.submaps[m.active.front()]->scans > 0) {
    const Submap& s = *m.submaps[m.active.front()];
    CeresMatchOptions mo;
    mo.occupied_space_weight = m.cfg.occupied_space_weight;
    mo.translation_weight = m.cfg.translation_weight;
    mo.rotation_weight = m.cfg.rotation_weight;
    mo.max_iterations = m.cfg.match_max_iterations;
    const Pose2 pred = relative(s.local, local);
    Pose2 start = pred;
    if (m.cfg.realtime_search_linear > 0 || m.cfg.realtime_search_angular > 0) {
      RealTimeSearch rs;
      rs.linear = m.cfg.realtime_search_linear;
      rs.angular = m.cfg.realtime_search_angular;
      start = realTimeMatch(s.grid, match_pts, pred, rs).pose;
    }
    const MatchResult mr = matchScan(s.grid, match_pts, start, pred, mo);
    r.match_score = mr.score;
    if (mr.score >= m.cfg.min_match_score) {
      local = compose(s.local, mr.pose);
      const MatchResult sr = m.refine(s.surfaces, match_pts, mr.pose, pred);
      if (sr.converged || sr.iterations > 0) local = compose(s.local, sr.pose);
    }
  } else {
    r.match_score = 1.0;  // the first scan defines the map
  }
  m.st.last_match_score = r.match_score;
  bool insert = m.nodes.empty();
  if (!insert && r.match_score >= m.cfg.min_match_score) {
    const Node& last = m.nodes.back();
    const Pose2 d = relative(last.local, local);
    insert = std::hypot(d.x, d.y) >= m.cfg.motion_filter_distance || std::abs(d.yaw) >= m.cfg.motion_filter_angle ||
             (m.cfg.motion_filter_time > 0 && t - last.stamp >= m.cfg.motion_filter_time);
  } else if (!insert && r.message.empty()) {
    r.message = "match score " + std::to_string(r.match_score) + " below min_match_score: not inserted";
  }
  m.last_local = local;
  m.last_prior = pri;
  m.last_odom = odom;
  m.have_scan = true;
  m.last_stamp = t;
  if (insert) {
    m.insertNode(t, local, odom, pri, voxelFilter(pts, m.cfg.insert_voxel), match_pts);
    r.inserted = true;
    r.node_id = m.nodes.back().id;
    m.maybeOptimize(lk);
  }
  m.current = compose(m.global_from_local, m.last_local);
  r.pose = m.current;
  r.stamp = t;
  return r;
}

int Slam::nodeCount() const {
  std::lock_guard<std::mutex> lk(impl_->mu);
  return static_cast<int>(impl_->nodes.size());
}

bool Slam::nodePose(int id, Pose2* pose) const {
  std::lock_guard<std::mutex> lk(impl_->mu);
  if (id < 0 || id >= impl_->graph.nodeCount()) return false;
  *pose = impl_->graph.node(id);
  return true;
}

std::vector<NodeInfo> Slam::nodes() const {
  std::lock_guard<std::mutex> lk(impl_->mu);
  std::vector<NodeInfo> out;
  for (const Node& n : impl_->nodes) out.push_back({n.id, n.stamp, impl_->graph.node(n.id), n.odom});
  return out;
}

std::vector<Eigen::Vector2d> Slam::nodePoints(int id) const {
  std::lock_guard<std::mutex> lk(impl_->mu);
  if (id < 0 || id >= static_cast<int>(impl_->nodes.size())) return {};
  return toDouble(*impl_->nodes[id].points);
}

std::vector<ConstraintInfo> Slam::constraints() const {
  std::lock_guard<std::mutex> lk(impl_->mu);
  std::vector<ConstraintInfo> out;
  const PoseGraph& g = impl_->graph;
  for (const Constraint& c : g.constraints())
    out.push_back({c.type, c.type == Constraint::kOdometry ? g.node(c.from) : g.submap(c.from), g.node(c.node), c.from,
                   c.node});
  return out;
}

uint64_t Slam::graphVersion() const { return impl_->version.load(); }

void Slam::setGraphChangedCallback(std::function<void(uint64_t)> cb) {
  std::lock_guard<std::mutex> lk(impl_->mu);
  impl_->graph_cb = std::move(cb);
}

void Slam::setLoopClosureCallback(std::function<void(const LoopClosureEvent&)> cb) {
  std::lock_guard<std::mutex> lk(impl_->mu);
  impl_->loop_cb = std::move(cb);
}

std::vector<LoopClosureEvent> Slam::loopClosures() const {
  std::lock_guard<std::mutex> lk(impl_->mu);
  return impl_->closures;
}

Pose2 Slam::currentPose() const {
  std::lock_guard<std::mutex> lk(impl_->mu);
  return impl_->current;
}

bool Slam::hasPose() const {
  std::lock_guard<std::mutex> lk(impl_->mu);
  return impl_->have_scan;
}

Pose2 Slam::mapToOdom() const {
  std::lock_guard<std::mutex> lk(impl_->mu);
  if (!impl_->have_scan) return Pose2();
  return compose(impl_->current, relative(impl_->last_odom, Pose2()));
}

OccupancyGrid2D Slam::exportMap() const {
  const Impl& m = *impl_;
  std::lock_guard<std::mutex> rl(m.render_mu);
  std::vector<Impl::RenderItem> items;
  uint64_t v;
  bool full;
  {
    std::lock_guard<std::mutex> lk(m.mu);
    v = m.version.load();
    full = !m.render || v != m.render_version || m.render_nodes > m.nodes.size();
    items = m.renderItems(full ? 0 : m.render_nodes);
    m.render_nodes = m.nodes.size();
  }
  if (full) m.render = std::make_unique<ProbabilityGrid>(m.cfg.resolution, Eigen::Vector2d::Zero(), 100);
  m.renderInto(*m.render, items);
  m.render_version = v;
  return toOccupancyGrid(*m.render);
}

OccupancyGrid2D Slam::exportLocalMap(const Pose2& center, double half_size) const {
  const OccupancyGrid2D full = exportMap();
  const double res = full.resolution;
  const int n = std::max(1, static_cast<int>(std::ceil(2 * half_size / res)));
  const double ox = std::floor((center.x - half_size) / res) * res, oy = std::floor((center.y - half_size) / res) * res;
  OccupancyGrid2D out(n, n, res, Pose2(ox, oy, 0.0));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      int fi, fj;
      if (full.cellOf(Eigen::Vector2d(ox + (i + 0.5) * res, oy + (j + 0.5) * res), &fi, &fj))
        out.at(i, j) = full.at(fi, fj);
    }
  return out;
}

void Slam::save(const std::string& path) const {
  const Impl& m = *impl_;
  std::lock_guard<std::mutex> lk(m.mu);
  AtomicFileWriter f(path);
  Writer w{f.stream()};
  f.stream().write(kMagic, 8);
  w.put(m.cfg.resolution);
  w.put(static_cast<uint32_t>(m.nodes.size()));
  for (const Node& n : m.nodes) {
    w.put(n.stamp);
    w.pose(n.local);
    w.pose(m.graph.node(n.id));
    w.pose(n.odom);
    w.pose(n.prior);
    w.put(n.travel);
    w.put(static_cast<uint32_t>(n.points->size()));
    for (const auto& p : *n.points) w.put(p.x()), w.put(p.y());
  }
  w.put(static_cast<uint32_t>(m.submaps.size()));
  for (const auto& sp : m.submaps) {
    const Submap& s = *sp;
    w.pose(s.local);
    w.pose(m.graph.submap(s.id));
    w.put(static_cast<int32_t>(s.scans));
    w.put(static_cast<uint8_t>(s.finished));
    w.put(s.last_travel);
    w.put(static_cast<uint32_t>(s.nodes.size()));
    for (int id : s.nodes) w.put(static_cast<int32_t>(id));
    w.put(s.grid.resolution());
    w.put(s.grid.origin().x());
    w.put(s.grid.origin().y());
    w.put(static_cast<int32_t>(s.grid.width()));
    w.put(static_cast<int32_t>(s.grid.height()));
    f.stream().write(reinterpret_cast<const char*>(s.grid.cells().data()),
                     static_cast<std::streamsize>(s.grid.cells().size() * sizeof(uint16_t)));
  }
  const auto& cs = m.graph.constraints();
  w.put(static_cast<uint32_t>(cs.size()));
  for (const Constraint& c : cs) {
    w.put(static_cast<int32_t>(c.type));
    w.put(static_cast<int32_t>(c.from));
    w.put(static_cast<int32_t>(c.node));
    w.pose(c.relative);
    w.put(c.sigma_xy);
    w.put(c.sigma_yaw);
    w.put(c.score);
  }
  w.put(static_cast<uint32_t>(m.closures.size()));
  for (const LoopClosureEvent& e : m.closures) {
    w.put(e.stamp);
    w.put(static_cast<int32_t>(e.node_id));
    w.put(static_cast<int32_t>(e.submap_id));
    w.put(static_cast<int32_t>(e.submap_node_id));
    w.pose(e.relative);
    w.put(e.score);
    w.put(e.second_score);
    w.pose(e.correction);
    w.put(e.travelled);
    w.put(static_cast<uint8_t>(e.near_earlier_pose));
    w.put(e.distance_to_earlier);
  }
  w.pose(m.last_local);
  w.pose(m.global_from_local);
  w.put(m.travel);
  w.put(m.travel_at_closure);
  w.put(kEndMarker);
  f.commit();
}

void Slam::load(const std::string& path) {
  const std::string bytes = readFile(path, "slam state", 4ull << 30);
  Reader rd{bytes, 0, path};
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0)
    throw std::runtime_error("slam state '" + path + "': not a RoboBIM SLAM state (bad magic)");
  rd.at = 8;
  const double res = rd.num("resolution");
  if (!(res > 0)) throw std::runtime_error("slam state '" + path + "': bad resolution");
  auto fail = [&](const std::string& what) { throw std::runtime_error("slam state '" + path + "': " + what); };
  std::vector<Node> nodes(rd.count("node", 10000000));
  PoseGraph graph;
  for (size_t i = 0; i < nodes.size(); ++i) {
    Node& n = nodes[i];
    n.id = static_cast<int>(i);
    n.stamp = rd.num("node stamp");
    n.local = rd.pose("node pose");
    graph.addNode(rd.pose("node pose"));
    n.odom = rd.pose("node pose");
    n.prior = rd.pose("node pose");
    n.travel = rd.num("node travel");
    auto pts = std::make_shared<Cloud2f>(rd.count("point", 1000000));
    for (auto& p : *pts) {
      p.x() = rd.get<float>("point");
      p.y() = rd.get<float>("point");
      if (!p.allFinite()) fail("non-finite point");
    }
    n.points = pts;
  }
  std::vector<std::unique_ptr<Submap>> submaps(rd.count("submap", 1000000));
  std::vector<int> active;
  for (size_t i = 0; i < submaps.size(); ++i) {
    auto s = std::make_unique<Submap>();
    s->id = static_cast<int>(i);
    s->local = rd.pose("submap pose");
    graph.addSubmap(rd.pose("submap pose"));
    s->scans = rd.get<int32_t>("submap scans");
    s->finished = rd.get<uint8_t>("submap flag") != 0;
    s->last_travel = rd.num("submap travel");
    s->nodes.resize(rd.count("submap node", nodes.size()));
    for (int& id : s->nodes) {
      id = rd.get<int32_t>("submap node");
      if (id < 0 || id >= static_cast<int>(nodes.size())) fail("submap names an unknown node");
    }
    const double gres = rd.num("grid resolution");
    const double ox = rd.num("grid origin"), oy = rd.num("grid origin");
    const int32_t w = rd.get<int32_t>("grid width"), h = rd.get<int32_t>("grid height");
    if (w < 0 || h < 0 || static_cast<uint64_t>(w) * h > (1ull << 28)) fail("implausible grid size");
    const size_t nb = static_cast<size_t>(w) * h * sizeof(uint16_t);
    if (rd.at + nb > bytes.size()) fail("truncated in a submap grid");
    std::vector<uint16_t> cells(static_cast<size_t>(w) * h);
    std::memcpy(cells.data(), bytes.data() + rd.at, nb);
    rd.at += nb;
    try {
      s->grid = ProbabilityGrid(gres, Eigen::Vector2d(ox, oy), w, h, std::move(cells));
    } catch (const std::invalid_argument& e) {
      fail(e.what());
    }
    if (!s->finished) active.push_back(s->id);
    submaps[i] = std::move(s);
  }
  const uint32_t nc = rd.count("constraint", 100000000);
  for (uint32_t k = 0; k < nc; ++k) {
    Constraint c;
    const int32_t type = rd.get<int32_t>("constraint type");
    if (type < 0 || type > 2) fail("unknown constraint type");
    c.type = static_cast<Constraint::Type>(type);
    c.from = rd.get<int32_t>("constraint");
    c.node = rd.get<int32_t>("constraint");
    c.relative = rd.pose("constraint pose");
    c.sigma_xy = rd.num("constraint sigma");
    c.sigma_yaw = rd.num("constraint sigma");
    c.score = rd.num("constraint score");
    try {
      graph.addConstraint(c);
    } catch (const std::exception& e) {
      fail(std::string("constraint: ") + e.what());
    }
  }
  std::vector<LoopClosureEvent> closures(rd.count("loop closure", 10000000));
  for (auto& e : closures) {
    e.stamp = rd.num("closure");
    e.node_id = rd.get<int32_t>("closure");
    e.submap_id = rd.get<int32_t>("closure");
    e.submap_node_id = rd.get<int32_t>("closure");
    e.relative = rd.pose("closure");
    e.score = rd.num("closure");
    e.second_score = rd.num("closure");
    e.correction = rd.pose("closure");
    e.travelled = rd.num("closure");
    e.near_earlier_pose = rd.get<uint8_t>("closure") != 0;
    e.distance_to_earlier = rd.num("closure");
  }
  const Pose2 last_local = rd.pose("local state"), gfl = rd.pose("local state");
  const double travel = rd.num("travel"), travel_at_closure = rd.num("travel");
  if (rd.get<uint32_t>("end marker") != kEndMarker || rd.at != bytes.size()) fail("bad end marker or trailing bytes");
  // Surfaces from the submaps' nodes (as they were inserted), matchers of the finished submaps.
  for (auto& s : submaps) {
    s->surfaces = SurfaceMap(impl_->cfg.resolution);
    for (int id : s->nodes)
      s->surfaces.insert(transformPoints(toDouble(*nodes[id].points), relative(s->local, nodes[id].local)));
  }
  for (auto& s : submaps)
    if (s->finished) {
      s->finished = false;
      impl_->finishSubmap(*s);
    }

  Impl& m = *impl_;
  m.waitIdleUnlocked();
  std::lock_guard<std::mutex> lk(m.mu);
  m.nodes = std::move(nodes);
  m.submaps = std::move(submaps);
  m.active = active;
  m.graph = std::move(graph);
  m.closures = std::move(closures);
  m.pending.clear();
  m.unconfirmed.clear();
  m.nodes_since_pending = 0;
  m.optimize_now = false;
  m.last_local = last_local;
  m.global_from_local = gfl;
  m.current = compose(gfl, last_local);
  m.travel = travel;
  m.travel_at_closure = travel_at_closure;
  m.prior.clear();
  m.have_scan = false;
  m.beams = 0;
  m.last_scan_stamp = -std::numeric_limits<double>::infinity();
  m.st.nodes = m.nodes.size();
  m.st.submaps = m.submaps.size();
  m.st.loops_accepted = m.closures.size();
  m.localization = false;
  m.loc_grid.reset();
  m.loc_matcher.reset();
  m.loc_surfaces.reset();
  ++m.version;
}

void Slam::setLocalizationOnly(bool on, const Pose2& initial) {
  Impl& m = *impl_;
  std::unique_ptr<ProbabilityGrid> grid;
  std::unique_ptr<SurfaceMap> surfaces;
  if (on) {
    std::vector<Impl::RenderItem> items;
    {
      std::lock_guard<std::mutex> lk(m.mu);
      items = m.renderItems(0);
    }
    grid = std::make_unique<ProbabilityGrid>(m.cfg.resolution, Eigen::Vector2d::Zero(), 100);
    surfaces = std::make_unique<SurfaceMap>(m.cfg.resolution);
    m.renderInto(*grid, items, surfaces.get());
  }
  std::lock_guard<std::mutex> lk(m.mu);
  m.localization = on;
  if (on) {
    m.loc_matcher = std::make_unique<FastCorrelativeMatcher>(*grid, m.cfg.branch_and_bound_depth);
    m.loc_grid = std::move(grid);
    m.loc_surfaces = std::move(surfaces);
    m.loc_pose = initial;
    m.loc_lost = true;
    m.have_scan = false;
    m.current = initial;
  } else {
    m.loc_grid.reset();
    m.loc_matcher.reset();
    m.loc_surfaces.reset();
  }
}

bool Slam::localizationOnly() const {
  std::lock_guard<std::mutex> lk(impl_->mu);
  return impl_->localization;
}

void Slam::optimizeNow() {
  Impl& m = *impl_;
  m.waitIdleUnlocked();
  std::unique_lock<std::mutex> lk(m.mu);
  m.runOptimization(lk);
}

void Slam::waitForOptimization() { impl_->waitIdleUnlocked(); }

SlamStats Slam::stats() const {
  std::lock_guard<std::mutex> lk(impl_->mu);
  SlamStats s = impl_->st;
  s.scan_rate = impl_->scan_rate;
  s.travelled = impl_->travel;
  const Pose2 sig = impl_->sigmaSinceClosure();
  s.uncertainty_xy = sig.x;
  s.uncertainty_yaw = sig.yaw;
  s.memory_bytes = impl_->memoryBytes();
  return s;
}

const SlamConfig& Slam::config() const { return impl_->cfg; }

}  // namespace slam
}  // namespace robobim
