// The one YAML reader of RoboBIM's own files (worlds, calibration files,
// configs): every error is "FILE:LINE: ENTRY: what is wrong", duplicate keys
// and unknown keys are refused, numbers must be finite. Built on yaml-cpp
// (which silently keeps the first of two equal keys). ROS-free.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <initializer_list>
#include <stdexcept>
#include <string>

namespace robobim {

class YamlReader {
 public:
  // Reads and parses PATH; a missing file, a directory or a syntax error
  // throws std::runtime_error naming the file (and the line). `what` names
  // the file's role ("world file", "calibration file").
  static YamlReader load(const std::string& path, const std::string& what = "YAML file");
  static YamlReader parse(const std::string& text, const std::string& source = "<string>");

  const YAML::Node& root() const { return root_; }
  const std::string& source() const { return source_; }

  // FILE:LINE of a node (LINE 0 when it has no position).
  std::string where(const YAML::Node& node) const;
  [[noreturn]] void fail(const YAML::Node& node, const std::string& entry, const std::string& what) const;

  // `node` must be a mapping whose keys are all in `allowed` and none twice.
  void checkKeys(const YAML::Node& node, const std::string& entry,
                 std::initializer_list<const char*> allowed) const;
  // `node` must be a mapping without a key given twice (any keys).
  void checkMapping(const YAML::Node& node, const std::string& entry) const;
  // Refuses a key given twice anywhere below `node`.
  void checkNoDuplicateKeys(const YAML::Node& node) const;

  double number(const YAML::Node& node, const std::string& entry) const;
  int integer(const YAML::Node& node, const std::string& entry) const;
  bool boolean(const YAML::Node& node, const std::string& entry) const;
  std::string string(const YAML::Node& node, const std::string& entry) const;
  // A list of exactly `size` finite numbers.
  Eigen::VectorXd vector(const YAML::Node& node, const std::string& entry, int size) const;
  Eigen::Vector3d vector3(const YAML::Node& node, const std::string& entry) const;

 private:
  YamlReader(YAML::Node root, std::string source) : root_(std::move(root)), source_(std::move(source)) {}
  YAML::Node root_;
  std::string source_;
};

}  // namespace robobim
