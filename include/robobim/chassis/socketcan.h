// SocketCAN: a raw CAN socket (PF_CAN, SOCK_RAW, CAN_RAW) bound to an
// interface (can0), with receive filters for the profile's status
// identifiers, error frames enabled (bus-off, controller and protocol
// errors, restarts), and a close-and-reopen after bus-off or a lost
// interface. The socket calls go through SocketApi so that everything above
// the kernel is tested without AF_CAN (this machine's kernel has none).
// Bring the interface up first: `ip link set can0 up type can bitrate
// 500000 restart-ms 100` (docs/chassis.md). ROS-free.
#pragma once

#include "robobim/chassis/transport.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

struct can_frame;

namespace robobim {
namespace chassis {

// struct can_frame <-> CanFrame (identifier flags, DLC), and error frames.
void packFrame(const CanFrame& f, can_frame* out);
// False (with *why) for a frame the driver cannot use (DLC > 8).
bool unpackFrame(const can_frame& in, CanFrame* f, std::string* why);
bool isErrorFrame(const can_frame& in);
// The events an error frame reports (linux/can/error.h classes and details).
std::vector<BusEvent> decodeErrorFrame(const can_frame& in);

// One filter per identifier, exact match (CAN_SFF_MASK | EFF/RTR flags).
struct RawFilter {
  uint32_t id, mask;
};
std::vector<RawFilter> makeFilters(const std::vector<uint32_t>& ids, bool extended = false);
// The error classes the transport subscribes to.
uint32_t errorMask();

// The system calls SocketCanTransport makes (tests inject a fake).
class SocketApi {
 public:
  virtual ~SocketApi() = default;
  virtual int openRaw(std::string* error) = 0;                          // socket(PF_CAN, SOCK_RAW, CAN_RAW)
  virtual int interfaceIndex(const std::string& name, std::string* error) = 0;  // if_nametoindex
  virtual bool setFilters(int fd, const std::vector<RawFilter>& filters, std::string* error) = 0;
  virtual bool setErrorMask(int fd, uint32_t mask, std::string* error) = 0;
  virtual bool bind(int fd, int ifindex, std::string* error) = 0;
  // > 0 bytes read, 0 = nothing (EAGAIN), -1 = error (*error set; `gone` when
  // the interface went down or away: ENETDOWN, ENODEV, ENXIO)
  virtual long read(int fd, can_frame* frame, bool* gone, std::string* error) = 0;
  virtual long write(int fd, const can_frame& frame, bool* gone, std::string* error) = 0;
  virtual void close(int fd) = 0;
  static std::unique_ptr<SocketApi> system();
};

class SocketCanTransport : public CanTransport {
 public:
  SocketCanTransport(std::string interface, std::unique_ptr<SocketApi> api = SocketApi::system());
  ~SocketCanTransport() override;
  std::string name() const override { return "socketcan:" + interface_; }
  bool open(std::string* error) override;
  void close() override;
  bool isOpen() const override { return fd_ >= 0; }
  int fd() const override { return fd_; }
  // Bus-off closes the socket (returns false: the driver reopens it after
  // its reopen interval, by which time the kernel's restart-ms has run).
  bool receive(std::vector<CanFrame>* frames, std::vector<BusEvent>* events, std::string* error) override;
  bool send(const CanFrame& frame, std::string* error) override;
  void setReceiveFilter(const std::vector<uint32_t>& ids) override { filter_ids_ = ids; }

 private:
  std::string interface_;
  std::unique_ptr<SocketApi> api_;
  std::vector<uint32_t> filter_ids_;
  int fd_ = -1;
};

}  // namespace chassis
}  // namespace robobim
