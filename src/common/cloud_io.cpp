#include "robobim/common/cloud_io.h"

#include "robobim/common/file_io.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace robobim {
namespace {

std::string oneLine(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

void checkSizes(const std::string& path, const CloudFile& c) {
  if (!c.times.empty() && c.times.size() != c.points.size())
    throw std::runtime_error(path + ": " + std::to_string(c.times.size()) + " times for " +
                             std::to_string(c.points.size()) + " points");
  if (!c.rings.empty() && c.rings.size() != c.points.size())
    throw std::runtime_error(path + ": " + std::to_string(c.rings.size()) + " rings for " +
                             std::to_string(c.points.size()) + " points");
}

// Records x y z intensity [time] [ring], written in chunks (bounded memory).
void writeWithHeader(const std::string& path, const std::string& header, const CloudFile& c) {
  AtomicFileWriter w(path);
  w.stream() << header;
  const bool time = !c.times.empty(), ring = !c.rings.empty();
  if (!time && !ring) {
    w.stream().write(reinterpret_cast<const char*>(c.points.data()),
                     static_cast<std::streamsize>(c.points.size() * sizeof(PointXYZI)));
  } else {
    const size_t rec = 16 + (time ? 8 : 0) + (ring ? 2 : 0), chunk = 65536;
    std::vector<char> buf;
    for (size_t i0 = 0; i0 < c.points.size(); i0 += chunk) {
      const size_t m = std::min(chunk, c.points.size() - i0);
      buf.resize(m * rec);
      for (size_t i = 0; i < m; ++i) {
        char* r = buf.data() + i * rec;
        std::memcpy(r, &c.points[i0 + i], 16);
        size_t o = 16;
        if (time) std::memcpy(r + o, &c.times[i0 + i], 8), o += 8;
        if (ring) std::memcpy(r + o, &c.rings[i0 + i], 2);
      }
      w.stream().write(buf.data(), static_cast<std::streamsize>(buf.size()));
    }
  }
  w.commit();
}

struct Field {
  std::string name;
  size_t offset = 0, size = 0;  // bytes in a binary record
  char type = 'F';              // F float, U unsigned, I signed
  size_t value = 0;             // index of its first value in an ASCII record
};

enum class Encoding { kBinaryLittle, kBinaryBig, kAscii };

constexpr size_t kMaxHeader = 65536;

// The header up to and including the line starting with `marker`; refuses a
// header longer than 64 kB (not a cloud file).
std::string readHeader(const std::string& path, const std::string& what, const std::string& magic,
                       const std::string& marker, size_t* header_len) {
  regularFileSize(path, what);
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + what + " '" + path + "'");
  std::string head(kMaxHeader, '\0');
  f.read(&head[0], static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(f.gcount()));
  if (!magic.empty() && head.compare(0, magic.size(), magic) != 0)
    throw std::runtime_error(path + ": not a " + what + " (first line '" + head.substr(0, std::min<size_t>(40, head.find('\n'))) + "')");
  size_t pos = 0;
  while (pos < head.size()) {
    const size_t eol = head.find('\n', pos);
    if (eol == std::string::npos) break;
    if (head.compare(pos, marker.size(), marker) == 0) {
      *header_len = eol + 1;
      return head.substr(0, eol + 1);
    }
    pos = eol + 1;
  }
  throw std::runtime_error(path + ": " + what + " header has no '" + marker + "' line (in its first " +
                           std::to_string(kMaxHeader) + " bytes)");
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

double numberAt(const char* raw, const Field& f, bool swap = false) {
  char b[8] = {0};
  std::memcpy(b, raw, std::min<size_t>(f.size, 8));
  if (swap) std::reverse(b, b + std::min<size_t>(f.size, 8));
  const char* p = b;
  switch (f.type) {
    case 'F': {
      if (f.size == 8) {
        double d;
        std::memcpy(&d, p, 8);
        return d;
      }
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case 'U': {
      uint64_t u = 0;
      std::memcpy(&u, p, std::min<size_t>(f.size, 8));
      return static_cast<double>(u);
    }
    default: {
      int64_t s = 0;
      std::memcpy(&s, p, std::min<size_t>(f.size, 8));
      const int shift = 64 - 8 * static_cast<int>(std::min<size_t>(f.size, 8));
      return static_cast<double>((s << shift) >> shift);  // sign-extend
    }
  }
}

struct Columns {
  const Field *x = nullptr, *y = nullptr, *z = nullptr, *intensity = nullptr, *time = nullptr, *ring = nullptr;
};

Columns columnsOf(const std::string& path, const std::vector<Field>& fields, CloudFile* out) {
  Columns c;
  for (const Field& f : fields) {
    out->fields.push_back(f.name);
    if (f.name == "x") c.x = &f;
    if (f.name == "y") c.y = &f;
    if (f.name == "z") c.z = &f;
    if (f.name == "intensity") c.intensity = &f;
    if (f.name == "time") c.time = &f;
    if (f.name == "ring") c.ring = &f;
  }
  if (!c.x || !c.y || !c.z) throw std::runtime_error(path + ": needs fields x, y, z");
  if (c.time && c.time->type != 'F') throw std::runtime_error(path + ": field 'time' is not floating point");
  if (c.ring && c.ring->type == 'F') throw std::runtime_error(path + ": field 'ring' is not an integer");
  return c;
}

// One point from its field values (fetch(field) gives the field's number).
template <class Fetch>
void appendPoint(const Columns& c, Fetch&& fetch, CloudFile* out) {
  PointXYZI p{static_cast<float>(fetch(*c.x)), static_cast<float>(fetch(*c.y)), static_cast<float>(fetch(*c.z)),
              c.intensity ? static_cast<float>(fetch(*c.intensity)) : 0.0f};
  out->points.push_back(p);
  if (c.time) out->times.push_back(fetch(*c.time));
  if (c.ring) out->rings.push_back(static_cast<std::uint16_t>(fetch(*c.ring)));
}

CloudFile decodeAscii(const std::string& path, const std::vector<Field>& fields, size_t values_per_point, size_t n,
                      size_t header_len) {
  CloudFile out;
  const Columns c = columnsOf(path, fields, &out);
  const std::string text = readFile(path, "cloud").substr(header_len);
  std::istringstream in(text);
  std::vector<double> v(values_per_point);
  out.points.reserve(std::min<size_t>(n, text.size() / (2 * values_per_point) + 1));
  for (size_t k = 0; k < n; ++k) {
    for (double& x : v)
      if (!(in >> x)) throw std::runtime_error(path + ": truncated ASCII data at point " + std::to_string(k));
    appendPoint(c, [&v](const Field& f) { return v[f.value]; }, &out);
  }
  return out;
}

// values_per_point: numbers per ASCII line; rec: bytes per binary record.
CloudFile decode(const std::string& path, const std::vector<Field>& fields, size_t values_per_point, size_t rec,
                 size_t n, size_t header_len, Encoding encoding) {
  if (fields.empty() || rec == 0) throw std::runtime_error(path + ": no fields");
  if (encoding == Encoding::kAscii) return decodeAscii(path, fields, values_per_point, n, header_len);
  const uint64_t size = regularFileSize(path, "cloud");
  const uint64_t have = size > header_len ? size - header_len : 0;
  if (have / rec < n)
    throw std::runtime_error(path + ": truncated: the header claims " + std::to_string(n) + " points of " +
                             std::to_string(rec) + " bytes but the file holds " + std::to_string(have) +
                             " bytes after it");
  if (have > static_cast<uint64_t>(n) * rec)
    throw std::runtime_error(path + ": " + std::to_string(have - static_cast<uint64_t>(n) * rec) +
                             " bytes after the " + std::to_string(n) + " announced points");
  CloudFile out;
  const Columns c = columnsOf(path, fields, &out);
  const bool swap = encoding == Encoding::kBinaryBig;  // this machine is little-endian
  std::ifstream in(path, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(header_len));
  out.points.reserve(n);
  if (c.time) out.times.reserve(n);
  if (c.ring) out.rings.reserve(n);
  std::vector<char> buf;
  const size_t chunk = 1 << 16;
  for (size_t i0 = 0; i0 < n; i0 += chunk) {
    const size_t m = std::min(chunk, n - i0);
    buf.resize(m * rec);
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    if (static_cast<size_t>(in.gcount()) != buf.size()) throw std::runtime_error(path + ": truncated data");
    for (size_t i = 0; i < m; ++i) {
      const char* r = buf.data() + i * rec;
      appendPoint(c, [r, swap](const Field& f) { return numberAt(r + f.offset, f, swap); }, &out);
    }
  }
  return out;
}

}  // namespace

void writeCloudPly(const std::string& path, const CloudFile& c, const std::string& comment) {
  checkSizes(path, c);
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\ncomment " << oneLine(comment) << "\n";
  if (!c.times.empty()) h << "comment time: ROS time [s] of the point\n";
  h << "element vertex " << c.points.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nproperty float intensity\n"
    << (c.times.empty() ? "" : "property double time\n") << (c.rings.empty() ? "" : "property ushort ring\n")
    << "end_header\n";
  writeWithHeader(path, h.str(), c);
}

void writeCloudPcd(const std::string& path, const CloudFile& c, const std::string& comment) {
  checkSizes(path, c);
  const bool t = !c.times.empty(), r = !c.rings.empty();
  std::ostringstream h;
  h << "# .PCD v0.7 - " << oneLine(comment) << "\nVERSION 0.7\n"
    << "FIELDS x y z intensity" << (t ? " time" : "") << (r ? " ring" : "") << "\nSIZE 4 4 4 4"
    << (t ? " 8" : "") << (r ? " 2" : "") << "\nTYPE F F F F" << (t ? " F" : "") << (r ? " U" : "")
    << "\nCOUNT 1 1 1 1" << (t ? " 1" : "") << (r ? " 1" : "") << "\nWIDTH " << c.points.size()
    << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << c.points.size() << "\nDATA binary\n";
  writeWithHeader(path, h.str(), c);
}

CloudFile readCloudPly(const std::string& path) {
  size_t header_len = 0;
  std::istringstream h(readHeader(path, "PLY file", "ply", "end_header", &header_len));
  std::string line;
  std::getline(h, line);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "ply") throw std::runtime_error(path + ": not a PLY file (first line '" + line.substr(0, 40) + "')");
  static const std::map<std::string, std::pair<char, size_t>> types = {
      {"char", {'I', 1}},  {"int8", {'I', 1}},  {"uchar", {'U', 1}},     {"uint8", {'U', 1}},
      {"short", {'I', 2}}, {"int16", {'I', 2}}, {"ushort", {'U', 2}},    {"uint16", {'U', 2}},
      {"int", {'I', 4}},   {"int32", {'I', 4}}, {"uint", {'U', 4}},      {"uint32", {'U', 4}},
      {"float", {'F', 4}}, {"float32", {'F', 4}}, {"double", {'F', 8}}, {"float64", {'F', 8}}};
  std::vector<Field> fields;
  size_t n = 0, offset = 0;
  bool vertex = false, have_n = false;
  std::string format;
  while (std::getline(h, line)) {
    std::istringstream ls(line);
    std::string a, b, c;
    ls >> a >> b >> c;
    if (a == "format") format = b;
    if (a == "element") {
      if (!have_n && b != "vertex" && c != "0")
        throw std::runtime_error(path + ": PLY element '" + b + "' before the vertices is not supported");
      vertex = b == "vertex";
      if (vertex) {
        n = parseCount(path, c);
        have_n = true;
      }
    }
    if (a == "property" && vertex) {
      auto it = types.find(b);
      if (it == types.end()) throw std::runtime_error(path + ": unsupported PLY property '" + line + "'");
      fields.push_back({c, offset, it->second.second, it->second.first, fields.size()});
      offset += it->second.second;
    }
  }
  // Elements after the vertices (faces of a mesh) are ignored in ASCII; in
  // binary they are refused by the size check unless empty.
  Encoding encoding;
  if (format == "binary_little_endian") encoding = Encoding::kBinaryLittle;
  else if (format == "binary_big_endian") encoding = Encoding::kBinaryBig;
  else if (format == "ascii") encoding = Encoding::kAscii;
  else throw std::runtime_error(path + ": unknown PLY format '" + format + "'");
  if (!have_n) throw std::runtime_error(path + ": PLY header has no 'element vertex' count");
  return decode(path, fields, fields.size(), offset, n, header_len, encoding);
}

CloudFile readCloudPcd(const std::string& path) {
  size_t header_len = 0;
  std::istringstream h(readHeader(path, "PCD file", "", "DATA", &header_len));
  std::string line;
  std::vector<std::string> names, types;
  std::vector<size_t> sizes, counts;
  size_t n = 0;
  bool have_n = false;
  std::string data;
  while (std::getline(h, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key, v;
    ls >> key;
    try {
      if (key == "FIELDS") while (ls >> v) names.push_back(v);
      if (key == "TYPE") while (ls >> v) types.push_back(v);
      if (key == "SIZE") while (ls >> v) sizes.push_back(std::stoul(v));
      if (key == "COUNT") while (ls >> v) counts.push_back(std::stoul(v));
    } catch (const std::exception&) {
      throw std::runtime_error(path + ": bad PCD header line '" + line + "'");
    }
    if (key == "POINTS") {
      ls >> v;
      n = parseCount(path, v);
      have_n = true;
    }
    if (key == "DATA") ls >> data;
  }
  if (names.empty() && types.empty() && !have_n) throw std::runtime_error(path + ": not a PCD file");
  if (!have_n) throw std::runtime_error(path + ": PCD header has no POINTS count");
  if (data != "binary" && data != "ascii")
    throw std::runtime_error(path + ": PCD DATA " + data + " is not supported (ascii or binary)");
  if (counts.empty()) counts.assign(names.size(), 1);
  if (names.size() != types.size() || names.size() != sizes.size() || names.size() != counts.size())
    throw std::runtime_error(path + ": PCD FIELDS, TYPE, SIZE, COUNT differ in length");
  std::vector<Field> fields;
  size_t offset = 0, value = 0;
  for (size_t i = 0; i < names.size(); ++i) {
    // A field of COUNT > 1 is read as its first element.
    fields.push_back({names[i], offset, sizes[i], types[i].empty() ? 'F' : types[i][0], value});
    offset += sizes[i] * counts[i];
    value += counts[i];
  }
  return decode(path, fields, value, offset, n, header_len, data == "ascii" ? Encoding::kAscii : Encoding::kBinaryLittle);
}

CloudFile readCloudFile(const std::string& path) {
  const size_t dot = path.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
  if (ext == "ply") return readCloudPly(path);
  if (ext == "pcd") return readCloudPcd(path);
  throw std::runtime_error(path + ": unknown cloud format (.ply or .pcd)");
}

void writePlyXYZI(const std::string& path, const std::vector<PointXYZI>& pts, const std::string& comment) {
  CloudFile c;
  c.points = pts;
  writeCloudPly(path, c, comment);
}

void writePcdXYZI(const std::string& path, const std::vector<PointXYZI>& pts, const std::string& comment) {
  CloudFile c;
  c.points = pts;
  writeCloudPcd(path, c, comment);
}

std::vector<PointXYZI> readPlyXYZI(const std::string& path) { return readCloudPly(path).points; }
std::vector<PointXYZI> readPcdXYZI(const std::string& path) { return readCloudPcd(path).points; }

}  // namespace robobim
