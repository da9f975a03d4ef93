#include "robobim/sim/sim_node.h"

#include <thread>

namespace robobim {
namespace sim {

std::string SimNodeConfig::apply(SimConfig* c) const {
  if (!(real_time_factor >= 0)) return "real_time_factor must be >= 0 (0 = as fast as possible)";
  if (!(clock_rate > 0)) return "clock_rate must be > 0";
  if (gimbal_initial_mode == "disabled") return "";
  GimbalCommandData& g = c->gimbal_initial;
  if (gimbal_initial_mode == "hold") g.mode = GimbalCommandData::HOLD;
  else if (gimbal_initial_mode == "angle") g.mode = GimbalCommandData::ANGLE;
  else if (gimbal_initial_mode == "sweep") g.mode = GimbalCommandData::SWEEP;
  else return "gimbal/initial_mode '" + gimbal_initial_mode + "' is not one of disabled, hold, angle, sweep";
  c->gimbal_initial_command = true;
  g.arm = true;
  g.angle = gimbal_initial_angle;
  g.sweep_min = gimbal_sweep_min;
  g.sweep_max = gimbal_sweep_max;
  g.sweep_rate = gimbal_sweep_rate;
  return "";
}

RealTimePacer::RealTimePacer(double factor, double sim_time)
    : factor_(factor), start_(Clock::now()), wall0_(start_), measured_wall_(start_), sim0_(sim_time),
      measured_sim_(sim_time) {}

void RealTimePacer::pace(double sim_time) {
  if (!(factor_ > 0)) return;
  const auto due = wall0_ + std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double>((sim_time - sim0_) / factor_));
  const auto now = Clock::now();
  if (due > now) {
    std::this_thread::sleep_until(due);
  } else if (now - due > std::chrono::seconds(1)) {
    wall0_ = now;
    sim0_ = sim_time;
  }
}

double RealTimePacer::measure(double sim_time) {
  const auto now = Clock::now();
  const double wall = std::chrono::duration<double>(now - measured_wall_).count();
  if (wall > 0) measured_ = (sim_time - measured_sim_) / wall;
  measured_wall_ = now;
  measured_sim_ = sim_time;
  return measured_;
}

double RealTimePacer::wallElapsed() const {
  return std::chrono::duration<double>(Clock::now() - start_).count();
}

}  // namespace sim
}  // namespace robobim
