// Sensor parameter sets of the simulator, read from config/sensors/*.yaml
// (the same files the real drivers' documentation refers to). Nothing about
// a sensor's geometry or timing is a constant in code. ROS-free.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace robobim {
namespace sim {

// Velodyne VLP-32C (config/sensors/vlp32c.yaml).
struct Vlp32Config {
  std::string model = "VLP-32C";
  double rpm = 600;                   // 300 .. 1200
  double min_range = 0.5, max_range = 200;  // [m]
  double range_noise_sigma = 0.015;   // [m]
  double dropout_probability = 0.0;   // a return is lost with this probability (dark, glossy, grazing)
  std::string timing = "velodyne";    // the key of timing_models in use
  double cycle = 55.296e-6;           // [s] one firing cycle (all lasers once + recharge)
  double group = 2.304e-6;            // [s] between firing groups within a cycle
  int lasers_per_group = 2;           // lasers fired together
  std::vector<double> vertical_angles;   // [rad] by laser id (firing order)
  std::vector<double> azimuth_offsets;   // [rad] by laser id, added to the rotor azimuth
  std::vector<uint16_t> ring;            // ring of each laser id (0 = lowest angle)

  int lasers() const { return static_cast<int>(vertical_angles.size()); }
  double revolutionPeriod() const { return 60.0 / rpm; }
  // Time of laser `laser`'s firing after the start of its cycle.
  double firingOffset(int laser) const { return (laser / lasers_per_group) * group; }
  // Firings (points) per second.
  double firingRate() const { return lasers() / cycle; }

  // Parses the YAML; `timing_override` ("" = the file's `timing`) selects a
  // timing model, `rpm_override` <= 0 keeps the file's rpm. Throws
  // std::runtime_error naming the file and the key.
  static Vlp32Config load(const std::string& path, const std::string& timing_override = "",
                          double rpm_override = 0);
  static Vlp32Config parse(const std::string& yaml, const std::string& source,
                           const std::string& timing_override = "", double rpm_override = 0);
};

// Slamtec RPLiDAR S2 (config/sensors/rplidar_s2.yaml).
struct NavLidarConfig {
  double scan_rate = 10;             // [Hz]
  int samples_per_revolution = 3200;
  double min_range = 0.05, max_range = 30;  // [m]
  double range_noise_sigma = 0.02;   // [m]
  double dropout_probability = 0.0;  // a return is lost with this probability
  double timeIncrement() const { return 1.0 / (scan_rate * samples_per_revolution); }
  static NavLidarConfig load(const std::string& path);
  static NavLidarConfig parse(const std::string& yaml, const std::string& source);
};

// Xsens MTi-630 (config/sensors/imu.yaml). Densities are continuous-time;
// the discrete model divides by sqrt(dt) (white noise) or multiplies by
// sqrt(dt) (random walk).
struct ImuConfig {
  double rate = 400;                       // [Hz]
  double gyro_noise_density = 1.2217e-4;   // [rad/s/sqrt(Hz)]
  double gyro_bias_stability = 3.878e-5;   // [rad/s] sigma of the turn-on bias
  double gyro_bias_random_walk = 2.0e-6;   // [rad/s^2/sqrt(Hz)]
  double accel_noise_density = 5.886e-4;   // [m/s^2/sqrt(Hz)]
  double accel_bias_stability = 9.81e-5;   // [m/s^2]
  double accel_bias_random_walk = 4.0e-5;  // [m/s^3/sqrt(Hz)]
  double gyro_range = 34.9;                // [rad/s] +/-2000 deg/s (MTi-630 datasheet)
  double accel_range = 98.1;               // [m/s^2] +/-10 g (MTi-630 datasheet)
  static ImuConfig load(const std::string& path);
  static ImuConfig parse(const std::string& yaml, const std::string& source);
};

}  // namespace sim
}  // namespace robobim
