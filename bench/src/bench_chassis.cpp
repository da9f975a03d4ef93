// bench_chassis: the chassis driver (robobim::chassis::ChassisDriver) over
// slcan on a real pty against the simulated RMP (ChassisSim, the
// simulator's chassis model with wheel errors and slip), legacy RMP
// profile. Measures, in one run:
//   - keep-alive rate and its largest gap (motion frames at the chassis);
//   - watchdog: last cmd_vel -> first zero command at the chassis (N trials);
//   - e-stop: estop() -> the profile's estop frame at the chassis (N trials);
//   - status -> odometry: cycle-end frame written by the chassis -> the
//     driver's odometry callback (every cycle of the drive);
//   - decode throughput (slcan line -> frame -> profile decode; candump line
//     -> frame -> profile decode) on one core;
//   - odometry error after a drive of D metres against the simulated truth,
//     with the calibrated wheel intrinsics and with the nominal ones.
// Usage: bench_chassis [--trials N] [--distance M] [--quick]
// Prints a table and, as its last line, one JSON object.
#include "robobim/chassis/chassis_sim.h"
#include "robobim/chassis/driver.h"
#include "robobim/chassis/slcan.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

using namespace robobim;
using namespace robobim::chassis;

namespace {

double now() { return ChassisDriver::steadyNow(); }
void sleepFor(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double idx = p * (v.size() - 1);
  const size_t i = static_cast<size_t>(idx);
  const double f = idx - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

template <class P>
bool waitFor(P&& pred, double seconds) {
  const double end = now() + seconds;
  while (now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  return pred();
}

struct Taps {
  std::mutex m;
  // motion frames at the chassis: (arrival, v, config command, config value)
  struct Rx {
    double t, v;
    int64_t config, value;
  };
  std::vector<Rx> rx;
  std::map<int64_t, double> cycle_sent;  // frame counter (raw) -> cycle-end frame written
  int64_t pending_counter = -1;
  std::vector<double> status_to_odom;
  OdometrySample odom;
  // nominal-intrinsics odometry fed from the frames the driver reads
  std::unique_ptr<WheelOdometry> nominal;
  double left = NAN, right = NAN;
};

}  // namespace

int main(int argc, char** argv) {
  int trials = 100, estop_trials = 200;
  double distance = 50.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--trials" && i + 1 < argc) trials = std::atoi(argv[++i]);
    else if (a == "--distance" && i + 1 < argc) distance = std::atof(argv[++i]);
    else if (a == "--quick") {
      trials = 10;
      estop_trials = 20;
      distance = 10;
    } else {
      std::fprintf(stderr, "usage: bench_chassis [--trials N] [--distance M] [--quick]\n");
      return 2;
    }
  }
  const std::string root = ROBOBIM_SOURCE_DIR;
  const ProtocolProfile profile = ProtocolProfile::load(root + "/config/chassis/rmp_legacy.yaml");
  const ChassisParams params = RobotModel::loadDefault(root).chassis();
  const ProtocolCodec codec(profile);

  // ------------------------------------------------------------ decode --
  std::string stream;
  std::vector<std::string> candump;
  {
    std::vector<CanFrame> frames;
    for (const FrameSpec& spec : profile.status) {
      std::vector<std::pair<Signal, double>> v;
      for (const FieldSpec& f : spec.fields) v.push_back({f.signal, f.values.empty() ? 0.37 * f.to_si : 1});
      frames.push_back(codec.encode(spec, v));
    }
    for (int i = 0; i < 20000; ++i)
      for (const CanFrame& f : frames) {
        stream += slcan::encode(f);
        if (candump.size() < 60000) {
          CandumpRecord r;
          r.time = 1.0 + 0.001 * candump.size();
          r.interface = "can0";
          r.frame = f;
          candump.push_back(formatCandumpLine(r));
        }
      }
  }
  double decode_fps = 0, candump_fps = 0;
  {
    uint64_t n = 0, ok = 0;
    ChassisReport report;
    const double t0 = now();
    int reps = 0;
    while (now() - t0 < 1.5 || reps < 1) {
      slcan::LineSplitter split;
      split.feed(stream.data(), stream.size(), [&](const std::string& line) {
        const slcan::Line l = slcan::parse(line);
        DecodedFrame d;
        if (l.kind == slcan::Line::Kind::Frame && codec.decode(l.frame, &d, nullptr) == DecodeResult::Ok) {
          report.apply(d);
          ++ok;
        }
        ++n;
      });
      ++reps;
    }
    decode_fps = n / (now() - t0);
    if (ok != n) std::fprintf(stderr, "decode: %lu of %lu frames decoded\n", ok, n);
    n = 0;
    const double t1 = now();
    while (now() - t1 < 1.0) {
      for (const std::string& line : candump) {
        CandumpRecord r;
        DecodedFrame d;
        if (parseCandumpLine(line, &r).empty() && codec.decode(r.frame, &d, nullptr) == DecodeResult::Ok) ++n;
      }
    }
    candump_fps = n / (now() - t1);
  }

  // --------------------------------------------------------------- rig --
  ChassisSimOptions so;
  so.link = "/tmp/robobim_bench_chassis_" + std::to_string(::getpid()) + ".tty";
  so.noise = true;
  so.wheel_errors.left_radius_scale = 1.004;
  so.wheel_errors.right_radius_scale = 0.997;
  so.wheel_errors.track_scale = 1.01;
  so.wheel_errors.slip_sigma = 0.002;
  ChassisSim sim(profile, params, so);
  Taps taps;
  const Kinematics calibrated(params, {so.wheel_errors.left_radius_scale, so.wheel_errors.right_radius_scale,
                                       so.wheel_errors.track_scale});
  taps.nominal.reset(new WheelOdometry(Kinematics(params), 0));
  sim.on_command_frame = [&](const DecodedFrame& d, const CanFrame&, double t) {
    std::lock_guard<std::mutex> l(taps.m);
    taps.rx.push_back({t, d.get(Signal::Velocity), static_cast<int64_t>(d.get(Signal::ConfigCommand)),
                       static_cast<int64_t>(d.get(Signal::ConfigValue))});
  };
  sim.on_status_frame = [&](const CanFrame& f, double t) {
    DecodedFrame d;
    if (codec.decode(f, &d, nullptr) != DecodeResult::Ok) return;
    std::lock_guard<std::mutex> l(taps.m);
    for (const auto& v : d.values)
      if (v.field->signal == Signal::FrameCounter) taps.pending_counter = v.raw;
    if (d.spec->cycle_end && taps.pending_counter >= 0) {
      taps.cycle_sent[taps.pending_counter] = t;
      if (taps.cycle_sent.size() > 4096) taps.cycle_sent.erase(taps.cycle_sent.begin());
    }
  };
  std::string start_error;
  if (!sim.start(&start_error)) {
    std::fprintf(stderr, "bench_chassis: %s\n", start_error.c_str());
    return 1;
  }
  DriverConfig cfg;  // the defaults of config/chassis.yaml
  ChassisDriver driver(profile, makeTransport(so.link, profile.bitrate), calibrated, CommandLimits::fromParams(params),
                       cfg, nullptr);
  const FieldSpec* counter_field = profile.statusFrame(0x402, false)
                                       ? profile.statusFrame(0x402, false)->field(Signal::FrameCounter)
                                       : nullptr;
  driver.on_odometry = [&](const OdometrySample& s) {
    const double t = now();
    std::lock_guard<std::mutex> l(taps.m);
    taps.odom = s;
    if (counter_field && s.frame_counter >= 0) {
      const int64_t raw = static_cast<int64_t>(std::llround(s.frame_counter * counter_field->scale));
      auto it = taps.cycle_sent.find(raw);
      if (it != taps.cycle_sent.end()) {
        taps.status_to_odom.push_back(t - it->second);
        taps.cycle_sent.erase(it);
      }
    }
  };
  driver.on_received = [&](const CanFrame& f, double) {
    DecodedFrame d;
    if (codec.decode(f, &d, nullptr) != DecodeResult::Ok) return;
    std::lock_guard<std::mutex> l(taps.m);
    if (d.has(Signal::LeftWheelDisplacement)) {
      taps.left = d.get(Signal::LeftWheelDisplacement);
      taps.right = d.get(Signal::RightWheelDisplacement);
    }
    if (d.spec->cycle_end && std::isfinite(taps.left)) taps.nominal->update(taps.left, taps.right, nullptr);
  };
  driver.start();
  if (!waitFor([&] { return driver.mode() == Mode::Disabled; }, 5.0)) {
    std::fprintf(stderr, "bench_chassis: no link: %s\n", driver.status().reason.c_str());
    return 1;
  }
  auto rxSnapshot = [&] {
    std::lock_guard<std::mutex> l(taps.m);
    return taps.rx;
  };
  auto enable = [&] {
    driver.enable();
    return waitFor([&] { return driver.status().enable_confirmed; }, 2.0);
  };

  // ---------------------------------------------------------- keep-alive --
  const double ka_t0 = now();
  sleepFor(3.0);
  double keepalive_hz = 0, keepalive_gap = 0;
  {
    std::vector<double> t;
    for (const auto& x : rxSnapshot())
      if (x.t >= ka_t0 && x.config == 0) t.push_back(x.t);
    if (t.size() > 1) {
      keepalive_hz = (t.size() - 1) / (t.back() - t.front());
      for (size_t i = 1; i < t.size(); ++i) keepalive_gap = std::max(keepalive_gap, t[i] - t[i - 1]);
    }
  }

  // ------------------------------------------------------------ watchdog --
  if (!enable()) {
    std::fprintf(stderr, "bench_chassis: enable not confirmed\n");
    return 1;
  }
  std::vector<double> stop_ms, still_ms;
  for (int k = 0; k < trials; ++k) {
    double last = 0;
    for (int i = 0; i < 6; ++i) {
      driver.command(0.3, 0.0);
      last = now();
      sleepFor(0.05);
    }
    waitFor(
        [&] {
          for (const auto& x : rxSnapshot())
            if (x.t > last && x.v == 0) return true;
          return false;
        },
        1.0);
    for (const auto& x : rxSnapshot())
      if (x.t > last && x.v == 0) {
        stop_ms.push_back((x.t - last) * 1e3);
        break;
      }
    if (waitFor([&] { return std::abs(sim.state().v) < 1e-4; }, 2.0)) still_ms.push_back((now() - last) * 1e3);
    std::lock_guard<std::mutex> l(taps.m);
    taps.rx.clear();
  }

  // --------------------------------------------------------------- e-stop --
  std::vector<double> estop_ms;
  for (int k = 0; k < estop_trials; ++k) {
    const double t0 = now();
    driver.estop("bench");
    waitFor(
        [&] {
          for (const auto& x : rxSnapshot())
            if (x.t >= t0 && x.config == 16 && x.value == 0) return true;
          return false;
        },
        0.5);
    for (const auto& x : rxSnapshot())
      if (x.t >= t0 && x.config == 16 && x.value == 0) {
        estop_ms.push_back((x.t - t0) * 1e3);
        break;
      }
    driver.reset();
    if (!enable()) {
      std::fprintf(stderr, "bench_chassis: enable after reset not confirmed\n");
      break;
    }
    sleepFor(0.005 + 0.03 * ((k * 7) % 10) / 10.0);  // not in step with the keep-alive
    std::lock_guard<std::mutex> l(taps.m);
    taps.rx.clear();
  }

  // ---------------------------------------------------------------- drive --
  {
    std::lock_guard<std::mutex> l(taps.m);
    taps.status_to_odom.clear();
  }
  const ChassisSimState s0 = sim.state();
  OdometrySample o0;
  Pose2 n0;
  {
    std::lock_guard<std::mutex> l(taps.m);
    o0 = taps.odom;
    n0 = taps.nominal->pose();
  }
  // a racetrack: 8 m straights, half circles of 2 m radius, at 1.2 m/s
  const double v = 1.2, R = 2.0, straight = 8.0 / v, turn = M_PI * R / v;
  const double drive_t0 = now();
  while (sim.state().distance - s0.distance < distance && now() - drive_t0 < 4 * distance / v + 30) {
    const double phase = std::fmod(now() - drive_t0, 2 * (straight + turn));
    const bool curve = (phase > straight && phase < straight + turn) || phase > 2 * straight + turn;
    driver.command(v, curve ? v / R : 0.0);
    sleepFor(0.05);
  }
  waitFor([&] { return std::abs(sim.state().v) < 1e-4; }, 3.0);
  sleepFor(0.2);
  const ChassisSimState s1 = sim.state();
  OdometrySample o1;
  Pose2 n1;
  std::vector<double> s2o;
  {
    std::lock_guard<std::mutex> l(taps.m);
    o1 = taps.odom;
    n1 = taps.nominal->pose();
    s2o = taps.status_to_odom;
  }
  const DriverStatus ds = driver.status();
  const ChassisSimState final_state = sim.state();
  driver.stop();
  sim.stop();
  // errors of the displacement since the start of the drive (the truth's
  // frame is the start pose, as is the odometry's)
  const Pose2 truth_rel = relative(Pose2(s0.truth.x, s0.truth.y, s0.truth.yaw), Pose2(s1.truth.x, s1.truth.y, s1.truth.yaw));
  const Pose2 odom_rel = relative(o0.pose, o1.pose);
  const Pose2 nom_rel = relative(n0, n1);
  const double driven = s1.distance - s0.distance;
  const double err = std::hypot(odom_rel.x - truth_rel.x, odom_rel.y - truth_rel.y);
  const double err_nom = std::hypot(nom_rel.x - truth_rel.x, nom_rel.y - truth_rel.y);
  const double head = std::abs(wrapAngle(odom_rel.yaw - truth_rel.yaw)) * 180 / M_PI;
  const double head_nom = std::abs(wrapAngle(nom_rel.yaw - truth_rel.yaw)) * 180 / M_PI;
  const double sigma_pos = std::sqrt(o1.covariance(0, 0) + o1.covariance(1, 1));
  for (double& x : s2o) x *= 1e3;

  std::printf("Chassis driver over slcan on a pty vs the simulated RMP (legacy profile, config/chassis.yaml defaults)\n");
  std::printf("%-44s %12s %12s %12s\n", "figure", "value", "target", "segway_rmp");
  std::printf("%-44s %12.1f %12s %12s\n", "keep-alive rate [Hz]", keepalive_hz, ">= 20", "20");
  std::printf("%-44s %12.1f %12s %12s\n", "keep-alive largest gap [ms]", keepalive_gap * 1e3, "", "");
  std::printf("%-44s %12.1f %12s %12s\n", "watchdog: last cmd -> zero on bus, max [ms]",
              stop_ms.empty() ? NAN : *std::max_element(stop_ms.begin(), stop_ms.end()), "<= 200", "500");
  std::printf("%-44s %12.1f %12s %12s\n", "watchdog: p50 [ms]", percentile(stop_ms, 0.5), "", "");
  std::printf("%-44s %12.1f %12s %12s\n", "watchdog: last cmd -> base still, p50 [ms]", percentile(still_ms, 0.5), "", "");
  std::printf("%-44s %12.2f %12s %12s\n", "e-stop -> estop frame on bus, p99 [ms]", percentile(estop_ms, 0.99), "<= 50", "");
  std::printf("%-44s %12.2f %12s %12s\n", "e-stop: p50 [ms]", percentile(estop_ms, 0.5), "", "");
  std::printf("%-44s %12.2f %12s %12s\n", "e-stop: max [ms]",
              estop_ms.empty() ? NAN : *std::max_element(estop_ms.begin(), estop_ms.end()), "", "");
  std::printf("%-44s %12.2f %12s %12s\n", "status -> odometry, p50 [ms]", percentile(s2o, 0.5), "", "");
  std::printf("%-44s %12.2f %12s %12s\n", "status -> odometry, p99 [ms]", percentile(s2o, 0.99), "", "");
  std::printf("%-44s %12.0f %12s %12s\n", "decode slcan line -> signals [frames/s]", decode_fps, "", "");
  std::printf("%-44s %12.0f %12s %12s\n", "decode candump line -> signals [frames/s]", candump_fps, "", "");
  std::printf("%-44s %12.1f %12s %12s\n", "drive [m]", driven, "", "");
  std::printf("%-44s %12.3f %12s %12s\n", "odometry position error, calibrated [% dist]", 100 * err / driven, "", "");
  std::printf("%-44s %12.3f %12s %12s\n", "odometry position error, nominal [% dist]", 100 * err_nom / driven, "", "");
  std::printf("%-44s %12.3f %12s %12s\n", "odometry heading error, calibrated [deg]", head, "", "");
  std::printf("%-44s %12.3f %12s %12s\n", "odometry heading error, nominal [deg]", head_nom, "", "");
  std::printf("%-44s %12.3f %12s %12s\n", "odometry 1-sigma position (covariance) [m]", sigma_pos, "", "");
  std::printf("(trials: watchdog %zu, e-stop %zu, status->odom %zu cycles; wheel truth: radius x%.3f/x%.3f, "
              "track x%.2f, slip %.3f; bad frames seen %lu, status timeouts %lu; chassis cycles %lu)\n",
              stop_ms.size(), estop_ms.size(), s2o.size(), so.wheel_errors.left_radius_scale,
              so.wheel_errors.right_radius_scale, so.wheel_errors.track_scale, so.wheel_errors.slip_sigma,
              static_cast<unsigned long>(ds.decode.malformed + ds.decode.out_of_range + ds.transport_stats.rx_malformed),
              static_cast<unsigned long>(ds.counters.status_timeouts),
              static_cast<unsigned long>(final_state.status_cycles));
  auto num = [](double x, int digits) {
    if (!std::isfinite(x)) return std::string("null");
    char b[64];
    std::snprintf(b, sizeof(b), "%.*f", digits, x);
    return std::string(b);
  };
  const double wd_max = stop_ms.empty() ? NAN : *std::max_element(stop_ms.begin(), stop_ms.end());
  const double es_max = estop_ms.empty() ? NAN : *std::max_element(estop_ms.begin(), estop_ms.end());
  std::string j = "{";
  auto put = [&](const char* k, const std::string& v) { j += (j.size() > 1 ? ", \"" : "\"") + std::string(k) + "\": " + v; };
  put("watchdog_stop_ms_max", num(wd_max, 2));
  put("watchdog_stop_ms_p50", num(percentile(stop_ms, 0.5), 2));
  put("watchdog_trials", std::to_string(stop_ms.size()));
  put("base_still_ms_p50", num(percentile(still_ms, 0.5), 1));
  put("keepalive_hz", num(keepalive_hz, 2));
  put("keepalive_max_gap_ms", num(keepalive_gap * 1e3, 2));
  put("estop_latency_ms_p99", num(percentile(estop_ms, 0.99), 3));
  put("estop_latency_ms_p50", num(percentile(estop_ms, 0.5), 3));
  put("estop_latency_ms_max", num(es_max, 3));
  put("estop_trials", std::to_string(estop_ms.size()));
  put("status_to_odom_ms_p50", num(percentile(s2o, 0.5), 3));
  put("status_to_odom_ms_p99", num(percentile(s2o, 0.99), 3));
  put("decode_frames_per_s", num(decode_fps, 0));
  put("candump_decode_frames_per_s", num(candump_fps, 0));
  put("drive_m", num(driven, 2));
  put("odom_err_pct_50m", num(100 * err / driven, 4));
  put("odom_err_pct_50m_nominal", num(100 * err_nom / driven, 4));
  put("odom_heading_err_deg", num(head, 4));
  put("odom_heading_err_deg_nominal", num(head_nom, 4));
  put("status_timeouts", std::to_string(ds.counters.status_timeouts));
  j += "}";
  std::printf("%s\n", j.c_str());
  return 0;
}
