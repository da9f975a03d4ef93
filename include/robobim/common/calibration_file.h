// calibration.yaml — the output of `robobim calibrate` and the simulator's
// true_mounts file share one format and this one parser (issue 12). Keys
// (docs/interfaces.md):
//
//   <link>: {xyz: [x, y, z], rpy: [r, p, y]}   pose of a URDF link in its parent
//                                              (either key may be left out: the
//                                              URDF value is kept); sigma and
//                                              observable sub-keys are read too
//   gimbal_zero_offset: 0.01                   [rad] encoder reading - true angle
//   time_offsets: {nav_scan: 0.012, ...}       [s] sensor stamp - true time;
//                                              streams nav_scan, velodyne_points,
//                                              gimbal, imu, wheel_odom
//   wheel: {left_radius_scale, right_radius_scale, track_scale}
//                                              true = nominal x scale (0.5 .. 2)
//
// A scalar is a number or {value: v, sigma: s, observable: b}. The sections
// calibrate writes for people (prior, data, observability, verdict, solver)
// are skipped. Any other key is refused with FILE:LINE, as are duplicate keys.
// ROS-free.
#pragma once

#include <Eigen/Geometry>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace robobim {
class RobotModel;

struct CalibrationFile {
  // A mount as written: either part may be absent (keeps the URDF's).
  struct Mount {
    std::optional<Eigen::Vector3d> xyz, rpy;
    // The pose with the absent parts taken from `nominal`.
    Eigen::Isometry3d resolve(const Eigen::Isometry3d& nominal) const;
  };

  std::string source;                       // file name, for messages ("" = none)
  std::map<std::string, Mount> mounts;      // link -> pose in its URDF parent
  std::optional<double> gimbal_zero_offset; // [rad]
  std::map<std::string, double> time_offsets;  // stream -> [s]
  double left_radius_scale = 1, right_radius_scale = 1, track_scale = 1;
  std::map<std::string, double> sigmas;     // "nav_laser.x", "time_offsets.gimbal", ... when given

  // The streams a time offset may be given for.
  static const std::vector<std::string>& streams();

  // Reads and checks the file; throws std::runtime_error "FILE:LINE: what".
  // With `model`, mount keys must be non-root links of it; without, any key
  // whose value is {xyz, rpy} is taken as a mount (checked when applied).
  static CalibrationFile load(const std::string& path, const RobotModel* model = nullptr);
  static CalibrationFile parse(const std::string& yaml, const std::string& source = "<string>",
                               const RobotModel* model = nullptr);

  bool empty() const;
  // Offset of `stream` (one of streams()), or `fallback` when not given.
  double timeOffset(const std::string& stream, double fallback = 0.0) const;
  bool hasTimeOffset(const std::string& stream) const { return time_offsets.count(stream) > 0; }
  // The mount of `link` resolved against `nominal`, or `nominal` when absent.
  Eigen::Isometry3d mountOr(const std::string& link, const Eigen::Isometry3d& nominal) const;
  // Replaces the joint origins of the mounted links in `model`; throws
  // std::runtime_error naming the file when a link is unknown or the root.
  void applyTo(RobotModel* model) const;

  // The file's keys as YAML (mounts, offsets, scales; no sigmas): what
  // load() reads back to the same values.
  std::string toYaml() const;
};

}  // namespace robobim
