// GimbalLink over real pseudo-terminals: against the firmware's portable
// code on the plant model (VirtualMcu) for handshake, commands and
// unplug/replug; against a scripted device for USB-like latency jitter (the
// clock-sync error is reported), version mismatch and corrupted lines.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "robobim/common/raw_pty.h"
#include "robobim/gimbal/gimbal_link.h"
#include "robobim/gimbal/protocol.h"
#include "robobim/gimbal/virtual_mcu.h"

using namespace robobim::gimbal;
using Clock = std::chrono::steady_clock;

namespace {

double now_s() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

// A stable device name that can vanish and come back, like
// /dev/serial/by-id/... when a USB device is unplugged and plugged in.
struct DeviceLink {
  std::string dir, path;
  DeviceLink() {
    char tmpl[] = "/tmp/robobim_gimbal_XXXXXX";
    dir = mkdtemp(tmpl);
    path = dir + "/gimbal";
  }
  ~DeviceLink() {
    ::unlink(path.c_str());
    ::rmdir(dir.c_str());
  }
  void point(const std::string& target) {
    ::unlink(path.c_str());
    ASSERT_EQ(::symlink(target.c_str(), path.c_str()), 0);
  }
  void remove() { ::unlink(path.c_str()); }
};

// Records what the link reports.
struct Observer {
  std::mutex m;
  std::condition_variable cv;
  std::vector<LinkState> states;
  std::vector<StatusSample> samples;
  std::vector<std::string> errors;
  void attach(GimbalLink& l) {
    l.on_state = [this](LinkState s, const std::string&) {
      std::lock_guard<std::mutex> g(m);
      states.push_back(s);
      cv.notify_all();
    };
    l.on_status = [this](const StatusSample& s) {
      std::lock_guard<std::mutex> g(m);
      samples.push_back(s);
      cv.notify_all();
    };
    l.on_error = [this](const std::string& e) {
      std::lock_guard<std::mutex> g(m);
      errors.push_back(e);
    };
  }
  template <class Pred>
  bool waitFor(Pred pred, double seconds) {
    std::unique_lock<std::mutex> g(m);
    return cv.wait_for(g, std::chrono::duration<double>(seconds), [&] { return pred(); });
  }
  size_t sampleCount() {
    std::lock_guard<std::mutex> g(m);
    return samples.size();
  }
  StatusSample lastSample() {
    std::lock_guard<std::mutex> g(m);
    return samples.empty() ? StatusSample() : samples.back();
  }
};

bool waitState(GimbalLink& link, LinkState s, double seconds) {
  const double end = now_s() + seconds;
  while (now_s() < end) {
    if (link.state() == s) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return link.state() == s;
}

LinkOptions optionsFor(const std::string& port) {
  LinkOptions o;
  o.port = port;
  o.reopen_interval = 0.2;
  // generous for a loaded CI machine; the behaviour, not the speed, is tested
  o.link_timeout = 1.0;
  o.handshake_timeout = 0.5;
  return o;
}

// ------------------------------------------------------------------ tests

TEST(GimbalLink, HandshakeConfigureAndCommandTheVirtualMcu) {
  VirtualMcu mcu;
  std::string err;
  ASSERT_TRUE(mcu.start(&err)) << err;
  GimbalLink link(optionsFor(mcu.path()));
  Observer obs;
  obs.attach(link);
  link.start();
  ASSERT_TRUE(waitState(link, LinkState::Running, 10.0)) << toString(link.state());
  const McuInfo info = link.info();
  EXPECT_TRUE(info.valid);
  EXPECT_EQ(info.proto, 1u);
  EXPECT_EQ(info.hw, "sim");
  EXPECT_EQ(info.inner_hz, 10000u);
  // telemetry flows and is stamped near its arrival (not at it)
  const size_t n0 = obs.sampleCount();
  std::this_thread::sleep_for(std::chrono::seconds(1));
  EXPECT_GT(obs.sampleCount() - n0, 250u) << "500 Hz telemetry expected";
  link.sendMode(GP_MODE_ANGLE, 0.3f, 0.0f, 0, 0, 0, true);
  // alignment (1.5 s) + the move
  const bool reached = obs.waitFor(
      [&] { return !obs.samples.empty() && std::fabs(obs.samples.back().angle - 0.3f) < 0.002f; },
      15.0);
  EXPECT_TRUE(reached) << "last angle " << obs.lastSample().angle;
  EXPECT_NEAR(mcu.trueAngle(), 0.3, 0.005);
  {
    std::lock_guard<std::mutex> g(obs.m);
    double prev = 0;
    int non_monotonic = 0;
    for (const StatusSample& s : obs.samples) {
      if (s.stamp < prev) ++non_monotonic;
      prev = s.stamp;
      EXPECT_LE(s.stamp, s.arrival + 1e-3) << "a sample cannot be stamped after it arrived";
    }
    EXPECT_EQ(non_monotonic, 0);
  }
  const LinkStats st = link.stats();
  EXPECT_EQ(st.rx_invalid, 0u);
  EXPECT_GE(st.acks, 3u);  // hello, cfg (x2), mode, keepalives
  EXPECT_EQ(st.commands_failed, 0u);
  link.stop();
  mcu.stop();
}

TEST(GimbalLink, SurvivesUnplugAndReplug) {
  DeviceLink dev;
  auto mcu = std::make_unique<VirtualMcu>();
  std::string err;
  ASSERT_TRUE(mcu->start(&err)) << err;
  dev.point(mcu->path());
  GimbalLink link(optionsFor(dev.path));
  Observer obs;
  obs.attach(link);
  link.start();
  ASSERT_TRUE(waitState(link, LinkState::Running, 10.0));
  link.sendMode(GP_MODE_ANGLE, 0.2f, 0, 0, 0, 0, true);
  ASSERT_TRUE(obs.waitFor(
      [&] { return !obs.samples.empty() && std::fabs(obs.samples.back().angle - 0.2f) < 0.003f; },
      15.0));

  // unplug: the device and its name disappear
  mcu->stop();
  dev.remove();
  ASSERT_TRUE(waitState(link, LinkState::Closed, 5.0)) << toString(link.state());
  const LinkStats down = link.stats();
  EXPECT_GE(down.link_losses, 1u);
  link.sendMode(GP_MODE_ANGLE, -0.2f, 0, 0, 0, 0, true);  // nothing to send it to
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_GE(link.stats().commands_dropped, 1u) << "a command while unplugged must be dropped";
  EXPECT_GE(link.stats().open_failures, 1u) << "the link keeps trying to reopen";

  // replug: a new device (a fresh MCU boot) under the same name
  mcu = std::make_unique<VirtualMcu>();
  ASSERT_TRUE(mcu->start(&err)) << err;
  dev.point(mcu->path());
  ASSERT_TRUE(waitState(link, LinkState::Running, 10.0)) << toString(link.state());
  EXPECT_EQ(link.stats().opens, 2u);
  // the stale command did not run after the reconnect
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_FALSE(mcu->armed());
  link.sendMode(GP_MODE_ANGLE, -0.2f, 0, 0, 0, 0, true);
  EXPECT_TRUE(obs.waitFor(
      [&] { return !obs.samples.empty() && std::fabs(obs.samples.back().angle + 0.2f) < 0.003f; },
      15.0))
      << "commands work after replug; last angle " << obs.lastSample().angle;
  {
    std::lock_guard<std::mutex> g(obs.m);
    const auto closed = std::find(obs.states.begin(), obs.states.end(), LinkState::Closed);
    ASSERT_NE(closed, obs.states.end());
    EXPECT_NE(std::find(closed, obs.states.end(), LinkState::Handshake), obs.states.end())
        << "re-handshake after replug";
  }
  link.stop();
  mcu->stop();
}

// A scripted MCU on a pty: answers hello/cfg/ka, streams status lines whose
// MCU time runs 100 ppm fast, each line delayed by an injected latency
// (USB-like: exponential jitter plus spikes, in order).
struct ScriptedMcu {
  int master = -1;
  std::string path;
  std::atomic<bool> run{false};
  std::thread thread;
  bool refuse_version = false;
  bool corrupt = false;
  double drift = 100e-6;
  double t0 = 0;
  std::mt19937 rng{7};
  std::atomic<uint64_t> sent{0};

  bool start() {
    robobim::RawPty pty;
    if (!robobim::openRawPty(&pty)) return false;
    ::close(pty.slave);
    master = pty.master;
    path = pty.slave_path;
    t0 = now_s();
    run = true;
    thread = std::thread(&ScriptedMcu::loop, this);
    return true;
  }
  void stop() {
    run = false;
    if (thread.joinable()) thread.join();
    if (master >= 0) ::close(master);
    master = -1;
  }
  ~ScriptedMcu() { stop(); }
  // MCU clock of a host instant
  uint64_t mcuUs(double host) const {
    return static_cast<uint64_t>((host - t0) * (1.0 + drift) * 1e6) + 5000000u;
  }
  double hostOf(uint64_t us) const { return t0 + (static_cast<double>(us) - 5e6) * 1e-6 / (1.0 + drift); }

  void write(const std::string& s) {
    size_t off = 0;
    while (off < s.size() && run) {
      const ssize_t n = ::write(master, s.data() + off, s.size() - off);
      if (n > 0) off += static_cast<size_t>(n);
      else std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  void answer(const char* data, size_t n, gp_framer* f, uint32_t* seq) {
    size_t pos = 0;
    while (pos < n) {
      size_t used = 0, ll = 0;
      const char* line = nullptr;
      const gp_frame_event ev = gp_framer_push(f, data + pos, n - pos, &used, &line, &ll);
      pos += used;
      if (ev != GP_FRAME_LINE) continue;
      gp_msg m, r;
      if (gp_decode_line(line, ll, &m).code != GP_OK) continue;
      if (refuse_version && m.type == GP_MSG_HELLO) {
        gp_msg_init(&r, GP_MSG_ERR, (*seq)++);
        r.code = GP_ERR_VERSION;
        r.proto = 2;
        r.reply_to = m.seq;
        r.present |= (1ull << GP_F_CODE) | (1ull << GP_F_PROTO) | (1ull << GP_F_RE);
      } else {
        gp_msg_init(&r, GP_MSG_ACK, (*seq)++);
        r.reply_to = m.seq;
        r.cmd = static_cast<uint8_t>(m.type);
        r.present |= (1ull << GP_F_RE) | (1ull << GP_F_CMD);
        if (m.type == GP_MSG_HELLO) {
          r.proto = 1;
          r.hw = GP_HW_SIM;
          r.reset_cause = GP_RST_POWER;
          r.clock = GP_CLK_HSE_PLL;
          r.inner_hz = 10000;
          r.outer_hz = 1000;
          std::snprintf(r.fw, sizeof(r.fw), "scripted");
          r.present |= (1ull << GP_F_PROTO) | (1ull << GP_F_FW) | (1ull << GP_F_HW) |
                       (1ull << GP_F_RST) | (1ull << GP_F_CLK) | (1ull << GP_F_IHZ) |
                       (1ull << GP_F_OHZ) | (1ull << GP_F_F);
        }
      }
      write(encode(r));
    }
  }
  void loop() {
    gp_framer f;
    gp_framer_init(&f);
    uint32_t seq = 1;
    char buf[1024];
    std::exponential_distribution<double> jitter(1.0 / 0.001);  // mean 1 ms
    std::uniform_real_distribution<double> u(0, 1);
    double next_sample = now_s();
    double last_write = 0;
    struct Due {
      double when;
      std::string line;
    };
    std::vector<Due> due;
    while (run) {
      const ssize_t n = ::read(master, buf, sizeof(buf));
      if (n > 0) answer(buf, static_cast<size_t>(n), &f, &seq);
      const double t = now_s();
      if (t >= next_sample) {
        // sample now; it leaves after a random latency, in order
        gp_msg m;
        gp_msg_init(&m, GP_MSG_STATUS, seq++);
        m.time_us = mcuUs(next_sample);
        m.reset_cause = GP_RST_POWER;
        m.present |= (1ull << GP_F_US) | (1ull << GP_F_M) | (1ull << GP_F_ARM) | (1ull << GP_F_A) |
                     (1ull << GP_F_W) | (1ull << GP_F_AS) | (1ull << GP_F_WS) | (1ull << GP_F_U) |
                     (1ull << GP_F_F) | (1ull << GP_F_RST);
        double lat = jitter(rng);
        if (u(rng) < 0.1) lat += 0.005 + 0.015 * u(rng);
        const double when = std::max(next_sample + lat, last_write);
        last_write = when;
        std::string line = encode(m);
        if (corrupt && (sent % 7) == 3) line = "\x01garbage{\"t\":\"st\"}*0000\n" + line;
        if (corrupt && (sent % 11) == 5) line[line.size() / 2] ^= 0x20;  // breaks the CRC
        due.push_back({when, line});
        ++sent;
        next_sample += 0.002;
      }
      while (!due.empty() && now_s() >= due.front().when) {
        write(due.front().line);
        due.erase(due.begin());
      }
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  }
};

TEST(GimbalLink, ClockSyncErrorUnderInjectedUsbJitter) {
  ScriptedMcu dev;
  ASSERT_TRUE(dev.start());
  GimbalLink link(optionsFor(dev.path));
  Observer obs;
  obs.attach(link);
  link.start();
  ASSERT_TRUE(waitState(link, LinkState::Running, 10.0));
  std::this_thread::sleep_for(std::chrono::seconds(12));
  link.stop();
  dev.stop();
  std::vector<double> err, naive;
  {
    std::lock_guard<std::mutex> g(obs.m);
    const double start = obs.samples.empty() ? 0 : obs.samples.front().arrival + 3.0;
    for (const StatusSample& s : obs.samples) {
      if (s.arrival < start) continue;  // let the estimate settle
      err.push_back(std::fabs(s.stamp - dev.hostOf(s.mcu_us)));
      naive.push_back(std::fabs(s.arrival - dev.hostOf(s.mcu_us)));
    }
  }
  ASSERT_GT(err.size(), 1000u) << "too few samples: was the machine stalled?";
  std::sort(err.begin(), err.end());
  std::sort(naive.begin(), naive.end());
  const auto pct = [](const std::vector<double>& v, double p) {
    return v[std::min(v.size() - 1, static_cast<size_t>(p * v.size()))];
  };
  std::printf(
      "clock sync over a pty, injected jitter (exp. mean 1 ms + 10%% spikes 5-20 ms), "
      "100 ppm drift, %zu samples:\n  mapped stamps: p50 %.0f us, p95 %.0f us, max %.0f us\n"
      "  arrival stamps: p50 %.0f us, p95 %.0f us, max %.0f us\n",
      err.size(), pct(err, 0.5) * 1e6, pct(err, 0.95) * 1e6, err.back() * 1e6,
      pct(naive, 0.5) * 1e6, pct(naive, 0.95) * 1e6, naive.back() * 1e6);
  RecordProperty("clock_error_p95_us", static_cast<int>(pct(err, 0.95) * 1e6));
  RecordProperty("clock_error_max_us", static_cast<int>(err.back() * 1e6));
  EXPECT_LT(pct(err, 0.95), 0.5e-3) << "target: well under 1 ms";
  EXPECT_LT(pct(err, 0.5), 0.25e-3);
  std::printf("  stamps held to stay monotonic: %llu, clamped to arrival: %llu\n",
              static_cast<unsigned long long>(link.stats().stamps_held),
              static_cast<unsigned long long>(link.stats().stamps_clamped));
  EXPECT_GT(pct(naive, 0.95), 3 * pct(err, 0.95)) << "the injected jitter must matter";
  // the MCU clock runs 100 ppm fast: 1 / (1 + 1e-4) - 1 host seconds per MCU second
  EXPECT_NEAR(link.stats().clock_drift, 1.0 / (1.0 + dev.drift) - 1.0, 30e-6);
}

TEST(GimbalLink, VersionMismatchIsReportedNotRun) {
  ScriptedMcu dev;
  dev.refuse_version = true;
  ASSERT_TRUE(dev.start());
  GimbalLink link(optionsFor(dev.path));
  Observer obs;
  obs.attach(link);
  link.start();
  EXPECT_TRUE(waitState(link, LinkState::VersionMismatch, 5.0)) << toString(link.state());
  link.sendMode(GP_MODE_ANGLE, 0.1f, 0, 0, 0, 0, true);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_GE(link.stats().commands_dropped, 1u);
  EXPECT_GE(link.stats().mcu_errors[GP_ERR_VERSION], 1u);
  link.stop();
}

TEST(GimbalLink, CorruptedLinesFromTheMcuAreCountedAndSkipped) {
  ScriptedMcu dev;
  dev.corrupt = true;
  ASSERT_TRUE(dev.start());
  GimbalLink link(optionsFor(dev.path));
  Observer obs;
  obs.attach(link);
  link.start();
  ASSERT_TRUE(waitState(link, LinkState::Running, 10.0));
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const LinkStats s = link.stats();
  EXPECT_GE(s.rx_invalid, 50u) << "garbage and CRC-broken lines are counted";
  EXPECT_GT(s.status, 500u) << "the valid lines around them still arrive";
  EXPECT_EQ(link.state(), LinkState::Running);
  link.stop();
}

TEST(GimbalLink, MissingDeviceIsRetriedWithoutBlocking) {
  LinkOptions o = optionsFor("/tmp/robobim_no_such_gimbal_device");
  GimbalLink link(o);
  Observer obs;
  obs.attach(link);
  link.start();
  const auto t0 = Clock::now();
  link.sendMode(GP_MODE_HOLD, 0, 0, 0, 0, 0, true);  // returns at once
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 0.05);
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  EXPECT_EQ(link.state(), LinkState::Closed);
  EXPECT_GE(link.stats().open_failures, 2u);
  EXPECT_GE(link.stats().commands_dropped, 1u);
  {
    std::lock_guard<std::mutex> g(obs.m);
    ASSERT_FALSE(obs.errors.empty());
    EXPECT_NE(obs.errors.front().find("cannot open"), std::string::npos) << obs.errors.front();
  }
  link.stop();
}

}  // namespace
