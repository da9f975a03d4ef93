#include "robobim/common/calibration_file.h"

#include "robobim/common/geometry.h"
#include "robobim/common/robot_model.h"
#include "robobim/common/yaml_reader.h"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace robobim {
namespace {

const char* kAxes[6] = {"x", "y", "z", "roll", "pitch", "yaw"};

// Sections calibrate writes for people; not read back.
bool isReportSection(const std::string& key) {
  return key == "prior" || key == "data" || key == "observability" || key == "verdict" || key == "solver";
}

// A 1-sigma as calibrate writes it: a number, possibly .nan or .inf where
// the covariance is not defined (then not kept).
void sigma(const YamlReader& r, const YAML::Node& n, const std::string& entry, std::map<std::string, double>* out) {
  if (n.IsNull()) return;
  double v;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    r.fail(n, entry, "'" + n.Scalar() + "' is not a number");
  }
  if (std::isfinite(v)) (*out)[entry] = v;
}

// A scalar is a number or {value: v, sigma: s, observable: b}.
double scalar(const YamlReader& r, const YAML::Node& n, const std::string& entry,
              std::map<std::string, double>* sigmas) {
  if (n.IsMap()) {
    r.checkKeys(n, entry, {"value", "sigma", "observable"});
    if (!n["value"]) r.fail(n, entry, "missing key 'value'");
    if (n["sigma"]) sigma(r, n["sigma"], entry, sigmas);
    if (n["observable"]) r.boolean(n["observable"], entry + ".observable");
    return r.number(n["value"], entry);
  }
  if (!n.IsScalar()) r.fail(n, entry, "must be a number or {value: number, ...}");
  return r.number(n, entry);
}

bool looksLikeMount(const YAML::Node& n) {
  if (!n.IsMap()) return false;
  const YAML::Node v = n["value"] && n["value"].IsMap() ? n["value"] : n;
  return v["xyz"] || v["rpy"];
}

CalibrationFile::Mount mount(const YamlReader& r, const YAML::Node& node, const std::string& key,
                             std::map<std::string, double>* sigmas) {
  if (!node.IsMap()) r.fail(node, key, "must be {xyz: [x, y, z], rpy: [r, p, y]}");
  r.checkKeys(node, key, {"xyz", "rpy", "sigma", "observable", "value"});
  YAML::Node v = node;
  if (node["value"]) {
    v = node["value"];
    if (!v.IsMap()) r.fail(v, key + ".value", "must be {xyz: [x, y, z], rpy: [r, p, y]}");
    r.checkKeys(v, key + ".value", {"xyz", "rpy"});
  }
  CalibrationFile::Mount m;
  if (v["xyz"]) m.xyz = r.vector(v["xyz"], key + ".xyz", 3);
  if (v["rpy"]) m.rpy = r.vector(v["rpy"], key + ".rpy", 3);
  if (const YAML::Node s = node["sigma"]) {
    r.checkKeys(s, key + ".sigma", {"x", "y", "z", "roll", "pitch", "yaw"});
    for (const char* a : kAxes)
      if (s[a]) sigma(r, s[a], key + "." + a, sigmas);
  }
  if (const YAML::Node o = node["observable"]) r.checkKeys(o, key + ".observable", {"x", "y", "z", "roll", "pitch", "yaw"});
  return m;
}

std::string num(double v) {
  if (v == 0) v = 0;  // no "-0"
  std::ostringstream s;
  s << std::setprecision(12) << v;
  return s.str();
}

std::string vec(const Eigen::Vector3d& v) { return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]"; }

}  // namespace

Eigen::Isometry3d CalibrationFile::Mount::resolve(const Eigen::Isometry3d& nominal) const {
  return poseFromXyzRpy(xyz ? *xyz : Eigen::Vector3d(nominal.translation()),
                        rpy ? *rpy : rpyFromRotation(nominal.linear()));
}

const std::vector<std::string>& CalibrationFile::streams() {
  static const std::vector<std::string> s{"nav_scan", "velodyne_points", "gimbal", "imu", "wheel_odom"};
  return s;
}

namespace {

CalibrationFile fromReader(const YamlReader& r, const RobotModel* model) {
  CalibrationFile c;
  c.source = r.source();
  const YAML::Node& root = r.root();
  if (root.IsNull()) return c;  // an empty file: nominal everything
  if (!root.IsMap()) r.fail(root, "", "expected a mapping (calibration.yaml keys, docs/interfaces.md)");
  r.checkMapping(root, "");
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string key = it->first.Scalar();
    const YAML::Node& v = it->second;
    if (key == "gimbal_zero_offset") {
      c.gimbal_zero_offset = scalar(r, v, key, &c.sigmas);
    } else if (key == "time_offsets") {
      if (!v.IsMap()) r.fail(v, key, "must be a mapping {stream: seconds}");
      r.checkMapping(v, key);
      for (auto s = v.begin(); s != v.end(); ++s) {
        const std::string stream = s->first.Scalar();
        bool known = false;
        std::string list;
        for (const auto& n : CalibrationFile::streams()) {
          known = known || n == stream;
          list += (list.empty() ? "" : ", ") + n;
        }
        if (!known) r.fail(s->first, key, "unknown stream '" + stream + "' (known: " + list + ")");
        c.time_offsets[stream] = scalar(r, s->second, key + "." + stream, &c.sigmas);
      }
    } else if (key == "wheel") {
      r.checkKeys(v, key, {"left_radius_scale", "right_radius_scale", "track_scale"});
      for (auto s = v.begin(); s != v.end(); ++s) {
        const std::string k = s->first.Scalar();
        double* dst = k == "left_radius_scale" ? &c.left_radius_scale
                    : k == "right_radius_scale" ? &c.right_radius_scale : &c.track_scale;
        *dst = scalar(r, s->second, key + "." + k, &c.sigmas);
        if (!(*dst > 0.5 && *dst < 2.0)) r.fail(s->second, key + "." + k, "must be between 0.5 and 2");
      }
    } else if (isReportSection(key)) {
      continue;
    } else if (model && model->hasLink(key)) {
      if (model->parentLink(key).empty()) r.fail(it->first, key, "'" + key + "' is the root link; it has no mount");
      c.mounts[key] = mount(r, v, key, &c.sigmas);
    } else if (!model && looksLikeMount(v)) {
      c.mounts[key] = mount(r, v, key, &c.sigmas);
    } else {
      r.fail(it->first, "", "unknown key '" + key + "' (" + (model ? "a URDF link, " : "a mount {xyz, rpy}, ") +
                                "gimbal_zero_offset, time_offsets or wheel)");
    }
  }
  return c;
}

}  // namespace

CalibrationFile CalibrationFile::load(const std::string& path, const RobotModel* model) {
  return fromReader(YamlReader::load(path, "calibration file"), model);
}

CalibrationFile CalibrationFile::parse(const std::string& yaml, const std::string& source, const RobotModel* model) {
  return fromReader(YamlReader::parse(yaml, source), model);
}

bool CalibrationFile::empty() const {
  return mounts.empty() && !gimbal_zero_offset && time_offsets.empty() && left_radius_scale == 1 &&
         right_radius_scale == 1 && track_scale == 1;
}

double CalibrationFile::timeOffset(const std::string& stream, double fallback) const {
  const auto it = time_offsets.find(stream);
  return it == time_offsets.end() ? fallback : it->second;
}

Eigen::Isometry3d CalibrationFile::mountOr(const std::string& link, const Eigen::Isometry3d& nominal) const {
  const auto it = mounts.find(link);
  return it == mounts.end() ? nominal : it->second.resolve(nominal);
}

void CalibrationFile::applyTo(RobotModel* model) const {
  for (const auto& m : mounts) {
    if (!model->hasLink(m.first))
      throw std::runtime_error((source.empty() ? std::string("calibration") : source) + ": mount '" + m.first +
                               "' is not a link of the robot model");
    if (model->parentLink(m.first).empty())
      throw std::runtime_error(source + ": '" + m.first + "' is the root link; it has no mount");
    model->setJointOrigin(m.first, m.second.resolve(model->jointOrigin(m.first)));
  }
}

std::string CalibrationFile::toYaml() const {
  std::ostringstream out;
  for (const auto& m : mounts) {
    out << m.first << ": {";
    if (m.second.xyz) out << "xyz: " << vec(*m.second.xyz);
    if (m.second.xyz && m.second.rpy) out << ", ";
    if (m.second.rpy) out << "rpy: " << vec(*m.second.rpy);
    out << "}\n";
  }
  if (gimbal_zero_offset) out << "gimbal_zero_offset: " << num(*gimbal_zero_offset) << "\n";
  if (!time_offsets.empty()) {
    out << "time_offsets: {";
    bool first = true;
    for (const auto& t : time_offsets) {
      out << (first ? "" : ", ") << t.first << ": " << num(t.second);
      first = false;
    }
    out << "}\n";
  }
  if (left_radius_scale != 1 || right_radius_scale != 1 || track_scale != 1)
    out << "wheel: {left_radius_scale: " << num(left_radius_scale) << ", right_radius_scale: "
        << num(right_radius_scale) << ", track_scale: " << num(track_scale) << "}\n";
  return out.str();
}

}  // namespace robobim
