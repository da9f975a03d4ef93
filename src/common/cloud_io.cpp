#include "robobim/common/cloud_io.h"

#include "robobim/common/file_io.h"

#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace robobim {
namespace {

void writeWithHeader(const std::string& path, const std::string& header, const std::vector<PointXYZI>& pts) {
  AtomicFileWriter w(path);
  w.stream() << header;
  w.stream().write(reinterpret_cast<const char*>(pts.data()), static_cast<std::streamsize>(pts.size() * 16));
  w.commit();
}

std::string oneLine(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

// Header lines up to and including the line starting with `end_marker`;
// `header_bytes` gets the header's length. Refuses a header longer than 64 kB
// (not one of our files).
std::vector<std::string> headerLines(const std::string& path, const std::string& what, const std::string& magic,
                                     const std::string& end_marker, size_t* header_bytes) {
  regularFileSize(path, what);
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + what + " '" + path + "'");
  std::vector<std::string> lines;
  std::string line;
  size_t bytes = 0;
  while (std::getline(f, line)) {
    bytes += line.size() + 1;
    if (bytes > 65536) break;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
    if (lines.size() == 1 && line.rfind(magic, 0) != 0 && !(magic == "#" && line.rfind("VERSION", 0) == 0))
      throw std::runtime_error(path + ": not a " + what + " (first line '" + line.substr(0, 40) + "')");
    if (line.rfind(end_marker, 0) == 0) {
      *header_bytes = bytes;
      return lines;
    }
  }
  throw std::runtime_error(path + ": " + what + " header has no '" + end_marker + "' line");
}

std::vector<PointXYZI> readPayload(const std::string& path, size_t header_bytes, size_t n) {
  const uint64_t size = regularFileSize(path, "cloud");
  if (size < header_bytes || (size - header_bytes) / 16 < n)
    throw std::runtime_error(path + ": the header claims " + std::to_string(n) + " points (" +
                             std::to_string(n * 16) + " bytes) but the file holds " +
                             std::to_string(size > header_bytes ? size - header_bytes : 0) + " bytes after it");
  std::ifstream f(path, std::ios::binary);
  f.seekg(static_cast<std::streamoff>(header_bytes));
  std::vector<PointXYZI> pts(n);
  f.read(reinterpret_cast<char*>(pts.data()), static_cast<std::streamsize>(n * 16));
  if (static_cast<size_t>(f.gcount()) != n * 16) throw std::runtime_error(path + ": truncated data");
  return pts;
}

size_t parseCount(const std::string& path, const std::string& token) {
  try {
    size_t used = 0;
    const unsigned long long n = std::stoull(token, &used);
    if (used != token.size()) throw std::invalid_argument(token);
    return static_cast<size_t>(n);
  } catch (const std::exception&) {
    throw std::runtime_error(path + ": point count '" + token + "' is not a number");
  }
}

}  // namespace

void writePlyXYZI(const std::string& path, const std::vector<PointXYZI>& pts, const std::string& comment) {
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\ncomment " << oneLine(comment) << "\nelement vertex " << pts.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nproperty float intensity\nend_header\n";
  writeWithHeader(path, h.str(), pts);
}

void writePcdXYZI(const std::string& path, const std::vector<PointXYZI>& pts, const std::string& comment) {
  std::ostringstream h;
  h << "# .PCD v0.7 - " << oneLine(comment) << "\nVERSION 0.7\n"
    << "FIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH " << pts.size()
    << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << pts.size() << "\nDATA binary\n";
  writeWithHeader(path, h.str(), pts);
}

std::vector<PointXYZI> readPlyXYZI(const std::string& path) {
  size_t header = 0;
  const auto lines = headerLines(path, "PLY file", "ply", "end_header", &header);
  size_t n = 0;
  bool counted = false, binary = false;
  std::vector<std::string> props;
  for (const auto& l : lines) {
    std::istringstream ls(l);
    std::string a, b, c, d;
    ls >> a >> b >> c >> d;
    if (a == "format") binary = b == "binary_little_endian";
    if (a == "element" && b == "vertex") {
      n = parseCount(path, c);
      counted = true;
    }
    if (a == "property" && counted) props.push_back(b + " " + c);
  }
  if (!binary) throw std::runtime_error(path + ": not a binary little-endian PLY");
  if (!counted) throw std::runtime_error(path + ": PLY header has no 'element vertex' count");
  if (props != std::vector<std::string>{"float x", "float y", "float z", "float intensity"})
    throw std::runtime_error(path + ": PLY vertices are not float x y z intensity");
  return readPayload(path, header, n);
}

std::vector<PointXYZI> readPcdXYZI(const std::string& path) {
  size_t header = 0;
  const auto lines = headerLines(path, "PCD file", "#", "DATA", &header);
  size_t n = 0;
  bool counted = false;
  std::string fields, types, data;
  for (const auto& l : lines) {
    if (l.rfind("POINTS ", 0) == 0) {
      n = parseCount(path, l.substr(7));
      counted = true;
    }
    if (l.rfind("FIELDS", 0) == 0) fields = l;
    if (l.rfind("TYPE", 0) == 0) types = l;
    if (l.rfind("DATA", 0) == 0) data = l;
  }
  if (!counted) throw std::runtime_error(path + ": PCD header has no POINTS count");
  if (data != "DATA binary") throw std::runtime_error(path + ": PCD data is not 'binary' (" + data + ")");
  if (fields != "FIELDS x y z intensity" || types != "TYPE F F F F")
    throw std::runtime_error(path + ": PCD points are not float x y z intensity");
  return readPayload(path, header, n);
}

}  // namespace robobim
