// Calibration benchmark driver (synthetic drives): for each seed, true mounts
// a few cm / degrees off the URDF, a figure-eight drive with gimbal holds,
// the calibration, and its errors against the truth (expressed in the same
// gauge for the gimbal pitch / zero offset pair, see docs/calibration.md).
// Writes one JSON line per seed and, with --dump DIR, the pose streams that
// bench/calibration feeds to OpenCV's calibrateHandEye. With --sim N it
// also runs N calibration drives of the simulator core through the real
// front-ends (runSimulatedCalibrationDrive, slow) and prints one JSON line
// per drive with "source": "sim".
#include "robobim/calibration/calibrator.h"
#include "robobim/calibration/geometry.h"
#include "robobim/calibration/hand_eye.h"
#include "robobim/calibration/sim_drive.h"
#include "robobim/calibration/synthetic.h"
#include "robobim/calibration/wheel_model.h"
#include "robobim/common/robot_model.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <cstdint>
#include <ctime>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

using namespace robobim;
using namespace robobim::calibration;

namespace {

void usage() {
  std::cout << "Usage: bench_calibration [--seeds N] [--first-seed K] [--duration S] [--no-ground-plane]\n"
               "                         [--motion figure8|straight|rotation|left] [--sweep]\n"
               "                         [--stride S] [--interval S] [--threads N]\n"
               "                         [--dump DIR] [--verbose]\n"
               "                         [--sim N] [--sim-duration S] [--sim-true-mounts FILE|perturbed]\n"
               "  --seeds 0 with --sim N runs the simulator drives only.\n";
}

double deg(double r) { return r * 180.0 / M_PI; }

// CPU time of this process [s]: the calibrate() call runs on this thread
// (threads = 1 unless --threads), and the machine is shared, so wall time
// alone says little.
double processCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Pose streams for OpenCV: wheel pose (odom) and sensor pose at the same
// stamps, the wheel interpolated at the sensor stamp as a user would do
// without knowing time offsets or intrinsics. Lines: t, then 12 numbers
// (R row-major, t) of the wheel pose, then 12 of the sensor pose.
void dumpStream(const std::string& path, const CalibrationData& d, const std::vector<OdometrySample>& s,
                const std::vector<int>& keep, const std::string& header, double nominal_track) {
  const WheelOdometryModel w(d.wheel, nominal_track);
  std::ofstream f(path);
  f << "# " << header << "\n";
  f.precision(12);
  for (int k : keep) {
    const Eigen::Isometry3d W = poseFromPlanar(w.poseAt(s[k].stamp, Eigen::Vector3d::Ones()));
    f << s[k].stamp;
    for (const Eigen::Isometry3d* T : {&W, &s[k].pose}) {
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) f << " " << T->linear()(r, c);
      for (int r = 0; r < 3; ++r) f << " " << T->translation()[r];
    }
    f << "\n";
  }
}

// The pose streams of one drive for OpenCV (bench/calibration_opencv.py):
// PREFIX_nav.txt and PREFIX_lidar_<hold deg>.txt, one sample every
// `interval` s; a gimbal-LiDAR sample is kept for a hold when the encoder
// read that hold (+-0.003 rad) within 0.6 s of it.
void dumpStreams(const std::string& prefix, const CalibrationData& data, const SensorGeometry& g,
                 const CalibrationParameters& truth, const CalibrationParameters& ours,
                 const std::vector<double>& true_angles, double interval) {
  auto pick = [&](const std::vector<OdometrySample>& s, double gap, const std::function<bool(size_t)>& ok) {
    std::vector<int> keep;
    double last = -1e9;
    for (size_t k = 0; k < s.size(); ++k)
      if (s[k].stamp >= last + gap && ok(k)) keep.push_back(static_cast<int>(k)), last = s[k].stamp;
    return keep;
  };
  auto pose12 = [](const Eigen::Isometry3d& T) {
    std::ostringstream s;
    s.precision(12);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) s << " " << T.linear()(r, c);
    for (int r = 0; r < 3; ++r) s << " " << T.translation()[r];
    return s.str();
  };
  if (!data.nav.empty())
    dumpStream(prefix + "_nav.txt", data, data.nav, pick(data.nav, interval, [](size_t) { return true; }),
               "nav truth" + pose12(g.navPose(truth)) + " ours" + pose12(g.navPose(ours)), g.wheel_track);
  if (data.lidar.empty()) return;
  // One stream per gimbal hold (OpenCV solves for one fixed X): the sweeps
  // during which the encoder stayed still (+-0.003 rad over +-0.6 s) near the
  // hold's expected reading (true angle + zero offset, +-0.05 rad: the
  // simulator's controller holds the reading, the synthetic drive the true
  // angle); the hold's reading is the median of those sweeps' readings.
  for (double h : true_angles) {
    const double expected = h + truth.gimbal_zero_offset;
    std::vector<double> readings;
    auto ok = [&](size_t k) {
      const double tt = data.lidar[k].stamp - truth.time_offset_lidar;
      double lo = 1e9, hi = -1e9, sum = 0;
      int n = 0;
      for (const auto& s : data.gimbal) {
        if (std::abs(s.stamp - truth.time_offset_gimbal - tt) >= 0.6) continue;
        lo = std::min(lo, s.angle), hi = std::max(hi, s.angle), sum += s.angle, ++n;
      }
      if (n == 0 || hi - lo > 0.006 || std::abs(sum / n - expected) > 0.05) return false;
      readings.push_back(sum / n);
      return true;
    };
    const std::vector<int> keep = pick(data.lidar, interval, ok);
    if (keep.empty()) continue;
    std::nth_element(readings.begin(), readings.begin() + readings.size() / 2, readings.end());
    const double reading = readings[readings.size() / 2];
    std::ostringstream name;
    name << prefix << "_lidar_" << std::lround(deg(h)) << ".txt";
    dumpStream(name.str(), data, data.lidar, keep,
               "lidar truth" + pose12(g.lidarPose(truth, reading)) + " ours" + pose12(g.lidarPose(ours, reading)),
               g.wheel_track);
  }
}

// One JSON line of a calibration result against the truth: per parameter
// the error (display units), sigma, observability and whether it was held
// at the prior (URDF) value; then the summary of compareWithTruth (the
// gimbal in the calibration's gauge) and the x/y of gimbal_base.
std::string resultJson(const std::string& source, int seed, double duration, const CalibrationResult& r,
                       const CalibrationParameters& truth, const CalibrationParameters& nominal,
                       const SensorGeometry& g, const std::vector<double>& true_angles, double cpu_s) {
  const int held = gimbalGaugeCoordinate(g, nominal.gimbal_base);
  CalibrationParameters t = truth;
  const GimbalSplit eq = equivalentGimbalGauge(truth.gimbal_base, truth.gimbal_zero_offset, g,
                                               nominal.gimbal_base, held);
  if (eq.ok) {
    t.gimbal_base = eq.gimbal_base;
    t.gimbal_zero_offset = eq.zero_offset;
  }
  const Eigen::VectorXd tv = t.toVector(), ev = r.params.toVector(), nv = nominal.toVector();
  const TruthErrors e = compareWithTruth(r, truth, nominal, g, true_angles);
  std::ostringstream js;
  js.precision(6);
  js << "{\"source\": \"" << source << "\", \"seed\": " << seed << ", \"runtime_s\": " << r.runtime
     << ", \"cpu_s\": " << cpu_s << ", \"duration_s\": " << duration;
  for (int p = 0; p < kNumParams; ++p) {
    js << ", \"" << paramName(p) << "\": {\"err\": " << toDisplayUnit(p, ev[p] - tv[p])
       << ", \"sigma\": " << toDisplayUnit(p, r.estimates[p].sigma)
       << ", \"observable\": " << (r.estimates[p].observable ? "true" : "false")
       << ", \"held_at_prior\": " << (std::abs(ev[p] - nv[p]) <= 1e-12 ? "true" : "false") << "}";
  }
  js << ", \"nav_xy_err_mm\": " << e.nav_xy_mm << ", \"nav_yaw_err_deg\": " << e.nav_yaw_deg
     << ", \"gimbal_xy_err_mm\": "
     << 1e3 * (r.params.gimbal_base.translation().head<2>() - t.gimbal_base.translation().head<2>()).norm()
     << ", \"gimbal_z_err_mm\": "
     << 1e3 * std::abs(r.params.gimbal_base.translation().z() - t.gimbal_base.translation().z())
     << ", \"gimbal_xyz_err_mm\": " << e.gimbal_xyz_mm << ", \"gimbal_yaw_err_deg\": " << e.gimbal_yaw_deg
     << ", \"lidar_rollpitch_err_deg\": " << e.lidar_rollpitch_deg << ", \"lidar_xyz_err_mm\": " << e.lidar_xyz_mm
     << ", \"gimbal_zero_err_deg\": " << e.gimbal_zero_deg << ", \"time_offset_err_ms\": " << e.time_offset_ms
     << ", \"wheel_err_pct\": " << e.wheel_pct;
  js << ", \"unobservable\": [";
  for (size_t k = 0; k < r.unobservable_directions.size(); ++k)
    js << (k ? ", " : "") << "\"" << r.unobservable_directions[k] << "\"";
  js << "], \"drive_ok\": " << (r.drive_ok ? "true" : "false") << ", \"iterations\": " << r.iterations << "}";
  return js.str();
}

// A true_mounts file (docs/interfaces.md) of these parameters, for the simulator.
void writeTrueMounts(const std::string& path, const CalibrationParameters& p) {
  const Eigen::VectorXd v = p.toVector();
  std::ofstream f(path);
  f.precision(12);
  f << "nav_laser: {xyz: [" << v[kNavX] << ", " << v[kNavY] << ", " << v[kNavZ] << "], rpy: [" << v[kNavRoll]
    << ", " << v[kNavPitch] << ", " << v[kNavYaw] << "]}\n";
  f << "gimbal_base: {xyz: [" << v[kGimbalX] << ", " << v[kGimbalY] << ", " << v[kGimbalZ] << "], rpy: ["
    << v[kGimbalRoll] << ", " << v[kGimbalPitch] << ", " << v[kGimbalYaw] << "]}\n";
  f << "gimbal_zero_offset: " << v[kGimbalZeroOffset] << "\n";
  f << "time_offsets: {nav_scan: " << v[kTimeOffsetNavScan] << ", velodyne_points: " << v[kTimeOffsetLidar]
    << ", gimbal: " << v[kTimeOffsetGimbal] << "}\n";
  f << "wheel: {left_radius_scale: " << v[kLeftRadiusScale] << ", right_radius_scale: " << v[kRightRadiusScale]
    << ", track_scale: " << v[kTrackScale] << "}\n";
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 10, first = 1;
  double duration = 180;
  bool ground = true, verbose = false, sweep = false;
  std::string dump, motion = "figure8";
  int sim_runs = 0;
  double sim_duration = 90;
  std::string sim_true_mounts = std::string(ROBOBIM_SOURCE_DIR) + "/config/calibration/true_mounts_example.yaml";
  CalibrationOptions base_opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--seeds") seeds = std::stoi(next());
    else if (a == "--first-seed") first = std::stoi(next());
    else if (a == "--duration") duration = std::stod(next());
    else if (a == "--no-ground-plane") ground = false;
    else if (a == "--motion") motion = next();
    else if (a == "--sweep") sweep = true;
    else if (a == "--dump") dump = next();
    else if (a == "--verbose") verbose = true;
    else if (a == "--sim") sim_runs = std::stoi(next());
    else if (a == "--sim-duration") sim_duration = std::stod(next());
    else if (a == "--sim-true-mounts") sim_true_mounts = next();
    else if (a == "--stride") base_opt.stride = std::stod(next());
    else if (a == "--interval") base_opt.interval = std::stod(next());
    else if (a == "--threads") base_opt.threads = std::stoi(next());
    else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else {
      usage();
      return 2;
    }
  }
  const RobotModel model = RobotModel::loadDefault(ROBOBIM_SOURCE_DIR);
  const SensorGeometry g = SensorGeometry::fromRobotModel(model);
  const CalibrationParameters nominal = CalibrationParameters::fromRobotModel(model);

  for (int seed = first; seed < first + seeds; ++seed) {
    const CalibrationParameters truth = perturbedParameters(nominal, static_cast<uint32_t>(seed));
    SyntheticConfig cfg;
    cfg.seed = static_cast<uint32_t>(seed);
    cfg.duration = duration;
    cfg.sweep = sweep;
    cfg.ground_planes = ground;
    if (motion == "straight") cfg.motion = SyntheticMotion::StraightLine;
    else if (motion == "rotation") cfg.motion = SyntheticMotion::PureRotation;
    else if (motion == "left") cfg.motion = SyntheticMotion::LeftCircles;
    const CalibrationData data = generateSynthetic(cfg, g, truth);
    CalibrationOptions opt = base_opt;
    opt.use_ground_plane = ground;
    opt.verbose = verbose;
    const double cpu0 = processCpuSeconds();
    const CalibrationResult r = calibrate(data, g, nominal, opt);
    const double cpu = processCpuSeconds() - cpu0;

    std::cout << resultJson("synthetic", seed, duration, r, truth, nominal, g, cfg.gimbal_angles, cpu) << std::endl;
    if (verbose) {
      for (const auto& v : r.verdict) std::cerr << "  fix: " << v << "\n";
      for (const auto& v : r.notes) std::cerr << "  note: " << v << "\n";
      for (const auto& v : r.unobservable_directions) std::cerr << "  weak: " << v << "\n";
    }
    if (!dump.empty()) dumpStreams(dump + "/seed" + std::to_string(seed), data, g, truth, r.params, cfg.gimbal_angles, opt.interval);
  }
  // The simulator pipeline: a calibration drive through the real front-ends.
  for (int k = 0; k < sim_runs; ++k) {
    const int seed = first + k;
    SimDriveConfig sc;
    sc.package_dir = ROBOBIM_SOURCE_DIR;
    sc.duration = sim_duration;
    sc.seed = static_cast<uint64_t>(seed);
    sc.true_mounts = sim_true_mounts;
    if (sim_true_mounts == "perturbed") {
      std::ostringstream path;
      path << (dump.empty() ? std::string("/tmp") : dump) << "/sim_true_mounts_seed" << seed << ".yaml";
      writeTrueMounts(path.str(), perturbedParameters(nominal, static_cast<uint32_t>(seed)));
      sc.true_mounts = path.str();
    }
    FrontEndOptions fo;
    fo.ground_planes = ground;
    try {
      const SimDriveResult drive = runSimulatedCalibrationDrive(sc, fo);
      CalibrationOptions opt = base_opt;
      opt.use_ground_plane = ground;
      opt.verbose = verbose;
      const double cpu0 = processCpuSeconds();
      const CalibrationResult r = calibrate(drive.data, drive.geometry, drive.nominal, opt);
      const double cpu = processCpuSeconds() - cpu0;
      std::string js = resultJson("sim", seed, sim_duration, r, drive.truth, drive.nominal, drive.geometry,
                                  sc.gimbal_angles, cpu);
      std::ostringstream extra;
      extra.precision(6);
      extra << ", \"sim_wall_s\": " << drive.wall_time << ", \"distance_m\": " << drive.distance
            << ", \"scans_lost\": " << drive.stats.scans_lost << ", \"sweeps\": " << drive.stats.sweeps
            << ", \"floors\": " << drive.stats.floors << ", \"true_mounts\": \"" << sc.true_mounts << "\"}";
      js.pop_back();
      std::cout << js << extra.str() << std::endl;
      if (!dump.empty())
        dumpStreams(dump + "/sim" + std::to_string(seed), drive.data, drive.geometry, drive.truth, r.params,
                    sc.gimbal_angles, opt.interval);
      if (verbose) {
        for (const auto& v : r.verdict) std::cerr << "  fix: " << v << "\n";
        for (const auto& v : r.notes) std::cerr << "  note: " << v << "\n";
      }
    } catch (const std::exception& ex) {
      std::cout << "{\"source\": \"sim\", \"seed\": " << seed << ", \"error\": \"" << ex.what() << "\"}" << std::endl;
    }
  }
  return 0;
}
