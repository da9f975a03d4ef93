// SLAM benchmark driver (one drive): the simulator core (ROS-free) drives a
// route with noise on, feeding wheel odometry, the IMU and the nav LiDAR to
// robobim::slam::Slam (synchronous optimisation: one core) and
// odometry::NavLidarOdometry, and optionally dumping the gimbal LiDAR's
// clouds for KISS-ICP (bench/slam_kiss.py). Every method is scored at the
// SLAM's final node times against the ground truth in the map frame (the
// start pose; no alignment):
//   ATE RMS / max [cm], yaw RMS [deg], the relations metric of Kuemmerle et
//   al. 2009 (mean translational [m] and rotational [deg] error of relative
//   poses: each node to the node 1 m of path later, and revisit pairs less
//   than 1 m apart after 10 m of path);
// plus for the SLAM: loop closures accepted / false (constraint off by
// > 20 cm or 1 deg from the truth), the drift corrected by the closures,
// whether the final loop closed, wall lengths of the exported 2D map against
// the world (--wall faces), CPU per scan, real-time factor on one core,
// memory. --standstill S: the robot stands S sim seconds; CPU and memory
// over time. Last line: one JSON object.
#include "robobim/common/occupancy_grid.h"
#include "robobim/common/pose_buffer.h"
#include "robobim/odometry/nav_lidar_odometry.h"
#include "robobim/sim/route_follower.h"
#include "robobim/sim/simulator.h"
#include "robobim/slam/slam.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <sys/resource.h>
#include <vector>

using namespace robobim;

namespace {

double deg(double r) { return r * 180.0 / M_PI; }

double threadCpu() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string num(double v, int prec = 5) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s.precision(prec);
  s << v;
  return s.str();
}

Pose2 toPose2(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d p = planarFromPose(T);
  return Pose2(p.x(), p.y(), wrapAngle(p.z()));
}

// A 2D trajectory with linear interpolation.
struct Track {
  std::vector<double> t;
  std::vector<Pose2> p;
  void add(double time, const Pose2& pose) {
    if (!t.empty() && time <= t.back()) return;
    t.push_back(time);
    p.push_back(pose);
  }
  bool at(double time, Pose2* out) const {
    if (t.empty() || time < t.front() - 0.06 || time > t.back() + 0.06) return false;
    auto it = std::lower_bound(t.begin(), t.end(), time);
    if (it == t.begin()) return *out = p.front(), true;
    if (it == t.end()) return *out = p.back(), true;
    const size_t k = it - t.begin();
    const double f = (time - t[k - 1]) / (t[k] - t[k - 1]);
    const Pose2 &a = p[k - 1], &b = p[k];
    *out = Pose2(a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), wrapAngle(a.yaw + f * wrapAngle(b.yaw - a.yaw)));
    return true;
  }
};

struct Score {
  int n = 0;
  double ate_rms = 0, ate_max = 0, rot_rms = 0, rel_m = 0, rel_deg = 0, final_err = 0, max_yaw = 0;
};

struct Relation {
  size_t i, j;
};

Score score(const std::vector<double>& times, const std::vector<Pose2>& truth, const Track& est,
            const std::vector<Relation>& rel) {
  Score s;
  std::vector<Pose2> e(times.size());
  std::vector<bool> ok(times.size(), false);
  double s2 = 0, r2 = 0;
  for (size_t k = 0; k < times.size(); ++k) {
    if (!est.at(times[k], &e[k])) continue;
    ok[k] = true;
    const double d = std::hypot(e[k].x - truth[k].x, e[k].y - truth[k].y);
    const double y = std::abs(wrapAngle(e[k].yaw - truth[k].yaw));
    s2 += d * d;
    r2 += y * y;
    s.ate_max = std::max(s.ate_max, d);
    s.max_yaw = std::max(s.max_yaw, y);
    s.final_err = d;
    ++s.n;
  }
  if (!s.n) return s;
  s.ate_rms = std::sqrt(s2 / s.n);
  s.rot_rms = std::sqrt(r2 / s.n);
  int nr = 0;
  for (const Relation& r : rel) {
    if (!ok[r.i] || !ok[r.j]) continue;
    const Pose2 dt = relative(truth[r.i], truth[r.j]), de = relative(e[r.i], e[r.j]);
    const Pose2 err = relative(dt, de);
    s.rel_m += std::hypot(err.x, err.y);
    s.rel_deg += std::abs(deg(err.yaw));
    ++nr;
  }
  if (nr) s.rel_m /= nr, s.rel_deg /= nr;
  return s;
}

// A wall face: the centre line of world wall `wall` offset by side * thickness / 2 along its left normal.
struct Face {
  Eigen::Vector2d p0, d, n;  // start, unit direction, unit normal (towards the side)
  double length = 0;
};

Face face(const sim::World& w, int wall, int side) {
  const sim::WallSpec& s = w.walls.at(wall);
  Face f;
  f.d = (s.to - s.from).normalized();
  f.n = Eigen::Vector2d(-f.d.y(), f.d.x()) * (side >= 0 ? 1.0 : -1.0);
  f.p0 = s.from + f.n * (0.5 * s.thickness);
  f.length = s.length();
  return f;
}

// Mean offset (along f.n) of the map's occupied cells near the face, in the world frame.
bool faceOffset(const OccupancyGrid2D& g, const Pose2& world_from_map, const Face& f, double* offset, int* cells) {
  double sum = 0;
  int n = 0;
  for (int j = 0; j < g.height; ++j)
    for (int i = 0; i < g.width; ++i) {
      if (g.at(i, j) < 65) continue;
      const Eigen::Vector2d c = g.cellCenter(i, j);
      const Pose2 wc = compose(world_from_map, Pose2(c.x(), c.y(), 0));
      const Eigen::Vector2d q(wc.x - f.p0.x(), wc.y - f.p0.y());
      const double along = q.dot(f.d), off = q.dot(f.n);
      if (along < 0.3 || along > f.length - 0.3 || std::abs(off) > 0.1) continue;
      sum += off;
      ++n;
    }
  *cells = n;
  if (n < 20) return false;
  *offset = sum / n;
  return true;
}

void usage() {
  std::cout << "Usage: bench_slam --world FILE [--route \"x,y x,y ...\"] [--seed N] [--speed M_S]\n"
               "                  [--true-mounts FILE|\"\"] [--slip SIGMA] [--dropout P] [--no-noise] [--no-imu]\n"
               "                  [--wall A,sa,B,sb]... [--kiss-dump FILE] [--map-out PREFIX]\n"
               "                  [--standstill S] [--max-duration S] [--param NAME=VALUE]...\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::string world, route_arg, true_mounts = "default", kiss_dump, map_out;
  uint64_t seed = 1;
  double speed = 0.8, slip = -1, standstill = 0, max_duration = 900, nav_dropout = 0.02, vlp_dropout = 0.01;
  bool noise = true, imu = true;
  std::vector<std::array<int, 4>> walls;
  std::vector<std::pair<std::string, std::string>> params;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "bench_slam: " << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--world") world = next();
    else if (a == "--route") route_arg = next();
    else if (a == "--seed") seed = std::stoull(next());
    else if (a == "--speed") speed = std::stod(next());
    else if (a == "--true-mounts") true_mounts = next();
    else if (a == "--slip") slip = std::stod(next());
    else if (a == "--dropout") nav_dropout = vlp_dropout = std::stod(next());
    else if (a == "--no-noise") noise = false;
    else if (a == "--no-imu") imu = false;
    else if (a == "--kiss-dump") kiss_dump = next();
    else if (a == "--map-out") map_out = next();
    else if (a == "--standstill") standstill = std::stod(next());
    else if (a == "--max-duration") max_duration = std::stod(next());
    else if (a == "--wall") {
      std::array<int, 4> w{};
      if (std::sscanf(next().c_str(), "%d,%d,%d,%d", &w[0], &w[1], &w[2], &w[3]) != 4) {
        std::cerr << "bench_slam: --wall A,sideA,B,sideB\n";
        return 2;
      }
      walls.push_back(w);
    } else if (a == "--param") {
      const std::string kv = next();
      const size_t eq = kv.find('=');
      if (eq == std::string::npos) {
        std::cerr << "bench_slam: --param NAME=VALUE\n";
        return 2;
      }
      params.push_back({kv.substr(0, eq), kv.substr(eq + 1)});
    } else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else {
      std::cerr << "bench_slam: unknown argument " << a << "\n";
      usage();
      return 2;
    }
  }
  const std::string root = ROBOBIM_SOURCE_DIR;
  if (world.empty()) world = root + "/config/worlds/single_room.yaml";

  sim::SimConfig c;
  c.world = world;
  c.true_mounts = true_mounts == "default" ? root + "/config/calibration/true_mounts_example.yaml" : true_mounts;
  c.setDefaults(root);
  c.seed = seed;
  c.noise = noise;
  c.velodyne = !kiss_dump.empty();
  c.imu = imu;
  c.threads = 1;
  if (slip >= 0) c.slip_sigma = slip;
  c.nav_dropout = nav_dropout;
  c.vlp_dropout = vlp_dropout;
  c.gimbal_initial_command = true;
  c.gimbal_initial.mode = sim::GimbalCommandData::ANGLE;
  c.gimbal_initial.angle = 0.0;
  c.gimbal_overrides.push_back({"command_timeout", 0.0});
  sim::Simulator sim(c);
  const sim::World& w = sim.world();
  const Pose2 start(w.start.x, w.start.y, w.start.yaw);  // world_from_map

  // The SLAM with the calibrated (here: true) mounts and time offsets.
  slam::SlamConfig sc;
  sc.background_optimization = false;
  sc.use_imu = imu;
  const CalibrationFile& tm = sim.trueMounts();
  sc.scan_time_offset = tm.timeOffset("nav_scan") - tm.timeOffset("wheel_odom");
  for (const auto& kv : params) {
    bool found = false;
    forEachParameter(sc, [&](const char* name, auto& v) {
      if (kv.first != name) return;
      found = true;
      using T = std::decay_t<decltype(v)>;
      if constexpr (std::is_same_v<T, bool>) v = kv.second == "true" || kv.second == "1";
      else if constexpr (std::is_same_v<T, int>) v = std::stoi(kv.second);
      else if constexpr (std::is_same_v<T, std::string>) v = kv.second;
      else v = static_cast<T>(std::stod(kv.second));
    });
    if (!found) {
      std::cerr << "bench_slam: unknown SLAM parameter " << kv.first << "\n";
      return 2;
    }
  }
  const RobotModel& model = sim.trueModel();
  const Eigen::Isometry3d laser = model.linkPose("nav_laser");
  slam::Slam slam(sc, laser, model.linkPose("imu_link"));
  odometry::NavLidarOdometry nav_odo;
  const Pose2 laser2 = toPose2(laser);

  PoseBuffer truth(0.05, 1 << 22);
  Track wheel, nav;
  std::vector<double> scan_cpu;
  double slam_cpu = 0;
  size_t mem_peak = 0;
  sim::Pose2D truth_pose;
  bool have_truth = false;
  uint64_t refused = 0;
  std::string first_refusal;
  std::vector<std::pair<double, size_t>> mem_series;  // (sim time, bytes)
  std::ofstream kiss;
  if (!kiss_dump.empty()) {
    kiss.open(kiss_dump, std::ios::binary);
    const Eigen::Isometry3d vm = model.linkPose("velodyne", 0.0);
    kiss.write(reinterpret_cast<const char*>(vm.matrix().data()), 16 * sizeof(double));
  }
  const double wheel_offset = tm.timeOffset("wheel_odom"), imu_offset = tm.timeOffset("imu");

  sim::SimOutputs o;
  o.ground_truth = [&](const sim::GroundTruthSample& s) {
    truth_pose = s.pose;
    have_truth = true;
    truth.add(s.time, s.pose.isometry());
  };
  o.wheel_odom = [&](const sim::WheelOdomSample& s) {
    wheel.add(s.true_time, Pose2(s.pose.x, s.pose.y, s.pose.yaw));
    const double t0 = threadCpu();
    slam.addOdometry(s.stamp - wheel_offset, Pose2(s.pose.x, s.pose.y, s.pose.yaw));
    slam_cpu += threadCpu() - t0;
  };
  o.imu = [&](const sim::ImuSample& s) {
    const double t0 = threadCpu();
    slam.addImu(s.stamp - imu_offset, s.angular_velocity);
    slam_cpu += threadCpu() - t0;
  };
  o.nav_scan = [&](const sim::NavScan& s) {
    LaserScan2D l = s;  // sim::NavScan is a LaserScan2D; the SLAM's clock is the wheel odometry's
    l.stamp = s.stamp - wheel_offset;
    const double t0 = threadCpu();
    const slam::ScanResult r = slam.addScan(l);
    const double dt = threadCpu() - t0;
    slam_cpu += dt;
    scan_cpu.push_back(1e3 * dt);
    if (!r.ok && refused++ == 0) first_refusal = r.message;
    const odometry::NavOdometryResult nr = nav_odo.process(s);
    if (nr.ok) {
      // nav_laser in its first frame -> base_link in the map (the first scan is at the start).
      const Pose2 lp(nr.pose.x(), nr.pose.y(), nr.pose.z());
      nav.add(s.true_time, compose(compose(laser2, lp), relative(laser2, Pose2())));
    }
    if (scan_cpu.size() % 50 == 0) {
      const size_t m = slam.stats().memory_bytes;
      mem_peak = std::max(mem_peak, m);
      mem_series.push_back({s.true_time, m});
    }
  };
  o.velodyne = [&](const sim::VelodyneCloud& cl) {
    if (!kiss.is_open()) return;
    const uint32_t n = static_cast<uint32_t>(cl.points.size());
    kiss.write(reinterpret_cast<const char*>(&cl.true_time), sizeof(double));
    kiss.write(reinterpret_cast<const char*>(&n), sizeof(uint32_t));
    for (const auto& p : cl.points) {
      const float v[4] = {p.x, p.y, p.z, p.time};
      kiss.write(reinterpret_cast<const char*>(v), sizeof(v));
    }
  };
  sim.setOutputs(o);

  std::vector<Eigen::Vector2d> route = w.route;
  if (!route_arg.empty()) {
    route.clear();
    std::istringstream in(route_arg);
    std::string tok;
    while (in >> tok) {
      double x, y;
      if (std::sscanf(tok.c_str(), "%lf,%lf", &x, &y) != 2) {
        std::cerr << "bench_slam: bad route point " << tok << "\n";
        return 2;
      }
      route.emplace_back(x, y);
    }
  }
  if (route.empty() && standstill <= 0) {
    std::cerr << "bench_slam: world " << world << " has no route (give --route)\n";
    return 2;
  }
  sim::RouteFollowerParams rp;
  rp.speed = speed;
  rp.wheelbase = model.chassis().wheelbase;
  rp.max_steering = model.chassis().max_steering_angle;
  std::unique_ptr<sim::RouteFollower> follower;
  if (standstill <= 0) follower = std::make_unique<sim::RouteFollower>(route, rp);

  const double t_begin = sim.time();
  bool done = false;
  std::vector<double> standstill_cpu_t;
  while (!done && sim.time() < t_begin + (standstill > 0 ? standstill : max_duration)) {
    double v = 0, om = 0;
    if (follower && have_truth) {
      const sim::RouteCommand cmd = follower->update(truth_pose);
      v = cmd.v;
      om = cmd.omega;
      done = cmd.done;
    }
    sim.commandVelocity(v, om);
    sim.runUntil(sim.time() + 0.02);
  }
  // Stand still 2 s at the end so the last scans and the final optimisation settle.
  for (int k = 0; k < 100; ++k) {
    sim.commandVelocity(0, 0);
    sim.runUntil(sim.time() + 0.02);
  }
  const double sim_duration = sim.time() - t_begin;
  {
    const double t0 = threadCpu();
    slam.optimizeNow();
    slam_cpu += threadCpu() - t0;
  }
  if (kiss.is_open()) kiss.close();

  // Evaluation times: the SLAM nodes (their times are true times: the time
  // offsets are the calibrated ones).
  const std::vector<slam::NodeInfo> nodes = slam.nodes();
  std::vector<double> times;
  std::vector<Pose2> truth_map;
  Track slam_track;
  std::vector<double> path;
  for (const auto& n : nodes) {
    Eigen::Isometry3d T;
    if (truth.lookup(n.stamp, &T) != InterpStatus::Ok) continue;
    const Pose2 tw = toPose2(T);
    times.push_back(n.stamp);
    truth_map.push_back(relative(start, tw));
    slam_track.add(n.stamp, n.pose);
    path.push_back(path.empty() ? 0.0
                                : path.back() + std::hypot(truth_map.back().x - truth_map[truth_map.size() - 2].x,
                                                           truth_map.back().y - truth_map[truth_map.size() - 2].y));
  }
  std::vector<Relation> rel;
  {
    size_t j = 0;
    for (size_t i = 0; i < times.size(); ++i) {
      j = std::max(j, i + 1);
      while (j < times.size() && path[j] - path[i] < 1.0) ++j;
      if (j < times.size()) rel.push_back({i, j});
    }
    for (size_t i = 0; i < times.size(); i += 5)
      for (size_t k = i + 1; k < times.size(); k += 5)
        if (path[k] - path[i] > 10.0 &&
            std::hypot(truth_map[k].x - truth_map[i].x, truth_map[k].y - truth_map[i].y) < 1.0)
          rel.push_back({i, k});
  }
  const Score ss = score(times, truth_map, slam_track, rel);
  const Score sw = score(times, truth_map, wheel, rel);
  const Score sn = score(times, truth_map, nav, rel);
  // Wheel-odometry drift over the whole drive (its own samples).
  double wheel_drift_m = 0, wheel_drift_deg = 0;
  for (size_t k = 0; k < wheel.t.size(); k += 10) {
    Eigen::Isometry3d T;
    if (truth.lookup(wheel.t[k], &T) != InterpStatus::Ok) continue;
    const Pose2 tm2 = relative(start, toPose2(T));
    wheel_drift_m = std::max(wheel_drift_m, std::hypot(wheel.p[k].x - tm2.x, wheel.p[k].y - tm2.y));
    wheel_drift_deg = std::max(wheel_drift_deg, std::abs(deg(wrapAngle(wheel.p[k].yaw - tm2.yaw))));
  }

  // Loop closures against the truth.
  std::map<int, Pose2> truth_node;
  for (const auto& n : nodes) {
    Eigen::Isometry3d T;
    if (truth.lookup(n.stamp, &T) == InterpStatus::Ok) truth_node[n.id] = relative(start, toPose2(T));
  }
  const std::vector<slam::LoopClosureEvent> loops = slam.loopClosures();
  int loops_false = 0, final_loop = 0;
  double max_loop_err_m = 0, max_loop_err_deg = 0, drift_corrected_m = 0, drift_corrected_deg = 0;
  double drift_before_m = 0, drift_before_deg = 0;
  const double total_path = path.empty() ? 0.0 : path.back();
  std::map<int, double> node_path;
  for (size_t k = 0; k < nodes.size() && k < path.size(); ++k) node_path[nodes[k].id] = path[k];
  for (const auto& e : loops) {
    if (!truth_node.count(e.node_id) || !truth_node.count(e.submap_node_id)) continue;
    const Pose2 tr = relative(truth_node[e.submap_node_id], truth_node[e.node_id]);
    const Pose2 err = relative(tr, e.relative);
    const double em = std::hypot(err.x, err.y), ed = std::abs(deg(err.yaw));
    max_loop_err_m = std::max(max_loop_err_m, em);
    max_loop_err_deg = std::max(max_loop_err_deg, ed);
    if (em > 0.2 || ed > 1.0) ++loops_false;
    drift_corrected_m = std::max(drift_corrected_m, std::hypot(e.correction.x, e.correction.y));
    drift_corrected_deg = std::max(drift_corrected_deg, std::abs(deg(e.correction.yaw)));
    // Wheel odometry's error at the closing node: the drift before the loop.
    Pose2 wp;
    if (wheel.at(nodes[e.node_id].stamp, &wp)) {
      const Pose2& t = truth_node[e.node_id];
      drift_before_m = std::max(drift_before_m, std::hypot(wp.x - t.x, wp.y - t.y));
      drift_before_deg = std::max(drift_before_deg, std::abs(deg(wrapAngle(wp.yaw - t.yaw))));
    }
    if (node_path.count(e.node_id) && node_path[e.node_id] > total_path - 20.0 && em <= 0.2 && ed <= 1.0) final_loop = 1;
  }

  // The exported map: area, walls.
  const OccupancyGrid2D map = slam.exportMap();
  size_t known = 0;
  for (int8_t v : map.data) known += v >= 0 ? 1 : 0;
  const double area = known * map.resolution * map.resolution;
  if (!map_out.empty()) writeMapServer(map, map_out, "bench_slam " + w.name);
  std::ostringstream wall_json;
  double wall_err_max = 0;
  int walls_measured = 0;
  wall_json << "[";
  for (size_t k = 0; k < walls.size(); ++k) {
    const Face a = face(w, walls[k][0], walls[k][1]), b = face(w, walls[k][2], walls[k][3]);
    const double truth_d = std::abs((b.p0 - a.p0).dot(a.n));
    double oa = 0, ob = 0;
    int na = 0, nb = 0;
    const bool ok = faceOffset(map, start, a, &oa, &na) && faceOffset(map, start, b, &ob, &nb);
    double meas = NAN, pct = NAN;
    if (ok) {
      meas = std::abs(((b.p0 + ob * b.n) - (a.p0 + oa * a.n)).dot(a.n));
      pct = 100.0 * std::abs(meas - truth_d) / truth_d;
      wall_err_max = std::max(wall_err_max, pct);
      ++walls_measured;
    } else {
      wall_err_max = INFINITY;
    }
    wall_json << (k ? "," : "") << "{\"faces\":[" << walls[k][0] << "," << walls[k][1] << "," << walls[k][2] << ","
              << walls[k][3] << "],\"truth_m\":" << num(truth_d, 6) << ",\"map_m\":" << num(meas, 6)
              << ",\"err_pct\":" << num(pct, 4) << ",\"cells\":[" << na << "," << nb << "]}";
  }
  wall_json << "]";

  std::vector<double> cpu = scan_cpu;
  std::sort(cpu.begin(), cpu.end());
  double cpu_mean = 0;
  for (double v : cpu) cpu_mean += v;
  cpu_mean = cpu.empty() ? 0 : cpu_mean / cpu.size();
  const slam::SlamStats st = slam.stats();
  mem_peak = std::max(mem_peak, st.memory_bytes);
  rusage ru;
  getrusage(RUSAGE_SELF, &ru);

  // Stand-still: CPU per scan and memory in the first and the last fifth.
  double cpu_first = 0, cpu_last = 0;
  size_t mem_first = 0, mem_last = 0;
  if (!scan_cpu.empty()) {
    const size_t q = std::max<size_t>(1, scan_cpu.size() / 5);
    for (size_t k = 0; k < q; ++k) cpu_first += scan_cpu[k], cpu_last += scan_cpu[scan_cpu.size() - 1 - k];
    cpu_first /= q, cpu_last /= q;
  }
  if (!mem_series.empty()) mem_first = mem_series.front().second, mem_last = mem_series.back().second;

  auto method = [&](const char* name, const Score& s) {
    std::printf("  %-10s ATE RMS %7.2f cm  max %7.2f cm  yaw RMS %6.3f deg  relations %.4f m / %.3f deg  (%d poses)\n",
                name, 100 * s.ate_rms, 100 * s.ate_max, deg(s.rot_rms), s.rel_m, s.rel_deg, s.n);
  };
  std::printf("%s seed %llu: %.1f m in %.1f s sim, %zu nodes, %zu scans\n", w.name.c_str(),
              static_cast<unsigned long long>(seed), total_path, sim_duration, nodes.size(), scan_cpu.size());
  method("wheel", sw);
  method("navodom", sn);
  method("slam", ss);
  std::printf("  loops %zu accepted, %d false (worst %.3f m / %.3f deg), final loop %s; wheel drift %.2f m / %.1f deg\n",
              loops.size(), loops_false, max_loop_err_m, max_loop_err_deg, final_loop ? "closed" : "OPEN",
              wheel_drift_m, wheel_drift_deg);
  std::printf("  CPU %.2f ms/scan (p99 %.2f), real-time factor %.1f on one core, memory peak %.1f MB for %.0f m^2\n",
              cpu_mean, cpu.empty() ? 0.0 : cpu[cpu.size() * 99 / 100], sim_duration / std::max(1e-9, slam_cpu),
              mem_peak / 1e6, area);
  if (sim.collisions()) std::printf("  WARNING: %llu collisions on the route\n", static_cast<unsigned long long>(sim.collisions()));
  if (refused) std::printf("  %llu scans refused, first: %s\n", static_cast<unsigned long long>(refused), first_refusal.c_str());

  std::ostringstream js;
  js << "{\"world\":\"" << w.name << "\",\"seed\":" << seed << ",\"path_m\":" << num(total_path)
     << ",\"sim_s\":" << num(sim_duration) << ",\"nodes\":" << nodes.size() << ",\"scans\":" << scan_cpu.size();
  auto put = [&](const char* p, const Score& s) {
    js << ",\"" << p << "_ate_rms_cm\":" << num(100 * s.ate_rms) << ",\"" << p << "_ate_max_cm\":" << num(100 * s.ate_max)
       << ",\"" << p << "_rot_rms_deg\":" << num(deg(s.rot_rms)) << ",\"" << p << "_rel_m\":" << num(s.rel_m)
       << ",\"" << p << "_rel_deg\":" << num(s.rel_deg) << ",\"" << p << "_poses\":" << s.n;
  };
  put("wheel", sw);
  put("navodom", sn);
  put("slam", ss);
  js << ",\"relations\":" << rel.size() << ",\"loops_accepted\":" << loops.size() << ",\"loops_false\":" << loops_false
     << ",\"loop_err_max_m\":" << num(max_loop_err_m) << ",\"loop_err_max_deg\":" << num(max_loop_err_deg)
     << ",\"final_loop_closed\":" << final_loop << ",\"drift_before_loop_m\":" << num(drift_before_m)
     << ",\"drift_before_loop_deg\":" << num(drift_before_deg) << ",\"drift_corrected_m\":" << num(drift_corrected_m)
     << ",\"drift_corrected_deg\":" << num(drift_corrected_deg) << ",\"wheel_drift_m\":" << num(wheel_drift_m)
     << ",\"wheel_drift_deg\":" << num(wheel_drift_deg) << ",\"loop_searches\":" << st.loop_searches
     << ",\"loop_candidates\":" << st.loop_candidates << ",\"loops_rejected\":" << st.loops_rejected
     << ",\"optimizations\":" << st.optimizations << ",\"walls\":" << wall_json.str()
     << ",\"wall_err_pct_max\":" << num(walls_measured ? wall_err_max : NAN) << ",\"walls_measured\":" << walls_measured
     << ",\"cpu_ms_per_scan\":" << num(cpu_mean) << ",\"cpu_ms_p99\":" << num(cpu.empty() ? 0.0 : cpu[cpu.size() * 99 / 100])
     << ",\"cpu_ms_max\":" << num(cpu.empty() ? 0.0 : cpu.back()) << ",\"slam_cpu_s\":" << num(slam_cpu)
     << ",\"realtime_factor_one_core\":" << num(sim_duration / std::max(1e-9, slam_cpu))
     << ",\"memory_mb_peak\":" << num(mem_peak / 1e6) << ",\"area_m2\":" << num(area)
     << ",\"memory_mb_per_100m2\":" << num(area > 0 ? mem_peak / 1e6 / (area / 100) : NAN)
     << ",\"process_max_rss_mb\":" << num(ru.ru_maxrss / 1024.0) << ",\"refused\":" << refused
     << ",\"collisions\":" << sim.collisions()
     << ",\"standstill_cpu_first_ms\":" << num(cpu_first) << ",\"standstill_cpu_last_ms\":" << num(cpu_last)
     << ",\"standstill_mem_first_mb\":" << num(mem_first / 1e6) << ",\"standstill_mem_last_mb\":" << num(mem_last / 1e6)
     << ",\"eval_times\":[";
  for (size_t k = 0; k < times.size(); ++k) js << (k ? "," : "") << num(times[k], 10);
  js << "],\"eval_truth\":[";
  for (size_t k = 0; k < truth_map.size(); ++k)
    js << (k ? "," : "") << "[" << num(truth_map[k].x, 7) << "," << num(truth_map[k].y, 7) << ","
       << num(truth_map[k].yaw, 7) << "]";
  js << "],\"eval_relations\":[";
  for (size_t k = 0; k < rel.size(); ++k) js << (k ? "," : "") << "[" << rel[k].i << "," << rel[k].j << "]";
  js << "]}";
  std::cout << js.str() << std::endl;
  return 0;
}
