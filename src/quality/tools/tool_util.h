// Small helpers shared by the quality CLI tools (source dir, JSON lists);
// argument parsing is common/cli_args.h.
#pragma once

#include "robobim/common/cli_args.h"

#include <cstdlib>
#include <cstring>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace robobim {
namespace tools {

using cli::parseList;
using cli::parseNumber;

inline std::string sourceDir() {
  const char* env = std::getenv("ROBOBIM_ROOT");
  return env && *env ? std::string(env) : std::string(ROBOBIM_SOURCE_DIR);
}

inline std::string jsonList(const std::vector<double>& v, int precision = 17) {
  std::ostringstream ss;
  ss.precision(precision);
  ss << "[";
  for (size_t i = 0; i < v.size(); ++i) ss << (i ? ", " : "") << v[i];
  ss << "]";
  return ss.str();
}

}  // namespace tools
}  // namespace robobim
