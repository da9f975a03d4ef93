// Profile-driven frame encoder/decoder, and the chassis status assembled
// from decoded frames. A frame is either used whole or not at all: one of
// the wrong length or with a value outside its `valid` range is counted and
// dropped, never acted on. ROS-free.
#pragma once

#include "robobim/chassis/can_frame.h"
#include "robobim/chassis/profile.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace robobim {
namespace chassis {

struct DecodedValue {
  const FieldSpec* field = nullptr;
  int64_t raw = 0;
  double value = 0;  // SI
};

struct DecodedFrame {
  const FrameSpec* spec = nullptr;
  bool is_command = false;  // a command frame (what the simulator and can-decode see)
  std::vector<DecodedValue> values;
  double get(Signal s, double fallback = 0) const;
  bool has(Signal s) const;
};

enum class DecodeResult {
  Ok,
  Unknown,     // identifier not in the profile (other nodes on the bus)
  Malformed,   // known identifier, wrong length, remote frame or id format
  OutOfRange,  // a value outside its `valid` range
};
const char* toString(DecodeResult r);

struct DecodeCounters {
  uint64_t ok = 0, unknown = 0, malformed = 0, out_of_range = 0;
  void count(DecodeResult r);
};

class ProtocolCodec {
 public:
  explicit ProtocolCodec(ProtocolProfile profile);
  const ProtocolProfile& profile() const { return profile_; }

  // Status frames (what the driver reads); with `commands`, command frames too.
  DecodeResult decode(const CanFrame& frame, DecodedFrame* out, std::string* why,
                      bool commands = false) const;

  // The motion frame for (v [m/s], yaw rate [rad/s]); *saturated counts
  // fields whose value did not fit their type.
  CanFrame encodeMotion(double velocity, double yaw_rate, int* saturated = nullptr) const;
  // Any frame of the profile from signal values (absent signals are 0).
  CanFrame encode(const FrameSpec& spec, const std::vector<std::pair<Signal, double>>& values,
                  int* saturated = nullptr) const;
  // The frames of an action (enable, disable, estop, reset_integrators);
  // empty when the profile defines none.
  std::vector<CanFrame> encodeAction(const std::string& action) const;
  bool hasAction(const std::string& action) const { return profile_.actions.count(action) > 0; }

 private:
  ProtocolProfile profile_;
};

// The chassis state as the status frames tell it (SI units).
struct ChassisReport {
  std::array<double, static_cast<size_t>(Signal::kCount)> value{};
  std::array<bool, static_cast<size_t>(Signal::kCount)> valid{};
  std::array<int64_t, static_cast<size_t>(Signal::kCount)> raw{};
  uint64_t cycles = 0;  // completed status cycles

  void apply(const DecodedFrame& f);
  double get(Signal s, double fallback = 0) const {
    return valid[static_cast<size_t>(s)] ? value[static_cast<size_t>(s)] : fallback;
  }
  bool has(Signal s) const { return valid[static_cast<size_t>(s)]; }
  int64_t rawOf(Signal s) const { return raw[static_cast<size_t>(s)]; }
};

}  // namespace chassis
}  // namespace robobim
