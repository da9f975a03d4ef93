// The CAN transports: slcan line encoding and parsing (byte vectors), the
// slcan transport over a real pty, and SocketCAN above the socket (frame
// packing, filters, error frames, bus-off and reopen) with an injected
// socket layer. The real-socket test skips: this kernel has no AF_CAN.
#include "robobim/chassis/slcan.h"
#include "robobim/chassis/socketcan.h"
#include "robobim/common/raw_pty.h"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <deque>
#include <thread>

#include "chassis_test_util.h"

using namespace robobim::chassis;

TEST(Slcan, EncodesFrames) {
  EXPECT_EQ(slcan::encode(CanFrame::make(0x413, {0x01, 0x4C, 0x00, 0xDF, 0, 0, 0, 0})), "t4138014C00DF00000000\r");
  EXPECT_EQ(slcan::encode(CanFrame::make(0x7FF, {})), "t7FF0\r");
  EXPECT_EQ(slcan::encode(CanFrame::make(0x12345678, {0xAB}, true)), "T123456781AB\r");
  CanFrame r = CanFrame::make(0x680, {});
  r.rtr = true;
  r.dlc = 8;
  EXPECT_EQ(slcan::encode(r), "r6808\r");
  EXPECT_EQ(slcan::bitrateCode(500000), 6);
  EXPECT_EQ(slcan::bitrateCode(1000000), 8);
  EXPECT_EQ(slcan::bitrateCode(33333), -1);
}

TEST(Slcan, ParsesLines) {
  slcan::Line l = slcan::parse("t40280102030405060708");
  ASSERT_EQ(l.kind, slcan::Line::Kind::Frame);
  EXPECT_EQ(l.frame, CanFrame::make(0x402, {1, 2, 3, 4, 5, 6, 7, 8}));
  l = slcan::parse("t4022ABCD1234");  // with a time stamp
  ASSERT_EQ(l.kind, slcan::Line::Kind::Frame);
  EXPECT_EQ(l.frame, CanFrame::make(0x402, {0xAB, 0xCD}));
  l = slcan::parse("T1FFFFFFF0");
  ASSERT_EQ(l.kind, slcan::Line::Kind::Frame);
  EXPECT_TRUE(l.frame.extended);
  EXPECT_EQ(l.frame.id, 0x1FFFFFFFu);
  l = slcan::parse("r4028");
  ASSERT_EQ(l.kind, slcan::Line::Kind::Frame);
  EXPECT_TRUE(l.frame.rtr);
  EXPECT_EQ(slcan::parse("").kind, slcan::Line::Kind::Ok);
  EXPECT_EQ(slcan::parse("\a").kind, slcan::Line::Kind::Error);
  EXPECT_EQ(slcan::parse("z").kind, slcan::Line::Kind::Queued);
  l = slcan::parse("F24");
  ASSERT_EQ(l.kind, slcan::Line::Kind::Status);
  EXPECT_EQ(l.status_flags, 0x24);
  EXPECT_EQ(slcan::statusEvents(0x24).size(), 2u);
  // corrupt lines
  for (const char* bad : {"t4028010203040506070",   // one digit short of DLC 8
                          "t402801020304050607080", // one digit long
                          "t40290102030405060708",  // DLC 9
                          "t4G280102030405060708",  // identifier not hex
                          "t4028010203040506070X",  // data not hex
                          "t8000",                  // standard identifier > 0x7FF
                          "T2000000000",            // extended identifier > 29 bits
                          "t40",                    // truncated
                          "x123", "F2", "FZZ"}) {
    EXPECT_EQ(slcan::parse(bad).kind, slcan::Line::Kind::Malformed) << bad;
    EXPECT_NE(slcan::parse(bad).text, "") << bad;
  }
}

TEST(Slcan, LineSplitterDropsOverlongLines) {
  slcan::LineSplitter s(16);
  std::vector<std::string> lines;
  const std::string in = "t1230\r\a" + std::string(40, 'x') + "\rt4560\n\rz\r";
  s.feed(in.data(), in.size(), [&](const std::string& l) { lines.push_back(l); });
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0], "t1230");
  EXPECT_EQ(lines[1], "\a");
  EXPECT_EQ(lines[2], "t4560");
  EXPECT_EQ(lines[3], "z");
  EXPECT_EQ(s.overlong(), 1u);
}

namespace {
// The adapter's side of a pty: what the transport writes, and bytes back.
struct FakeAdapter {
  int master = -1;
  std::string slave;
  FakeAdapter() {
    robobim::RawPty pty;
    EXPECT_TRUE(robobim::openRawPty(&pty));
    ::close(pty.slave);
    master = pty.master;
    slave = pty.slave_path;
  }
  ~FakeAdapter() {
    if (master >= 0) ::close(master);
  }
  std::string readAll(double wait = 0.2) {
    std::string out;
    char buf[512];
    for (int i = 0; i < static_cast<int>(wait / 0.01); ++i) {
      const ssize_t n = ::read(master, buf, sizeof(buf));
      if (n > 0) out.append(buf, static_cast<size_t>(n));
      else std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return out;
  }
  void write(const std::string& s) { ASSERT_EQ(::write(master, s.data(), s.size()), static_cast<ssize_t>(s.size())); }
};

bool receiveFor(CanTransport& t, std::vector<CanFrame>* frames, double seconds, std::string* error) {
  std::vector<BusEvent> events;
  for (int i = 0; i < static_cast<int>(seconds / 0.01); ++i) {
    if (!t.receive(frames, &events, error)) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}
}  // namespace

TEST(SlcanTransport, OverAPty) {
  FakeAdapter a;
  SlcanTransport t(a.slave, 500000);
  std::string err;
  ASSERT_TRUE(t.open(&err)) << err;
  EXPECT_EQ(t.name(), "slcan:" + a.slave);
  // close, 500 kbit/s, open
  EXPECT_EQ(a.readAll(), "\r\r\rC\rS6\rO\r");
  ASSERT_TRUE(t.send(CanFrame::make(0x413, {0x01, 0x4C, 0, 0, 0, 0, 0, 0}), &err)) << err;
  EXPECT_EQ(a.readAll(), "t4138014C000000000000\r");
  // frames back, with replies, a corrupt line, a BEL and a split line
  a.write("\r");
  a.write("z\rt40280102030405060708\rt402GARBAGE\r\at4060");
  std::vector<CanFrame> frames;
  ASSERT_TRUE(receiveFor(t, &frames, 0.1, &err)) << err;
  a.write("\r");
  ASSERT_TRUE(receiveFor(t, &frames, 0.1, &err)) << err;
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0], CanFrame::make(0x402, {1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(frames[1], CanFrame::make(0x406, {}));
  EXPECT_EQ(t.stats().rx_malformed, 1u);
  EXPECT_EQ(t.stats().tx_errors, 1u);
  EXPECT_EQ(t.stats().rx_frames, 2u);
  // unplugged: the master closes, the transport reports the loss
  ::close(a.master);
  a.master = -1;
  frames.clear();
  EXPECT_FALSE(receiveFor(t, &frames, 0.2, &err));
  EXPECT_NE(err.find("gone"), std::string::npos) << err;
  EXPECT_FALSE(t.isOpen());
  EXPECT_EQ(t.stats().losses, 1u);
  // a missing device: open fails with the reason
  SlcanTransport missing("/nonexistent/ttyACM9", 500000);
  EXPECT_FALSE(missing.open(&err));
  EXPECT_NE(err.find("/nonexistent/ttyACM9"), std::string::npos) << err;
}

// ------------------------------------------------------------ SocketCAN --

TEST(SocketCan, FramePacking) {
  can_frame raw;
  packFrame(CanFrame::make(0x413, {1, 2, 3}), &raw);
  EXPECT_EQ(raw.can_id, 0x413u);
  EXPECT_EQ(raw.can_dlc, 3);
  EXPECT_EQ(raw.data[2], 3);
  packFrame(CanFrame::make(0x1ABCDEF0, {}, true), &raw);
  EXPECT_EQ(raw.can_id, 0x1ABCDEF0u | CAN_EFF_FLAG);
  CanFrame r = CanFrame::make(0x402, {});
  r.rtr = true;
  packFrame(r, &raw);
  EXPECT_EQ(raw.can_id, 0x402u | CAN_RTR_FLAG);
  CanFrame back;
  std::string why;
  packFrame(CanFrame::make(0x1ABCDEF0, {9, 8, 7, 6, 5, 4, 3, 2}, true), &raw);
  ASSERT_TRUE(unpackFrame(raw, &back, &why));
  EXPECT_EQ(back, CanFrame::make(0x1ABCDEF0, {9, 8, 7, 6, 5, 4, 3, 2}, true));
  raw.can_dlc = 9;
  EXPECT_FALSE(unpackFrame(raw, &back, &why));
  raw.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  EXPECT_TRUE(isErrorFrame(raw));
  EXPECT_FALSE(unpackFrame(raw, &back, &why));
}

TEST(SocketCan, FiltersAndErrorFrames) {
  const auto f = makeFilters({0x400, 0x680});
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[1].id, 0x680u);
  EXPECT_EQ(f[1].mask, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG);  // exact: no extended or remote frames
  EXPECT_TRUE(errorMask() & CAN_ERR_BUSOFF);
  EXPECT_TRUE(errorMask() & CAN_ERR_CRTL);
  can_frame e;
  std::memset(&e, 0, sizeof(e));
  e.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL;
  e.can_dlc = CAN_ERR_DLC;
  e.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  auto ev = decodeErrorFrame(e);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].type, BusEvent::Type::ErrorPassive);
  e.data[1] = CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_RX_OVERFLOW;
  ev = decodeErrorFrame(e);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].type, BusEvent::Type::Overflow);
  EXPECT_EQ(ev[1].type, BusEvent::Type::ErrorWarning);
  e.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF | CAN_ERR_ACK;
  ev = decodeErrorFrame(e);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].type, BusEvent::Type::BusOff);
  EXPECT_EQ(ev[1].type, BusEvent::Type::NoAck);
  e.can_id = CAN_ERR_FLAG | CAN_ERR_PROT;
  e.data[2] = CAN_ERR_PROT_STUFF;
  ev = decodeErrorFrame(e);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_NE(ev[0].text.find("stuff"), std::string::npos);
}

namespace {
// A socket layer in memory: records the set-up, plays back reads.
struct FakeApi : SocketApi {
  struct Shared {
    int opens = 0, closes = 0, next_fd = 10;
    std::vector<RawFilter> filters;
    uint32_t err_mask = 0;
    int bound_ifindex = -1;
    bool fail_open = false, no_interface = false;
    std::deque<std::pair<long, can_frame>> reads;  // bytes (or -1 gone, -2 error), frame
    std::vector<can_frame> writes;
    bool write_gone = false;
  };
  explicit FakeApi(Shared* s) : s(s) {}
  Shared* s;
  int openRaw(std::string* error) override {
    if (s->fail_open) {
      *error = "socket(PF_CAN, SOCK_RAW, CAN_RAW): Address family not supported by protocol";
      return -1;
    }
    ++s->opens;
    return s->next_fd++;
  }
  int interfaceIndex(const std::string& name, std::string* error) override {
    if (s->no_interface) {
      *error = "no CAN interface " + name;
      return 0;
    }
    return 3;
  }
  bool setFilters(int, const std::vector<RawFilter>& f, std::string*) override {
    s->filters = f;
    return true;
  }
  bool setErrorMask(int, uint32_t m, std::string*) override {
    s->err_mask = m;
    return true;
  }
  bool bind(int, int idx, std::string*) override {
    s->bound_ifindex = idx;
    return true;
  }
  long read(int, can_frame* f, bool* gone, std::string* error) override {
    *gone = false;
    if (s->reads.empty()) return 0;
    auto r = s->reads.front();
    s->reads.pop_front();
    if (r.first == -1) {
      *gone = true;
      *error = "read: Network is down";
      return -1;
    }
    *f = r.second;
    return r.first;
  }
  long write(int, const can_frame& f, bool* gone, std::string* error) override {
    *gone = s->write_gone;
    if (s->write_gone) {
      *error = "write: No such device";
      return -1;
    }
    s->writes.push_back(f);
    return sizeof(f);
  }
  void close(int) override { ++s->closes; }
};

can_frame rawFrame(const CanFrame& f) {
  can_frame r;
  packFrame(f, &r);
  return r;
}
}  // namespace

TEST(SocketCanTransport, SetUpReceiveAndBusOff) {
  FakeApi::Shared s;
  SocketCanTransport t("can0", std::unique_ptr<SocketApi>(new FakeApi(&s)));
  t.setReceiveFilter(test::legacyProfile().statusIds());
  std::string err;
  ASSERT_TRUE(t.open(&err)) << err;
  EXPECT_EQ(t.name(), "socketcan:can0");
  EXPECT_EQ(s.bound_ifindex, 3);
  ASSERT_EQ(s.filters.size(), 9u);
  EXPECT_EQ(s.filters[0].id, 0x400u);
  EXPECT_EQ(s.filters[8].id, 0x680u);
  EXPECT_EQ(s.err_mask, errorMask());
  ASSERT_TRUE(t.send(CanFrame::make(0x413, {1, 2}), &err));
  ASSERT_EQ(s.writes.size(), 1u);
  EXPECT_EQ(s.writes[0].can_id, 0x413u);
  // two frames, a short read, an error-passive frame
  s.reads.push_back({sizeof(can_frame), rawFrame(CanFrame::make(0x402, {1, 2, 3, 4, 5, 6, 7, 8}))});
  s.reads.push_back({8, rawFrame(CanFrame::make(0x403, {}))});
  can_frame passive;
  std::memset(&passive, 0, sizeof(passive));
  passive.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL;
  passive.can_dlc = CAN_ERR_DLC;
  passive.data[1] = CAN_ERR_CRTL_RX_PASSIVE;
  s.reads.push_back({sizeof(can_frame), passive});
  s.reads.push_back({sizeof(can_frame), rawFrame(CanFrame::make(0x680, {0, 0, 0, 0x80}))});
  std::vector<CanFrame> frames;
  std::vector<BusEvent> events;
  ASSERT_TRUE(t.receive(&frames, &events, &err)) << err;
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].id, 0x680u);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].type, BusEvent::Type::ErrorPassive);
  EXPECT_EQ(t.stats().rx_malformed, 1u);
  EXPECT_EQ(t.stats().error_frames, 1u);
  // bus-off: closed, reported; a reopen sets the socket up again
  can_frame off;
  std::memset(&off, 0, sizeof(off));
  off.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  off.can_dlc = CAN_ERR_DLC;
  s.reads.push_back({sizeof(can_frame), off});
  events.clear();
  EXPECT_FALSE(t.receive(&frames, &events, &err));
  EXPECT_NE(err.find("bus-off"), std::string::npos) << err;
  EXPECT_FALSE(t.isOpen());
  EXPECT_EQ(t.stats().bus_off, 1u);
  EXPECT_EQ(s.closes, 1);
  s.filters.clear();
  ASSERT_TRUE(t.open(&err)) << err;
  EXPECT_EQ(s.opens, 2);
  EXPECT_EQ(s.filters.size(), 9u);
  // the interface goes down
  s.reads.push_back({-1, can_frame()});
  EXPECT_FALSE(t.receive(&frames, &events, &err));
  EXPECT_NE(err.find("down"), std::string::npos) << err;
  EXPECT_FALSE(t.isOpen());
  ASSERT_TRUE(t.open(&err));
  s.write_gone = true;
  EXPECT_FALSE(t.send(CanFrame::make(0x413, {}), &err));
  EXPECT_FALSE(t.isOpen());
  // a missing interface: the socket is closed again, the reason given
  s.no_interface = true;
  const int closes = s.closes;
  EXPECT_FALSE(t.open(&err));
  EXPECT_NE(err.find("no CAN interface can0"), std::string::npos) << err;
  EXPECT_EQ(s.closes, closes + 1);
}

TEST(SocketCanTransport, TransportSpec) {
  EXPECT_EQ(makeTransport("socketcan:can1", 500000)->name(), "socketcan:can1");
  EXPECT_EQ(makeTransport("can0", 500000)->name(), "socketcan:can0");
  EXPECT_EQ(makeTransport("slcan:/dev/ttyACM0", 500000)->name(), "slcan:/dev/ttyACM0");
  EXPECT_EQ(makeTransport("/dev/ttyUSB0", 500000)->name(), "slcan:/dev/ttyUSB0");
  EXPECT_THROW(makeTransport("", 500000), std::runtime_error);
  EXPECT_THROW(makeTransport("/dev/ttyACM0", 33333), std::runtime_error);
}

// The real socket: only where the kernel has SocketCAN and a can0/vcan0.
TEST(SocketCanTransport, RealSocket) {
  std::string err;
  std::unique_ptr<SocketApi> api = SocketApi::system();
  const int fd = api->openRaw(&err);
  if (fd < 0 && err.find("Address family not supported") != std::string::npos)
    GTEST_SKIP() << "this kernel has no AF_CAN (SocketCAN): the SocketCAN transport is tested above the socket "
                    "(FramePacking, FiltersAndErrorFrames, SetUpReceiveAndBusOff); " << err;
  ASSERT_GE(fd, 0) << err;
  api->close(fd);
  SocketCanTransport t("vcan0");
  if (!t.open(&err)) GTEST_SKIP() << "SocketCAN present but no vcan0 (ip link add dev vcan0 type vcan): " << err;
  EXPECT_TRUE(t.send(CanFrame::make(0x413, {0, 0, 0, 0, 0, 0, 0, 0}), &err)) << err;
}
