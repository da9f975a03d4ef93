#include "robobim/sim/sensor_config.h"

#include "robobim/common/file_io.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace robobim {
namespace sim {

namespace {

YAML::Node loadYaml(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw std::runtime_error(source + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax: " +
                             e.msg);
  }
}

[[noreturn]] void fail(const std::string& source, const YAML::Node& n, const std::string& what) {
  const int line = n.IsDefined() && !n.IsNull() ? n.Mark().line + 1 : 0;
  throw std::runtime_error(source + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " +
                           what);
}

double num(const std::string& source, const YAML::Node& map, const char* key, bool required,
           double fallback) {
  const YAML::Node n = map[key];
  if (!n) {
    if (required) fail(source, map, std::string("missing key '") + key + "'");
    return fallback;
  }
  try {
    const double v = n.as<double>();
    if (!std::isfinite(v)) fail(source, n, std::string("'") + key + "' is not finite");
    return v;
  } catch (const YAML::Exception&) {
    fail(source, n, std::string("'") + key + "' is not a number");
  }
}

std::vector<double> degList(const std::string& source, const YAML::Node& map, const char* key) {
  const YAML::Node n = map[key];
  if (!n || !n.IsSequence()) fail(source, map, std::string("missing list '") + key + "'");
  std::vector<double> out;
  for (const auto& x : n) {
    try {
      out.push_back(x.as<double>() * M_PI / 180.0);
    } catch (const YAML::Exception&) {
      fail(source, x, std::string("'") + key + "' has a non-number entry");
    }
  }
  return out;
}

}  // namespace

Vlp32Config Vlp32Config::load(const std::string& path, const std::string& timing, double rpm) {
  return parse(readFile(path, "sensor config"), path, timing, rpm);
}

Vlp32Config Vlp32Config::parse(const std::string& text, const std::string& source,
                               const std::string& timing_override, double rpm_override) {
  const YAML::Node y = loadYaml(text, source);
  Vlp32Config c;
  if (y["model"]) c.model = y["model"].as<std::string>();
  c.rpm = rpm_override > 0 ? rpm_override : num(source, y, "rpm", true, 0);
  if (c.rpm < 300 || c.rpm > 1200)
    throw std::runtime_error(source + ": rpm " + std::to_string(c.rpm) +
                             " is outside the VLP-32C's 300 .. 1200");
  c.min_range = num(source, y, "min_range", true, 0);
  c.max_range = num(source, y, "max_range", true, 0);
  c.range_noise_sigma = num(source, y, "range_noise_sigma", true, 0);
  c.dropout_probability = num(source, y, "dropout_probability", false, 0.0);
  if (c.dropout_probability < 0 || c.dropout_probability >= 1)
    throw std::runtime_error(source + ": dropout_probability must be in [0, 1)");
  if (!(c.max_range > c.min_range) || c.min_range < 0 || c.range_noise_sigma < 0)
    throw std::runtime_error(source + ": need 0 <= min_range < max_range, range_noise_sigma >= 0");
  c.timing = timing_override.empty() ? (y["timing"] ? y["timing"].as<std::string>() : "velodyne")
                                     : timing_override;
  const YAML::Node models = y["timing_models"];
  if (!models || !models.IsMap()) fail(source, y, "missing map 'timing_models'");
  const YAML::Node m = models[c.timing];
  if (!m) {
    std::string names;
    for (auto it = models.begin(); it != models.end(); ++it)
      names += (names.empty() ? "" : ", ") + it->first.as<std::string>();
    fail(source, models, "timing model '" + c.timing + "' not in timing_models (" + names + ")");
  }
  c.cycle = num(source, m, "cycle_us", true, 0) * 1e-6;
  c.group = num(source, m, "group_us", true, 0) * 1e-6;
  c.lasers_per_group = static_cast<int>(num(source, m, "lasers_per_group", true, 0));
  c.vertical_angles = degList(source, y, "vertical_angles_deg");
  c.azimuth_offsets = degList(source, y, "azimuth_offsets_deg");
  const int n = c.lasers();
  if (n == 0) fail(source, y["vertical_angles_deg"], "vertical_angles_deg is empty");
  if (static_cast<int>(c.azimuth_offsets.size()) != n)
    fail(source, y["azimuth_offsets_deg"],
         "azimuth_offsets_deg has " + std::to_string(c.azimuth_offsets.size()) + " entries, " +
             "vertical_angles_deg " + std::to_string(n));
  if (c.lasers_per_group < 1 || c.group <= 0 || c.cycle <= 0)
    fail(source, m, "timing model needs cycle_us > 0, group_us > 0, lasers_per_group >= 1");
  const int groups = (n + c.lasers_per_group - 1) / c.lasers_per_group;
  if ((groups - 1) * c.group >= c.cycle)
    fail(source, m, "the " + std::to_string(groups) + " firing groups do not fit in one cycle");
  // Ring = rank of the vertical angle (bottom-up), ties by laser id.
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return c.vertical_angles[a] < c.vertical_angles[b]; });
  c.ring.assign(n, 0);
  for (int r = 0; r < n; ++r) c.ring[order[r]] = static_cast<uint16_t>(r);
  return c;
}

NavLidarConfig NavLidarConfig::load(const std::string& path) { return parse(readFile(path, "sensor config"), path); }

NavLidarConfig NavLidarConfig::parse(const std::string& text, const std::string& source) {
  const YAML::Node y = loadYaml(text, source);
  NavLidarConfig c;
  c.scan_rate = num(source, y, "scan_rate", true, 0);
  c.samples_per_revolution = static_cast<int>(num(source, y, "samples_per_revolution", true, 0));
  c.min_range = num(source, y, "min_range", true, 0);
  c.max_range = num(source, y, "max_range", true, 0);
  c.range_noise_sigma = num(source, y, "range_noise_sigma", true, 0);
  c.dropout_probability = num(source, y, "dropout_probability", false, 0.0);
  if (c.dropout_probability < 0 || c.dropout_probability >= 1)
    throw std::runtime_error(source + ": dropout_probability must be in [0, 1)");
  if (c.scan_rate <= 0 || c.samples_per_revolution < 3 || !(c.max_range > c.min_range) ||
      c.range_noise_sigma < 0)
    throw std::runtime_error(source + ": need scan_rate > 0, samples_per_revolution >= 3, "
                                      "min_range < max_range, range_noise_sigma >= 0");
  return c;
}

ImuConfig ImuConfig::load(const std::string& path) { return parse(readFile(path, "sensor config"), path); }

ImuConfig ImuConfig::parse(const std::string& text, const std::string& source) {
  const YAML::Node y = loadYaml(text, source);
  ImuConfig c;
  c.rate = num(source, y, "rate", true, 0);
  c.gyro_noise_density = num(source, y, "gyro_noise_density", true, 0);
  c.gyro_bias_stability = num(source, y, "gyro_bias_stability", true, 0);
  c.gyro_bias_random_walk = num(source, y, "gyro_bias_random_walk", true, 0);
  c.accel_noise_density = num(source, y, "accel_noise_density", true, 0);
  c.accel_bias_stability = num(source, y, "accel_bias_stability", true, 0);
  c.accel_bias_random_walk = num(source, y, "accel_bias_random_walk", true, 0);
  c.gyro_range = num(source, y, "gyro_range", false, c.gyro_range);
  c.accel_range = num(source, y, "accel_range", false, c.accel_range);
  if (c.rate <= 0) throw std::runtime_error(source + ": rate must be > 0");
  for (double v : {c.gyro_noise_density, c.gyro_bias_stability, c.gyro_bias_random_walk,
                   c.accel_noise_density, c.accel_bias_stability, c.accel_bias_random_walk})
    if (v < 0) throw std::runtime_error(source + ": noise parameters must be >= 0");
  return c;
}

}  // namespace sim
}  // namespace robobim
