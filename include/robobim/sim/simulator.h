// The simulator core: world + chassis + gimbal + sensors + ground truth on
// one fixed physics step, ROS-free. The nodelet (robobim/Simulator) feeds it
// /cmd_vel and /gimbal/command and turns its outputs into messages; the
// calibration and quality benchmarks can drive it directly.
//
// Timing model: time advances in fixed steps (default 0.5 ms). Periodic
// outputs (IMU, wheel odometry, ground truth, gimbal) fall on step
// boundaries. The LiDARs are event-exact: every VLP-32C firing and every
// RPLiDAR sample has its own time from the configured timing table, and its
// ray is cast from the sensor pose at that time, with the robot pose and the
// gimbal angle interpolated between the two surrounding steps. Noise comes
// from counter-based generators keyed by the seed and the sample index, so a
// run is deterministic for a seed and a command sequence, whatever the
// thread count.
#pragma once

#include "robobim/common/calibration_file.h"
#include "robobim/common/laser_scan.h"
#include "robobim/common/robot_model.h"
#include "robobim/sim/chassis.h"
#include "robobim/sim/gimbal_axis.h"
#include "robobim/sim/ray_caster.h"
#include "robobim/sim/sensor_config.h"
#include "robobim/sim/world.h"

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace robobim {
namespace sim {

struct SimConfig {
  // Files (absolute, or relative to the working directory).
  std::string world;            // world YAML or mesh
  std::string urdf;             // nominal robot description
  std::string robot_yaml;       // config/robot.yaml
  std::string vlp32c_yaml;      // config/sensors/vlp32c.yaml
  std::string nav_lidar_yaml;   // config/sensors/rplidar_s2.yaml
  std::string imu_yaml;         // config/sensors/imu.yaml
  std::string true_mounts;      // calibration.yaml format (CalibrationFile); "" = nominal mounts
  // Fills the file names above and gimbal_yaml with the package's defaults
  // (world: single_room) where they are empty.
  void setDefaults(const std::string& package_dir);

  uint64_t seed = 1;
  bool noise = true;                 // false: every sensor noise-free and bias-free
  double start_time = 1.0;           // [s] sim time of step 0 (ROS time 0 means "unset")
  double physics_rate = 2000;        // [Hz]
  int threads = 2;                   // ray-casting threads (the caller's thread included)

  // Output rates [Hz] (rounded to whole steps).
  double wheel_odom_rate = 50;
  double ground_truth_rate = 100;
  double joint_state_rate = 250;
  double gimbal_status_rate = 50;

  // Sensors.
  bool velodyne = true, nav_lidar = true, imu = true;
  double vlp_rpm = 0;                // 0 = the config file's rpm
  std::string vlp_timing;            // "" = the config file's timing model
  bool vlp_packets = false;          // one output per 12-cycle packet (384 firings) instead of per revolution
  bool truth_points = false;         // also compute the noise-free world-frame hit points
  std::string velodyne_link = "velodyne", nav_link = "nav_laser", imu_link = "imu_link";

  // LiDAR return dropouts: probability that a return is lost (-1 = the
  // sensor file's dropout_probability; docs/sim.md).
  double nav_dropout = -1, vlp_dropout = -1;

  // Wheel slip (radius and track errors come from true_mounts).
  double slip_sigma = 0.002;         // relative, Gauss-Markov
  double slip_correlation_time = 0.5;  // [s]

  // Gimbal axis: "firmware" (the STM32 firmware's controller at 10 kHz /
  // 1 kHz on its plant model with the URDF's mechanics,
  // firmware_gimbal_axis.h) or "simple" (GimbalAxisModel, gimbal_axis.h).
  // The firmware starts disarmed: the first command needs `arm` (as the
  // GimbalCommander sends it); it is aligned before t0 ("pre_aligned" 1, the
  // default), so the first arm + command moves at once; "pre_aligned" 0 runs
  // the firmware's 1.5 s electrical alignment at the first arm.
  std::string gimbal_model = "firmware";
  // Driver settings the firmware receives (config/gimbal.yaml: gains,
  // max_acceleration, zero_offset); "" = the firmware's defaults.
  std::string gimbal_yaml;
  // Parameters of the selected model by name, after the URDF, robot.yaml and
  // gimbal_yaml ("command_timeout", "pre_aligned", "position_kp", ...;
  // firmwareGimbalParamNames() / docs/sim.md). Unknown names are refused.
  std::vector<std::pair<std::string, double>> gimbal_overrides;
  bool gimbal_initial_command = false;
  // Applied at t = start_time when set, armed (arm is implied unless DISABLED).
  GimbalCommandData gimbal_initial;
};

// The parameters of SimConfig by name (common/parameters.h), as robobim/Simulator
// reads them from its private namespace and config/sim.yaml sets them. Not
// parameters: the link names, gimbal_overrides (~gimbal/<model>/<name>) and
// the initial command (SimNodeConfig, sim_node.h).
template <class Visit>
void forEachParameter(SimConfig& c, Visit&& v) {
  v("world", c.world);
  v("urdf", c.urdf);
  v("robot_config", c.robot_yaml);
  v("vlp32c_config", c.vlp32c_yaml);
  v("nav_lidar_config", c.nav_lidar_yaml);
  v("imu_config", c.imu_yaml);
  v("true_mounts", c.true_mounts);
  v("gimbal_config", c.gimbal_yaml);
  int seed = static_cast<int>(c.seed);  // ROS parameters are 32-bit integers
  v("seed", seed);
  c.seed = static_cast<uint64_t>(seed);
  v("noise", c.noise);
  v("start_time", c.start_time);
  v("physics_rate", c.physics_rate);
  v("threads", c.threads);
  v("wheel_odom_rate", c.wheel_odom_rate);
  v("ground_truth_rate", c.ground_truth_rate);
  v("joint_state_rate", c.joint_state_rate);
  v("gimbal_status_rate", c.gimbal_status_rate);
  v("velodyne/enabled", c.velodyne);
  v("velodyne/rpm", c.vlp_rpm);
  v("velodyne/timing", c.vlp_timing);
  v("velodyne/packets", c.vlp_packets);
  v("velodyne/dropout", c.vlp_dropout);
  v("nav_lidar/enabled", c.nav_lidar);
  v("nav_lidar/dropout", c.nav_dropout);
  v("imu/enabled", c.imu);
  v("truth_points", c.truth_points);
  v("wheel/slip_sigma", c.slip_sigma);
  v("wheel/slip_correlation_time", c.slip_correlation_time);
  v("gimbal_model", c.gimbal_model);
}

struct ImuSample {
  double stamp = 0;       // sensor stamp (true time + imu time offset)
  double true_time = 0;
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // imu_link in the world frame
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();       // [rad/s] imu_link
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d::Zero();    // [m/s^2] specific force, imu_link
};

struct WheelOdomSample {
  double stamp = 0, true_time = 0;
  Pose2D pose;            // base_link in odom (odom = base_link at start)
  double v = 0, omega = 0;
  int64_t left_ticks = 0, right_ticks = 0;
  double distance = 0;    // [m] odometry path length
};

struct GroundTruthSample {
  double time = 0;        // true time
  Pose2D pose;            // base_link in world
  double v = 0, omega = 0, steering = 0;
};

struct GimbalSample {
  double stamp = 0;       // sensor stamp (true time + gimbal time offset)
  double true_time = 0;
  GimbalAxisState state;
};

// A navigation LiDAR revolution: the cores' scan type (stamp = sensor stamp
// of ranges[0], true time + nav_scan time offset; ranges +inf = no return,
// REP 117; one intensity per range) with the simulator's extras.
struct NavScan : LaserScan2D {
  double true_time = 0;  // true time of the first sample
  uint64_t index = 0;    // revolution number
};

struct VelodynePoint {
  float x, y, z;       // [m] in the velodyne frame at the point's firing time
  float intensity;     // 0..255
  uint16_t ring;       // 0 = lowest vertical angle
  float time;          // [s] since the cloud's stamp
};

struct VelodyneCloud {
  double stamp = 0;        // sensor stamp of the first firing (true + offset)
  double true_time = 0;    // true time of the first firing
  uint64_t index = 0;      // revolution (or packet) number
  bool packet = false;
  size_t firings = 0;      // rays cast (returns + no-returns)
  std::vector<VelodynePoint> points;
  std::vector<Eigen::Vector3f> truth_world;  // same order, noise-free, world frame (if enabled)
};

struct SimOutputs {
  std::function<void(const ImuSample&)> imu;
  std::function<void(const WheelOdomSample&)> wheel_odom;
  std::function<void(const GroundTruthSample&)> ground_truth;
  std::function<void(const GimbalSample&)> joint_state;   // at joint_state_rate
  std::function<void(const GimbalSample&)> gimbal_status; // at gimbal_status_rate
  std::function<void(const NavScan&)> nav_scan;
  std::function<void(const VelodyneCloud&)> velodyne;
  std::function<void(uint64_t count, double time)> collision;  // a new collision
};

class Simulator {
 public:
  // Loads every file; throws std::runtime_error naming the file and entry.
  // Also refuses a start pose where the robot's body intersects the world.
  explicit Simulator(const SimConfig& config);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  void setOutputs(const SimOutputs& outputs);

  // Commands take effect from the next step. They return "" or why they
  // were rejected (the state is unchanged then).
  std::string commandVelocity(double v, double omega);
  std::string commandGimbal(const GimbalCommandData& cmd);

  void step();
  // Steps until time() >= t (at least one step if t > time()).
  void runUntil(double t);
  double time() const;            // current sim time [s]
  double stepSize() const;
  uint64_t steps() const;

  // Access for the node, the tests and the benchmarks.
  const SimConfig& config() const;
  const World& world() const;
  const RobotModel& nominalModel() const;
  const RobotModel& trueModel() const;   // true mounts applied
  // The true mounts, encoder zero offset, time offsets and wheel scales
  // (config.true_mounts; empty when none).
  const CalibrationFile& trueMounts() const;
  const Vlp32Config& vlp32c() const;
  const NavLidarConfig& navLidar() const;
  const ImuConfig& imuConfig() const;
  const ChassisModel& chassis() const;
  const GimbalAxis& gimbal() const;
  const WheelOdometry& wheelOdometry() const;
  const RayCaster& rayCaster() const;
  uint64_t collisions() const;
  bool inCollision() const;
  double distanceDriven() const;   // [m] true path length of base_link
  // True pose of a link in the world frame at the current time (gimbal at its true angle).
  Eigen::Isometry3d trueLinkPose(const std::string& link) const;
  // Replace the gimbal model (e.g. with an adapter around the firmware's
  // control code). Keeps nothing of the old model's state.
  void setGimbalAxis(std::unique_ptr<GimbalAxis> axis);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sim
}  // namespace robobim
