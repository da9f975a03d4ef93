// From raw sensor streams to CalibrationData, ROS-free: runs the nav-LiDAR
// and gimbal-LiDAR odometry front-ends (robobim_odometry) on the scans and
// sweeps, extracts the floor plane from each (sub-sampled) sweep, and keeps
// the wheel odometry and encoder readings as they come. `robobim calibrate`
// feeds it from a rosbag or from the simulator core; the calibration test
// feeds it from the simulator core.
#pragma once

#include "robobim/calibration/types.h"
#include "robobim/odometry/gimbal_lidar_odometry.h"
#include "robobim/odometry/nav_lidar_odometry.h"

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

namespace robobim {
namespace calibration {

struct FrontEndOptions {
  odometry::NavOdometryOptions nav;
  odometry::GimbalOdometryOptions lidar;
  bool use_nav = true;
  // Nav LiDAR in two passes, one scan behind: the first pass's poses of the
  // neighbouring scans give each scan's velocity and acceleration, the
  // second deskews with them and matches again. A one-pass odometry deskews
  // with the previous interval's velocity, which under yaw acceleration (the
  // turn reversals of a figure-eight) errs like a time offset of a few ms.
  bool nav_two_pass = true;
  // The same for the gimbal LiDAR (the second pass gets sweeps deskewed here
  // with the neighbours' twist and its rate).
  bool lidar_two_pass = true;
  bool use_lidar = true;
  // Floor extraction: points within `floor_gate` of the floor predicted from
  // the prior LiDAR pose (nominal mounts + encoder reading), within
  // `floor_max_range` of the sensor, refit twice with the gate shrinking to
  // `floor_fine_gate`.
  bool ground_planes = true;
  double floor_gate = 0.25;        // [m]
  double floor_fine_gate = 0.04;   // [m]
  double floor_max_range = 8.0;    // [m]
  int floor_min_points = 200;
  double floor_stride = 0.5;       // [s] one floor observation every ...
};

// Statistics of what the front-ends did with the data (for the report).
struct FrontEndStats {
  int scans = 0, scans_rejected = 0, scans_lost = 0;
  int sweeps = 0, sweeps_rejected = 0;
  int floors = 0, floors_rejected = 0;
  std::vector<std::string> messages;  // first few reasons, "nav_scan 12.3 s: ..."
};

// A floor plane n . p + d = 0 fitted to the points (LiDAR frame) within
// `gate` of the plane `guess`, then refit twice on the points within
// `fine_gate` of the fit; false (with a reason) when too few points or a
// degenerate fit. The covariance is of (n, d), rank 3, from the fit's
// Hessian scaled by its residual variance.
bool fitFloorPlane(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector4d& guess, double gate,
                   double fine_gate, double max_range, int min_points, GroundPlaneObservation* out,
                   std::string* why);

class CalibrationFrontEnd {
 public:
  // `geometry` and `prior` (nominal mounts) only serve the floor extraction's
  // first guess; nothing of the odometries depends on them.
  CalibrationFrontEnd(const SensorGeometry& geometry, const CalibrationParameters& prior,
                      const FrontEndOptions& options = {});
  ~CalibrationFrontEnd();

  // Wheel odometry: base_link in odom (planar), nominal intrinsics.
  void addWheel(double stamp, double x, double y, double yaw);
  void addGimbal(double stamp, double encoder_reading);
  void addNavScan(const LaserScan2D& scan);
  // `points`: x y z in the velodyne frame, time after `stamp` [s].
  void addLidarSweep(double stamp, const std::vector<Eigen::Vector4f>& points);

  // Processes what is still held back (the two-pass nav odometry's last
  // scan). Call once after the last input; data() is complete after it.
  void finish();
  const CalibrationData& data() const { return data_; }
  const FrontEndStats& stats() const { return stats_; }

 private:
  void note(const std::string& s);
  double gimbalReadingAt(double stamp) const;
  // Second nav pass of the scan before the newest one (pending_[1] of three).
  struct PendingScan {
    LaserScan2D scan;
    Eigen::Vector3d pose;  // first pass
  };
  void navSecondPass(const PendingScan* before, const PendingScan& scan, const PendingScan* after);
  void addNavSample(const odometry::NavOdometryResult& r, const LaserScan2D& scan);
  struct PendingSweep {
    double stamp;
    std::vector<Eigen::Vector4f> points;
    Eigen::Isometry3d pose;  // first pass
  };
  void lidarSecondPass(const PendingSweep* before, const PendingSweep& sweep, const PendingSweep* after);
  void addLidarSample(const odometry::GimbalOdometryResult& r);
  void finishLidar();

  SensorGeometry geometry_;
  CalibrationParameters prior_;
  FrontEndOptions options_;
  odometry::NavLidarOdometry nav_, nav_second_;
  std::vector<PendingScan> pending_;  // first-pass scans not yet through the second pass (<= 2)
  bool second_connected_ = true;
  odometry::GimbalLidarOdometry lidar_, lidar_second_;
  std::vector<PendingSweep> pending_sweeps_;
  bool lidar_second_connected_ = true;
  CalibrationData data_;
  FrontEndStats stats_;
  bool nav_connected_ = true, lidar_connected_ = true;
  double last_floor_stamp_ = -1e300;
};

}  // namespace calibration
}  // namespace robobim
