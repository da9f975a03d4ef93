// The ROS-free part of the robobim/Simulator nodelet: its parameters beyond
// SimConfig (pacing, frames, TF, run length, the gimbal's state until the
// first /gimbal/command), so that their defaults live here once (issue 12)
// and config/sim.yaml can be checked against them; and its real-time pacing.
#pragma once

#include "robobim/sim/simulator.h"

#include <chrono>
#include <string>

namespace robobim {
namespace sim {

struct SimNodeConfig {
  double real_time_factor = 1.0;   // 1 = real time, 0 = as fast as possible
  double clock_rate = 1000;        // [Hz] /clock messages per sim second
  double duration = 0;             // [s] of sim time after which ROS is shut down (0 = run on)
  std::string world_frame = "world", map_frame = "map", odom_frame = "odom", base_frame = "base_link";
  bool publish_tf = true;          // odom -> base_link from the wheel odometry
  // false when another node publishes odom -> base_link (sim.launch chassis:=can: the chassis driver)
  bool publish_odom_tf = true;
  bool publish_map_to_odom = true; // static identity map -> odom (map = odom = the start pose)
  // Until a /gimbal/command arrives: disabled | hold | angle | sweep.
  std::string gimbal_initial_mode = "disabled";
  double gimbal_initial_angle = 0;                                   // [rad] angle
  double gimbal_sweep_min = -1.0472, gimbal_sweep_max = 1.0472;      // [rad] sweep
  double gimbal_sweep_rate = 0.5236;                                 // [rad/s] sweep

  // "" or what is wrong (real_time_factor < 0, clock_rate <= 0, an unknown
  // initial mode). Sets config->gimbal_initial(_command) from the gimbal_*
  // fields unless the mode is disabled.
  std::string apply(SimConfig* config) const;
};

template <class Visit>
void forEachParameter(SimNodeConfig& c, Visit&& v) {
  v("real_time_factor", c.real_time_factor);
  v("clock_rate", c.clock_rate);
  v("duration", c.duration);
  v("world_frame", c.world_frame);
  v("map_frame", c.map_frame);
  v("odom_frame", c.odom_frame);
  v("base_frame", c.base_frame);
  v("publish_tf", c.publish_tf);
  v("publish_odom_tf", c.publish_odom_tf);
  v("publish_map_to_odom", c.publish_map_to_odom);
  v("gimbal/initial_mode", c.gimbal_initial_mode);
  v("gimbal/initial_angle", c.gimbal_initial_angle);
  v("gimbal/sweep_min", c.gimbal_sweep_min);
  v("gimbal/sweep_max", c.gimbal_sweep_max);
  v("gimbal/sweep_rate", c.gimbal_sweep_rate);
}

// What the nodelet counts, for its diagnostics.
struct SimNodeStats {
  double requested_rtf = 1, measured_rtf = 0;  // real-time factors (requested 0 = as fast as possible)
  uint64_t rejected_cmd_vel = 0, rejected_gimbal = 0;
  uint64_t clouds = 0, points = 0;             // VLP-32C clouds published and their points
  GimbalAxisState last_gimbal;                 // of the last gimbal status
};

// Paces a simulation against the steady clock: pace(t) sleeps until sim time
// t is due at `factor` x real time (factor 0: never sleeps). More than 1 s
// behind (a loaded machine), it restarts from now instead of catching up in
// a burst.
class RealTimePacer {
 public:
  RealTimePacer(double factor, double sim_time);
  void pace(double sim_time);
  // Sim seconds per wall second since the previous call (or the start); the
  // previous value when no wall time has passed.
  double measure(double sim_time);
  double wallElapsed() const;  // [s] since construction

 private:
  using Clock = std::chrono::steady_clock;
  double factor_;
  Clock::time_point start_, wall0_, measured_wall_;
  double sim0_, measured_sim_, measured_ = 0;
};

}  // namespace sim
}  // namespace robobim
