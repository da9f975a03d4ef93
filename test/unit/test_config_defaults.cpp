// Defaults from one source (issue 12): the config structs' initialisers are
// the defaults; every value config/*.yaml and cfg/*.cfg give for a parameter
// a struct lists must equal it, unless it is a deliberate override written
// down below with its reason (and then it must still differ, or the entry is
// stale). A default changed in a header but not in the YAML fails here.
#include "robobim/calibration/manoeuvre.h"
#include "robobim/common/parameters.h"
#include "robobim/deskew/sweep_pipeline.h"
#include "robobim/gimbal/gimbal_link.h"
#include "robobim/odometry/gimbal_lidar_odometry.h"
#include "robobim/odometry/nav_lidar_odometry.h"
#include "robobim/slam/slam.h"
#include "robobim/slam/slam_node.h"

#include "gimbal_control.h"

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

using namespace robobim;

namespace {

const std::string kRoot = ROBOBIM_SOURCE_DIR;

struct Override {
  std::string file, key, reason;
};
// Values a file sets on purpose to something else than the struct (none
// today: config/deskew.yaml leaves lidar_config "" as the struct does, the
// launch files set the path). An entry must differ, or the test says so.
const std::vector<Override> kOverrides = {};

bool overridden(const std::string& file, const std::string& key) {
  for (const auto& o : kOverrides)
    if (o.file == file && o.key == key) return true;
  return false;
}

bool sameValue(const std::string& a, const std::string& b) {
  if (a == b) return true;
  auto lower = [](std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(c));
    return s;
  };
  if (lower(a) == lower(b)) return true;  // True / true
  try {
    size_t ia = 0, ib = 0;
    const double x = std::stod(a, &ia), y = std::stod(b, &ib);
    return ia == a.size() && ib == b.size() && std::abs(x - y) <= 1e-12 * std::max(1.0, std::abs(x));
  } catch (const std::exception&) {
    return false;
  }
}

std::string scalarText(const YAML::Node& n) {
  if (n.IsSequence()) {
    std::ostringstream s;
    s.precision(17);
    s << "[";
    for (size_t i = 0; i < n.size(); ++i) s << (i ? ", " : "") << n[i].as<double>();
    s << "]";
    return s.str();
  }
  return n.IsNull() ? std::string() : n.Scalar();
}

// Compares the keys of `section` (a YAML map) that `defaults` lists.
void expectYamlAgrees(const std::string& file, const YAML::Node& section,
                      const std::map<std::string, std::string>& defaults, int* compared) {
  ASSERT_TRUE(section.IsMap()) << file;
  for (auto it = section.begin(); it != section.end(); ++it) {
    const std::string key = it->first.Scalar();
    const auto d = defaults.find(key);
    if (d == defaults.end()) continue;  // a node-level parameter the structs do not list
    ++*compared;
    const std::string value = scalarText(it->second);
    if (overridden(file, key))
      EXPECT_FALSE(sameValue(value, d->second)) << file << ": " << key << " is listed as an override but equals the default";
    else
      EXPECT_TRUE(sameValue(value, d->second)) << file << ": " << key << " = " << value << ", the struct's default is "
                                               << d->second;
  }
}

std::map<std::string, std::string> merged(std::initializer_list<std::map<std::string, std::string>> parts) {
  std::map<std::string, std::string> out;
  for (const auto& p : parts) out.insert(p.begin(), p.end());
  return out;
}

// gen.add("name", type, level, "description", default, ...) of a cfg file.
std::map<std::string, std::string> cfgDefaults(const std::string& file) {
  std::ifstream f(kRoot + "/" + file);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string text = ss.str();
  std::map<std::string, std::string> out;
  const std::regex add(R"re(\.add\(\s*"(\w+)"\s*,\s*\w+\s*,\s*\w+\s*,\s*"(?:[^"\\]|\\.)*"\s*,\s*("[^"]*"|[-+.\w]+))re");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), add); it != std::sregex_iterator(); ++it) {
    std::string v = (*it)[2].str();
    if (!v.empty() && v.front() == '"') v = v.substr(1, v.size() - 2);
    out[(*it)[1].str()] = v;
  }
  return out;
}

void expectCfgAgrees(const std::string& file, const std::map<std::string, std::string>& defaults, int* compared) {
  const auto cfg = cfgDefaults(file);
  ASSERT_FALSE(cfg.empty()) << file << ": no gen.add() found";
  for (const auto& kv : cfg) {
    const auto d = defaults.find(kv.first);
    ASSERT_NE(d, defaults.end()) << file << ": " << kv.first << " is not a parameter of the node's config structs";
    ++*compared;
    EXPECT_TRUE(sameValue(kv.second, d->second))
        << file << ": " << kv.first << " defaults to " << kv.second << ", the struct's default is " << d->second;
  }
}

std::map<std::string, std::string> deskewDefaults() {
  // The offsets are read outside forEachParameter (explicit value, else the
  // calibration file); their default is the struct's too.
  const deskew::MotionConfig m;
  const deskew::DeskewConfig d;
  std::map<std::string, std::string> offsets = {{"gimbal_time_offset", std::to_string(m.gimbal_time_offset)},
                                                {"gimbal_zero_offset", std::to_string(m.gimbal_zero_offset)},
                                                {"pose_time_offset", std::to_string(m.pose_time_offset)},
                                                {"imu_time_offset", std::to_string(m.imu_time_offset)},
                                                {"lidar_time_offset", std::to_string(d.lidar_time_offset)}};
  return merged({dumpParameters(deskew::PipelineConfig()), dumpParameters(deskew::DeskewConfig()),
                 dumpParameters(deskew::MotionConfig()), offsets});
}

}  // namespace

TEST(ConfigDefaults, DeskewYamlAndCfgEqualTheStructs) {
  const auto defaults = deskewDefaults();
  int compared = 0;
  expectYamlAgrees("config/deskew.yaml", YAML::LoadFile(kRoot + "/config/deskew.yaml"), defaults, &compared);
  expectCfgAgrees("cfg/Deskew.cfg", defaults, &compared);
  EXPECT_GE(compared, 30);
}

TEST(ConfigDefaults, OdometryYamlEqualsTheStructs) {
  const YAML::Node y = YAML::LoadFile(kRoot + "/config/odometry.yaml");
  int compared = 0;
  expectYamlAgrees("config/odometry.yaml", y["nav_lidar_odometry"], dumpParameters(odometry::NavOdometryOptions()),
                   &compared);
  expectYamlAgrees("config/odometry.yaml", y["gimbal_lidar_odometry"],
                   dumpParameters(odometry::GimbalOdometryOptions()), &compared);
  EXPECT_GE(compared, 15);
}

TEST(ConfigDefaults, SlamYamlEqualsTheStructs) {
  int compared = 0;
  expectYamlAgrees("config/slam.yaml", YAML::LoadFile(kRoot + "/config/slam.yaml"),
                   merged({dumpParameters(slam::SlamConfig()), dumpParameters(slam::SlamNodeConfig())}), &compared);
  EXPECT_GE(compared, 60);
}

TEST(ConfigDefaults, GimbalYamlCfgAndFirmwareGainsAgree) {
  int compared = 0;
  const YAML::Node y = YAML::LoadFile(kRoot + "/config/gimbal.yaml");
  expectYamlAgrees("config/gimbal.yaml", y, dumpParameters(gimbal::DriverConfig()), &compared);
  EXPECT_GE(compared, 15);
  // The gains: the firmware's gc_default_params() is their one source.
  gc_params p;
  gc_default_params(&p);
  const std::map<std::string, std::string> gains = {
      {"pos_kp", std::to_string(p.pos_kp)}, {"pos_ki", std::to_string(p.pos_ki)},
      {"pos_kd", std::to_string(p.pos_kd)}, {"vel_kp", std::to_string(p.vel_kp)},
      {"vel_ki", std::to_string(p.vel_ki)}, {"vel_kd", std::to_string(p.vel_kd)}};
  for (const auto& kv : gains) {
    ASSERT_TRUE(y[kv.first]) << "config/gimbal.yaml has no " << kv.first;
    EXPECT_NEAR(y[kv.first].as<double>(), std::stod(kv.second), 1e-4 * std::max(1.0, std::stod(kv.second)))
        << "config/gimbal.yaml: " << kv.first;
  }
  const auto cfg = cfgDefaults("cfg/GimbalDriver.cfg");
  ASSERT_EQ(cfg.size(), gains.size());
  for (const auto& kv : cfg)
    EXPECT_NEAR(std::stod(kv.second), std::stod(gains.at(kv.first)), 1e-4 * std::max(1.0, std::stod(kv.second)))
        << "cfg/GimbalDriver.cfg: " << kv.first;
}

TEST(ConfigDefaults, TheCheckCatchesADrift) {
  // The comparison itself: a YAML value that differs from the struct fails.
  ::testing::TestPartResultArray failures;
  {
    ::testing::ScopedFakeTestPartResultReporter reporter(::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ALL_THREADS,
                                                         &failures);
    int compared = 0;
    expectYamlAgrees("x.yaml", YAML::Load("knot_interval: 0.001\nmax_wait: 0.1\n"), deskewDefaults(), &compared);
    EXPECT_EQ(compared, 2);
  }
  ASSERT_EQ(failures.size(), 1);
  EXPECT_NE(std::string(failures.GetTestPartResult(0).message()).find("knot_interval"), std::string::npos);
}
