// robobim world-grid WORLD --resolution R --out PREFIX: map_server grid of a world.
#include "robobim/common/robot_model.h"
#include "robobim/sim/rasterise.h"
#include "robobim/sim/robot_geometry.h"
#include "robobim/sim/world.h"

#include <cmath>
#include <iostream>
#include <sstream>
#include <string>

namespace {
void usage(std::ostream& out) {
  out << "Usage: robobim world-grid WORLD --resolution R --out PREFIX [options]\n\n"
         "Rasterises the simulator world WORLD into a map_server occupancy grid:\n"
         "PREFIX.pgm + PREFIX.yaml. A cell is occupied when any geometry passes\n"
         "between --z-min and --z-max above it (default: 0.05 m and the robot's\n"
         "height from the URDF, gimbal at any angle). The grid is in the robot's\n"
         "`map` frame (its start pose; REP-105), axis-aligned with it, so\n"
         "map_server's origin is [x, y, 0] in map coordinates; --frame world\n"
         "rasterises in the world file's frame instead.\n\n"
         "  --resolution R   cell size [m] (required, e.g. 0.05)\n"
         "  --out PREFIX     output prefix (required)\n"
         "  --z-min Z        lowest blocking height [m] (default 0.05)\n"
         "  --z-max Z        highest blocking height [m] (default: robot height)\n"
         "  --margin M       free border around the world [m] (default 0.5)\n"
         "  --frame F        map (default) or world\n"
         "  --urdf FILE      robot URDF (default: the package's urdf/robobim.urdf)\n"
         "  --robot-yaml F   robot limits (default: the package's config/robot.yaml)\n"
         "  --help           this text\n";
}

bool parseNumber(const std::string& s, double* v) {
  std::istringstream in(s);
  in >> *v;
  return in && in.eof() && std::isfinite(*v);
}
}  // namespace

int main(int argc, char** argv) {
  std::string world_path, prefix, frame = "map";
  std::string urdf = std::string(ROBOBIM_SOURCE_DIR) + "/urdf/robobim.urdf";
  std::string robot_yaml = std::string(ROBOBIM_SOURCE_DIR) + "/config/robot.yaml";
  robobim::sim::RasterOptions opt;
  opt.resolution = -1;
  double z_max = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "world-grid: " << name << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    auto num = [&](const char* name) {
      double v;
      const std::string s = value(name);
      if (!parseNumber(s, &v)) {
        std::cerr << "world-grid: " << name << ": '" << s << "' is not a number\n";
        std::exit(2);
      }
      return v;
    };
    if (a == "-h" || a == "--help") {
      usage(std::cout);
      return 0;
    } else if (a == "--resolution") {
      opt.resolution = num("--resolution");
    } else if (a == "--out") {
      prefix = value("--out");
    } else if (a == "--z-min") {
      opt.z_min = num("--z-min");
    } else if (a == "--z-max") {
      z_max = num("--z-max");
    } else if (a == "--margin") {
      opt.margin = num("--margin");
    } else if (a == "--frame") {
      frame = value("--frame");
    } else if (a == "--urdf") {
      urdf = value("--urdf");
    } else if (a == "--robot-yaml") {
      robot_yaml = value("--robot-yaml");
    } else if (!a.empty() && a[0] == '-') {
      std::cerr << "world-grid: unknown option '" << a << "'\n";
      usage(std::cerr);
      return 2;
    } else if (world_path.empty()) {
      world_path = a;
    } else {
      usage(std::cerr);
      return 2;
    }
  }
  if (world_path.empty() || prefix.empty() || !(opt.resolution > 0) ||
      (frame != "map" && frame != "world")) {
    std::cerr << "world-grid: need WORLD, --resolution R > 0 and --out PREFIX\n";
    usage(std::cerr);
    return 2;
  }
  try {
    if (z_max > 0) {
      opt.z_max = z_max;
    } else {
      const robobim::RobotModel model = robobim::RobotModel::load(urdf, robot_yaml);
      opt.z_max = robobim::sim::robotHeight(model);
    }
    const robobim::sim::World world = robobim::sim::loadWorld(world_path);
    const Eigen::Isometry3d t =
        frame == "map" ? world.mapFromWorld() : Eigen::Isometry3d::Identity();
    const robobim::OccupancyGrid2D grid = robobim::sim::rasteriseWorld(world, t, opt);
    std::ostringstream comment;
    comment << "robobim world-grid " << world_path << " (" << frame << " frame, z " << opt.z_min
            << " .. " << opt.z_max << " m)";
    robobim::writeMapServer(grid, prefix, comment.str());
    std::cout << "world-grid: " << grid.width << " x " << grid.height << " cells at "
              << opt.resolution << " m, " << grid.countOccupied() << " occupied, origin ["
              << grid.origin.x << ", " << grid.origin.y << "] (" << frame
              << " frame), blocking z " << opt.z_min << " .. " << opt.z_max << " m -> " << prefix
              << ".pgm/.yaml\n";
  } catch (const std::exception& e) {
    std::cerr << "world-grid: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
