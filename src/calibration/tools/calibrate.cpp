// robobim calibrate: extrinsic calibration of the nav LiDAR and the gimbal
// to the chassis (plus encoder zero, time offsets, wheel intrinsics) from a
// rosbag, or from a drive on the simulator core. Writes calibration.yaml and
// a calibrated copy of the URDF, and prints what was and was not observable.
#include "robobim/calibration/calibration_io.h"
#include "robobim/calibration/calibrator.h"
#include "robobim/calibration/frontend.h"
#include "robobim/calibration/sim_drive.h"
#include "robobim/common/cli_args.h"
#include "robobim/common/robot_model.h"
#include "robobim/ros/conversions.h"
#include "robobim/ros/point_cloud.h"

#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2/utils.h>

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>

using namespace robobim;
using namespace robobim::calibration;

namespace {

void usage(std::ostream& os) {
  os << "Usage: robobim calibrate (--bag FILE | --sim) --out DIR [options]\n"
        "\n"
        "Input (one of):\n"
        "  --bag FILE           rosbag with /wheel_odom, /nav_scan, /velodyne_points,\n"
        "                       /gimbal/joint_states (topics: --wheel-topic, --scan-topic,\n"
        "                       --cloud-topic, --gimbal-topic; --gimbal-joint NAME, default the\n"
        "                       URDF's). Stamps: header stamps, not bag time. Clouds need\n"
        "                       float32 x y z and a per-point 'time' field\n"
        "  --sim                drive the simulator core through a calibration manoeuvre\n"
        "                       (figure-eights, gimbal holds at 0 / -20 / +20 deg)\n"
        "    --world FILE       default config/worlds/calibration_bay.yaml\n"
        "    --true-mounts FILE the simulator's true mounts (default: nominal URDF); with\n"
        "                       --bag (a bag of calibration_drive.launch sim:=true) the\n"
        "                       errors against it are printed as with --sim\n"
        "    --duration S       seconds of driving (default 90)\n"
        "    --seed N           simulator noise seed (default 1)\n"
        "    --no-velodyne      wheels and nav LiDAR only\n"
        "Options:\n"
        "  --out DIR            output folder (calibration.yaml, robobim_calibrated.urdf)\n"
        "  --urdf FILE          nominal robot description (default: the package's)\n"
        "  --no-ground-plane    leave out the floor constraint (z, roll, pitch of the\n"
        "                       gimbal LiDAR then become unobservable and are flagged)\n"
        "  --no-time-offsets    do not estimate time offsets\n"
        "  --no-wheel           do not estimate wheel intrinsics\n"
        "  --init-only          closed-form initialisation only (no optimisation)\n"
        "  --verbose            solver progress\n"
        "Exit status: 0 written, 1 calibration failed (reason on stderr), 2 usage.\n";
}

std::string packageDir() {
#ifdef ROBOBIM_SOURCE_DIR
  return ROBOBIM_SOURCE_DIR;
#else
  return ".";
#endif
}

std::string fixed(double v, int prec) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

struct BagTopics {
  std::string wheel = "/wheel_odom", scan = "/nav_scan", cloud = "/velodyne_points",
              gimbal = "/gimbal/joint_states";
  std::string gimbal_joint;  // "" = the URDF's gimbal joint
};

// What the bag reader did with each stream (skipped messages are counted
// with the first reason, never fatal on their own).
struct BagCounts {
  int wheel = 0, scan = 0, cloud = 0, gimbal = 0;
  int skipped_wheel = 0, skipped_scan = 0, skipped_cloud = 0, skipped_gimbal = 0;
};

// Feeds the front-ends from a bag. Stamps are the messages' header stamps
// (the sensors' time, what the time offsets are relative to), never the bag
// (arrival) time; the bag's order is arrival order, each stream in its own
// stamp order. Messages that cannot be used are skipped and counted, with a
// warning naming the first reason; a missing stream is reported by main().
BagCounts readBag(const std::string& path, const BagTopics& topics, CalibrationFrontEnd* fe,
                  const std::string& nav_frame, const std::string& lidar_frame, std::ostream& log) {
  rosbag::Bag bag;
  bag.open(path, rosbag::bagmode::Read);  // throws rosbag::BagException naming the problem
  {
    // Which topics the bag has (for the error when one is missing).
    rosbag::View all(bag);
    std::map<std::string, std::string> types;
    for (const rosbag::ConnectionInfo* ci : all.getConnections()) types[ci->topic] = ci->datatype;
    log << "bag " << path << ": " << fixed(all.getEndTime().toSec() - all.getBeginTime().toSec(), 1)
        << " s, topics:";
    for (const auto& kv : types) log << " " << kv.first << " [" << kv.second << "]";
    log << "\n";
  }
  rosbag::View view(bag, rosbag::TopicQuery({topics.wheel, topics.scan, topics.cloud, topics.gimbal}));
  BagCounts n;
  auto warn = [&](int* count, const std::string& topic, const std::string& why) {
    if ((*count)++ == 0) log << "warning: " << topic << ": " << why << "; such messages are skipped\n";
  };
  std::vector<Eigen::Vector4f> pts;
  int gimbal_index = -1;
  bool warned_nav_frame = false, warned_lidar_frame = false;
  for (const rosbag::MessageInstance& m : view) {
    const std::string& topic = m.getTopic();
    if (topic == topics.wheel) {
      auto o = m.instantiate<nav_msgs::Odometry>();
      if (!o) {
        warn(&n.skipped_wheel, topic, "not nav_msgs/Odometry (" + m.getDataType() + ")");
      } else if (o->header.stamp.isZero()) {
        warn(&n.skipped_wheel, topic, "header.stamp is zero");
      } else {
        fe->addWheel(o->header.stamp.toSec(), o->pose.pose.position.x, o->pose.pose.position.y,
                     tf2::getYaw(o->pose.pose.orientation));
        ++n.wheel;
      }
    } else if (topic == topics.scan) {
      auto s = m.instantiate<sensor_msgs::LaserScan>();
      if (!s) {
        warn(&n.skipped_scan, topic, "not sensor_msgs/LaserScan (" + m.getDataType() + ")");
      } else if (s->header.stamp.isZero()) {
        warn(&n.skipped_scan, topic, "header.stamp is zero");
      } else {
        if (!warned_nav_frame && !nav_frame.empty() && s->header.frame_id != nav_frame) {
          warned_nav_frame = true;
          log << "warning: " << topic << " is in frame '" << s->header.frame_id << "', the URDF's nav LiDAR is '"
              << nav_frame << "' (calibrating it as " << nav_frame << ")\n";
        }
        LaserScan2D l;
        const std::string bad = ros_adapter::fromMsg(*s, &l);
        if (!bad.empty()) {
          warn(&n.skipped_scan, topic, bad);
        } else {
          fe->addNavScan(l);
          ++n.scan;
        }
      }
    } else if (topic == topics.cloud) {
      auto c = m.instantiate<sensor_msgs::PointCloud2>();
      std::string why;
      if (!c) {
        warn(&n.skipped_cloud, topic, "not sensor_msgs/PointCloud2 (" + m.getDataType() + ")");
      } else if (c->header.stamp.isZero()) {
        warn(&n.skipped_cloud, topic, "header.stamp is zero");
      } else if (!(why = ros_adapter::xyzTimePoints(*c, &pts)).empty()) {
        warn(&n.skipped_cloud, topic, why);
      } else {
        if (!warned_lidar_frame && !lidar_frame.empty() && c->header.frame_id != lidar_frame) {
          warned_lidar_frame = true;
          log << "warning: " << topic << " is in frame '" << c->header.frame_id << "', the URDF's gimbal LiDAR is '"
              << lidar_frame << "' (calibrating it as " << lidar_frame << ")\n";
        }
        fe->addLidarSweep(c->header.stamp.toSec(), pts);
        ++n.cloud;
      }
    } else if (topic == topics.gimbal) {
      auto j = m.instantiate<sensor_msgs::JointState>();
      if (!j) {
        warn(&n.skipped_gimbal, topic, "not sensor_msgs/JointState (" + m.getDataType() + ")");
        continue;
      }
      if (j->header.stamp.isZero()) {
        warn(&n.skipped_gimbal, topic, "header.stamp is zero");
        continue;
      }
      // The gimbal joint by name (a joint state may carry several joints);
      // an unnamed single position is taken as the gimbal's.
      int k = -1;
      if (gimbal_index >= 0 && gimbal_index < static_cast<int>(j->name.size()) &&
          j->name[gimbal_index] == topics.gimbal_joint)
        k = gimbal_index;
      for (size_t i = 0; k < 0 && i < j->name.size(); ++i)
        if (j->name[i] == topics.gimbal_joint) k = gimbal_index = static_cast<int>(i);
      if (k < 0 && j->name.empty() && j->position.size() == 1) k = 0;
      if (k < 0) {
        warn(&n.skipped_gimbal, topic, "no joint named '" + topics.gimbal_joint + "'");
      } else if (k >= static_cast<int>(j->position.size()) || !std::isfinite(j->position[k])) {
        warn(&n.skipped_gimbal, topic, "no finite position for '" + topics.gimbal_joint + "'");
      } else {
        fe->addGimbal(j->header.stamp.toSec(), j->position[k]);
        ++n.gimbal;
      }
    }
  }
  log << "read " << n.wheel << " wheel odometry, " << n.scan << " scans, " << n.cloud << " sweeps, " << n.gimbal
      << " gimbal joint states";
  if (n.skipped_wheel + n.skipped_scan + n.skipped_cloud + n.skipped_gimbal > 0)
    log << " (skipped: " << n.skipped_wheel << " wheel, " << n.skipped_scan << " scans, " << n.skipped_cloud
        << " sweeps, " << n.skipped_gimbal << " joint states)";
  log << "\n";
  return n;
}

void printResult(const CalibrationResult& r, const CalibrationParameters& prior, std::ostream& os) {
  const Eigen::VectorXd pv = prior.toVector();
  os << "parameter                        estimate        1 sigma     prior     status\n";
  for (int p = 0; p < kNumParams; ++p) {
    const ParameterEstimate& e = r.estimates[p];
    char line[200];
    std::snprintf(line, sizeof line, "  %-28s %12.4f %12.4f %10.4f  %s  [%s]\n", paramName(p),
                  toDisplayUnit(p, e.value), toDisplayUnit(p, e.sigma), toDisplayUnit(p, pv[p]),
                  e.observable ? "estimated   " : "UNOBSERVABLE (held at prior)", displayUnit(p));
    os << line;
  }
  if (!r.unobservable_directions.empty()) {
    os << "not observable from this data (held at the URDF value, flagged in the YAML):\n";
    for (const auto& d : r.unobservable_directions) os << "  - " << d << "\n";
  }
  for (const auto& n : r.notes) os << "note: " << n << "\n";
  for (const auto& v : r.verdict) os << "drive: " << v << "\n";
  os << "solver: " << r.termination << ", " << r.iterations << " iterations, cost " << r.initial_cost << " -> "
     << r.final_cost << ", " << fixed(r.runtime, 2) << " s\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::string bag, out, urdf, world, true_mounts;
  bool sim = false, ground = true, time_offsets = true, wheel = true, init_only = false, verbose = false,
       velodyne = true;
  double duration = 90;
  uint64_t seed = 1;
  BagTopics topics;
  std::ostringstream cmdline;
  for (int i = 0; i < argc; ++i) cmdline << (i ? " " : "") << argv[i];
  try {
    for (cli::Args args(argc, argv); args.next();) {
      if (args.is("--bag")) bag = args.value();
      else if (args.is("--sim")) sim = true;
      else if (args.is("--out")) out = args.value();
      else if (args.is("--urdf")) urdf = args.value();
      else if (args.is("--world")) world = args.value();
      else if (args.is("--true-mounts")) true_mounts = args.value();
      else if (args.is("--duration")) duration = std::stod(args.value());
      else if (args.is("--seed")) seed = std::stoull(args.value());
      else if (args.is("--no-velodyne")) velodyne = false;
      else if (args.is("--no-ground-plane")) ground = false;
      else if (args.is("--no-time-offsets")) time_offsets = false;
      else if (args.is("--no-wheel")) wheel = false;
      else if (args.is("--init-only")) init_only = true;
      else if (args.is("--verbose")) verbose = true;
      else if (args.is("--wheel-topic")) topics.wheel = args.value();
      else if (args.is("--scan-topic")) topics.scan = args.value();
      else if (args.is("--cloud-topic")) topics.cloud = args.value();
      else if (args.is("--gimbal-topic")) topics.gimbal = args.value();
      else if (args.is("--gimbal-joint")) topics.gimbal_joint = args.value();
      else if (args.help()) {
        usage(std::cout);
        return 0;
      } else {
        throw std::invalid_argument("unknown option " + args.arg());
      }
    }
    if (bag.empty() == !sim) throw std::invalid_argument("give exactly one of --bag FILE and --sim");
    if (out.empty()) throw std::invalid_argument("--out DIR is required");
  } catch (const std::exception& e) {
    std::cerr << "robobim calibrate: " << e.what() << "\n";
    usage(std::cerr);
    return 2;
  }

  try {
    ::mkdir(out.c_str(), 0755);
    struct stat st;
    if (::stat(out.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
      throw std::runtime_error("cannot create output folder " + out);
    const std::string pkg = packageDir();
    if (urdf.empty()) urdf = pkg + "/urdf/robobim.urdf";
    const RobotModel model = RobotModel::load(urdf, pkg + "/config/robot.yaml");
    const SensorGeometry geometry = SensorGeometry::fromRobotModel(model);
    const CalibrationParameters prior = CalibrationParameters::fromRobotModel(model);
    FrontEndOptions fo;
    fo.ground_planes = ground;
    fo.use_lidar = velodyne;

    CalibrationData data;
    FrontEndStats stats;
    SimDriveResult drive;
    std::string source;
    if (sim) {
      SimDriveConfig sc;
      sc.package_dir = pkg;
      sc.world = world;
      sc.true_mounts = true_mounts;
      sc.duration = duration;
      sc.seed = seed;
      sc.velodyne = velodyne;
      std::cerr << "simulating a " << duration << " s calibration drive...\n";
      drive = runSimulatedCalibrationDrive(sc, fo);
      data = drive.data;
      stats = drive.stats;
      source = "simulator core, world " + (world.empty() ? std::string("calibration_bay") : world) +
               ", true mounts " + (true_mounts.empty() ? std::string("nominal") : true_mounts);
      std::cerr << "drove " << fixed(drive.distance, 1) << " m (" << drive.collisions << " collisions) in "
                << fixed(drive.wall_time, 1) << " s wall time\n";
    } else {
      if (topics.gimbal_joint.empty()) topics.gimbal_joint = model.gimbal().joint;
      CalibrationFrontEnd fe(geometry, prior, fo);
      const BagCounts n = readBag(bag, topics, &fe, "nav_laser", "velodyne", std::cerr);
      fe.finish();  // the two-pass odometries hold the last scan back
      if (n.wheel == 0)
        throw std::runtime_error("no usable wheel odometry on " + topics.wheel +
                                 " (the time and motion reference; --wheel-topic to pick another topic)");
      if (n.scan == 0 && n.cloud == 0)
        throw std::runtime_error("no usable scans on " + topics.scan + " and no usable sweeps on " + topics.cloud +
                                 ": nothing to calibrate (--scan-topic, --cloud-topic)");
      if (n.scan == 0)
        std::cerr << "warning: no usable scans on " << topics.scan << ": the nav LiDAR is not calibrated\n";
      if (n.cloud == 0 && velodyne)
        std::cerr << "warning: no usable sweeps on " << topics.cloud << ": the gimbal is not calibrated\n";
      else if (n.cloud > 0 && n.gimbal == 0)
        std::cerr << "warning: no gimbal joint states on " << topics.gimbal << " (joint '" << topics.gimbal_joint
                  << "'): the encoder reading is taken as 0\n";
      data = fe.data();
      stats = fe.stats();
      source = bag;
    }
    std::cerr << "front-ends: " << stats.scans << " scans (" << stats.scans_rejected << " rejected, "
              << stats.scans_lost << " lost), " << stats.sweeps << " sweeps (" << stats.sweeps_rejected
              << " rejected), " << stats.floors << " floor planes (" << stats.floors_rejected << " rejected)\n";
    for (const auto& m : stats.messages) std::cerr << "  " << m << "\n";

    CalibrationOptions opt;
    opt.use_ground_plane = ground;
    opt.estimate_time_offsets = time_offsets;
    opt.estimate_wheel_intrinsics = wheel;
    opt.verbose = verbose;
    CalibrationResult r;
    if (init_only) {
      std::vector<std::string> log;
      r.params = closedFormInitialization(data, geometry, prior, opt, &log);
      for (const auto& l : log) std::cerr << "init: " << l << "\n";
      const Eigen::VectorXd v = r.params.toVector();
      for (int p = 0; p < kNumParams; ++p) r.estimates[p] = {v[p], 0.0, true};
      r.termination = "closed-form initialisation only";
    } else {
      r = calibrate(data, geometry, prior, opt);
    }
    printResult(r, prior, std::cout);

    CalibrationFileInfo info;
    info.source = source;
    info.command = cmdline.str();
    info.urdf = urdf;
    const std::string yaml_path = out + "/calibration.yaml", urdf_path = out + "/robobim_calibrated.urdf";
    writeCalibrationYaml(yaml_path, r, prior, info);
    std::ifstream in(urdf);
    std::stringstream xml;
    xml << in.rdbuf();
    std::ofstream(urdf_path) << calibratedUrdf(xml.str(), r.params);
    std::cout << "wrote " << yaml_path << "\nwrote " << urdf_path << "\n";

    CalibrationParameters truth = drive.truth;
    if (!sim && !true_mounts.empty()) {
      // A bag from the simulator (calibration_drive.launch): the same
      // comparison as --sim, with the true mounts file's offsets relative to
      // wheel odometry, the calibration's time reference.
      double wheel_offset = 0;
      truth = readCalibrationParameters(true_mounts, prior, &wheel_offset);
      truth.time_offset_nav_scan -= wheel_offset;
      truth.time_offset_lidar -= wheel_offset;
      truth.time_offset_gimbal -= wheel_offset;
    }
    if (sim || !true_mounts.empty()) {
      const TruthErrors e = compareWithTruth(r, truth, prior, geometry, {0.0, -0.35, 0.35});
      std::cout << "{\"nav_xy_err_mm\": " << fixed(e.nav_xy_mm, 2) << ", \"nav_yaw_err_deg\": "
                << fixed(e.nav_yaw_deg, 4) << ", \"gimbal_xyz_err_mm\": " << fixed(e.gimbal_xyz_mm, 2)
                << ", \"gimbal_yaw_err_deg\": " << fixed(e.gimbal_yaw_deg, 4)
                << ", \"lidar_rollpitch_err_deg\": " << fixed(e.lidar_rollpitch_deg, 4)
                << ", \"lidar_xyz_err_mm\": " << fixed(e.lidar_xyz_mm, 2)
                << ", \"gimbal_zero_err_deg\": " << fixed(e.gimbal_zero_deg, 4)
                << ", \"time_offset_err_ms\": " << fixed(e.time_offset_ms, 2)
                << ", \"wheel_err_pct\": " << fixed(e.wheel_pct, 3) << ", \"runtime_s\": " << fixed(r.runtime, 2)
                << ", \"sim_wall_s\": " << fixed(sim ? drive.wall_time : 0.0, 1) << "}" << std::endl;
    }
  } catch (const std::exception& e) {
    std::cerr << "robobim calibrate: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
