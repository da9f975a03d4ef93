// C++ side of the shared gimbal protocol (firmware/stm32_gimbal/protocol):
// the C module does all parsing and printing; this adds std::string
// helpers and the host's command builders.
#pragma once

#include <cstdint>
#include <string>

#include "gimbal_protocol.h"

namespace robobim {
namespace gimbal {

// Encodes with a CRC and '\n'; empty if the message is not encodable.
std::string encode(const gp_msg& msg);
// Decodes one line (with or without the trailing '\n').
gp_result decode(const std::string& line, gp_msg* msg);

// Host -> MCU messages. `seq` is filled in by the sender.
gp_msg makeHello();
gp_msg makeKeepalive();
gp_msg makeArm();
gp_msg makeDisarm();
gp_msg makeGet();
// mode: GP_MODE_*; unused values are not sent. arm: re-arm first.
gp_msg makeMode(uint8_t mode, float angle, float velocity, float sweep_lo, float sweep_hi,
                float sweep_rate, bool arm);

// Host-side fault bits (robobim/GimbalStatus FAULT_LINK_DOWN, _VERSION_MISMATCH);
// bits 0-15 are the firmware's GC_FAULT_* (gimbal_control.h).
constexpr uint32_t kFaultLinkDown = 1u << 16;
constexpr uint32_t kFaultVersionMismatch = 1u << 17;

// Names of fault bits (FAULT_* of robobim/GimbalStatus), comma separated.
std::string faultNames(uint32_t faults);

}  // namespace gimbal
}  // namespace robobim
