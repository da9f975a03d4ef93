// robobim plan: plans a path on a map_server grid and prints one JSON object.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "robobim/common/robot_model.h"
#include "robobim/planning/octomap_grid.h"
#include "robobim/planning/planner.h"

namespace {

const char* kUsage =
    "Usage: robobim plan --grid MAP.yaml --start X,Y,YAW --goal X,Y,YAW [--budget S]\n"
    "                    [--no-reverse] [--seed N] [--octomap FILE.bt] [--urdf FILE] [--robot-config FILE]\n"
    "\n"
    "Plans a path for the robot's footprint on a map_server grid (PGM + YAML) with\n"
    "the kinodynamic RRT* + state-lattice planner and prints one JSON object:\n"
    "status, message, planning_ms, length_m, cusps, min_turning_radius_m,\n"
    "footprint ([[x, y], ...] in base_link, the collision polygon used, margin\n"
    "included), poses ([[x, y, yaw], ...] <= 5 cm apart) and trajectory_s.\n"
    "Yaw in radians, positions in the map frame.\n"
    "\n"
    "  --budget S        time budget in seconds (default 1.0)\n"
    "  --no-reverse      forward driving only (Dubins curves)\n"
    "  --seed N          random seed (default: random)\n"
    "  --urdf FILE       robot description (default: the package's urdf/robobim.urdf)\n"
    "  --robot-config F  chassis limits (default: the package's config/robot.yaml)\n"
    "  --octomap FILE    also block what an OctoMap has between 0.05 m and the robot's\n"
    "                    height (tables, overhangs); alone (no --grid) it is the map\n"
    "  --set NAME=VALUE  planner option (repeatable), e.g. lattice.heuristic_weight=1.5;\n"
    "                    --set help lists the names\n"
    "  --debug FILE      also write the RRT* tree, the RRT* path and the lattice\n"
    "                    expansions to FILE (JSON), e.g. for plotting\n"
    "\n"
    "Exit status: 0 ok, 1 bad file, 2 usage, 3 start_in_collision,\n"
    "4 goal_in_collision, 5 no_free_space, 6 unreachable, 7 no_path_found,\n"
    "8 invalid_request.\n";

bool parsePose(const std::string& s, robobim::Pose2& p) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double d = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(d)) return false;
    v.push_back(d);
  }
  if (v.size() != 3) return false;
  p = robobim::Pose2(v[0], v[1], v[2]);
  return true;
}

std::string packageDir() {
  if (const char* env = std::getenv("ROBOBIM_ROOT")) return env;
  return ROBOBIM_DEFAULT_PACKAGE_DIR;
}

std::string num(double v, int digits = 4) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    o += c;
  }
  return o;
}

int exitCode(robobim::planning::PlanStatus s) {
  using robobim::planning::PlanStatus;
  switch (s) {
    case PlanStatus::Success: return 0;
    case PlanStatus::StartInCollision: return 3;
    case PlanStatus::GoalInCollision: return 4;
    case PlanStatus::NoFreeSpace: return 5;
    case PlanStatus::Unreachable: return 6;
    case PlanStatus::NoPathFound: return 7;
    case PlanStatus::InvalidRequest: return 8;
  }
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace robobim;
  using namespace robobim::planning;
  std::string grid_path, urdf, robot_yaml, debug_path, octomap_path;
  Pose2 start, goal;
  bool have_start = false, have_goal = false;
  PlanRequest req;
  unsigned seed = 0;
  std::vector<std::pair<std::string, std::string>> settings;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "robobim plan: " << name << " needs a value\n" << kUsage;
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--grid") {
      grid_path = value("--grid");
    } else if (a == "--octomap") {
      octomap_path = value("--octomap");
    } else if (a == "--start") {
      if (!parsePose(value("--start"), start)) {
        std::cerr << "robobim plan: --start must be X,Y,YAW (numbers)\n";
        return 2;
      }
      have_start = true;
    } else if (a == "--goal") {
      if (!parsePose(value("--goal"), goal)) {
        std::cerr << "robobim plan: --goal must be X,Y,YAW (numbers)\n";
        return 2;
      }
      have_goal = true;
    } else if (a == "--budget") {
      const std::string v = value("--budget");
      char* end = nullptr;
      req.budget = std::strtod(v.c_str(), &end);
      if (*end != '\0' || !(req.budget > 0) || !std::isfinite(req.budget)) {
        std::cerr << "robobim plan: --budget must be a number of seconds > 0\n";
        return 2;
      }
    } else if (a == "--no-reverse") {
      req.allow_reverse = false;
    } else if (a == "--seed") {
      seed = static_cast<unsigned>(std::strtoul(value("--seed").c_str(), nullptr, 10));
    } else if (a == "--set") {
      const std::string kv = value("--set");
      if (kv == "help") {
        for (const auto& n : plannerOptionNames()) std::cout << n << "\n";
        return 0;
      }
      const size_t eq = kv.find('=');
      if (eq == std::string::npos) {
        std::cerr << "robobim plan: --set needs NAME=VALUE\n";
        return 2;
      }
      settings.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
    } else if (a == "--debug") {
      debug_path = value("--debug");
      req.record_debug = true;
    } else if (a == "--urdf") {
      urdf = value("--urdf");
    } else if (a == "--robot-config") {
      robot_yaml = value("--robot-config");
    } else {
      std::cerr << "robobim plan: unknown argument '" << a << "'\n" << kUsage;
      return 2;
    }
  }
  if ((grid_path.empty() && octomap_path.empty()) || !have_start || !have_goal) {
    std::cerr << "robobim plan: --grid (or --octomap), --start and --goal are required\n" << kUsage;
    return 2;
  }
  req.start = start;
  req.goal = goal;

  OccupancyGrid2D grid;
  std::unique_ptr<PathPlanner> planner;
  try {
    const std::string pkg = packageDir();
    const robobim::RobotModel model = robobim::RobotModel::load(
        urdf.empty() ? pkg + "/urdf/robobim.urdf" : urdf,
        robot_yaml.empty() ? pkg + "/config/robot.yaml" : robot_yaml);
    PlannerOptions opt;
    opt.rrt.seed = seed;
    try {
      for (const auto& kv : settings) setPlannerOption(opt, kv.first, kv.second);
    } catch (const std::invalid_argument& e) {
      std::cerr << "robobim plan: " << e.what() << "\n";
      return 2;
    }
    planner.reset(new PathPlanner(model, opt));
    if (!octomap_path.empty()) {
      OctomapSlab slab;
      slab.z_max = robotHeight(model);
      const OccupancyGrid2D obstacles = octomapToGrid(octomap_path, slab);
      if (grid_path.empty()) {
        grid = obstacles;
      } else {
        grid = loadMapServerMap(grid_path);
        addObstacles(grid, obstacles);
      }
    } else {
      grid = loadMapServerMap(grid_path);
    }
    planner->setMap(grid);
  } catch (const std::exception& e) {
    std::cerr << "robobim plan: " << e.what() << "\n";
    return 1;
  }
  const PlanResult r = planner->plan(req);
  if (r.status != PlanStatus::Success) std::cerr << "robobim plan: " << r.message << "\n";

  std::ostringstream js;
  js << "{\"status\": \"" << toString(r.status) << "\", \"message\": \"" << escape(r.message)
     << "\", \"planning_ms\": " << num(r.planning_seconds * 1000.0, 2)
     << ", \"length_m\": " << num(r.length, 3) << ", \"cusps\": " << r.cusps
     << ", \"min_turning_radius_m\": " << num(r.min_turning_radius, 3)
     << ", \"trajectory_s\": " << num(r.trajectory.duration(), 2)
     << ", \"source\": \"" << r.details.source << "\"";
  const PlannerOutcome& d = r.details;
  js << ", \"stats\": {\"time_to_first_ms\": " << num(d.time_to_first * 1000.0, 2)
     << ", \"rrt_ms\": " << num(d.rrt_seconds * 1000.0, 2)
     << ", \"lattice_ms\": " << num(d.lattice_seconds * 1000.0, 2)
     << ", \"smoothing_ms\": " << num(d.smoothing_seconds * 1000.0, 2)
     << ", \"iterations\": " << d.iterations << ", \"tree_size\": " << d.tree_size
     << ", \"lattice_expansions\": " << d.lattice_expansions
     << ", \"rrt_length_m\": " << num(d.rrt_cost, 3) << ", \"lattice_failure\": \""
     << escape(d.lattice_failure) << "\"}";
  js << ", \"footprint\": [";
  const auto& poly = planner->checker()->inflatedFootprint().polygon();
  for (size_t k = 0; k < poly.size(); ++k)
    js << (k ? ", " : "") << "[" << num(poly[k].x()) << ", " << num(poly[k].y()) << "]";
  js << "], \"collision_margin_m\": " << num(planner->options().collision.margin, 3)
     << ", \"poses\": [";
  for (size_t k = 0; k < r.path.size(); ++k) {
    const auto& p = r.path[k].pose;
    js << (k ? ", " : "") << "[" << num(p.x) << ", " << num(p.y) << ", " << num(p.yaw) << "]";
  }
  js << "]}";
  std::cout << js.str() << std::endl;
  if (!debug_path.empty()) {
    std::ofstream dbg(debug_path);
    auto poses = [&dbg](const std::vector<Pose2>& v) {
      dbg << "[";
      for (size_t k = 0; k < v.size(); ++k)
        dbg << (k ? ", " : "") << "[" << num(v[k].x, 3) << ", " << num(v[k].y, 3) << ", "
            << num(v[k].yaw, 3) << "]";
      dbg << "]";
    };
    dbg << "{\"tree\": [";
    for (size_t k = 0; k < d.tree_edges.size(); ++k) {
      dbg << (k ? ", " : "");
      poses(d.tree_edges[k]);
    }
    dbg << "], \"rrt_path\": ";
    poses(d.rrt_path);
    dbg << ", \"lattice_expanded\": ";
    poses(d.lattice_expanded);
    dbg << ", \"key_poses\": ";
    poses(d.key_poses);
    dbg << "}\n";
    if (!dbg) {
      std::cerr << "robobim plan: cannot write '" << debug_path << "'\n";
      return 1;
    }
  }
  return exitCode(r.status);
}
