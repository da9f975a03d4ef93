// Helpers for the simulator's unit tests.
#pragma once

#include "robobim/sim/simulator.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

namespace robobim {
namespace sim {
namespace test {

inline const std::string& root() {
  static const std::string r = ROBOBIM_SOURCE_DIR;
  return r;
}

// Writes text to a temp file and returns its path.
inline std::string writeTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/robobim_simtest_" + name;
  std::ofstream(path) << text;
  return path;
}

// A large empty hall (40 x 40 m, 3 m high) with the robot in the middle.
inline std::string hallWorld() {
  return writeTemp("hall.yaml",
                   "name: hall\nceiling_height: 3.0\nwalls:\n"
                   "  - {from: [0, 0], to: [40, 0]}\n  - {from: [40, 0], to: [40, 40]}\n"
                   "  - {from: [40, 40], to: [0, 40]}\n  - {from: [0, 40], to: [0, 0]}\n"
                   "start: {x: 20, y: 20, yaw: 0}\n");
}

inline SimConfig baseConfig(const std::string& world, bool noise = false) {
  SimConfig c;
  c.world = world;
  c.setDefaults(root());
  c.noise = noise;
  c.velodyne = false;
  c.nav_lidar = false;
  // The firmware axis (the default): no command timeout (the driver's
  // keepalives), aligned before t0 so that a first command moves at once.
  c.gimbal_overrides.push_back({"command_timeout", 0.0});
  c.gimbal_overrides.push_back({"pre_aligned", 1.0});
  return c;
}

// Keeps sending (v, omega) every 0.1 s for `seconds` of sim time.
inline void drive(Simulator& sim, double v, double omega, double seconds) {
  const double end = sim.time() + seconds;
  while (sim.time() < end - 1e-9) {
    EXPECT_EQ(sim.commandVelocity(v, omega), "");
    sim.runUntil(std::min(end, sim.time() + 0.1));
  }
}

// Gimbal commands: hold `a` [rad] (approached at `rate` rad/s, 0 = the
// axis' limit), and sweep between lo and hi at `rate`.
inline GimbalCommandData angleCommand(double a, double rate = 0, bool arm = false) {
  GimbalCommandData c;
  c.mode = GimbalCommandData::ANGLE;
  c.angle = a;
  c.velocity = rate;
  c.arm = arm;
  return c;
}

inline GimbalCommandData sweepCommand(double lo, double hi, double rate, bool arm = false) {
  GimbalCommandData c;
  c.mode = GimbalCommandData::SWEEP;
  c.sweep_min = lo;
  c.sweep_max = hi;
  c.sweep_rate = rate;
  c.arm = arm;
  return c;
}

}  // namespace test
}  // namespace sim
}  // namespace robobim
