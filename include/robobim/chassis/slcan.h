// slcan: the Lawicel CAN232/CANUSB ASCII protocol, as CANable, USBtin and
// similar USB adapters speak it (and Linux' slcand). Commands end in '\r':
//   Sn      bit rate (S0 10k, S1 20k, S2 50k, S3 100k, S4 125k, S5 250k,
//           S6 500k, S7 800k, S8 1M)      O / C  open / close the channel
//   tiiiLdd..        standard data frame   Tiiiiiiii Ldd..  extended
//   riiiL / RiiiiiiiiL  remote frames       F      status flags -> "Fxx"
// Replies: '\r' (ok), BEL 0x07 (error), "z\r"/"Z\r" (frame queued).
// Received frames come as t/T/r/R lines, optionally with a 4-hex-digit
// time stamp. ROS-free.
#pragma once

#include "robobim/chassis/transport.h"
#include "robobim/gimbal/serial_port.h"

#include <string>

namespace robobim {
namespace chassis {

namespace slcan {
// "t4138014C00DF00000000\r"
std::string encode(const CanFrame& f);
// 'S' command digit for a bit rate, -1 when slcan has none.
int bitrateCode(int bitrate);

// What one received line (without the '\r') is.
struct Line {
  enum class Kind { Frame, Ok, Error, Queued, Status, Version, Other, Malformed };
  Kind kind = Kind::Malformed;
  CanFrame frame;
  int status_flags = 0;
  std::string text;  // why it is malformed, or the reply's text
};
Line parse(const std::string& line);
// The events a status-flag byte ("Fxx") reports.
std::vector<BusEvent> statusEvents(int flags);

// Splits a byte stream into lines at '\r' (BEL is a line of its own; '\n'
// is ignored); a line longer than `max_line` is dropped and counted.
class LineSplitter {
 public:
  explicit LineSplitter(size_t max_line = 64) : max_(max_line) {}
  template <class F>
  void feed(const char* data, size_t n, F&& on_line) {
    for (size_t i = 0; i < n; ++i) {
      const char c = data[i];
      if (c == '\r' || c == '\a') {
        if (overlong_) {
          ++overlong_count_;
          overlong_ = false;
        } else {
          if (c == '\a') buf_ += '\a';
          on_line(buf_);
        }
        buf_.clear();
      } else if (c == '\n') {
        continue;
      } else if (!overlong_) {
        if (buf_.size() >= max_) {
          overlong_ = true;
          buf_.clear();
        } else {
          buf_ += c;
        }
      }
    }
  }
  uint64_t overlong() const { return overlong_count_; }
  void clear() {
    buf_.clear();
    overlong_ = false;
  }

 private:
  size_t max_;
  std::string buf_;
  bool overlong_ = false;
  uint64_t overlong_count_ = 0;
};
}  // namespace slcan

class SlcanTransport : public CanTransport {
 public:
  // `port`: the adapter's serial device; `bitrate`: the CAN bit rate.
  SlcanTransport(std::string port, int bitrate, int serial_baud = 115200, double status_poll_period = 1.0);
  std::string name() const override { return "slcan:" + port_; }
  bool open(std::string* error) override;
  void close() override;
  bool isOpen() const override { return serial_.isOpen(); }
  int fd() const override { return serial_.fd(); }
  bool receive(std::vector<CanFrame>* frames, std::vector<BusEvent>* events, std::string* error) override;
  bool send(const CanFrame& frame, std::string* error) override;
  bool pendingOutput() const override { return !tx_.empty(); }
  bool flush(std::string* error) override;
  void poll(double now) override;
  uint64_t overlongLines() const { return splitter_.overlong(); }

 private:
  bool write(const std::string& s, std::string* error);
  std::string port_;
  int bitrate_, baud_;
  double status_period_, last_status_poll_ = -1e9;
  gimbal::SerialPort serial_;
  slcan::LineSplitter splitter_;
  uint64_t counted_overlong_ = 0;
  std::string tx_;
  static constexpr size_t kTxCap = 4096;
};

}  // namespace chassis
}  // namespace robobim
