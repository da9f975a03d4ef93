// A CAN transport behind one interface: slcan (Lawicel ASCII over a serial
// port: CANable/USBtin-class USB adapters, tests over a pty) or SocketCAN
// (a raw socket on can0). Non-blocking; the driver's I/O thread polls fd().
// ROS-free.
#pragma once

#include "robobim/chassis/can_frame.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace robobim {
namespace chassis {

// Something the bus or the adapter reports besides frames.
struct BusEvent {
  enum class Type { BusOff, ErrorPassive, ErrorWarning, ErrorActive, Restarted, Overflow, TxTimeout,
                    ProtocolError, NoAck, AdapterError };
  Type type;
  std::string text;
};
const char* toString(BusEvent::Type t);

struct TransportStats {
  uint64_t rx_frames = 0, tx_frames = 0;
  uint64_t rx_malformed = 0;   // lines/records that are not a frame (corrupt slcan line, short read)
  uint64_t tx_dropped = 0;     // frames not sent (output full)
  uint64_t tx_errors = 0;      // adapter refused a command (slcan BEL)
  uint64_t error_frames = 0;   // SocketCAN error frames / slcan status flags
  uint64_t bus_off = 0;
  uint64_t opens = 0, open_failures = 0, losses = 0;
};

class CanTransport {
 public:
  virtual ~CanTransport() = default;
  // "slcan:/dev/ttyACM0", "socketcan:can0"
  virtual std::string name() const = 0;
  // Opens (and configures) the device; false with the reason.
  virtual bool open(std::string* error) = 0;
  virtual void close() = 0;
  virtual bool isOpen() const = 0;
  // Descriptor to poll for input, -1 when closed.
  virtual int fd() const = 0;
  // Reads what is available without blocking. False when the device went
  // away (the transport is then closed and *error says why).
  virtual bool receive(std::vector<CanFrame>* frames, std::vector<BusEvent>* events, std::string* error) = 0;
  // Sends one frame without blocking (queued when the device is busy). False
  // when the device went away.
  virtual bool send(const CanFrame& frame, std::string* error) = 0;
  // Output still queued (poll for POLLOUT and call flush()).
  virtual bool pendingOutput() const { return false; }
  virtual bool flush(std::string* error) {
    (void)error;
    return true;
  }
  // Identifiers the driver wants (SocketCAN: kernel receive filters; set before open()).
  virtual void setReceiveFilter(const std::vector<uint32_t>& ids) { (void)ids; }
  // Periodic housekeeping (slcan: ask the adapter for its status flags).
  virtual void poll(double now) { (void)now; }
  const TransportStats& stats() const { return stats_; }

 protected:
  TransportStats stats_;
};

// "slcan:/dev/ttyACM0" or "socketcan:can0" (a bare "can0" or a path also
// work: a path is slcan). Throws std::runtime_error for a bad spec.
std::unique_ptr<CanTransport> makeTransport(const std::string& spec, int bitrate, int serial_baud = 115200);

}  // namespace chassis
}  // namespace robobim
