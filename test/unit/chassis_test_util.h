// Shared helpers of the chassis tests (test_chassis_*.cpp).
#pragma once

#include "robobim/chassis/profile.h"
#include "robobim/common/robot_model.h"

#include <gtest/gtest.h>

#include <string>

namespace robobim {
namespace chassis {
namespace test {

inline std::string legacyProfilePath() { return std::string(ROBOBIM_SOURCE_DIR) + "/config/chassis/rmp_legacy.yaml"; }
inline ProtocolProfile legacyProfile() { return ProtocolProfile::load(legacyProfilePath()); }
// The chassis of config/robot.yaml (the one place its numbers live).
inline ChassisParams robotChassis() { return RobotModel::loadDefault(ROBOBIM_SOURCE_DIR).chassis(); }

// Message of the exception `f` throws ("" when it does not throw).
template <class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace test
}  // namespace chassis
}  // namespace robobim
