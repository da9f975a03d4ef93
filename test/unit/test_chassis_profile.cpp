// Protocol profile loading and the profile-driven codec against hand-made
// byte vectors of the public legacy Segway RMP protocol (libsegwayrmp
// src/segwayrmp.cc, CARMEN segwaycore.c; see config/chassis/rmp_legacy.yaml).
#include "robobim/chassis/can_frame.h"
#include "robobim/chassis/codec.h"

#include <cmath>

#include "chassis_test_util.h"

using namespace robobim::chassis;
using robobim::chassis::test::errorOf;

namespace {

const double kDeg = M_PI / 180;

class LegacyCodec : public ::testing::Test {
 protected:
  LegacyCodec() : codec(test::legacyProfile()) {}
  DecodedFrame decodeOk(const CanFrame& f) {
    DecodedFrame d;
    std::string why;
    const DecodeResult r = codec.decode(f, &d, &why);
    EXPECT_EQ(r, DecodeResult::Ok) << f.str() << ": " << why;
    return d;
  }
  DecodeResult decodeResult(const CanFrame& f, std::string* why = nullptr) {
    DecodedFrame d;
    std::string w;
    const DecodeResult r = codec.decode(f, &d, &w);
    if (why) *why = w;
    return r;
  }
  ProtocolCodec codec;
};

}  // namespace

TEST_F(LegacyCodec, ProfileHasThePublicFrames) {
  const ProtocolProfile& p = codec.profile();
  EXPECT_EQ(p.bitrate, 500000);
  EXPECT_EQ(p.motion().id, 0x413u);
  ASSERT_NE(p.command("shutdown"), nullptr);
  EXPECT_EQ(p.command("shutdown")->id, 0x412u);
  const std::vector<uint32_t> ids = p.statusIds();
  const std::vector<uint32_t> expected = {0x400, 0x401, 0x402, 0x403, 0x404, 0x405, 0x406, 0x407, 0x680};
  EXPECT_EQ(ids, expected);
  ASSERT_NE(p.statusFrame(0x407, false), nullptr);
  EXPECT_TRUE(p.statusFrame(0x407, false)->cycle_end);
  EXPECT_FALSE(p.statusFrame(0x402, false)->cycle_end);
}

// libsegwayrmp move(): counts = m/s * 332, deg/s * 7.8, big-endian int16 in
// bytes 0-1 and 2-3, bytes 4-7 zero.
TEST_F(LegacyCodec, MotionFrameBytes) {
  EXPECT_EQ(codec.encodeMotion(1.0, 0.0), CanFrame::make(0x413, {0x01, 0x4C, 0x00, 0x00, 0, 0, 0, 0}));
  // -0.5 m/s = -166 counts = 0xFF5A (two's complement)
  EXPECT_EQ(codec.encodeMotion(-0.5, 0.0), CanFrame::make(0x413, {0xFF, 0x5A, 0x00, 0x00, 0, 0, 0, 0}));
  // +10 deg/s (left, counter-clockwise) = 78 counts; -10 deg/s = 0xFFB2
  EXPECT_EQ(codec.encodeMotion(0.0, 10 * kDeg), CanFrame::make(0x413, {0x00, 0x00, 0x00, 0x4E, 0, 0, 0, 0}));
  EXPECT_EQ(codec.encodeMotion(0.0, -10 * kDeg), CanFrame::make(0x413, {0x00, 0x00, 0xFF, 0xB2, 0, 0, 0, 0}));
  // rounding to the nearest count: 0.5 rad/s = 28.648 deg/s = 223.45 counts -> 223
  EXPECT_EQ(codec.encodeMotion(1.0, 0.5), CanFrame::make(0x413, {0x01, 0x4C, 0x00, 0xDF, 0, 0, 0, 0}));
  EXPECT_EQ(codec.encodeMotion(0, 0).dlc, 8);
}

// CARMEN clamps to +-1176 velocity counts; the profile's valid range
// (+-3.54 m/s = +-1175 counts) clips and counts the saturation.
TEST_F(LegacyCodec, MotionSaturatesAtTheValidRange) {
  int sat = 0;
  const CanFrame f = codec.encodeMotion(5.0, 0.0, &sat);
  EXPECT_EQ(sat, 1);
  EXPECT_EQ(f.data[0], 0x04);
  EXPECT_EQ(f.data[1], 0x97);  // round(3.54 * 332) = 1175
  sat = 0;
  codec.encodeMotion(-5.0, -10.0, &sat);
  EXPECT_EQ(sat, 2);
  sat = 0;
  codec.encodeMotion(3.5, 2.0, &sat);
  EXPECT_EQ(sat, 0);
}

// setOperationalMode(): bytes 4-5 = 0x0010, bytes 6-7 = the mode (1 tractor,
// 0 disabled); resetAllIntegrators(): 0x0032 with 1, 2, 4, 8.
TEST_F(LegacyCodec, ActionFrames) {
  const auto en = codec.encodeAction("enable");
  ASSERT_EQ(en.size(), 1u);
  EXPECT_EQ(en[0], CanFrame::make(0x413, {0, 0, 0, 0, 0x00, 0x10, 0x00, 0x01}));
  const auto dis = codec.encodeAction("disable");
  ASSERT_EQ(dis.size(), 1u);
  EXPECT_EQ(dis[0], CanFrame::make(0x413, {0, 0, 0, 0, 0x00, 0x10, 0x00, 0x00}));
  const auto es = codec.encodeAction("estop");
  ASSERT_EQ(es.size(), 1u);
  EXPECT_EQ(es[0], dis[0]);
  const auto ri = codec.encodeAction("reset_integrators");
  ASSERT_EQ(ri.size(), 4u);
  const uint8_t bits[] = {1, 2, 4, 8};
  for (int i = 0; i < 4; ++i) EXPECT_EQ(ri[i], CanFrame::make(0x413, {0, 0, 0, 0, 0x00, 0x32, 0x00, bits[i]}));
  EXPECT_TRUE(codec.encodeAction("no_such_action").empty());
}

// 0x0402: wheel speeds / 332, yaw rate / 7.8 (deg/s), servo frames * 0.01 s.
TEST_F(LegacyCodec, WheelSpeedFrame) {
  const DecodedFrame d = decodeOk(CanFrame::make(0x402, {0x01, 0x4C, 0xFE, 0xB4, 0x00, 0x4E, 0x00, 0x64}));
  EXPECT_NEAR(d.get(Signal::LeftWheelSpeed), 1.0, 1e-12);
  EXPECT_NEAR(d.get(Signal::RightWheelSpeed), -1.0, 1e-12);
  EXPECT_NEAR(d.get(Signal::YawRate), 10 * kDeg, 1e-12);
  EXPECT_NEAR(d.get(Signal::FrameCounter), 1.0, 1e-12);
}

// 0x0403/0x0404: 32-bit values as CARMEN assembles them,
// (b2 << 24) | (b3 << 16) | (b0 << 8) | b1; 33215 counts/m, 112644 counts/rev.
TEST_F(LegacyCodec, DisplacementFramesUseSwappedWords) {
  // left = 33215 = 0x000081BF (1 m), right = -33215 = 0xFFFF7E41 (-1 m)
  DecodedFrame d = decodeOk(CanFrame::make(0x403, {0x81, 0xBF, 0x00, 0x00, 0x7E, 0x41, 0xFF, 0xFF}));
  EXPECT_NEAR(d.get(Signal::LeftWheelDisplacement), 1.0, 1e-12);
  EXPECT_NEAR(d.get(Signal::RightWheelDisplacement), -1.0, 1e-12);
  // a value over 16 bits: 0x00011234 = 70196 counts
  d = decodeOk(CanFrame::make(0x403, {0x12, 0x34, 0x00, 0x01, 0, 0, 0, 0}));
  EXPECT_NEAR(d.get(Signal::LeftWheelDisplacement), 70196 / 33215.0, 1e-12);
  // yaw 112644 = 0x0001B804 counts = one revolution
  d = decodeOk(CanFrame::make(0x404, {0x81, 0xBF, 0x00, 0x00, 0xB8, 0x04, 0x00, 0x01}));
  EXPECT_NEAR(d.get(Signal::ForwardDisplacement), 1.0, 1e-12);
  EXPECT_NEAR(d.get(Signal::YawDisplacement), 2 * M_PI, 1e-12);
}

TEST_F(LegacyCodec, AttitudeModeBatteryAndMotorFrames) {
  DecodedFrame d = decodeOk(CanFrame::make(0x401, {0x00, 0x4E, 0xFF, 0xB2, 0, 0, 0, 0}));
  EXPECT_NEAR(d.get(Signal::Pitch), 10 * kDeg, 1e-12);
  EXPECT_NEAR(d.get(Signal::PitchRate), -10 * kDeg, 1e-12);
  // mode 1 = tractor, gain 2 = heavy, UI 0x0350 * 0.0125 + 1.4 = 12.0 V, base 0x0120 / 4 = 72 V
  d = decodeOk(CanFrame::make(0x406, {0x00, 0x01, 0x00, 0x02, 0x03, 0x50, 0x01, 0x20}));
  EXPECT_EQ(d.get(Signal::OperationalMode), 1);
  EXPECT_EQ(codec.profile().statusFrame(0x406, false)->field(Signal::OperationalMode)->valueName(1), "tractor");
  EXPECT_TRUE(codec.profile().isDriveMode(1));
  EXPECT_FALSE(codec.profile().isDriveMode(0));
  EXPECT_FALSE(codec.profile().isDriveMode(3));
  EXPECT_EQ(d.get(Signal::GainSchedule), 2);
  EXPECT_NEAR(d.get(Signal::UiBatteryVoltage), 12.0, 1e-9);
  EXPECT_NEAR(d.get(Signal::BaseBatteryVoltage), 72.0, 1e-9);
  // 0x0680: data[3] == 0x80 -> motors enabled, anything else e-stopped
  EXPECT_EQ(decodeOk(CanFrame::make(0x680, {0, 0, 0, 0x80, 0, 0, 0, 0})).get(Signal::MotorsEnabled), 1);
  EXPECT_EQ(decodeOk(CanFrame::make(0x680, {0, 0, 0, 0x00, 0, 0, 0, 0})).get(Signal::MotorsEnabled), 0);
  EXPECT_EQ(decodeOk(CanFrame::make(0x680, {0xFF, 0xFF, 0xFF, 0x81})).get(Signal::MotorsEnabled), 0);
  // torque / 1094 counts per N m; commanded yaw rate / 1024 as libsegwayrmp reads it
  d = decodeOk(CanFrame::make(0x405, {0x04, 0x46, 0xFB, 0xBA}));
  EXPECT_NEAR(d.get(Signal::LeftMotorTorque), 1.0, 1e-12);
  EXPECT_NEAR(d.get(Signal::RightMotorTorque), -1.0, 1e-12);
  d = decodeOk(CanFrame::make(0x407, {0x01, 0x4C, 0x04, 0x00}));
  EXPECT_NEAR(d.get(Signal::CommandedVelocity), 1.0, 1e-12);
  EXPECT_NEAR(d.get(Signal::CommandedYawRate), kDeg, 1e-12);
}

TEST_F(LegacyCodec, BadFramesAreRejectedWithTheReason) {
  std::string why;
  // 0x0402 needs 8 bytes (its frame counter is in bytes 6-7)
  EXPECT_EQ(decodeResult(CanFrame::make(0x402, {0x01, 0x4C, 0xFE, 0xB4}), &why), DecodeResult::Malformed);
  EXPECT_NE(why.find("4 data bytes"), std::string::npos) << why;
  EXPECT_EQ(decodeResult(CanFrame::make(0x403, {0, 0, 0, 0, 0, 0, 0})), DecodeResult::Malformed);
  // 0x0400 carries no field: any length is fine
  EXPECT_EQ(decodeResult(CanFrame::make(0x400, {})), DecodeResult::Ok);
  CanFrame rtr = CanFrame::make(0x402, {});
  rtr.rtr = true;
  EXPECT_EQ(decodeResult(rtr), DecodeResult::Malformed);
  EXPECT_EQ(decodeResult(CanFrame::make(0x402, {0, 0, 0, 0, 0, 0, 0, 0}, true)), DecodeResult::Malformed);
  // 11 m/s = 3652 counts = 0x0E44: outside valid [-10, 10]
  EXPECT_EQ(decodeResult(CanFrame::make(0x402, {0x0E, 0x44, 0, 0, 0, 0, 0, 0}), &why), DecodeResult::OutOfRange);
  EXPECT_NE(why.find("left_wheel_speed"), std::string::npos) << why;
  EXPECT_EQ(decodeResult(CanFrame::make(0x123, {1, 2, 3})), DecodeResult::Unknown);
  // command frames are only decoded on request (simulator, can-decode)
  EXPECT_EQ(decodeResult(codec.encodeMotion(1, 0)), DecodeResult::Unknown);
  DecodedFrame d;
  EXPECT_EQ(codec.decode(codec.encodeMotion(1, 0), &d, &why, true), DecodeResult::Ok);
  EXPECT_TRUE(d.is_command);
  EXPECT_NEAR(d.get(Signal::Velocity), 1.0, 1e-12);
}

// Every status frame the simulator encodes decodes to the same values.
TEST_F(LegacyCodec, StatusRoundTrip) {
  for (const FrameSpec& spec : codec.profile().status) {
    std::vector<std::pair<Signal, double>> v;
    double x = 0.1;
    for (const FieldSpec& f : spec.fields) {
      double val = f.values.empty() ? x * f.to_si : 1.0;
      if (f.is_flag) val = 1;
      if (f.signal == Signal::FrameCounter || f.signal == Signal::UiBatteryVoltage ||
          f.signal == Signal::BaseBatteryVoltage)
        val = 3.0 + x;
      v.push_back({f.signal, val});
      x += 0.37;
    }
    const CanFrame fr = codec.encode(spec, v);
    const DecodedFrame d = decodeOk(fr);
    for (const auto& kv : v) {
      const FieldSpec* f = spec.field(kv.first);
      EXPECT_NEAR(d.get(kv.first), kv.second, 0.51 * f->to_si / std::abs(f->scale) + 1e-12)
          << spec.name << "." << f->name;
    }
  }
}

// ------------------------------------------------------- profile errors --

namespace {
const char* kMinimal = R"(name: t
commands:
  motion:
    id: 0x100
    fields:
      velocity: {at: 0, type: int16, scale: 100, unit: m/s}
      yaw_rate: {at: 2, type: int16, scale: 100, unit: rad/s}
status:
  - id: 0x200
    fields:
      left_wheel_speed: {at: 0, type: int16, scale: 100, unit: m/s}
      right_wheel_speed: {at: 2, type: int16, scale: 100, unit: m/s}
)";

std::string parseError(const std::string& yaml) {
  return errorOf([&] { ProtocolProfile::parse(yaml, "p.yaml"); });
}
std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const size_t i = s.find(from);
  EXPECT_NE(i, std::string::npos) << from;
  return s.replace(i, from.size(), to);
}
}  // namespace

TEST(ChassisProfile, MinimalProfileLoads) {
  const ProtocolProfile p = ProtocolProfile::parse(kMinimal, "p.yaml");
  EXPECT_EQ(p.name, "t");
  EXPECT_EQ(p.status.size(), 1u);
  EXPECT_EQ(p.status[0].name, "0x200");
  EXPECT_EQ(p.motion().sendLength(), 8);
  EXPECT_EQ(p.status[0].minLength(), 4);
}

TEST(ChassisProfile, LittleEndianAndExplicitBytes) {
  const std::string y = replaced(kMinimal, "name: t\n", "name: t\nbyte_order: little\n");
  const ProtocolCodec c(ProtocolProfile::parse(y, "p.yaml"));
  EXPECT_EQ(c.encodeMotion(1.0, -0.01), CanFrame::make(0x100, {0x64, 0x00, 0xFF, 0xFF, 0, 0, 0, 0}));
}

TEST(ChassisProfile, ErrorsNameFileAndLine) {
  // unknown key in a frame (line 9: "  - id: 0x200")
  std::string e = parseError(replaced(kMinimal, "  - id: 0x200\n", "  - id: 0x200\n    colour: red\n"));
  EXPECT_NE(e.find("p.yaml:10"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key 'colour'"), std::string::npos) << e;
  // unknown signal
  e = parseError(replaced(kMinimal, "      right_wheel_speed:", "      rigth_wheel_speed:"));
  EXPECT_NE(e.find("p.yaml:12"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown signal 'rigth_wheel_speed'"), std::string::npos) << e;
  // overlapping bytes
  e = parseError(replaced(kMinimal, "right_wheel_speed: {at: 2,", "right_wheel_speed: {at: 1,"));
  EXPECT_NE(e.find("p.yaml:12"), std::string::npos) << e;
  EXPECT_NE(e.find("byte 1 is also used by field 'left_wheel_speed'"), std::string::npos) << e;
  EXPECT_NE(e.find("overlapping"), std::string::npos) << e;
  // a byte beyond the declared length, and beyond 8 bytes
  e = parseError(replaced(kMinimal, "  - id: 0x200\n", "  - id: 0x200\n    length: 3\n"));
  EXPECT_NE(e.find("beyond the frame's length 3"), std::string::npos) << e;
  e = parseError(replaced(kMinimal, "right_wheel_speed: {at: 2,", "right_wheel_speed: {at: 7,"));
  EXPECT_NE(e.find("outside 0..7"), std::string::npos) << e;
  // units
  e = parseError(replaced(kMinimal, "scale: 100, unit: rad/s}", "scale: 100, unit: m}"));
  EXPECT_NE(e.find("does not fit signal 'yaw_rate'"), std::string::npos) << e;
  e = parseError(replaced(kMinimal, "scale: 100, unit: rad/s}", "scale: 100, unit: furlong}"));
  EXPECT_NE(e.find("unknown unit 'furlong'"), std::string::npos) << e;
  e = parseError(replaced(kMinimal, "scale: 100, unit: rad/s}", "scale: 100}"));
  EXPECT_NE(e.find("missing 'unit'"), std::string::npos) << e;
  // types, scales, ids
  e = parseError(replaced(kMinimal, "velocity: {at: 0, type: int16", "velocity: {at: 0, type: int12"));
  EXPECT_NE(e.find("p.yaml:6"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown type 'int12'"), std::string::npos) << e;
  e = parseError(replaced(kMinimal, "velocity: {at: 0, type: int16, scale: 100", "velocity: {at: 0, type: int16, scale: 0"));
  EXPECT_NE(e.find("must not be 0"), std::string::npos) << e;
  e = parseError(replaced(kMinimal, "id: 0x200", "id: 0x100"));
  EXPECT_NE(e.find("identifier 0x100 is used by two frames"), std::string::npos) << e;
  e = parseError(replaced(kMinimal, "id: 0x200", "id: 0x800"));
  EXPECT_NE(e.find("larger than 2047"), std::string::npos) << e;
  // a command signal in a status frame, missing pieces
  e = parseError(replaced(kMinimal, "      right_wheel_speed:", "      velocity:"));
  EXPECT_NE(e.find("is a command signal"), std::string::npos) << e;
  e = parseError(replaced(kMinimal, "      yaw_rate: {at: 2, type: int16, scale: 100, unit: rad/s}\n", ""));
  EXPECT_NE(e.find("needs the fields 'velocity' and 'yaw_rate'"), std::string::npos) << e;
  e = parseError(replaced(kMinimal, "      right_wheel_speed: {at: 2, type: int16, scale: 100, unit: m/s}\n", ""));
  EXPECT_NE(e.find("odometry source"), std::string::npos) << e;
  e = parseError(replaced(kMinimal, "  motion:", "  moton:"));
  EXPECT_NE(e.find("missing 'motion'"), std::string::npos) << e;
  // duplicate key (YamlReader)
  e = parseError(replaced(kMinimal, "name: t\n", "name: t\nname: u\n"));
  EXPECT_NE(e.find("given twice"), std::string::npos) << e;
  // drive modes and actions refer to names that exist
  e = parseError(replaced(kMinimal, "name: t\n", "name: t\ndrive_modes: [tractor]\n"));
  EXPECT_NE(e.find("no status field 'operational_mode'"), std::string::npos) << e;
  e = parseError(std::string(kMinimal) + "actions:\n  enable: [{frame: motion, config_value: 1}]\n");
  EXPECT_NE(e.find("has no field 'config_value'"), std::string::npos) << e;
  e = parseError(std::string(kMinimal) + "actions:\n  launch: [{frame: motion}]\n");
  EXPECT_NE(e.find("unknown key 'launch'"), std::string::npos) << e;
  // a missing file names the file
  e = errorOf([] { ProtocolProfile::load("/nonexistent/profile.yaml"); });
  EXPECT_NE(e.find("/nonexistent/profile.yaml"), std::string::npos) << e;
}

// ------------------------------------------------------------- candump --

TEST(Candump, ParsesLogLines) {
  CandumpRecord r;
  ASSERT_EQ(parseCandumpLine("(1436509052.249713) can0 413#014C00DF00000000", &r), "");
  EXPECT_NEAR(r.time, 1436509052.249713, 1e-6);
  EXPECT_EQ(r.interface, "can0");
  EXPECT_EQ(r.frame, CanFrame::make(0x413, {0x01, 0x4C, 0x00, 0xDF, 0, 0, 0, 0}));
  EXPECT_EQ(formatCandumpLine(r), "(1436509052.249713) can0 413#014C00DF00000000");
  ASSERT_EQ(parseCandumpLine("(0.000001) vcan1 12345678#", &r), "");
  EXPECT_TRUE(r.frame.extended);
  EXPECT_EQ(r.frame.id, 0x12345678u);
  EXPECT_EQ(r.frame.dlc, 0);
  ASSERT_EQ(parseCandumpLine("(1.5) can0 680#R", &r), "");
  EXPECT_TRUE(r.frame.rtr);
  ASSERT_EQ(parseCandumpLine("(1.5) can0 402#01.4C.FE.B4 R", &r), "");
  EXPECT_EQ(r.frame, CanFrame::make(0x402, {0x01, 0x4C, 0xFE, 0xB4}));
  EXPECT_NE(parseCandumpLine("can0 413#00", &r), "");
  EXPECT_NE(parseCandumpLine("(1.0) can0 413#0", &r), "");
  EXPECT_NE(parseCandumpLine("(1.0) can0 413#001122334455667788", &r), "");
  EXPECT_NE(parseCandumpLine("(1.0) can0 4130#00", &r), "");
  EXPECT_NE(parseCandumpLine("(1.0) can0 41G#00", &r), "");
  EXPECT_NE(parseCandumpLine("(1.0) can0 413##100", &r).find("CAN FD"), std::string::npos);
  EXPECT_NE(parseCandumpLine("(1.0) can0 20000040#0000000000000000", &r).find("error frame"), std::string::npos);
}

// ------------------------------------------------------------- defaults --

#include "robobim/chassis/driver.h"
#include "robobim/common/file_io.h"
#include "robobim/common/parameters.h"
#include "robobim/common/yaml_reader.h"

#include <regex>

// config/chassis.yaml, the DriverConfig defaults, cfg/Chassis.cfg and
// robot.yaml's limits say the same.
TEST(ChassisConfig, DefaultsAgree) {
  const std::string root = ROBOBIM_SOURCE_DIR;
  const robobim::YamlReader r = robobim::YamlReader::load(root + "/config/chassis.yaml");
  const auto defaults = robobim::dumpParameters(DriverConfig());
  for (const auto& kv : defaults) {
    ASSERT_TRUE(r.root()[kv.first]) << "config/chassis.yaml lacks " << kv.first;
    const std::string v = r.root()[kv.first].Scalar();
    if (v == "true" || v == "false")
      EXPECT_EQ(v, kv.second) << kv.first;
    else
      EXPECT_DOUBLE_EQ(std::stod(v), std::stod(kv.second)) << kv.first;
  }
  EXPECT_EQ(DriverConfig().check(), "");
  const CommandLimits robot = CommandLimits::fromParams(test::robotChassis());
  const std::string cfg = robobim::readFile(root + "/cfg/Chassis.cfg");
  const std::map<std::string, double> limits = {
      {"max_speed", robot.max_speed},
      {"max_reverse_speed", robot.max_reverse_speed},
      {"max_acceleration", robot.max_acceleration},
      {"max_deceleration", robot.max_deceleration},
      {"max_steering_angle", robot.max_steering_angle},
      {"max_steering_rate", robot.max_steering_rate}};
  for (const auto& kv : limits) {
    ASSERT_TRUE(r.root()[kv.first]) << kv.first;
    EXPECT_DOUBLE_EQ(r.root()[kv.first].as<double>(), kv.second) << kv.first << " (config/chassis.yaml vs robot.yaml)";
    std::smatch m;
    ASSERT_TRUE(std::regex_search(cfg, m, std::regex("gen.add\\(\"" + kv.first + "\", double_t, 0, \"[^\"]*\", ([0-9.]+),")))
        << kv.first << " not in cfg/Chassis.cfg";
    EXPECT_DOUBLE_EQ(std::stod(m[1]), kv.second) << kv.first << " (cfg/Chassis.cfg vs robot.yaml)";
  }
}
