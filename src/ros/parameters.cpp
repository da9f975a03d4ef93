#include "robobim/ros/parameters.h"

namespace robobim {
namespace ros_adapter {

YAML::Node toYaml(const XmlRpc::XmlRpcValue& cv) {
  // XmlRpcValue's accessors are not const.
  XmlRpc::XmlRpcValue& v = const_cast<XmlRpc::XmlRpcValue&>(cv);
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean: return YAML::Node(static_cast<bool>(v));
    case XmlRpc::XmlRpcValue::TypeInt: return YAML::Node(static_cast<int>(v));
    case XmlRpc::XmlRpcValue::TypeDouble: return YAML::Node(static_cast<double>(v));
    case XmlRpc::XmlRpcValue::TypeString: return YAML::Node(static_cast<std::string>(v));
    case XmlRpc::XmlRpcValue::TypeArray: {
      YAML::Node n(YAML::NodeType::Sequence);
      for (int i = 0; i < v.size(); ++i) n.push_back(toYaml(v[i]));
      return n;
    }
    case XmlRpc::XmlRpcValue::TypeStruct: {
      YAML::Node n(YAML::NodeType::Map);
      for (auto it = v.begin(); it != v.end(); ++it) n[it->first] = toYaml(it->second);
      return n;
    }
    default: return YAML::Node();
  }
}

YAML::Node paramAsYaml(const ros::NodeHandle& nh, const std::string& key) {
  XmlRpc::XmlRpcValue v;
  if (!nh.getParam(key, v)) return YAML::Node();
  return toYaml(v);
}

Diagnostics makeDiagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& name,
                            const std::string& hardware_id, double period) {
  Diagnostics d;
  d.updater.reset(new diagnostic_updater::Updater(nh, pnh, name));
  d.updater->setHardwareID(hardware_id);
  diagnostic_updater::Updater* u = d.updater.get();
  d.timer = nh.createTimer(ros::Duration(period), [u](const ros::TimerEvent&) { u->update(); });
  return d;
}

std::string numberMap(const ros::NodeHandle& nh, const std::string& key,
                      std::vector<std::pair<std::string, double>>* out) {
  XmlRpc::XmlRpcValue map;
  if (!nh.getParam(key, map)) return "";
  const std::string name = nh.resolveName(key);
  if (map.getType() != XmlRpc::XmlRpcValue::TypeStruct) return name + " must be a map of names to numbers";
  for (auto it = map.begin(); it != map.end(); ++it) {
    XmlRpc::XmlRpcValue& v = it->second;
    switch (v.getType()) {
      case XmlRpc::XmlRpcValue::TypeDouble: out->emplace_back(it->first, static_cast<double>(v)); break;
      case XmlRpc::XmlRpcValue::TypeInt: out->emplace_back(it->first, static_cast<int>(v)); break;
      case XmlRpc::XmlRpcValue::TypeBoolean:
        out->emplace_back(it->first, static_cast<bool>(v) ? 1.0 : 0.0);
        break;
      default: return name + "/" + it->first + " must be a number";
    }
  }
  return "";
}

}  // namespace ros_adapter
}  // namespace robobim
