// dynamic_reconfigure <-> config structs (common/parameters.h), by
// parameter name: a core's struct stays the one source of the values, the
// generated <Name>Config only carries them (issue 12).
//
//   PlannerConfig dr;
//   ros_adapter::toReconfigure(config, &dr);  // the struct's values (e.g. after loadConfig)
//   server.updateConfig(dr);                  // before setCallback: the server starts from them
//   ... callback(PlannerConfig& dr, uint32_t) { ros_adapter::fromReconfigure(dr, &config); }
#pragma once

#include <dynamic_reconfigure/Config.h>
#include <dynamic_reconfigure/config_tools.h>

#include <string>

namespace robobim {
namespace ros_adapter {

namespace detail {

// Sets the values the message has (same name and type) from the visited members.
struct ReconfigureWriter {
  dynamic_reconfigure::Config* msg;
  template <typename T>
  void set(const char* name, const T& v) const {
    for (auto& p : dynamic_reconfigure::ConfigTools::getVectorForType(*msg, v))
      if (p.name == name) p.value = v;
  }
  void operator()(const char* name, const double& v) const { set(name, v); }
  void operator()(const char* name, const float& v) const { set(name, static_cast<double>(v)); }
  void operator()(const char* name, const int& v) const { set(name, v); }
  void operator()(const char* name, const bool& v) const { set(name, v); }
  void operator()(const char* name, const std::string& v) const { set(name, v); }
};

// Reads the visited members the message has; the others keep their values.
struct ReconfigureReader {
  const dynamic_reconfigure::Config* msg;
  void operator()(const char* name, double& v) const { dynamic_reconfigure::ConfigTools::getParameter(*msg, name, v); }
  void operator()(const char* name, float& v) const {
    double d = v;
    if (dynamic_reconfigure::ConfigTools::getParameter(*msg, name, d)) v = static_cast<float>(d);
  }
  void operator()(const char* name, int& v) const { dynamic_reconfigure::ConfigTools::getParameter(*msg, name, v); }
  void operator()(const char* name, bool& v) const { dynamic_reconfigure::ConfigTools::getParameter(*msg, name, v); }
  void operator()(const char* name, std::string& v) const {
    dynamic_reconfigure::ConfigTools::getParameter(*msg, name, v);
  }
};

}  // namespace detail

// Every parameter of `config` that the .cfg also has, into `dr` (clamped to
// the .cfg's range); dr's other parameters keep their values.
template <class Config, class DrConfig>
void toReconfigure(Config config, DrConfig* dr) {
  dynamic_reconfigure::Config msg;
  dr->__toMessage__(msg);
  forEachParameter(config, detail::ReconfigureWriter{&msg});
  dr->__fromMessage__(msg);
  dr->__clamp__();
}

// Every parameter of `config` that the .cfg has, from `dr`.
template <class DrConfig, class Config>
void fromReconfigure(const DrConfig& dr, Config* config) {
  dynamic_reconfigure::Config msg;
  dr.__toMessage__(msg);
  forEachParameter(*config, detail::ReconfigureReader{&msg});
}

}  // namespace ros_adapter
}  // namespace robobim
