// The ROS-free part of robobim/Simulator: its parameters (SimConfig and
// SimNodeConfig by name, config/sim.yaml against the structs' defaults), the
// initial gimbal command, and the real-time pacer.
#include "robobim/common/parameters.h"
#include "robobim/sim/sim_node.h"
#include "sim_test_util.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cstdlib>
#include <map>
#include <string>

using namespace robobim;
using namespace robobim::sim;

namespace {

// config/sim.yaml's scalars as "a/b" -> text.
void flatten(const YAML::Node& n, const std::string& prefix, std::map<std::string, std::string>* out) {
  for (auto it = n.begin(); it != n.end(); ++it) {
    const std::string key = prefix + it->first.as<std::string>();
    if (it->second.IsMap()) flatten(it->second, key + "/", out);
    else (*out)[key] = it->second.as<std::string>();
  }
}

bool sameValue(const std::string& yaml, const std::string& dumped) {
  if (yaml == dumped) return true;
  char* end = nullptr;
  const double a = std::strtod(yaml.c_str(), &end);
  if (*end != '\0' || end == yaml.c_str()) return false;
  const double b = std::strtod(dumped.c_str(), &end);
  return *end == '\0' && a == b;
}

// A parameter reader that finds seed = 7 and nothing else.
struct SetSeed {
  void operator()(const char* name, int& v) const {
    if (std::string(name) == "seed") v = 7;
  }
  template <typename T>
  void operator()(const char*, T&) const {}
};

}  // namespace

TEST(SimNode, ConfigFileAgreesWithTheStructDefaults) {
  std::map<std::string, std::string> file;
  flatten(YAML::LoadFile(test::root() + "/config/sim.yaml"), "", &file);
  std::map<std::string, std::string> defaults = dumpParameters(SimConfig());
  for (const auto& kv : dumpParameters(SimNodeConfig())) defaults.insert(kv);
  ASSERT_GT(file.size(), 15u);
  int compared = 0;
  for (const auto& kv : file) {
    // ~gimbal/<model>/<name>: overrides of the axis' own defaults, not struct members.
    if (kv.first.rfind("gimbal/firmware/", 0) == 0 || kv.first.rfind("gimbal/simple/", 0) == 0) continue;
    const auto d = defaults.find(kv.first);
    ASSERT_NE(d, defaults.end()) << "config/sim.yaml sets '" << kv.first << "', which is no parameter";
    EXPECT_TRUE(sameValue(kv.second, d->second))
        << kv.first << ": config/sim.yaml " << kv.second << ", struct default " << d->second;
    ++compared;
  }
  EXPECT_GT(compared, 15);
  // The parameter names the nodelet has always read.
  for (const char* name : {"world", "urdf", "robot_config", "true_mounts", "seed", "velodyne/rpm",
                           "velodyne/timing", "gimbal_config", "real_time_factor", "duration", "map_frame",
                           "publish_map_to_odom", "gimbal/sweep_rate"})
    EXPECT_EQ(defaults.count(name), 1u) << name;
  EXPECT_EQ(defaults["seed"], "1");
}

TEST(SimNode, SeedGoesThroughTheParameterAsAnInteger) {
  SimConfig c;
  c.seed = 42;
  EXPECT_EQ(dumpParameters(c)["seed"], "42");
  forEachParameter(c, SetSeed());
  EXPECT_EQ(c.seed, 7u);
}

TEST(SimNode, InitialGimbalCommandAndBadValues) {
  SimNodeConfig n;
  SimConfig c;
  EXPECT_EQ(n.apply(&c), "");
  EXPECT_FALSE(c.gimbal_initial_command);

  n.gimbal_initial_mode = "sweep";
  n.gimbal_sweep_min = -0.5;
  n.gimbal_sweep_max = 0.7;
  n.gimbal_sweep_rate = 0.3;
  EXPECT_EQ(n.apply(&c), "");
  EXPECT_TRUE(c.gimbal_initial_command);
  EXPECT_EQ(c.gimbal_initial.mode, GimbalCommandData::SWEEP);
  EXPECT_TRUE(c.gimbal_initial.arm);
  EXPECT_DOUBLE_EQ(c.gimbal_initial.sweep_min, -0.5);
  EXPECT_DOUBLE_EQ(c.gimbal_initial.sweep_max, 0.7);
  EXPECT_DOUBLE_EQ(c.gimbal_initial.sweep_rate, 0.3);

  n.gimbal_initial_mode = "angle";
  n.gimbal_initial_angle = 0.25;
  EXPECT_EQ(n.apply(&c), "");
  EXPECT_EQ(c.gimbal_initial.mode, GimbalCommandData::ANGLE);
  EXPECT_DOUBLE_EQ(c.gimbal_initial.angle, 0.25);

  SimConfig untouched;
  n.gimbal_initial_mode = "spin";
  EXPECT_NE(n.apply(&untouched).find("gimbal/initial_mode 'spin' is not one of"), std::string::npos);
  EXPECT_FALSE(untouched.gimbal_initial_command);
  n.gimbal_initial_mode = "disabled";
  n.real_time_factor = -1;
  EXPECT_NE(n.apply(&untouched).find("real_time_factor must be >= 0"), std::string::npos);
  n.real_time_factor = 1;
  n.clock_rate = 0;
  EXPECT_NE(n.apply(&untouched).find("clock_rate must be > 0"), std::string::npos);
}

TEST(SimNode, PacerSleepsToTheFactorAndNeverAtZero) {
  using Clock = std::chrono::steady_clock;
  auto wall = [](Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); };
  {
    RealTimePacer fast(0.0, 1.0);
    const auto a = Clock::now();
    for (int i = 1; i <= 1000; ++i) fast.pace(1.0 + i);  // 1000 s of sim time
    EXPECT_LT(wall(a), 0.5);
  }
  RealTimePacer pacer(20.0, 1.0);
  const auto a = Clock::now();
  for (int i = 1; i <= 10; ++i) pacer.pace(1.0 + 0.02 * i);  // 0.2 s of sim at 20 x: >= 10 ms
  EXPECT_GE(wall(a), 0.2 / 20);
  const double measured = pacer.measure(1.2);
  EXPECT_GT(measured, 0);
  EXPECT_LE(measured, 20.0 * 1.001);  // it slept, so it cannot have been faster
  EXPECT_GE(pacer.wallElapsed(), 0.2 / 20);
}
