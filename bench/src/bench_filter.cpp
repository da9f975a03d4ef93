// bench_filter: the filter chain on a deskewed VLP-32C revolution, and its
// voxel / SOR stages against pcl::VoxelGrid / pcl::StatisticalOutlierRemoval
// on the same points (same binary, same run). Writes the points (x y z
// float32) for the Open3D peer when --dump FILE is given. Prints one JSON line.
//
// The revolution: the exact VLP-32C firing model (config/sensors/vlp32c.yaml)
// in a 10 x 5 x 2.8 m room with furniture, the robot driving at 0.5 m/s with
// the gimbal sweeping at 30 deg/s; the robot's own boxes are in the scene (the
// self-filter's work), 0.3 % of the beams return spurious points (the outlier
// filters' work). Points are deskewed into the world frame.
#include "robobim/common/file_io.h"
#include "robobim/common/point_types.h"
#include "robobim/common/robot_model.h"
#include "robobim/filtering/filter_chain.h"
#include "robobim/filtering/outlier_removal.h"
#include "robobim/filtering/voxel_grid.h"
#include "robobim/quality/scan_model.h"
#include "robobim/sim/simulator.h"
#include "robobim/common/pose_buffer.h"

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <sstream>

#include <time.h>

using namespace robobim;
using Clock = std::chrono::steady_clock;

namespace {
double ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }
// CPU time of this thread [ms]: the machine is shared, so wall-clock medians
// include time the scheduler gave to other processes; this does not.
double cpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  std::string dump, input, source_kind = "sim";
  int runs = 30;
  double leaf = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--dump" && i + 1 < argc) dump = argv[++i];
    else if (a == "--input" && i + 1 < argc) input = argv[++i];  // x y z intensity ring time float rows (binary)
    else if (a == "--runs" && i + 1 < argc) runs = std::max(3, std::atoi(argv[++i]));
    else if (a == "--leaf" && i + 1 < argc) leaf = std::atof(argv[++i]);
    else if (a == "--source" && i + 1 < argc) source_kind = argv[++i];  // sim | synthetic
    else {
      std::cerr << "usage: bench_filter [--source sim|synthetic] [--dump FILE] [--input FILE] [--runs N] [--leaf M]\n";
      return 2;
    }
  }
  const std::string src = ROBOBIM_SOURCE_DIR;
  const RobotModel robot = RobotModel::loadDefault(src);
  const quality::LidarModel lidar = quality::LidarModel::load(src + "/config/sensors/vlp32c.yaml");
  quality::ScanModelParams smp;
  const quality::ScanModel model(lidar, robot, smp);

  // Robot pose over the revolution: 0.5 m/s along x, gimbal 30 deg/s in +/-60 deg.
  quality::GimbalMotion g;
  g.rate = 0.5236;
  g.phase = 0.3;
  const double t0 = 0.0;
  auto base = [&](double t) {
    Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
    b.translation() = Eigen::Vector3d(0.5 * t, 0.0, 0.0);
    return b;
  };
  filtering::Cloud cloud;
  std::string source = "synthetic VLP-32C revolution (exact firing model), box room with furniture";
  filtering::CloudContext ctx;
  if (input.empty() && source_kind == "sim") {
    // A revolution of the simulator (module sim: its own VLP-32C model, range
    // noise, gimbal control loop) in the single_room world, the robot driving
    // at 0.5 m/s with the gimbal sweeping +/-60 deg at 30 deg/s; deskewed into
    // the world frame with the true LiDAR pose at every point's time (what
    // the deskew module does with estimated poses).
    sim::SimConfig cfg;
    cfg.world = src + "/config/worlds/single_room.yaml";
    cfg.setDefaults(src);
    cfg.nav_lidar = false;
    cfg.imu = false;
    sim::Simulator simulator(cfg);
    std::vector<sim::VelodyneCloud> clouds;
    sim::SimOutputs outs;
    outs.velodyne = [&](const sim::VelodyneCloud& c) { clouds.push_back(c); };
    simulator.setOutputs(outs);
    std::map<std::string, PoseBuffer> link_poses;
    std::vector<std::string> links = robot.selfFilterLinks();
    if (std::find(links.begin(), links.end(), "velodyne") == links.end()) links.push_back("velodyne");
    for (const auto& l : links) link_poses.emplace(l, PoseBuffer(0.01, 20000));
    sim::GimbalCommandData gc;
    gc.mode = sim::GimbalCommandData::SWEEP;
    gc.sweep_min = -1.0472;
    gc.sweep_max = 1.0472;
    gc.sweep_rate = 0.5236;
    gc.arm = true;
    const double t_end = simulator.time() + 2.05;
    while (simulator.time() < t_end) {
      simulator.commandVelocity(0.5, 0.0);
      simulator.commandGimbal(gc);
      gc.arm = false;
      const double until = simulator.time() + 0.05;
      while (simulator.time() < until) {
        simulator.step();
        for (const auto& l : links) link_poses.at(l).add(simulator.time(), simulator.trueLinkPose(l));
      }
    }
    const sim::VelodyneCloud* rev = nullptr;
    for (const auto& c : clouds)
      if (c.true_time + 0.1 < simulator.time()) rev = &c;  // the last complete revolution
    if (!rev) {
      std::cerr << "bench_filter: the simulator gave no revolution\n";
      return 1;
    }
    const double t_rev = rev->true_time;
    for (const auto& p : rev->points) {
      Eigen::Isometry3d T;
      if (link_poses.at("velodyne").lookup(t_rev + p.time, &T) != InterpStatus::Ok) continue;
      const Eigen::Vector3d w = T * Eigen::Vector3d(p.x, p.y, p.z);
      filtering::Point q;
      q.x = float(w.x()), q.y = float(w.y()), q.z = float(w.z());
      q.intensity = p.intensity;
      q.ring = p.ring;
      q.time = p.time;
      cloud.push_back(q);
    }
    for (const auto& l : links) {
      filtering::PoseTrack t;
      for (int k = 0; k < 5; ++k) {
        Eigen::Isometry3d T;
        if (link_poses.at(l).lookup(t_rev + 0.025 * k, &T) == InterpStatus::Ok) t.add(0.025 * k, T);
      }
      if (l == "velodyne") ctx.sensor = t;
      ctx.links[l] = t;  // the LiDAR's own housing is one of the self-filter links
    }
    source = "simulator revolution (single_room, 0.5 m/s, gimbal +/-60 deg at 30 deg/s), deskewed with true poses";
  } else if (input.empty()) {
    quality::BoxRoom room;
    room.obstacles.push_back(Eigen::AlignedBox3d(Eigen::Vector3d(3, 1.2, 0), Eigen::Vector3d(4.2, 2.0, 0.75)));
    room.obstacles.push_back(Eigen::AlignedBox3d(Eigen::Vector3d(-2, -2.4, 0), Eigen::Vector3d(-0.8, -1.8, 1.9)));
    room.obstacles.push_back(Eigen::AlignedBox3d(Eigen::Vector3d(5.5, -0.6, 0), Eigen::Vector3d(5.9, -0.2, 1.1)));
    // The robot's chassis and payload bay (at t0; it moves 5 cm in the revolution).
    for (const char* link : {"chassis_link", "payload_bay_link"}) {
      const auto s = robot.collisionShapes(link)[0];
      const Eigen::Vector3d c = (robot.linkPose(link) * s.origin).translation();
      room.obstacles.push_back(Eigen::AlignedBox3d(c - 0.5 * s.size, c + 0.5 * s.size));
    }
    cloud = quality::synthesizeRevolution(
        lidar, room, [&](double t) { return base(t) * model.baseToSensor(g.angleAt(t)); }, t0, lidar.range_noise_sigma, 11);
    // Spurious returns (dust, edges): 0.3 % of the beams.
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> ux(-3, 7), uy(-2.5, 2.5), uz(0, 2.8);
    const size_t n_spurious = cloud.size() * 3 / 1000;
    for (size_t i = 0; i < n_spurious; ++i) {
      filtering::Point p;
      p.x = ux(rng), p.y = uy(rng), p.z = uz(rng);
      p.intensity = 5;
      p.ring = static_cast<std::uint16_t>(i % 32);
      p.time = 0.1f * static_cast<float>(i) / static_cast<float>(n_spurious);
      cloud.insert(cloud.begin() + static_cast<long>((i * 997) % cloud.size()), p);
    }
    for (const auto& link : robot.selfFilterLinks()) {
      filtering::PoseTrack t;
      for (int k = 0; k < 5; ++k) t.add(0.025 * k, base(0.025 * k) * robot.linkPose(link, g.angleAt(0.025 * k)));
      ctx.links[link] = t;
    }
    for (int k = 0; k < 5; ++k) ctx.sensor.add(0.025 * k, base(0.025 * k) * model.baseToSensor(g.angleAt(0.025 * k)));
  } else {
    // A recorded revolution (x y z intensity ring time as float32 x 6), e.g. from the simulator.
    std::ifstream in(input, std::ios::binary);
    if (!in) {
      std::cerr << "bench_filter: cannot open " << input << "\n";
      return 1;
    }
    float row[6];
    while (in.read(reinterpret_cast<char*>(row), sizeof(row))) {
      filtering::Point p;
      p.x = row[0], p.y = row[1], p.z = row[2], p.intensity = row[3];
      p.ring = static_cast<std::uint16_t>(row[4]);
      p.time = row[5];
      cloud.push_back(p);
    }
    source = input;
  }

  std::string chain_yaml = readFile(src + "/config/filter.yaml");
  auto configs = filtering::parseChainYaml(chain_yaml);
  if (!input.empty())  // no robot poses for a recorded cloud: drop the stages that need them
    configs.erase(std::remove_if(configs.begin(), configs.end(), [](const filtering::StageConfig& c) {
                    return c.type == "self_filter" || c.type == "range";
                  }), configs.end());
  double voxel_leaf = 0.02;
  for (auto& c : configs)
    if (c.type == "voxel_grid") {
      if (leaf > 0) c.params["leaf_size"] = filtering::ParamValue::num(leaf);
      if (c.params.count("leaf_size")) voxel_leaf = c.params.at("leaf_size").number;
    }
  filtering::FilterChain chain;
  chain.configure(configs, &robot);

  // Full chain.
  filtering::Cloud out;
  std::vector<double> chain_ms, chain_cpu_ms;
  std::vector<std::vector<double>> stage_ms(chain.size());
  for (int r = 0; r < runs; ++r) {
    const double c = cpuMs();
    const auto a = Clock::now();
    chain.apply(cloud, ctx, &out);
    chain_ms.push_back(ms(a, Clock::now()));
    chain_cpu_ms.push_back(cpuMs() - c);
    for (size_t s = 0; s < chain.size(); ++s) stage_ms[s].push_back(chain.lastStats()[s].milliseconds);
  }
  const auto stats = chain.lastStats();

  // Voxel stage alone vs pcl::VoxelGrid<PointXYZIRT> (downsample_all_data: all fields) on the same points.
  pcl::PointCloud<PointXYZIRT>::Ptr pc(new pcl::PointCloud<PointXYZIRT>);
  pcl::PointCloud<pcl::PointXYZ>::Ptr pxyz(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : cloud) {
    PointXYZIRT q;
    q.x = p.x, q.y = p.y, q.z = p.z, q.intensity = p.intensity, q.ring = p.ring, q.time = p.time;
    pc->push_back(q);
    pxyz->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  }
  filtering::VoxelGrid vg(filtering::VoxelGridParams{voxel_leaf, filtering::VoxelMode::Centroid, 1});
  pcl::VoxelGrid<PointXYZIRT> pvg;
  pvg.setLeafSize(float(voxel_leaf), float(voxel_leaf), float(voxel_leaf));
  pvg.setInputCloud(pc);
  filtering::Cloud vout;
  pcl::PointCloud<PointXYZIRT> pvout;
  std::vector<double> voxel_ms, pcl_voxel_ms, voxel_cpu_ms, pcl_voxel_cpu_ms;
  for (int r = 0; r < runs; ++r) {  // interleaved: both see the same machine load
    double c = cpuMs();
    auto a = Clock::now();
    vg.filter(cloud, &vout);
    voxel_ms.push_back(ms(a, Clock::now()));
    voxel_cpu_ms.push_back(cpuMs() - c);
    c = cpuMs();
    a = Clock::now();
    pvg.filter(pvout);
    pcl_voxel_ms.push_back(ms(a, Clock::now()));
    pcl_voxel_cpu_ms.push_back(cpuMs() - c);
  }
  // SOR stage vs pcl::StatisticalOutlierRemoval on the voxelised points.
  filtering::StatisticalOutlierParams sp{8, 2.0, 0};
  for (const auto& c : configs)
    if (c.type == "statistical_outlier") {
      if (c.params.count("mean_k")) sp.mean_k = static_cast<unsigned>(c.params.at("mean_k").number);
      if (c.params.count("stddev_mul")) sp.stddev_mul = c.params.at("stddev_mul").number;
    }
  filtering::StatisticalOutlierRemoval sor(sp);
  pcl::PointCloud<pcl::PointXYZ>::Ptr vxyz(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : vout) vxyz->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> psor;
  psor.setMeanK(static_cast<int>(sp.mean_k));
  psor.setStddevMulThresh(sp.stddev_mul);
  psor.setInputCloud(vxyz);
  filtering::Cloud sout;
  pcl::PointCloud<pcl::PointXYZ> psout;
  std::vector<double> sor_ms, pcl_sor_ms;
  const int sor_runs = std::max(3, runs / 3);
  for (int r = 0; r < sor_runs; ++r) {
    auto a = Clock::now();
    sor.filter(vout, &sout);
    sor_ms.push_back(ms(a, Clock::now()));
    a = Clock::now();
    psor.filter(psout);
    pcl_sor_ms.push_back(ms(a, Clock::now()));
  }
  if (!dump.empty()) {
    std::ofstream f(dump, std::ios::binary);
    for (const auto& p : cloud) {
      const float xyz[3] = {p.x, p.y, p.z};
      f.write(reinterpret_cast<const char*>(xyz), sizeof(xyz));
    }
  }

  std::printf("input: %s\n%zu points, %d runs (median ms)\n", source.c_str(), cloud.size(), runs);
  std::printf("%-28s %10s %10s %10s\n", "stage", "in", "out", "ms");
  for (size_t s = 0; s < stats.size(); ++s)
    std::printf("%-28s %10zu %10zu %10.3f\n", (stats[s].name + " (" + stats[s].type + ")").c_str(), stats[s].points_in,
                stats[s].points_out, median(stage_ms[s]));
  std::printf("%-28s %10zu %10zu %10.3f\n", "full chain", cloud.size(), out.size(), median(chain_ms));
  std::printf("%-28s %10s %10s %10.3f\n", "full chain, thread CPU", "", "", median(chain_cpu_ms));
  std::printf("voxel %.3f m: ours %.3f ms (%zu voxels), pcl::VoxelGrid %.3f ms (%zu); thread CPU %.3f vs %.3f ms\n",
              voxel_leaf, median(voxel_ms), vout.size(), median(pcl_voxel_ms), pvout.size(), median(voxel_cpu_ms),
              median(pcl_voxel_cpu_ms));
  std::printf("SOR k=%u: ours %.3f ms (%zu kept), pcl %.3f ms (%zu kept)\n", sp.mean_k, median(sor_ms), sout.size(),
              median(pcl_sor_ms), psout.size());
  std::printf("{\"source\": \"%s\", \"points\": %zu, \"points_out\": %zu, \"chain_ms\": %.4f, \"voxel_ms\": %.4f, \"pcl_voxel_ms\": %.4f, "
              "\"voxel_speedup_vs_pcl\": %.3f, \"sor_ms\": %.4f, \"pcl_sor_ms\": %.4f, \"sor_speedup_vs_pcl\": %.3f, "
              "\"voxel_leaf\": %.4f, \"voxels\": %zu, \"pcl_voxels\": %zu, \"sor_kept\": %zu, \"pcl_sor_kept\": %zu, "
              "\"chain_cpu_ms\": %.4f, \"voxel_cpu_ms\": %.4f, \"pcl_voxel_cpu_ms\": %.4f, \"voxel_cpu_speedup_vs_pcl\": %.3f}\n",
              source_kind.c_str(), cloud.size(), out.size(), median(chain_ms), median(voxel_ms), median(pcl_voxel_ms),
              median(pcl_voxel_ms) / median(voxel_ms), median(sor_ms), median(pcl_sor_ms),
              median(pcl_sor_ms) / median(sor_ms), voxel_leaf, vout.size(), pvout.size(), sout.size(), psout.size(),
              median(chain_cpu_ms), median(voxel_cpu_ms), median(pcl_voxel_cpu_ms),
              median(pcl_voxel_cpu_ms) / median(voxel_cpu_ms));
  return 0;
}
