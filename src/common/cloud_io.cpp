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
  size_t offset = 0, size = 0;
  char type = 'F';  // F float, U unsigned, I signed
};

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

double numberAt(const char* p, const Field& f) {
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

CloudFile decode(const std::string& path, const std::vector<Field>& fields, size_t n, size_t header_len) {
  if (fields.empty()) throw std::runtime_error(path + ": no fields");
  const size_t rec = fields.back().offset + fields.back().size;
  const uint64_t size = regularFileSize(path, "cloud");
  const uint64_t have = size > header_len ? size - header_len : 0;
  if (have / rec < n)
    throw std::runtime_error(path + ": truncated: the header claims " + std::to_string(n) + " points of " +
                             std::to_string(rec) + " bytes but the file holds " + std::to_string(have) +
                             " bytes after it");
  if (have > static_cast<uint64_t>(n) * rec)
    throw std::runtime_error(path + ": " + std::to_string(have - static_cast<uint64_t>(n) * rec) +
                             " bytes after the " + std::to_string(n) + " announced points");
  const Field *fx = nullptr, *fy = nullptr, *fz = nullptr, *fi = nullptr, *ft = nullptr, *fr = nullptr;
  CloudFile out;
  for (const Field& f : fields) {
    out.fields.push_back(f.name);
    if (f.name == "x") fx = &f;
    if (f.name == "y") fy = &f;
    if (f.name == "z") fz = &f;
    if (f.name == "intensity") fi = &f;
    if (f.name == "time") ft = &f;
    if (f.name == "ring") fr = &f;
  }
  for (const Field* f : {fx, fy, fz})
    if (!f || f->type != 'F' || f->size != 4) throw std::runtime_error(path + ": needs float32 fields x, y, z");
  if (ft && ft->type != 'F') throw std::runtime_error(path + ": field 'time' is not floating point");
  if (fr && fr->type == 'F') throw std::runtime_error(path + ": field 'ring' is not an integer");
  std::ifstream in(path, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(header_len));
  out.points.reserve(n);
  if (ft) out.times.reserve(n);
  if (fr) out.rings.reserve(n);
  std::vector<char> buf;
  const size_t chunk = 1 << 16;
  for (size_t i0 = 0; i0 < n; i0 += chunk) {
    const size_t m = std::min(chunk, n - i0);
    buf.resize(m * rec);
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    if (static_cast<size_t>(in.gcount()) != buf.size()) throw std::runtime_error(path + ": truncated data");
    for (size_t i = 0; i < m; ++i) {
      const char* r = buf.data() + i * rec;
      PointXYZI p{0, 0, 0, 0};
      std::memcpy(&p.x, r + fx->offset, 4);
      std::memcpy(&p.y, r + fy->offset, 4);
      std::memcpy(&p.z, r + fz->offset, 4);
      if (fi) p.intensity = static_cast<float>(numberAt(r + fi->offset, *fi));
      out.points.push_back(p);
      if (ft) out.times.push_back(numberAt(r + ft->offset, *ft));
      if (fr) out.rings.push_back(static_cast<std::uint16_t>(numberAt(r + fr->offset, *fr)));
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
  bool vertex = false, have_n = false, binary = false;
  while (std::getline(h, line)) {
    std::istringstream ls(line);
    std::string a, b, c;
    ls >> a >> b >> c;
    if (a == "format") binary = b == "binary_little_endian";
    if (a == "element") {
      vertex = b == "vertex";
      if (vertex) {
        n = parseCount(path, c);
        have_n = true;
      } else if (c != "0") {
        throw std::runtime_error(path + ": PLY element '" + b + "' besides the vertices is not supported");
      }
    }
    if (a == "property" && vertex) {
      auto it = types.find(b);
      if (it == types.end()) throw std::runtime_error(path + ": unsupported PLY property '" + line + "'");
      fields.push_back({c, offset, it->second.second, it->second.first});
      offset += it->second.second;
    }
  }
  if (!binary) throw std::runtime_error(path + ": not a binary little-endian PLY");
  if (!have_n) throw std::runtime_error(path + ": PLY header has no 'element vertex' count");
  return decode(path, fields, n, header_len);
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
  if (data != "binary") throw std::runtime_error(path + ": PCD data is not 'binary' (DATA " + data + ")");
  if (counts.empty()) counts.assign(names.size(), 1);
  if (names.size() != types.size() || names.size() != sizes.size() || names.size() != counts.size())
    throw std::runtime_error(path + ": PCD FIELDS, TYPE, SIZE, COUNT differ in length");
  std::vector<Field> fields;
  size_t offset = 0;
  for (size_t i = 0; i < names.size(); ++i) {
    fields.push_back({names[i], offset, sizes[i] * counts[i], types[i].empty() ? 'F' : types[i][0]});
    offset += sizes[i] * counts[i];
  }
  return decode(path, fields, n, header_len);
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
