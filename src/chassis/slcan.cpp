#include "robobim/chassis/slcan.h"

#include <poll.h>

#include <cstdio>
#include <stdexcept>

namespace robobim {
namespace chassis {

namespace slcan {

namespace {
bool hexValue(const std::string& s, size_t at, size_t n, uint32_t* v) {
  if (at + n > s.size()) return false;
  uint32_t x = 0;
  for (size_t i = 0; i < n; ++i) {
    const int d = hexDigit(s[at + i]);
    if (d < 0) return false;
    x = (x << 4) | static_cast<uint32_t>(d);
  }
  *v = x;
  return true;
}
const char kHex[] = "0123456789ABCDEF";
}  // namespace

std::string encode(const CanFrame& f) {
  std::string s;
  s.reserve(32);
  const int id_digits = f.extended ? 8 : 3;
  s += f.rtr ? (f.extended ? 'R' : 'r') : (f.extended ? 'T' : 't');
  for (int i = id_digits - 1; i >= 0; --i) s += kHex[(f.id >> (4 * i)) & 0xF];
  const int dlc = f.dlc > 8 ? 8 : f.dlc;
  s += static_cast<char>('0' + dlc);
  if (!f.rtr)
    for (int i = 0; i < dlc; ++i) {
      s += kHex[f.data[i] >> 4];
      s += kHex[f.data[i] & 0xF];
    }
  s += '\r';
  return s;
}

int bitrateCode(int bitrate) {
  switch (bitrate) {
    case 10000: return 0;
    case 20000: return 1;
    case 50000: return 2;
    case 100000: return 3;
    case 125000: return 4;
    case 250000: return 5;
    case 500000: return 6;
    case 800000: return 7;
    case 1000000: return 8;
    default: return -1;
  }
}

Line parse(const std::string& s) {
  Line l;
  if (s.empty()) {
    l.kind = Line::Kind::Ok;
    return l;
  }
  if (s == "\a") {
    l.kind = Line::Kind::Error;
    return l;
  }
  const char c = s[0];
  if ((c == 'z' || c == 'Z') && s.size() == 1) {
    l.kind = Line::Kind::Queued;
    return l;
  }
  if (c == 't' || c == 'T' || c == 'r' || c == 'R') {
    const bool ext = c == 'T' || c == 'R', rtr = c == 'r' || c == 'R';
    const size_t idn = ext ? 8 : 3;
    uint32_t id = 0, dlc = 0;
    if (!hexValue(s, 1, idn, &id)) {
      l.text = "bad identifier in '" + s + "'";
      return l;
    }
    if (s.size() < 2 + idn || s[1 + idn] < '0' || s[1 + idn] > '8') {
      l.text = "bad data length code in '" + s + "'";
      return l;
    }
    dlc = static_cast<uint32_t>(s[1 + idn] - '0');
    const size_t body = 2 + idn + (rtr ? 0 : 2 * dlc);
    // optional 4-hex-digit time stamp (Lawicel Z1)
    if (s.size() != body && s.size() != body + 4) {
      l.text = "length of '" + s + "' does not match its data length code " + std::to_string(dlc);
      return l;
    }
    if (ext ? id > 0x1FFFFFFFu : id > 0x7FFu) {
      l.text = "identifier out of range in '" + s + "'";
      return l;
    }
    CanFrame f;
    f.id = id;
    f.extended = ext;
    f.rtr = rtr;
    f.dlc = static_cast<uint8_t>(dlc);
    if (!rtr)
      for (uint32_t i = 0; i < dlc; ++i) {
        uint32_t b;
        if (!hexValue(s, 2 + idn + 2 * i, 2, &b)) {
          l.text = "data of '" + s + "' is not hex";
          return l;
        }
        f.data[i] = static_cast<uint8_t>(b);
      }
    if (s.size() == body + 4) {
      uint32_t ts;
      if (!hexValue(s, body, 4, &ts)) {
        l.text = "time stamp of '" + s + "' is not hex";
        return l;
      }
    }
    l.kind = Line::Kind::Frame;
    l.frame = f;
    return l;
  }
  if (c == 'F') {
    uint32_t v;
    if (s.size() == 3 && hexValue(s, 1, 2, &v)) {
      l.kind = Line::Kind::Status;
      l.status_flags = static_cast<int>(v);
      return l;
    }
    l.text = "bad status reply '" + s + "'";
    return l;
  }
  if (c == 'V' || c == 'v' || c == 'N') {
    l.kind = c == 'V' ? Line::Kind::Version : Line::Kind::Other;
    l.text = s;
    return l;
  }
  l.text = "not an slcan line: '" + s + "'";
  return l;
}

std::vector<BusEvent> statusEvents(int flags) {
  // Lawicel status flags: bit 0 receive FIFO full, 1 transmit FIFO full,
  // 2 error warning, 3 data overrun, 5 error passive, 6 arbitration lost,
  // 7 bus error.
  std::vector<BusEvent> e;
  if (flags & 0x01) e.push_back({BusEvent::Type::Overflow, "adapter receive FIFO full"});
  if (flags & 0x02) e.push_back({BusEvent::Type::Overflow, "adapter transmit FIFO full"});
  if (flags & 0x04) e.push_back({BusEvent::Type::ErrorWarning, "error warning"});
  if (flags & 0x08) e.push_back({BusEvent::Type::Overflow, "data overrun"});
  if (flags & 0x20) e.push_back({BusEvent::Type::ErrorPassive, "error passive"});
  if (flags & 0x80) e.push_back({BusEvent::Type::ProtocolError, "bus error"});
  return e;
}

}  // namespace slcan

const char* toString(BusEvent::Type t) {
  switch (t) {
    case BusEvent::Type::BusOff: return "bus-off";
    case BusEvent::Type::ErrorPassive: return "error passive";
    case BusEvent::Type::ErrorWarning: return "error warning";
    case BusEvent::Type::ErrorActive: return "error active";
    case BusEvent::Type::Restarted: return "controller restarted";
    case BusEvent::Type::Overflow: return "overflow";
    case BusEvent::Type::TxTimeout: return "transmit timeout";
    case BusEvent::Type::ProtocolError: return "protocol error";
    case BusEvent::Type::NoAck: return "no acknowledgement";
    case BusEvent::Type::AdapterError: return "adapter error";
  }
  return "?";
}

SlcanTransport::SlcanTransport(std::string port, int bitrate, int serial_baud, double status_poll_period)
    : port_(std::move(port)), bitrate_(bitrate), baud_(serial_baud), status_period_(status_poll_period) {
  if (slcan::bitrateCode(bitrate_) < 0)
    throw std::runtime_error("slcan: no bit rate code for " + std::to_string(bitrate_) + " bit/s");
}

bool SlcanTransport::open(std::string* error) {
  close();
  if (!serial_.open(port_, baud_, true, error)) {
    ++stats_.open_failures;
    return false;
  }
  splitter_.clear();
  tx_.clear();
  // Empty lines clear a half-written command; close, bit rate, open.
  const std::string init = std::string("\r\r\rC\rS") + static_cast<char>('0' + slcan::bitrateCode(bitrate_)) + "\rO\r";
  if (!write(init, error)) {
    ++stats_.open_failures;
    return false;
  }
  ++stats_.opens;
  return true;
}

void SlcanTransport::close() {
  if (serial_.isOpen()) {
    size_t n;
    serial_.write("C\r", 2, &n);  // best effort: close the channel
  }
  serial_.close();
  tx_.clear();
}

bool SlcanTransport::receive(std::vector<CanFrame>* frames, std::vector<BusEvent>* events, std::string* error) {
  // The port is raw with VMIN = VTIME = 0: a read without data returns 0,
  // as a hang-up does. Ask poll() first: a 0-byte read of a readable port
  // is a hang-up; no readiness is no data.
  char buf[4096];
  for (int round = 0; round < 16; ++round) {
    pollfd p = {serial_.fd(), POLLIN, 0};
    if (::poll(&p, 1, 0) <= 0 || !(p.revents & (POLLIN | POLLHUP | POLLERR))) break;
    size_t n = 0;
    const gimbal::SerialPort::Io io = serial_.read(buf, sizeof(buf), &n);
    if (io == gimbal::SerialPort::Io::WouldBlock) break;
    if (io == gimbal::SerialPort::Io::Closed) {
      *error = port_ + ": device gone (unplugged?)";
      ++stats_.losses;
      serial_.close();
      tx_.clear();
      return false;
    }
    splitter_.feed(buf, n, [&](const std::string& line) {
      const slcan::Line l = slcan::parse(line);
      switch (l.kind) {
        case slcan::Line::Kind::Frame:
          ++stats_.rx_frames;
          frames->push_back(l.frame);
          break;
        case slcan::Line::Kind::Error:
          ++stats_.tx_errors;
          break;
        case slcan::Line::Kind::Status:
          if (l.status_flags) {
            ++stats_.error_frames;
            for (const auto& e : slcan::statusEvents(l.status_flags)) events->push_back(e);
          }
          break;
        case slcan::Line::Kind::Malformed:
          ++stats_.rx_malformed;
          break;
        default:
          break;
      }
    });
    if (n < sizeof(buf)) break;
  }
  stats_.rx_malformed += splitter_.overlong() - counted_overlong_;
  counted_overlong_ = splitter_.overlong();
  return true;
}

bool SlcanTransport::write(const std::string& s, std::string* error) {
  if (tx_.size() + s.size() > kTxCap) {
    ++stats_.tx_dropped;
    return flush(error);
  }
  tx_ += s;
  return flush(error);
}

bool SlcanTransport::flush(std::string* error) {
  while (!tx_.empty()) {
    size_t n = 0;
    const gimbal::SerialPort::Io io = serial_.write(tx_.data(), tx_.size(), &n);
    if (io == gimbal::SerialPort::Io::Closed) {
      *error = port_ + ": write failed (device gone?)";
      ++stats_.losses;
      serial_.close();
      tx_.clear();
      return false;
    }
    if (io == gimbal::SerialPort::Io::WouldBlock || n == 0) break;
    tx_.erase(0, n);
  }
  return true;
}

bool SlcanTransport::send(const CanFrame& frame, std::string* error) {
  if (!serial_.isOpen()) {
    *error = port_ + " is not open";
    return false;
  }
  ++stats_.tx_frames;
  return write(slcan::encode(frame), error);
}

void SlcanTransport::poll(double now) {
  if (status_period_ <= 0 || !serial_.isOpen() || now - last_status_poll_ < status_period_) return;
  last_status_poll_ = now;
  std::string err;
  write("F\r", &err);
}

}  // namespace chassis
}  // namespace robobim
