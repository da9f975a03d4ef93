// robobim bim-extract: walls, slabs, openings and columns of a run's cloud
// -> model.json (docs/bim.md). `scripts/robobim bim` runs it, then writes the
// IFC and the floor plan from the JSON.
#include "robobim/bim/model.h"
#include "robobim/bim/run_io.h"
#include "robobim/common/cli_args.h"
#include "robobim/common/file_io.h"
#include "robobim/common/robot_model.h"

#include <sys/stat.h>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>

using namespace robobim;

namespace {

void usage(std::ostream& os) {
  os << "Usage: robobim bim-extract RUN_DIR [--cloud FILE] [--trajectory FILE] [--out FILE]\n"
        "                           [--urdf FILE --robot-yaml FILE] [--set NAME=VALUE]...\n\n"
        "Segments RUN_DIR/cloud.ply (or cloud.pcd) into planes (PCL region growing), extracts the\n"
        "floor and ceiling slabs, walls (paired faces or one-sided with the default thickness),\n"
        "doors and windows (holes the sensor path could see: trajectory.tum), and columns, and\n"
        "writes them as JSON to --out (default RUN_DIR/model.json, written atomically).\n"
        "--segments FILE also writes the planar segments (JSON) for tuning.\n"
        "--set changes a parameter of BimParams (include/robobim/bim/model.h), e.g.\n"
        "--set default_thickness=0.25. Exit 1 with 'error: ...' on bad input.\n";
}

bool isFile(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

}  // namespace

int main(int argc, char** argv) {
  std::string run, cloud_path, traj_path, out, urdf, robot_yaml, segments_out;
  bim::BimParams params;
  try {
    // The argv walk and "needs a value" are common/cli_args.h's.
    for (cli::Args args(argc, argv); args.next();) {
      const std::string a = args.arg();
      auto next = [&args] { return args.value(); };
      if (a == "-h" || a == "--help") {
        usage(std::cout);
        return 0;
      } else if (a == "--cloud") cloud_path = next();
      else if (a == "--trajectory") traj_path = next();
      else if (a == "--out") out = next();
      else if (a == "--urdf") urdf = next();
      else if (a == "--robot-yaml") robot_yaml = next();
      else if (a == "--segments") segments_out = next();
      else if (a == "--set") {
        const std::string kv = next();
        const size_t eq = kv.find('=');
        if (eq == std::string::npos) throw std::invalid_argument("--set needs NAME=VALUE, got '" + kv + "'");
        const std::string name = kv.substr(0, eq), value = kv.substr(eq + 1);
        bool found = false;
        forEachParameter(params, [&](const char* n, auto& v) {
          if (name != n) return;
          found = true;
          char* end = nullptr;
          const double x = std::strtod(value.c_str(), &end);
          if (value.empty() || *end) throw std::invalid_argument("--set " + name + ": '" + value + "' is not a number");
          v = static_cast<std::decay_t<decltype(v)>>(x);
        });
        if (!found) throw std::invalid_argument("--set: unknown parameter '" + name + "'");
      } else if (!a.empty() && a[0] == '-') {
        throw std::invalid_argument("unknown option '" + a + "'");
      } else if (run.empty()) {
        run = a;
      } else {
        throw std::invalid_argument("more than one RUN_DIR");
      }
    }
    if (run.empty()) throw std::invalid_argument("RUN_DIR is required");
    struct stat st;
    if (::stat(run.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
      throw std::runtime_error("run folder '" + run + "' does not exist");
    if (cloud_path.empty()) {
      for (const char* n : {"/cloud.ply", "/cloud.pcd"})
        if (isFile(run + n)) {
          cloud_path = run + n;
          break;
        }
      if (cloud_path.empty()) throw std::runtime_error("run folder '" + run + "' has no cloud.ply or cloud.pcd");
    }
    if (traj_path.empty()) traj_path = run + "/trajectory.tum";
    if (!isFile(traj_path))
      throw std::runtime_error("run folder '" + run + "' has no trajectory.tum (the sensor path tells holes from "
                               "occlusions; --trajectory FILE gives another)");
    if (out.empty()) out = run + "/model.json";

    const auto t0 = std::chrono::steady_clock::now();
    const bim::RunCloud cloud = bim::readRunCloud(cloud_path);
    if (cloud.points.size() < 100)
      throw std::runtime_error(cloud_path + ": " + std::to_string(cloud.points.size()) +
                               " points: too few to extract a model");
    const bim::TumTrajectory traj = bim::readTum(traj_path);
    const RobotModel robot = urdf.empty() ? RobotModel::loadDefault(ROBOBIM_SOURCE_DIR)
                                          : RobotModel::load(urdf, robot_yaml.empty()
                                                                       ? std::string(ROBOBIM_SOURCE_DIR) +
                                                                             "/config/robot.yaml"
                                                                       : robot_yaml);
    // The sensor origin: the gimbal pivot (fixed in base_link whatever the angle).
    const Eigen::Vector3d pivot = robot.linkPose(robot.gimbal().child_link, 0.0).translation();
    bim::SensorPath path;
    for (size_t i = 0; i < traj.t.size(); ++i) {
      path.times.push_back(traj.t[i]);
      path.positions.push_back(traj.poses[i] * pivot);
    }
    const bim::Model model = bim::extractModel(cloud.points, cloud.times, path, params);
    if (!segments_out.empty()) {  // the planar segments, for tuning (docs/bim.md)
      std::ostringstream s;
      s << "[";
      const auto segs = bim::segmentPlanes(cloud.points, params);
      for (size_t i = 0; i < segs.size(); ++i) {
        Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
        for (int k : segs[i].indices) lo = lo.cwiseMin(cloud.points[k].cast<double>()), hi = hi.cwiseMax(cloud.points[k].cast<double>());
        s << (i ? ",\n" : "\n") << "{\"normal\": [" << segs[i].normal.x() << ", " << segs[i].normal.y() << ", "
          << segs[i].normal.z() << "], \"d\": " << segs[i].d << ", \"points\": " << segs[i].indices.size()
          << ", \"rms\": " << segs[i].rms << ", \"min\": [" << lo.x() << ", " << lo.y() << ", " << lo.z()
          << "], \"max\": [" << hi.x() << ", " << hi.y() << ", " << hi.z() << "]}";
      }
      s << "\n]\n";
      writeFileAtomic(segments_out, s.str());
    }
    writeFileAtomic(out, bim::modelJson(model, params, cloud_path));
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    size_t openings = 0;
    for (const auto& w : model.walls) openings += w.openings.size();
    std::cout << "{\"model\": \"" << out << "\", \"points\": " << model.points << ", \"walls\": " << model.walls.size()
              << ", \"openings\": " << openings << ", \"slabs\": " << model.slabs.size()
              << ", \"columns\": " << model.columns.size() << ", \"seconds\": " << secs << "}" << std::endl;
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n\n";
    usage(std::cerr);
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
