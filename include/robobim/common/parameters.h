// Config structs list their parameters once, by name and member:
//
//   template <class Visit> void forEachParameter(DeskewConfig& c, Visit&& visit) {
//     visit("knot_interval", c.knot_interval);
//     ...
//   }
//
// The struct's initialisers are the one source of every default (issue 12):
// src/ros reads the listed parameters from a nodelet's private namespace with
// the struct's values as defaults (kiss-icp's pattern), and the defaults test
// dumps them to compare with config/*.yaml and cfg/*.cfg. Members may be
// double, float, int, bool, std::string or std::vector<double>. ROS-free.
#pragma once

#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace robobim {

// Every parameter of a config as text, for the defaults test and --help.
struct ParameterDump {
  std::string prefix;
  std::map<std::string, std::string> values;
  void operator()(const char* name, const double& v) { put(name, v); }
  void operator()(const char* name, const float& v) { put(name, static_cast<double>(v)); }
  void operator()(const char* name, const int& v) { put(name, v); }
  void operator()(const char* name, const bool& v) { values[prefix + name] = v ? "true" : "false"; }
  void operator()(const char* name, const std::string& v) { values[prefix + name] = v; }
  void operator()(const char* name, const std::vector<double>& v) {
    std::ostringstream s;
    s.precision(17);
    s << "[";
    for (size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v[i];
    s << "]";
    values[prefix + name] = s.str();
  }

 private:
  template <typename T>
  void put(const char* name, const T& v) {
    std::ostringstream s;
    s.precision(17);
    s << v;
    values[prefix + name] = s.str();
  }
};

template <class Config>
std::map<std::string, std::string> dumpParameters(Config config, const std::string& prefix = "") {
  ParameterDump d;
  d.prefix = prefix;
  forEachParameter(config, d);
  return d.values;
}

}  // namespace robobim
