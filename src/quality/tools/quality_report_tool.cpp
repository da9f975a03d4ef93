// robobim quality-report: quality.json of a cloud file (PCD or PLY).
#include "robobim/quality/config.h"
#include "robobim/quality/surface_quality.h"
#include "tool_util.h"

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <cstdio>
#include <fstream>

using namespace robobim;

namespace {
void usage(std::ostream& os) {
  os << "Usage: robobim quality-report --input CLOUD.{pcd,ply} [--out quality.json] [--config FILE]\n\n"
        "Segments the cloud into planar surfaces (walls, floor, ceiling) and writes per surface\n"
        "the point density, coverage of 5 cm cells, holes and the Ripley-L uniformity score\n"
        "(docs/quality.md) as JSON, to --out (written atomically) or stdout. --config defaults\n"
        "to config/quality.yaml.\n";
}

bool endsWith(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && std::equal(e.rbegin(), e.rend(), s.rbegin(),
                                            [](char a, char b) { return std::tolower(a) == std::tolower(b); });
}
}  // namespace

int main(int argc, char** argv) {
  std::string input, out, config = tools::sourceDir() + "/config/quality.yaml";
  try {
    for (cli::Args args(argc, argv); args.next();) {
      if (args.help()) {
        usage(std::cout);
        return 0;
      } else if (args.is("--input")) input = args.value();
      else if (args.is("--out")) out = args.value();
      else if (args.is("--config")) config = args.value();
      else args.unknown();
    }
    if (input.empty()) throw std::invalid_argument("--input is required");
    const quality::QualityConfig cfg = quality::loadQualityConfig(config);
    pcl::PointCloud<pcl::PointXYZ> pc;
    std::ifstream probe(input);
    if (!probe) throw std::invalid_argument("cannot open '" + input + "'");
    int rc;
    if (endsWith(input, ".pcd")) rc = pcl::io::loadPCDFile(input, pc);
    else if (endsWith(input, ".ply")) rc = pcl::io::loadPLYFile(input, pc);
    else throw std::invalid_argument("'" + input + "': expected a .pcd or .ply file");
    if (rc < 0) throw std::invalid_argument("'" + input + "' could not be read as a point cloud");
    filtering::Cloud cloud;
    cloud.reserve(pc.size());
    for (const auto& p : pc) {
      filtering::Point q;
      q.x = p.x, q.y = p.y, q.z = p.z;
      cloud.push_back(q);
    }
    const quality::QualityReport rep = quality::evaluateQuality(cloud, cfg.quality);
    const std::string json = quality::qualityJson(rep, cfg.quality, input);
    if (out.empty()) {
      std::cout << json;
    } else {
      const std::string tmp = out + ".tmp";
      {
        std::ofstream f(tmp);
        if (!(f << json)) throw std::runtime_error("cannot write '" + tmp + "'");
      }
      if (std::rename(tmp.c_str(), out.c_str()) != 0) throw std::runtime_error("cannot rename to '" + out + "'");
      std::cerr << "quality-report: " << rep.surfaces.size() << " surfaces, mean uniformity " << rep.mean_uniformity
                << ", written to " << out << "\n";
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "robobim quality-report: " << e.what() << "\n";
    return 1;
  }
}
