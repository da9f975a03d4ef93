// Parameters and diagnostics for nodelets: a core's config struct read from
// the private namespace with the struct's own values as defaults, parameter
// subtrees handed to the cores' YAML parsers, and the diagnostics set-up
// every nodelet repeats.
#pragma once

#include "robobim/common/parameters.h"

#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/node_handle.h>
#include <ros/timer.h>
#include <xmlrpcpp/XmlRpcValue.h>
#include <yaml-cpp/yaml.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace robobim {
namespace ros_adapter {

// Reads the parameters a struct lists with forEachParameter() (see
// common/parameters.h) from `pnh`, each defaulting to the struct's value.
class ParameterReader {
 public:
  explicit ParameterReader(const ros::NodeHandle& pnh, std::string prefix = "")
      : pnh_(pnh), prefix_(std::move(prefix)) {}
  void operator()(const char* name, double& v) const { pnh_.param(prefix_ + name, v, v); }
  void operator()(const char* name, float& v) const {
    double d = v;
    pnh_.param(prefix_ + name, d, d);
    v = static_cast<float>(d);
  }
  void operator()(const char* name, int& v) const { pnh_.param(prefix_ + name, v, v); }
  void operator()(const char* name, bool& v) const { pnh_.param(prefix_ + name, v, v); }
  void operator()(const char* name, std::string& v) const { pnh_.param(prefix_ + name, v, v); }
  void operator()(const char* name, std::vector<double>& v) const { pnh_.param(prefix_ + name, v, v); }

 private:
  const ros::NodeHandle& pnh_;
  std::string prefix_;
};

template <class Config>
void loadConfig(const ros::NodeHandle& pnh, Config* config, const std::string& prefix = "") {
  forEachParameter(*config, ParameterReader(pnh, prefix));
}

// A parameter subtree (XmlRpc) as YAML, so a core's own YAML parser checks
// it with the same messages as its files.
YAML::Node toYaml(const XmlRpc::XmlRpcValue& value);
// The parameter `key` of `nh` as YAML; a null node when it is not set.
YAML::Node paramAsYaml(const ros::NodeHandle& nh, const std::string& key);

// Diagnostics named after the nodelet (so several instances differ), updated
// by a timer every `period` seconds. Keep both returned objects alive.
struct Diagnostics {
  std::unique_ptr<diagnostic_updater::Updater> updater;
  ros::Timer timer;
};
Diagnostics makeDiagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& name,
                            const std::string& hardware_id, double period = 1.0);

// A parameter map {name: number, ...} (booleans as 1/0), appended to `out` as
// (name, value) pairs: "" (also when `key` is not set) or what is wrong.
std::string numberMap(const ros::NodeHandle& nh, const std::string& key,
                      std::vector<std::pair<std::string, double>>* out);

}  // namespace ros_adapter
}  // namespace robobim
