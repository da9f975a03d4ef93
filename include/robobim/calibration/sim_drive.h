// A calibration drive on the simulator core (ROS-free): figure-eights
// (turns both ways, speed varying) while the gimbal holds at several angles,
// every sensor stream fed through CalibrationFrontEnd as it is produced.
// `robobim calibrate --sim` and the calibration tests use it; the truth it
// returns is the simulator's true mounts, so the estimate can be checked.
#pragma once

#include "robobim/calibration/frontend.h"
#include "robobim/calibration/types.h"

#include <cstdint>
#include <string>
#include <vector>

namespace robobim {
namespace calibration {

struct SimDriveConfig {
  std::string package_dir;           // for the default URDF, configs and world
  std::string world;                 // "" = config/worlds/calibration_bay.yaml
  std::string true_mounts;           // "" = nominal mounts
  double duration = 90;              // [s] of driving
  uint64_t seed = 1;
  bool noise = true;
  bool velodyne = true;              // false: wheels + nav LiDAR only (fast)
  // Figure-eight: two circles of `radius` about (cx -+ radius, cy), the
  // speed modulated by +-speed_variation around `speed`.
  double cx = 7.0, cy = 5.0, radius = 2.0;
  double speed = 0.5, speed_variation = 0.3;
  // Gimbal holds (commanded true angles, rad), `hold_time` s each, cycled.
  std::vector<double> gimbal_angles = {0.0, -0.35, 0.35};
  double hold_time = 12;
  int threads = 2;
};

struct SimDriveResult {
  CalibrationData data;
  FrontEndStats stats;
  CalibrationParameters truth;       // the simulator's true mounts, offsets and intrinsics
  CalibrationParameters nominal;     // the URDF's
  SensorGeometry geometry;
  std::string urdf_path;
  double distance = 0;               // [m] driven (truth)
  uint64_t collisions = 0;
  double wall_time = 0;              // [s] simulation + front-ends
  // Ground truth of base_link (planar, world frame) at the simulator's true
  // time, every simulator ground-truth sample: for front-end error analysis.
  struct TruthPose {
    double time;
    double x, y, yaw;
  };
  std::vector<TruthPose> ground_truth;
};

// Errors of an estimate against the truth, in human units. The gimbal
// mount and zero offset are compared in the calibration's gauge (the pitch
// of gimbal_base and the zero offset cannot be told apart; the truth is
// re-expressed with gimbal_base's gauge coordinate at the nominal value, so
// the LiDAR poses are the same for every reading).
struct TruthErrors {
  double nav_xy_mm = 0, nav_yaw_deg = 0;
  double gimbal_xyz_mm = 0;           // |translation error| of gimbal_base (gauge)
  double gimbal_yaw_deg = 0;
  double lidar_rollpitch_deg = 0;     // worst roll/pitch of the LiDAR pose at the given readings
  double lidar_xyz_mm = 0;            // worst LiDAR position error at the given readings
  double gimbal_zero_deg = 0;         // gauge-equivalent zero offset
  double time_offset_ms = 0;          // worst of the estimated (observable) time offsets
  double wheel_pct = 0;               // worst of the three scales
};
TruthErrors compareWithTruth(const CalibrationResult& result, const CalibrationParameters& truth,
                             const CalibrationParameters& nominal, const SensorGeometry& geometry,
                             const std::vector<double>& true_gimbal_angles);

// Throws std::runtime_error (from the simulator: bad file, start pose in collision).
SimDriveResult runSimulatedCalibrationDrive(const SimDriveConfig& config,
                                            const FrontEndOptions& frontend = {});

}  // namespace calibration
}  // namespace robobim
