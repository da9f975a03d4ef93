// robobim evaluate RUN_DIR --world WORLD: scores a run folder against its
// simulator world (accuracy, completeness, Table 5.2-style measurements,
// explored share, path length, mission time); RUN_DIR/evaluation.json.
#include "robobim/common/cli_args.h"
#include "robobim/common/file_io.h"
#include "robobim/common/occupancy_grid.h"
#include "robobim/common/robot_model.h"
#include "robobim/mission/evaluation.h"
#include "robobim/sim/world.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>

using namespace robobim;
using namespace robobim::mission;

namespace {

void usage(std::ostream& os) {
  os << "Usage: robobim evaluate RUN_DIR --world WORLD.yaml [options]\n\n"
        "Scores a run folder (cloud.ply or cloud.pcd in the map frame, trajectory.tum,\n"
        "trajectory_truth.tum, map2d.yaml; each optional but the cloud) against the world\n"
        "it ran in (the map frame is the world's start pose):\n"
        "  accuracy      point-to-surface distance, median and p95 (outliers beyond --outlier excluded)\n"
        "  completeness  share of the observable wall/floor/ceiling/obstacle area with a point\n"
        "                within 2 cm; observable = seen from the free space the footprint reaches\n"
        "                from the start, at the LiDAR's height, within --range\n"
        "  measurements  distances between opposite walls along lines (automatic, or --lines)\n"
        "  explored      share of the reachable free area that map2d.yaml has as free\n"
        "  path length, trajectory error (ATE vs truth), mission time\n"
        "Writes RUN_DIR/evaluation.json (atomically), prints a table on stderr and the JSON on stdout.\n\n"
        "Options:\n"
        "  --world FILE        the world file (required)\n"
        "  --lines FILE        truth measurement lines (YAML, world frame):\n"
        "                        lines: [{name: corridor, from: [0, 1.2, 1.2], to: [19.5, 1.2, 1.2], truth: 19.515}]\n"
        "  --out FILE          instead of RUN_DIR/evaluation.json\n"
        "  --range M           LiDAR range for observability (default 12)\n"
        "  --spacing M         surface sample spacing (default 0.05)\n"
        "  --distance M        completeness distance (default 0.02)\n"
        "  --outlier M         accuracy outlier distance (default 0.25)\n"
        "  --lidar-height M    default: the velodyne link's height in the URDF\n"
        "  --urdf FILE --robot FILE   robot description (default urdf/robobim.urdf, config/robot.yaml)\n"
        "  --threads N         (default 2)\n";
}

bool exists(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

double number(const std::string& v, const std::string& what) {
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || !std::isfinite(d) || d <= 0)
    throw std::invalid_argument(what + " needs a number > 0 (got '" + v + "')");
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  std::string run, world_path, lines_path, out;
  std::string src = ROBOBIM_SOURCE_DIR;
  std::string urdf = src + "/urdf/robobim.urdf", robot = src + "/config/robot.yaml";
  EvaluationConfig c;
  double lidar_height = -1;
  try {
    // The argv walk and "needs a value" are common/cli_args.h's.
    for (cli::Args args(argc, argv); args.next();) {
      const std::string a = args.arg();
      auto next = [&args] { return args.value(); };
      if (a == "-h" || a == "--help") {
        usage(std::cout);
        return 0;
      } else if (a == "--world") world_path = next();
      else if (a == "--lines") lines_path = next();
      else if (a == "--out") out = next();
      else if (a == "--range") c.lidar_range = number(next(), a);
      else if (a == "--spacing") c.sample_spacing = number(next(), a);
      else if (a == "--distance") c.completeness_distance = number(next(), a);
      else if (a == "--outlier") c.outlier_distance = number(next(), a);
      else if (a == "--lidar-height") lidar_height = number(next(), a);
      else if (a == "--urdf") urdf = next();
      else if (a == "--robot") robot = next();
      else if (a == "--threads") c.threads = static_cast<int>(number(next(), a));
      else if (!a.empty() && a[0] == '-') throw std::invalid_argument("unknown option '" + a + "' (--help lists them)");
      else if (run.empty()) run = a;
      else throw std::invalid_argument("more than one RUN_DIR ('" + run + "', '" + a + "')");
    }
    if (run.empty() || world_path.empty()) {
      usage(std::cerr);
      return 2;
    }
    const sim::World world = sim::loadWorld(world_path);
    const RobotModel model = RobotModel::load(urdf, robot);
    c.lidar_height = lidar_height > 0 ? lidar_height : model.linkPose("velodyne", 0.0).translation().z();
    double ymax = 0;
    for (const auto& p : model.footprintPolygon()) ymax = std::max(ymax, std::abs(p.y()));
    c.robot_radius = ymax + 0.05;

    EvaluationInputs in;
    const std::string ply = run + "/cloud.ply", pcd = run + "/cloud.pcd";
    if (exists(ply)) in.cloud = readCloudXyz(ply);
    else if (exists(pcd)) in.cloud = readCloudXyz(pcd);
    else throw std::runtime_error("no cloud.ply or cloud.pcd in '" + run + "'");
    if (exists(run + "/trajectory.tum")) in.trajectory = readTum(run + "/trajectory.tum");
    if (exists(run + "/trajectory_truth.tum")) in.truth = readTum(run + "/trajectory_truth.tum");
    if (exists(run + "/map2d.yaml")) {
      in.map = loadMapServerMap(run + "/map2d.yaml");
      in.has_map = true;
    }
    if (!lines_path.empty()) in.lines = readMeasurementLines(lines_path, world);
    EvaluationResult r = evaluateRun(in, world, c);
    if (!in.has_map) r.notes.push_back("no map2d.yaml in the run folder: explored share not computed");
    if (in.trajectory.empty()) r.notes.push_back("no trajectory.tum: path length not computed");
    const std::string json = r.toJson();
    writeFileAtomic(out.empty() ? run + "/evaluation.json" : out, json + "\n");
    std::cerr << r.table();
    std::cout << json << std::endl;
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "robobim evaluate: " << e.what() << "\n";
    return 1;
  }
}
