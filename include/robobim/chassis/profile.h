// A chassis CAN protocol profile: which frames exist (identifiers, lengths),
// where each signal sits in them (bytes, signedness, byte order), how raw
// counts become SI values (scale, offset, unit), which values are
// plausible, how status words decode (flags, enumerations), and which frames
// the driver sends to enable, disable and e-stop the base. The layout is
// data, not code: config/chassis/rmp_legacy.yaml is the public legacy Segway
// RMP protocol; docs/chassis.md says how to write a profile from a capture.
//
// File format (every key is checked; unknown keys, a signal outside the
// vocabulary below, two fields sharing a byte or a byte beyond the frame
// are refused with FILE:LINE):
//
//   name: segway_rmp_legacy
//   bitrate: 500000
//   byte_order: big                       # default of the `at:` form
//   drive_modes: [tractor, balanced]      # operational_mode values that drive
//   commands:
//     motion:                             # sent every keep-alive period
//       id: 0x0413
//       length: 8                         # data length the driver sends
//       fields:
//         velocity: {at: 0, type: int16, scale: 332, unit: m/s}
//         config_command: {at: 4, type: uint16, values: {16: operational_mode}}
//     shutdown: {id: 0x0412, length: 8}
//   status:
//     - name: wheels                      # optional; default "0x402"
//       id: 0x0402
//       length: 8                         # optional: exact length required
//       cycle_end: false                  # optional: last frame of a cycle
//       fields:
//         left_wheel_speed: {at: 0, type: int16, scale: 332, unit: m/s, valid: [-10, 10]}
//         left_wheel_displacement: {bytes: [2, 3, 0, 1], type: int32, scale: 33215, unit: m}
//         motors_enabled: {at: 3, type: uint8, equals: 0x80}   # a flag
//   actions:
//     enable: [{frame: motion, config_command: operational_mode, config_value: 1}]
//
// A field: `at` (first byte, with byte_order) or `bytes` (byte indices, most
// significant first, for layouts such as 16-bit words in swapped order);
// `type` one of uint8 int8 uint16 int16 uint32 int32; `scale` counts per
// unit (raw = (value - offset) * scale; a negative scale flips the sign);
// `offset` in the unit; `unit` one of m m/s rad rad/s deg deg/s rev V "N m"
// s count (decoded values are SI: deg -> rad, rev -> rad); `valid: [lo,
// hi]` in the unit (a frame with a value outside is counted and not used);
// `equals` (+ optional `mask`): a flag, 1 when (raw & mask) == equals;
// `values`: names of enumerated raw values.
// ROS-free.
#pragma once

#include "robobim/chassis/can_frame.h"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace robobim {
namespace chassis {

// The signals the driver knows. A profile maps them onto bytes.
enum class Signal : uint8_t {
  // motion command
  Velocity,            // [m/s] forward, base_link
  YawRate,             // [rad/s] counter-clockwise positive (also a status signal)
  ConfigCommand,       // configuration command number (with ConfigValue)
  ConfigValue,
  // status
  LeftWheelSpeed,      // [m/s]
  RightWheelSpeed,
  LeftWheelDisplacement,   // [m] integrated, as the chassis counts it
  RightWheelDisplacement,
  ForwardDisplacement,     // [m]
  YawDisplacement,         // [rad]
  Pitch, PitchRate, Roll, RollRate,  // [rad], [rad/s]
  LeftMotorTorque, RightMotorTorque,  // [N m]
  UiBatteryVoltage, BaseBatteryVoltage,  // [V]
  OperationalMode,     // enumeration (profile `values`)
  GainSchedule,        // enumeration
  FrameCounter,        // [s] or counts (servo frames)
  CommandedVelocity,   // [m/s] echoed by the chassis
  CommandedYawRate,
  MotorsEnabled,       // flag: 0 = motors off (e-stop on the base)
  kCount
};
const char* signalName(Signal s);
// Signal of a profile key; false when the name is not in the vocabulary.
bool signalFromName(const std::string& name, Signal* s);

enum class FieldType : uint8_t { U8, I8, U16, I16, U32, I32 };

struct FieldSpec {
  Signal signal = Signal::Velocity;
  std::string name;            // the profile key
  FieldType type = FieldType::U8;
  std::vector<int> bytes;      // byte indices, most significant first
  double scale = 1;            // counts per unit
  double offset = 0;           // [unit]
  std::string unit = "count";
  double to_si = 1;            // unit -> SI factor
  bool has_valid = false;
  double valid_min = 0, valid_max = 0;  // [unit]
  bool is_flag = false;
  uint32_t mask = 0xFFFFFFFFu, equals = 0;
  std::map<int64_t, std::string> values;  // enumeration names
  int line = 0;                // in the profile file

  bool isSigned() const { return type == FieldType::I8 || type == FieldType::I16 || type == FieldType::I32; }
  int width() const;           // bytes
  int64_t rawMin() const;
  int64_t rawMax() const;
  // Raw value of a frame's bytes (sign-extended for signed types).
  int64_t extract(const uint8_t* data) const;
  void insert(int64_t raw, uint8_t* data) const;
  // Raw counts <-> SI value (flags: 0/1; enumerations: the raw number).
  double toSi(int64_t raw) const;
  // SI value -> raw counts, rounded and saturated to the type; *saturated
  // is set when the value did not fit.
  int64_t fromSi(double si, bool* saturated) const;
  bool validSi(double si) const;
  // Name of an enumerated value ("" when not listed).
  std::string valueName(int64_t raw) const;
};

struct FrameSpec {
  std::string name;
  uint32_t id = 0;
  bool extended = false;
  int length = -1;        // exact data length, -1 = at least minLength()
  bool cycle_end = false;
  std::vector<FieldSpec> fields;
  int line = 0;

  int minLength() const;  // highest byte used + 1
  int sendLength() const { return length >= 0 ? length : 8; }
  const FieldSpec* field(Signal s) const;
};

// One frame of an action: frame name + signal values (SI; config values raw).
struct ActionStep {
  std::string frame;
  std::map<Signal, double> values;
};

struct ProtocolProfile {
  std::string name, description, source;
  int bitrate = 500000;
  std::vector<FrameSpec> commands;  // commands[0] is `motion`
  std::vector<FrameSpec> status;
  std::map<std::string, std::vector<ActionStep>> actions;  // enable, disable, estop, reset_integrators
  std::vector<std::string> drive_modes;

  static ProtocolProfile load(const std::string& path);
  static ProtocolProfile parse(const std::string& yaml, const std::string& source = "<string>");

  const FrameSpec& motion() const { return commands.front(); }
  const FrameSpec* command(const std::string& name) const;
  // A status or command frame with this identifier, or nullptr.
  const FrameSpec* statusFrame(uint32_t id, bool extended) const;
  const FrameSpec* commandFrame(uint32_t id, bool extended) const;
  // Status frame carrying a signal, or nullptr.
  const FrameSpec* statusWith(Signal s) const;
  bool hasStatus(Signal s) const { return statusWith(s) != nullptr; }
  // True when the raw operational mode is one of drive_modes.
  bool isDriveMode(int64_t raw) const;
  // The status identifiers (for receive filters).
  std::vector<uint32_t> statusIds() const;
};

}  // namespace chassis
}  // namespace robobim
