// calibration.yaml and the calibrated URDF.
//
// calibration.yaml uses the keys of the simulator's true_mounts file
// (docs/interfaces.md), each estimate with its 1 sigma and observability:
//   nav_laser / gimbal_base: {xyz, rpy, sigma: {x..yaw}, observable: {x..yaw}}
//   gimbal_zero_offset: {value, sigma, observable}
//   time_offsets: {nav_scan, velodyne_points, gimbal}: {value, sigma, observable}
//   wheel: {left_radius_scale, right_radius_scale, track_scale}: {value, sigma, observable}
// plus `data`, `observability`, `verdict` and `solver` sections.
#pragma once

#include "robobim/calibration/types.h"
#include "robobim/common/calibration_file.h"

#include <string>

namespace robobim {
namespace calibration {

struct CalibrationFileInfo {
  std::string source;      // e.g. the bag path
  std::string command;     // command line that produced it
  std::string urdf;        // URDF the prior came from
};

std::string calibrationYaml(const CalibrationResult& result, const CalibrationParameters& prior,
                            const CalibrationFileInfo& info = {});
// Writes the text above; throws std::runtime_error naming the path on failure.
void writeCalibrationYaml(const std::string& path, const CalibrationResult& result,
                          const CalibrationParameters& prior, const CalibrationFileInfo& info = {});

// Reads mounts/offsets/intrinsics from a calibration.yaml or a simulator
// true_mounts file (scalars or {value: ...} maps; missing keys keep
// `defaults`). `wheel_time_offset` (optional) gets time_offsets.wheel_odom
// when the file has it (0 otherwise). Throws std::runtime_error naming the
// file and key on malformed input.
// The calibration's unknowns from a parsed calibration file (the one parser,
// common/calibration_file.h); what the file does not give keeps `defaults`.
CalibrationParameters fromCalibrationFile(const CalibrationFile& file, const CalibrationParameters& defaults,
                                          double* wheel_time_offset = nullptr);
CalibrationParameters readCalibrationParameters(const std::string& path,
                                                const CalibrationParameters& defaults,
                                                double* wheel_time_offset = nullptr);
CalibrationParameters parseCalibrationParameters(const std::string& yaml_text,
                                                 const CalibrationParameters& defaults,
                                                 const std::string& source_name = "<string>",
                                                 double* wheel_time_offset = nullptr);

// A copy of the URDF with the calibrated joint origins (written with
// urdfdom's exportURDF). The mount joints are found by their child links.
// With bake_zero_offset the encoder zero offset is folded into the gimbal
// joint's origin, so robot_state_publisher fed with raw encoder readings puts
// the LiDAR where it really is.
std::string calibratedUrdf(const std::string& urdf_xml, const CalibrationParameters& params,
                           const std::string& nav_link = "nav_laser",
                           const std::string& gimbal_link = "gimbal_base",
                           bool bake_zero_offset = true);

}  // namespace calibration
}  // namespace robobim
