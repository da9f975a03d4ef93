#include "robobim/common/yaml_reader.h"

#include "robobim/common/file_io.h"

#include <cmath>
#include <set>

namespace robobim {

YamlReader YamlReader::parse(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw std::runtime_error(source + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(source + ": not valid YAML: " + e.what());
  }
  YamlReader r(root, source);
  r.checkNoDuplicateKeys(root);
  return r;
}

YamlReader YamlReader::load(const std::string& path, const std::string& what) {
  // 64 MiB: far beyond any of our files, and a refusal instead of an
  // allocation when a path points at something else.
  return parse(readFile(path, what, uint64_t(64) << 20), path);
}

std::string YamlReader::where(const YAML::Node& node) const {
  const int line = node.IsDefined() && node.Mark().line >= 0 ? node.Mark().line + 1 : 0;
  return source_ + ":" + std::to_string(line);
}

void YamlReader::fail(const YAML::Node& node, const std::string& entry, const std::string& what) const {
  throw std::runtime_error(where(node) + ": " + (entry.empty() ? "" : entry + ": ") + what);
}

void YamlReader::checkMapping(const YAML::Node& node, const std::string& entry) const {
  if (!node.IsMap()) fail(node, entry, "expected a mapping {key: value, ...}");
  std::set<std::string> seen;
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (!seen.insert(key).second) fail(it->first, entry, "key '" + key + "' is given twice");
  }
}

void YamlReader::checkKeys(const YAML::Node& node, const std::string& entry,
                           std::initializer_list<const char*> allowed) const {
  checkMapping(node, entry);
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.Scalar();
    bool ok = false;
    for (const char* a : allowed) ok = ok || key == a;
    if (!ok) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      fail(it->first, entry, "unknown key '" + key + "' (allowed: " + list + ")");
    }
  }
}

void YamlReader::checkNoDuplicateKeys(const YAML::Node& node) const {
  if (node.IsMap()) {
    std::set<std::string> seen;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (!seen.insert(key).second) fail(it->first, "", "key '" + key + "' is given twice");
      checkNoDuplicateKeys(it->second);
    }
  } else if (node.IsSequence()) {
    for (const auto& child : node) checkNoDuplicateKeys(child);
  }
}

double YamlReader::number(const YAML::Node& n, const std::string& entry) const {
  if (!n.IsScalar()) fail(n, entry, "expected a number");
  double v;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(n, entry, "'" + n.Scalar() + "' is not a number");
  }
  if (!std::isfinite(v)) fail(n, entry, "value is not finite");
  return v;
}

int YamlReader::integer(const YAML::Node& n, const std::string& entry) const {
  if (!n.IsScalar()) fail(n, entry, "expected an integer");
  try {
    return n.as<int>();
  } catch (const YAML::Exception&) {
    fail(n, entry, "'" + n.Scalar() + "' is not an integer");
  }
}

bool YamlReader::boolean(const YAML::Node& n, const std::string& entry) const {
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    fail(n, entry, "expected true or false");
  }
}

std::string YamlReader::string(const YAML::Node& n, const std::string& entry) const {
  if (!n.IsScalar()) fail(n, entry, "expected a string");
  return n.Scalar();
}

Eigen::VectorXd YamlReader::vector(const YAML::Node& n, const std::string& entry, int size) const {
  if (!n.IsSequence() || static_cast<int>(n.size()) != size)
    fail(n, entry, "expected a list of " + std::to_string(size) + " numbers");
  Eigen::VectorXd v(size);
  for (int i = 0; i < size; ++i) v[i] = number(n[i], entry);
  return v;
}

Eigen::Vector3d YamlReader::vector3(const YAML::Node& n, const std::string& entry) const {
  return vector(n, entry, 3);
}

}  // namespace robobim
