// Shared helpers of the calibration tests (test_calibration_*.cpp).
#pragma once

#include "robobim/calibration/calibrator.h"

#include <set>
#include <string>

namespace robobim {
namespace calibration {
namespace test {

// Indices of the parameters the calibration flagged as not observable.
inline std::set<int> unobservable(const CalibrationResult& r) {
  std::set<int> s;
  for (int p = 0; p < kNumParams; ++p)
    if (!r.estimates[p].observable) s.insert(p);
  return s;
}

// "a, b, c": the parameter names of `s`, for failure messages.
inline std::string names(const std::set<int>& s) {
  std::string out;
  for (int p : s) out += std::string(out.empty() ? "" : ", ") + paramName(p);
  return out;
}

}  // namespace test
}  // namespace calibration
}  // namespace robobim
