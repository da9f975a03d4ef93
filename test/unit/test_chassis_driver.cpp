// The driver core against the simulated chassis over slcan on a real pty
// (no ROS): link-up, explicit enable, driving with odometry following the
// simulated base, the 200 ms watchdog, the latched e-stop, status loss ->
// FAULT, corrupt lines and wrong-length frames counted and not acted on,
// unplug and replug, the base's own e-stop. Timing bounds here are the
// safety requirements; the measured figures are in scripts/bench chassis.
#include "robobim/chassis/chassis_sim.h"
#include "robobim/chassis/driver.h"
#include "robobim/chassis/slcan.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

#include "chassis_test_util.h"

using namespace robobim;
using namespace robobim::chassis;

namespace {

template <class P>
bool waitFor(P&& pred, double seconds) {
  const double end = ChassisDriver::steadyNow() + seconds;
  while (ChassisDriver::steadyNow() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return pred();
}

void sleepFor(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

struct Rig {
  ProtocolProfile profile = test::legacyProfile();
  ChassisParams params = test::robotChassis();
  std::unique_ptr<ChassisSim> sim;
  std::unique_ptr<ChassisDriver> driver;
  std::mutex m;
  struct Rx {
    double t, v;
    int64_t config, value;
  };
  std::vector<Rx> rx;  // command frames at the simulator
  OdometrySample odom;
  uint64_t odoms = 0;
  std::string link;

  explicit Rig(const DriverConfig& cfg = DriverConfig()) {
    link = "/tmp/robobim_test_chassis_" + std::to_string(::getpid()) + ".tty";
    ChassisSimOptions so;
    so.noise = false;
    so.link = link;
    sim.reset(new ChassisSim(profile, params, so));
    sim->on_command_frame = [this](const DecodedFrame& d, const CanFrame&, double t) {
      std::lock_guard<std::mutex> l(m);
      rx.push_back({t, d.get(Signal::Velocity), static_cast<int64_t>(d.get(Signal::ConfigCommand)),
                    static_cast<int64_t>(d.get(Signal::ConfigValue))});
    };
    std::string err;
    EXPECT_TRUE(sim->start(&err)) << err;
    driver.reset(new ChassisDriver(profile, makeTransport(link, profile.bitrate), Kinematics(params),
                                   CommandLimits::fromParams(params), cfg, nullptr));
    driver->on_odometry = [this](const OdometrySample& s) {
      std::lock_guard<std::mutex> l(m);
      odom = s;
      ++odoms;
    };
    driver->start();
  }
  ~Rig() {
    driver->stop();
    sim->stop();
  }
  std::vector<Rx> received() {
    std::lock_guard<std::mutex> l(m);
    return rx;
  }
  OdometrySample lastOdom() {
    std::lock_guard<std::mutex> l(m);
    return odom;
  }
  void drive(double v, double omega, double seconds) {
    const double end = ChassisDriver::steadyNow() + seconds;
    while (ChassisDriver::steadyNow() < end) {
      EXPECT_EQ(driver->command(v, omega), "");
      sleepFor(0.05);
    }
  }
  bool up() {
    return waitFor([&] { return driver->mode() == Mode::Disabled; }, 3.0);
  }
  bool enabled() {
    return waitFor([&] { return driver->status().enable_confirmed; }, 2.0);
  }
};

}  // namespace

TEST(ChassisDriver, LinkKeepAliveAndDrive) {
  Rig r;
  ASSERT_TRUE(r.up()) << r.driver->status().reason;
  EXPECT_TRUE(r.sim->state().channel_open);
  // keep-alive >= 20 Hz whatever the mode (here: DISABLED, zero)
  const size_t n0 = r.received().size();
  sleepFor(1.0);
  const size_t frames = r.received().size() - n0;
  EXPECT_GE(frames, 20u * 0.9);
  for (const auto& x : r.received()) EXPECT_EQ(x.v, 0);
  // commands before enable do not move the base
  r.drive(0.5, 0, 0.3);
  EXPECT_LT(r.sim->state().distance, 1e-6);
  // explicit enable: the profile's operational-mode frame, confirmed by the status
  ASSERT_EQ(r.driver->enable(), "");
  ASSERT_TRUE(r.enabled());
  EXPECT_EQ(r.sim->state().operational_mode, 1);
  bool saw_enable = false;
  for (const auto& x : r.received()) saw_enable = saw_enable || (x.config == 16 && x.value == 1);
  EXPECT_TRUE(saw_enable);
  // drive: the base moves, the odometry follows it
  r.drive(0.6, 0.2, 2.5);
  const ChassisSimState s = r.sim->state();
  const OdometrySample o = r.lastOdom();
  EXPECT_GT(s.distance, 0.8);
  EXPECT_GT(r.odoms, 100u);
  EXPECT_NEAR(o.pose.x, s.truth.x, 0.01 + 0.01 * s.distance);
  EXPECT_NEAR(o.pose.y, s.truth.y, 0.01 + 0.01 * s.distance);
  EXPECT_NEAR(o.pose.yaw, s.truth.yaw, 0.01);
  EXPECT_NEAR(o.twist.v, 0.6, 0.05);
  EXPECT_GT(o.covariance(0, 0), 0);
  EXPECT_GT(o.covariance(2, 2), 0);
}

TEST(ChassisDriver, WatchdogZeroesTheCommandWithin200ms) {
  Rig r;
  ASSERT_TRUE(r.up());
  ASSERT_EQ(r.driver->enable(), "");
  ASSERT_TRUE(r.enabled());
  for (int trial = 0; trial < 5; ++trial) {
    r.drive(0.5, 0, 0.6);
    const double last = ChassisDriver::steadyNow();
    ASSERT_EQ(r.driver->command(0.5, 0), "");
    ASSERT_TRUE(waitFor(
        [&] {
          for (const auto& x : r.received())
            if (x.t > last && x.v == 0) return true;
          return false;
        },
        1.0));
    double first_zero = -1;
    for (const auto& x : r.received())
      if (x.t > last && x.v == 0) {
        first_zero = x.t;
        break;
      }
    EXPECT_LT(first_zero - last, 0.2) << "trial " << trial;
    EXPECT_GT(first_zero - last, 0.1) << "zero before the timeout: trial " << trial;
  }
  EXPECT_GE(r.driver->status().counters.watchdog_stops, 5u);
  EXPECT_EQ(r.driver->mode(), Mode::Enabled);  // the watchdog stops, it does not disable
  EXPECT_TRUE(waitFor([&] { return std::abs(r.sim->state().v) < 1e-3; }, 1.0));
}

TEST(ChassisDriver, EstopLatchesUntilReset) {
  Rig r;
  ASSERT_TRUE(r.up());
  ASSERT_EQ(r.driver->enable(), "");
  ASSERT_TRUE(r.enabled());
  r.drive(0.5, 0, 0.5);
  const double t = ChassisDriver::steadyNow();
  r.driver->estop("test");
  ASSERT_TRUE(waitFor([&] { return r.sim->state().operational_mode == 0; }, 0.5));
  double at = -1;
  for (const auto& x : r.received())
    if (x.t > t && x.config == 16 && x.value == 0) {
      at = x.t;
      break;
    }
  ASSERT_GT(at, 0);
  EXPECT_LT(at - t, 0.05);
  EXPECT_EQ(r.driver->mode(), Mode::Estop);
  // latched: commands and enable do nothing
  EXPECT_NE(r.driver->enable(), "");
  const size_t n = r.received().size();
  r.drive(0.5, 0, 0.3);
  const auto rx = r.received();
  for (size_t i = n; i < rx.size(); ++i) EXPECT_EQ(rx[i].v, 0);
  // a held e-stop input refuses the reset
  r.driver->setEstopInput(true, "topic");
  EXPECT_NE(r.driver->reset(), "");
  r.driver->setEstopInput(false, "topic");
  EXPECT_EQ(r.driver->reset(), "");
  EXPECT_EQ(r.driver->mode(), Mode::Disabled);
  ASSERT_EQ(r.driver->enable(), "");
  ASSERT_TRUE(r.enabled());
  // the input alone latches too
  r.driver->setEstopInput(true, "topic");
  EXPECT_EQ(r.driver->mode(), Mode::Estop);
}

TEST(ChassisDriver, StatusLossFaultsAndBadFramesAreCounted) {
  Rig r;
  ASSERT_TRUE(r.up());
  ASSERT_EQ(r.driver->enable(), "");
  ASSERT_TRUE(r.enabled());
  // corrupt slcan lines, a wrong-length frame, an out-of-range value
  const DriverStatus before = r.driver->status();
  const OdometrySample o0 = r.lastOdom();
  r.sim->injectRaw("t40GZZ\rt4028010203\rgarbage\r");
  r.sim->injectFrame(CanFrame::make(0x403, {0x81, 0xBF, 0x00, 0x10}));        // 4 of 8 bytes
  r.sim->injectFrame(CanFrame::make(0x402, {0x0E, 0x44, 0x0E, 0x44, 0, 0, 0, 0}));  // 11 m/s
  ASSERT_TRUE(waitFor([&] { return r.driver->status().decode.out_of_range > before.decode.out_of_range; }, 1.0));
  const DriverStatus after = r.driver->status();
  EXPECT_EQ(after.transport_stats.rx_malformed - before.transport_stats.rx_malformed, 3u);
  EXPECT_EQ(after.decode.malformed - before.decode.malformed, 1u);
  EXPECT_EQ(after.decode.out_of_range - before.decode.out_of_range, 1u);
  EXPECT_NE(after.last_bad_frame, "");
  sleepFor(0.1);
  const OdometrySample o1 = r.lastOdom();
  EXPECT_NEAR(o1.pose.x, o0.pose.x, 1e-6);  // not acted on
  EXPECT_NEAR(o1.twist.v, 0, 1e-6);
  EXPECT_EQ(r.driver->mode(), Mode::Enabled);
  // status silent > 100 ms: stop + FAULT
  r.sim->setStatusPaused(true);
  const double t = ChassisDriver::steadyNow();
  ASSERT_TRUE(waitFor([&] { return r.driver->mode() == Mode::Fault; }, 1.0));
  EXPECT_LT(ChassisDriver::steadyNow() - t, 0.2);
  EXPECT_TRUE(r.driver->status().faults & kFaultStatusTimeout);
  r.sim->setStatusPaused(false);
  ASSERT_TRUE(waitFor([&] { return r.driver->status().link; }, 1.0));
  EXPECT_EQ(r.driver->mode(), Mode::Fault);  // latched
  EXPECT_NE(r.driver->enable(), "");
  EXPECT_EQ(r.driver->reset(), "");
  EXPECT_EQ(r.driver->mode(), Mode::Disabled);
  // the base's own e-stop while driving: FAULT (chassis)
  ASSERT_EQ(r.driver->enable(), "");
  ASSERT_TRUE(r.enabled());
  r.sim->setBaseEstop(true);
  ASSERT_TRUE(waitFor([&] { return r.driver->mode() == Mode::Fault; }, 1.0));
  EXPECT_TRUE(r.driver->status().faults & kFaultChassis);
  r.sim->setBaseEstop(false);
  EXPECT_EQ(r.driver->reset(), "");
  // enable without confirmation: FAULT after enable_timeout
  r.sim->setBaseEstop(true);
  ASSERT_EQ(r.driver->enable(), "");
  ASSERT_TRUE(waitFor([&] { return r.driver->mode() == Mode::Fault; }, 2.0));
  EXPECT_TRUE(r.driver->status().faults & kFaultEnableTimeout);
}

TEST(ChassisDriver, UnplugAndReplug) {
  DriverConfig cfg;
  cfg.reopen_interval = 0.2;
  Rig r(cfg);
  ASSERT_TRUE(r.up());
  ASSERT_EQ(r.driver->enable(), "");
  ASSERT_TRUE(r.enabled());
  r.drive(0.4, 0, 0.5);
  r.sim->unplug();
  ASSERT_TRUE(waitFor([&] { return r.driver->mode() == Mode::Fault; }, 1.0));
  ASSERT_TRUE(waitFor([&] { return !r.driver->status().transport_open; }, 1.0));
  // the API never blocks while the port is gone
  const double t = ChassisDriver::steadyNow();
  for (int i = 0; i < 100; ++i) {
    r.driver->command(0.4, 0);
    r.driver->status();
    r.driver->enable();
  }
  EXPECT_LT(ChassisDriver::steadyNow() - t, 0.1);
  sleepFor(0.5);  // reopen attempts fail meanwhile
  EXPECT_GT(r.driver->status().transport_stats.open_failures, 0u);
  std::string err;
  ASSERT_TRUE(r.sim->replug(&err)) << err;
  ASSERT_TRUE(waitFor([&] { return r.driver->status().link; }, 2.0));
  EXPECT_EQ(r.driver->mode(), Mode::Fault);
  EXPECT_EQ(r.driver->reset(), "");
  ASSERT_EQ(r.driver->enable(), "");
  ASSERT_TRUE(r.enabled());
  const double d0 = r.sim->state().distance;
  r.drive(0.4, 0, 1.0);
  EXPECT_GT(r.sim->state().distance - d0, 0.2);
  EXPECT_GE(r.driver->status().transport_stats.opens, 2u);
}
