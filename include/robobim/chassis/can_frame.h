// A classic CAN frame (11- or 29-bit identifier, 0..8 data bytes), and the
// text forms RoboBIM reads and writes: candump's log line
// "(1436509052.249713) can0 413#0000000000000000" and its short "413#00FF".
// ROS-free.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace robobim {
namespace chassis {

struct CanFrame {
  uint32_t id = 0;        // 11 bits, or 29 bits when `extended`
  bool extended = false;  // 29-bit identifier
  bool rtr = false;       // remote transmission request (no data)
  uint8_t dlc = 0;        // data length 0..8
  std::array<uint8_t, 8> data{};

  static CanFrame make(uint32_t id, std::initializer_list<uint8_t> bytes, bool extended = false);
  bool operator==(const CanFrame& o) const;
  bool operator!=(const CanFrame& o) const { return !(*this == o); }
  // "413#0011223344556677" (candump's compact form; "R" for a remote frame).
  std::string str() const;
};

// One line of a `candump -l` log (or candump -L output):
//   (SECONDS.MICROSECONDS) INTERFACE ID#DATA
// ID is 3 hex digits (standard) or 8 (extended); DATA is 0..8 bytes in hex,
// "R" (optionally followed by a DLC digit) for a remote frame. CAN FD
// lines ("##") and error frames (ID with bit 0x20000000 in an 8-digit ID)
// are reported as not supported. Returns "" or what is wrong with the line.
struct CandumpRecord {
  double time = 0;
  std::string interface;
  CanFrame frame;
};
std::string parseCandumpLine(const std::string& line, CandumpRecord* record);
// The compact "ID#DATA" part alone.
std::string parseCompactFrame(const std::string& text, CanFrame* frame);
std::string formatCandumpLine(const CandumpRecord& record);

// Value of one hex digit (either case), -1 if c is not one; shared by the
// candump and SLCAN parsers.
int hexDigit(char c);

}  // namespace chassis
}  // namespace robobim
