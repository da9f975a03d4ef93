#include "robobim/chassis/socketcan.h"

#include "robobim/chassis/slcan.h"

#include <stdexcept>

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

namespace robobim {
namespace chassis {

void packFrame(const CanFrame& f, can_frame* out) {
  std::memset(out, 0, sizeof(*out));
  out->can_id = f.extended ? ((f.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (f.id & CAN_SFF_MASK);
  if (f.rtr) out->can_id |= CAN_RTR_FLAG;
  out->can_dlc = f.dlc > 8 ? 8 : f.dlc;
  if (!f.rtr) std::memcpy(out->data, f.data.data(), out->can_dlc);
}

bool isErrorFrame(const can_frame& in) { return (in.can_id & CAN_ERR_FLAG) != 0; }

bool unpackFrame(const can_frame& in, CanFrame* f, std::string* why) {
  *f = CanFrame();
  if (isErrorFrame(in)) {
    if (why) *why = "error frame";
    return false;
  }
  if (in.can_dlc > 8) {
    if (why) *why = "data length code " + std::to_string(in.can_dlc) + " > 8";
    return false;
  }
  f->extended = (in.can_id & CAN_EFF_FLAG) != 0;
  f->rtr = (in.can_id & CAN_RTR_FLAG) != 0;
  f->id = in.can_id & (f->extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  f->dlc = in.can_dlc;
  if (!f->rtr) std::memcpy(f->data.data(), in.data, in.can_dlc);
  return true;
}

std::vector<BusEvent> decodeErrorFrame(const can_frame& in) {
  std::vector<BusEvent> e;
  const uint32_t c = in.can_id & CAN_ERR_MASK;
  if (c & CAN_ERR_BUSOFF) e.push_back({BusEvent::Type::BusOff, "bus-off"});
  if (c & CAN_ERR_TX_TIMEOUT) e.push_back({BusEvent::Type::TxTimeout, "transmit timeout"});
  if (c & CAN_ERR_ACK) e.push_back({BusEvent::Type::NoAck, "no acknowledgement (no other node on the bus?)"});
  if (c & CAN_ERR_RESTARTED) e.push_back({BusEvent::Type::Restarted, "controller restarted"});
  if (c & CAN_ERR_CRTL) {
    const uint8_t d = in.data[1];
    if (d & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW))
      e.push_back({BusEvent::Type::Overflow, d & CAN_ERR_CRTL_RX_OVERFLOW ? "controller receive overflow"
                                                                        : "controller transmit overflow"});
    if (d & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE))
      e.push_back({BusEvent::Type::ErrorPassive, d & CAN_ERR_CRTL_TX_PASSIVE ? "transmit error passive"
                                                                           : "receive error passive"});
    else if (d & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING))
      e.push_back({BusEvent::Type::ErrorWarning, "error warning level"});
    if (d & CAN_ERR_CRTL_ACTIVE) e.push_back({BusEvent::Type::ErrorActive, "back to error active"});
  }
  if (c & CAN_ERR_PROT) {
    const uint8_t t = in.data[2];
    std::string what = "protocol violation";
    if (t & CAN_ERR_PROT_BIT) what += ": bit error";
    if (t & CAN_ERR_PROT_FORM) what += ": form error";
    if (t & CAN_ERR_PROT_STUFF) what += ": stuff error";
    e.push_back({BusEvent::Type::ProtocolError, what});
  }
  if (c & CAN_ERR_BUSERROR) e.push_back({BusEvent::Type::ProtocolError, "bus error"});
  return e;
}

std::vector<RawFilter> makeFilters(const std::vector<uint32_t>& ids, bool extended) {
  std::vector<RawFilter> f;
  for (uint32_t id : ids) {
    if (extended)
      f.push_back({(id & CAN_EFF_MASK) | CAN_EFF_FLAG, CAN_EFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
    else
      f.push_back({id & CAN_SFF_MASK, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
  }
  return f;
}

uint32_t errorMask() {
  return CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_ACK | CAN_ERR_BUSOFF | CAN_ERR_RESTARTED;
}

namespace {

class SystemSocketApi : public SocketApi {
 public:
  int openRaw(std::string* error) override {
    const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
      *error = std::string("socket(PF_CAN, SOCK_RAW, CAN_RAW): ") + std::strerror(errno) +
               (errno == EAFNOSUPPORT ? " (this kernel has no SocketCAN; use slcan)" : "");
    }
    return fd;
  }
  int interfaceIndex(const std::string& name, std::string* error) override {
    const unsigned idx = if_nametoindex(name.c_str());
    if (idx == 0) *error = "no CAN interface " + name + ": " + std::strerror(errno);
    return static_cast<int>(idx);
  }
  bool setFilters(int fd, const std::vector<RawFilter>& filters, std::string* error) override {
    std::vector<can_filter> f(filters.size());
    for (size_t i = 0; i < filters.size(); ++i) {
      f[i].can_id = filters[i].id;
      f[i].can_mask = filters[i].mask;
    }
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(), static_cast<socklen_t>(f.size() * sizeof(can_filter))) != 0) {
      *error = std::string("CAN_RAW_FILTER: ") + std::strerror(errno);
      return false;
    }
    return true;
  }
  bool setErrorMask(int fd, uint32_t mask, std::string* error) override {
    can_err_mask_t m = mask;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &m, sizeof(m)) != 0) {
      *error = std::string("CAN_RAW_ERR_FILTER: ") + std::strerror(errno);
      return false;
    }
    return true;
  }
  bool bind(int fd, int ifindex, std::string* error) override {
    sockaddr_can addr;
    std::memset(&addr, 0, sizeof(addr));
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifindex;
    if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
      *error = std::string("bind: ") + std::strerror(errno);
      return false;
    }
    return true;
  }
  long read(int fd, can_frame* frame, bool* gone, std::string* error) override {
    const ssize_t n = ::read(fd, frame, sizeof(*frame));
    *gone = false;
    if (n >= 0) return static_cast<long>(n);
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return 0;
    *gone = errno == ENETDOWN || errno == ENODEV || errno == ENXIO;
    *error = std::string("read: ") + std::strerror(errno);
    return -1;
  }
  long write(int fd, const can_frame& frame, bool* gone, std::string* error) override {
    const ssize_t n = ::write(fd, &frame, sizeof(frame));
    *gone = false;
    if (n >= 0) return static_cast<long>(n);
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS) return 0;
    *gone = errno == ENETDOWN || errno == ENODEV || errno == ENXIO;
    *error = std::string("write: ") + std::strerror(errno);
    return -1;
  }
  void close(int fd) override { ::close(fd); }
};

}  // namespace

std::unique_ptr<SocketApi> SocketApi::system() { return std::unique_ptr<SocketApi>(new SystemSocketApi); }

SocketCanTransport::SocketCanTransport(std::string interface, std::unique_ptr<SocketApi> api)
    : interface_(std::move(interface)), api_(std::move(api)) {}

SocketCanTransport::~SocketCanTransport() { close(); }

bool SocketCanTransport::open(std::string* error) {
  close();
  const int fd = api_->openRaw(error);
  if (fd < 0) {
    ++stats_.open_failures;
    return false;
  }
  const int idx = api_->interfaceIndex(interface_, error);
  bool ok = idx > 0;
  if (ok && !filter_ids_.empty()) ok = api_->setFilters(fd, makeFilters(filter_ids_), error);
  if (ok) ok = api_->setErrorMask(fd, errorMask(), error);
  if (ok) ok = api_->bind(fd, idx, error);
  if (!ok) {
    api_->close(fd);
    ++stats_.open_failures;
    return false;
  }
  fd_ = fd;
  ++stats_.opens;
  return true;
}

void SocketCanTransport::close() {
  if (fd_ >= 0) api_->close(fd_);
  fd_ = -1;
}

bool SocketCanTransport::receive(std::vector<CanFrame>* frames, std::vector<BusEvent>* events, std::string* error) {
  if (fd_ < 0) {
    *error = interface_ + " is not open";
    return false;
  }
  for (int i = 0; i < 256; ++i) {  // bounded: a flood of error frames cannot starve the caller
    can_frame raw;
    bool gone = false;
    const long n = api_->read(fd_, &raw, &gone, error);
    if (n == 0) break;
    if (n < 0) {
      if (!gone) {
        ++stats_.rx_malformed;
        break;
      }
      ++stats_.losses;
      close();
      return false;
    }
    if (n != static_cast<long>(sizeof(can_frame))) {
      ++stats_.rx_malformed;  // a short read is not a frame
      continue;
    }
    if (isErrorFrame(raw)) {
      ++stats_.error_frames;
      bool bus_off = false;
      for (const auto& e : decodeErrorFrame(raw)) {
        events->push_back(e);
        bus_off = bus_off || e.type == BusEvent::Type::BusOff;
      }
      if (bus_off) {
        ++stats_.bus_off;
        ++stats_.losses;
        *error = interface_ + ": bus-off (check wiring, termination and bit rate)";
        close();
        return false;
      }
      continue;
    }
    CanFrame f;
    std::string why;
    if (!unpackFrame(raw, &f, &why)) {
      ++stats_.rx_malformed;
      continue;
    }
    ++stats_.rx_frames;
    frames->push_back(f);
  }
  return true;
}

bool SocketCanTransport::send(const CanFrame& frame, std::string* error) {
  if (fd_ < 0) {
    *error = interface_ + " is not open";
    return false;
  }
  can_frame raw;
  packFrame(frame, &raw);
  bool gone = false;
  const long n = api_->write(fd_, raw, &gone, error);
  if (n < 0 && gone) {
    ++stats_.losses;
    close();
    return false;
  }
  if (n != static_cast<long>(sizeof(raw))) {
    ++stats_.tx_dropped;  // queue full (ENOBUFS) or an error that is not fatal
    return true;
  }
  ++stats_.tx_frames;
  return true;
}

std::unique_ptr<CanTransport> makeTransport(const std::string& spec, int bitrate, int serial_baud) {
  if (spec.rfind("socketcan:", 0) == 0) return std::unique_ptr<CanTransport>(new SocketCanTransport(spec.substr(10)));
  if (spec.rfind("slcan:", 0) == 0)
    return std::unique_ptr<CanTransport>(new SlcanTransport(spec.substr(6), bitrate, serial_baud, 0.0));
  if (spec.empty()) throw std::runtime_error("empty CAN transport (slcan:/dev/ttyACM0 or socketcan:can0)");
  if (spec.find('/') != std::string::npos)
    return std::unique_ptr<CanTransport>(new SlcanTransport(spec, bitrate, serial_baud, 0.0));
  return std::unique_ptr<CanTransport>(new SocketCanTransport(spec));
}

}  // namespace chassis
}  // namespace robobim
