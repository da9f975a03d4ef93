#include "robobim/chassis/can_frame.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace robobim {
namespace chassis {

int hexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

CanFrame CanFrame::make(uint32_t id, std::initializer_list<uint8_t> bytes, bool extended) {
  CanFrame f;
  f.id = id;
  f.extended = extended;
  f.dlc = 0;
  for (uint8_t b : bytes) {
    if (f.dlc == 8) break;
    f.data[f.dlc++] = b;
  }
  return f;
}

bool CanFrame::operator==(const CanFrame& o) const {
  if (id != o.id || extended != o.extended || rtr != o.rtr || dlc != o.dlc) return false;
  if (rtr) return true;
  for (int i = 0; i < dlc && i < 8; ++i)
    if (data[i] != o.data[i]) return false;
  return true;
}

std::string CanFrame::str() const {
  char b[40];
  int n = extended ? std::snprintf(b, sizeof(b), "%08X#", id) : std::snprintf(b, sizeof(b), "%03X#", id);
  if (rtr) {
    n += std::snprintf(b + n, sizeof(b) - n, "R");
    if (dlc) std::snprintf(b + n, sizeof(b) - n, "%u", dlc);
  } else {
    for (int i = 0; i < dlc && i < 8; ++i) n += std::snprintf(b + n, sizeof(b) - n, "%02X", data[i]);
  }
  return b;
}

std::string parseCompactFrame(const std::string& t, CanFrame* f) {
  *f = CanFrame();
  const size_t hash = t.find('#');
  if (hash == std::string::npos) return "no '#' between identifier and data in '" + t + "'";
  if (t.compare(hash, 2, "##") == 0) return "CAN FD frame (ID##...) not supported";
  const std::string id = t.substr(0, hash);
  if (id.size() != 3 && id.size() != 8)
    return "identifier '" + id + "' must have 3 (standard) or 8 (extended) hex digits";
  uint32_t v = 0;
  for (char c : id) {
    const int d = hexDigit(c);
    if (d < 0) return "identifier '" + id + "' is not hex";
    v = (v << 4) | static_cast<uint32_t>(d);
  }
  f->extended = id.size() == 8;
  if (f->extended && (v & 0x20000000u)) return "error frame (" + id + ") not decoded";
  if (f->extended ? v > 0x1FFFFFFFu : v > 0x7FFu) return "identifier " + id + " out of range";
  f->id = v;
  std::string data = t.substr(hash + 1);
  if (!data.empty() && (data[0] == 'R' || data[0] == 'r')) {
    f->rtr = true;
    if (data.size() == 2 && data[1] >= '0' && data[1] <= '8') f->dlc = static_cast<uint8_t>(data[1] - '0');
    else if (data.size() != 1) return "remote frame '" + data + "' must be R or R<dlc>";
    return "";
  }
  // candump -l may separate bytes with '.'
  std::string hex;
  for (char c : data)
    if (c != '.') hex += c;
  if (hex.size() % 2) return "data '" + data + "' has an odd number of hex digits";
  if (hex.size() > 16) return "data '" + data + "' is longer than 8 bytes";
  for (size_t i = 0; i < hex.size(); i += 2) {
    const int hi = hexDigit(hex[i]), lo = hexDigit(hex[i + 1]);
    if (hi < 0 || lo < 0) return "data '" + data + "' is not hex";
    f->data[i / 2] = static_cast<uint8_t>(hi * 16 + lo);
  }
  f->dlc = static_cast<uint8_t>(hex.size() / 2);
  return "";
}

std::string parseCandumpLine(const std::string& line, CandumpRecord* r) {
  *r = CandumpRecord();
  size_t i = 0;
  while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
  if (i >= line.size() || line[i] != '(') return "expected '(SECONDS.MICROSECONDS)' at the start";
  const size_t close = line.find(')', i);
  if (close == std::string::npos) return "no ')' after the time stamp";
  const std::string ts = line.substr(i + 1, close - i - 1);
  char* end = nullptr;
  r->time = std::strtod(ts.c_str(), &end);
  if (ts.empty() || end != ts.c_str() + ts.size() || !std::isfinite(r->time)) return "bad time stamp '" + ts + "'";
  i = close + 1;
  while (i < line.size() && line[i] == ' ') ++i;
  const size_t sp = line.find(' ', i);
  if (sp == std::string::npos) return "expected 'INTERFACE ID#DATA' after the time stamp";
  r->interface = line.substr(i, sp - i);
  i = sp + 1;
  while (i < line.size() && line[i] == ' ') ++i;
  size_t e = line.size();
  while (e > i && std::isspace(static_cast<unsigned char>(line[e - 1]))) --e;
  std::string frame = line.substr(i, e - i);
  // candump -l may append a direction flag (" T"/" R") after the frame
  const size_t sp2 = frame.find(' ');
  if (sp2 != std::string::npos) frame = frame.substr(0, sp2);
  return parseCompactFrame(frame, &r->frame);
}

std::string formatCandumpLine(const CandumpRecord& r) {
  char b[48];
  const long long us = std::llround(r.time * 1e6);
  std::snprintf(b, sizeof(b), "(%010lld.%06lld) ", us / 1000000, us % 1000000);
  return b + r.interface + " " + r.frame.str();
}

}  // namespace chassis
}  // namespace robobim
