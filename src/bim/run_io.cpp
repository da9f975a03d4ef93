#include "robobim/bim/run_io.h"

#include "robobim/common/cloud_io.h"
#include "robobim/common/file_io.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace robobim {
namespace bim {

// One PLY/PCD reader for the project (common/cloud_io.h): x y z, time.
RunCloud readRunCloud(const std::string& path) {
  CloudFile file = readCloudFile(path);
  RunCloud out;
  out.points.reserve(file.points.size());
  for (const PointXYZI& p : file.points) out.points.emplace_back(p.x, p.y, p.z);
  out.times = std::move(file.times);
  out.fields = std::move(file.fields);
  return out;
}

TumTrajectory readTum(const std::string& path) {
  const std::string text = readFile(path, "trajectory", 256ull << 20);
  std::istringstream in(text);
  std::string line;
  std::vector<std::pair<double, Eigen::Isometry3d>> rows;
  int k = 0;
  while (std::getline(in, line)) {
    ++k;
    const size_t s = line.find_first_not_of(" \t\r");
    if (s == std::string::npos || line[s] == '#') continue;
    std::istringstream ls(line);
    double v[8];
    int i = 0;
    while (i < 8 && ls >> v[i]) ++i;
    std::string extra;
    if (i != 8 || (ls >> extra))
      throw std::runtime_error(path + ":" + std::to_string(k) + ": a TUM line has 8 numbers (t x y z qx qy qz qw)");
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (q.norm() < 1e-6) throw std::runtime_error(path + ":" + std::to_string(k) + ": zero quaternion");
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q.normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    rows.emplace_back(v[0], T);
  }
  if (rows.empty()) throw std::runtime_error(path + ": no poses");
  std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  TumTrajectory out;
  for (auto& r : rows) out.t.push_back(r.first), out.poses.push_back(r.second);
  return out;
}

}  // namespace bim
}  // namespace robobim
