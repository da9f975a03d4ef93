#include "robobim/bim/run_io.h"

#include "robobim/common/file_io.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace robobim {
namespace bim {

namespace {

struct Field {
  std::string name;
  size_t offset = 0, size = 0;
  char type = 'F';  // F float, U unsigned, I signed
};

constexpr size_t kMaxHeader = 65536;

// Reads the header (up to and including the line starting with `marker`).
std::string readHeader(const std::string& path, const std::string& marker, size_t* header_len) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read cloud '" + path + "'");
  std::string head(kMaxHeader, '\0');
  f.read(&head[0], static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(f.gcount()));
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
  throw std::runtime_error(path + ": no complete header (no '" + marker + "' line in the first " +
                           std::to_string(kMaxHeader) + " bytes)");
}

RunCloud decode(const std::string& path, const std::vector<Field>& fields, size_t n, size_t header_len) {
  const size_t rec = fields.empty() ? 0 : fields.back().offset + fields.back().size;
  const uint64_t size = regularFileSize(path, "cloud");
  const uint64_t have = size - header_len, need = static_cast<uint64_t>(n) * rec;
  if (rec == 0) throw std::runtime_error(path + ": no fields");
  if (have < need)
    throw std::runtime_error(path + ": truncated: the header announces " + std::to_string(n) + " points of " +
                             std::to_string(rec) + " bytes, the file holds " + std::to_string(have) +
                             " bytes after the header");
  if (have > need)
    throw std::runtime_error(path + ": " + std::to_string(have - need) + " bytes after the " + std::to_string(n) +
                             " announced points");
  const Field *fx = nullptr, *fy = nullptr, *fz = nullptr, *ft = nullptr;
  RunCloud out;
  for (const Field& f : fields) {
    out.fields.push_back(f.name);
    if (f.name == "x") fx = &f;
    if (f.name == "y") fy = &f;
    if (f.name == "z") fz = &f;
    if (f.name == "time") ft = &f;
  }
  for (const Field* f : {fx, fy, fz})
    if (!f || f->type != 'F' || f->size != 4)
      throw std::runtime_error(path + ": needs float32 fields x, y, z");
  if (ft && ft->type != 'F') throw std::runtime_error(path + ": field 'time' is not floating point");
  std::ifstream in(path, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(header_len));
  out.points.reserve(n);
  if (ft) out.times.reserve(n);
  std::vector<char> buf;
  const size_t chunk = 1 << 16;
  for (size_t i0 = 0; i0 < n; i0 += chunk) {
    const size_t m = std::min(chunk, n - i0);
    buf.resize(m * rec);
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    if (static_cast<size_t>(in.gcount()) != buf.size()) throw std::runtime_error(path + ": read failed");
    for (size_t i = 0; i < m; ++i) {
      const char* r = buf.data() + i * rec;
      float x, y, z;
      std::memcpy(&x, r + fx->offset, 4);
      std::memcpy(&y, r + fy->offset, 4);
      std::memcpy(&z, r + fz->offset, 4);
      out.points.emplace_back(x, y, z);
      if (ft) {
        if (ft->size == 8) {
          double t;
          std::memcpy(&t, r + ft->offset, 8);
          out.times.push_back(t);
        } else {
          float t;
          std::memcpy(&t, r + ft->offset, 4);
          out.times.push_back(t);
        }
      }
    }
  }
  return out;
}

RunCloud readPly(const std::string& path) {
  size_t header_len = 0;
  std::istringstream h(readHeader(path, "end_header", &header_len));
  std::string line;
  std::getline(h, line);
  if (line != "ply") throw std::runtime_error(path + ": not a PLY file");
  static const std::map<std::string, std::pair<char, size_t>> types = {
      {"char", {'I', 1}},  {"int8", {'I', 1}},  {"uchar", {'U', 1}},   {"uint8", {'U', 1}},
      {"short", {'I', 2}}, {"int16", {'I', 2}}, {"ushort", {'U', 2}},  {"uint16", {'U', 2}},
      {"int", {'I', 4}},   {"int32", {'I', 4}}, {"uint", {'U', 4}},    {"uint32", {'U', 4}},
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
        try {
          n = std::stoull(c);
          have_n = true;
        } catch (const std::exception&) {
          throw std::runtime_error(path + ": bad vertex count '" + c + "'");
        }
      } else if (c != "0") {
        throw std::runtime_error(path + ": element '" + b + "' besides the vertices is not supported");
      }
    }
    if (a == "property" && vertex) {
      auto it = types.find(b);
      if (it == types.end()) throw std::runtime_error(path + ": unsupported property '" + line + "'");
      fields.push_back({c, offset, it->second.second, it->second.first});
      offset += it->second.second;
    }
  }
  if (!binary) throw std::runtime_error(path + ": only binary_little_endian PLY is supported");
  if (!have_n) throw std::runtime_error(path + ": no 'element vertex N' in the header");
  return decode(path, fields, n, header_len);
}

RunCloud readPcd(const std::string& path) {
  size_t header_len = 0;
  std::istringstream h(readHeader(path, "DATA", &header_len));
  std::string line;
  std::vector<std::string> names, types;
  std::vector<size_t> sizes, counts;
  size_t n = 0;
  std::string data;
  while (std::getline(h, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key, v;
    ls >> key;
    if (key == "FIELDS") while (ls >> v) names.push_back(v);
    if (key == "TYPE") while (ls >> v) types.push_back(v);
    if (key == "SIZE") while (ls >> v) sizes.push_back(std::stoul(v));
    if (key == "COUNT") while (ls >> v) counts.push_back(std::stoul(v));
    if (key == "POINTS") ls >> n;
    if (key == "DATA") ls >> data;
  }
  if (data != "binary") throw std::runtime_error(path + ": only 'DATA binary' PCD is supported");
  if (counts.empty()) counts.assign(names.size(), 1);
  if (names.size() != types.size() || names.size() != sizes.size() || names.size() != counts.size())
    throw std::runtime_error(path + ": FIELDS, TYPE, SIZE, COUNT differ in length");
  std::vector<Field> fields;
  size_t offset = 0;
  for (size_t i = 0; i < names.size(); ++i) {
    fields.push_back({names[i], offset, sizes[i] * counts[i], types[i].empty() ? 'F' : types[i][0]});
    offset += sizes[i] * counts[i];
  }
  return decode(path, fields, n, header_len);
}

}  // namespace

RunCloud readRunCloud(const std::string& path) {
  const size_t dot = path.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
  if (ext == "ply") return readPly(path);
  if (ext == "pcd") return readPcd(path);
  throw std::runtime_error(path + ": unknown cloud format (.ply or .pcd)");
}

TumTrajectory readTum(const std::string& path) {
  const std::string text = readFile(path, "trajectory", 256ull << 20);
  std::istringstream in(text);
  std::string line;
  std::vector<std::pair<double, Eigen::Isometry3d>> rows;
  int k = 0;
  while (std::getline(in, line)) {
    ++k;
    const size_t s = line.find_first_not_of(" \t\r");
    if (s == std::string::npos || line[s] == '#') continue;
    std::istringstream ls(line);
    double v[8];
    int i = 0;
    while (i < 8 && ls >> v[i]) ++i;
    std::string extra;
    if (i != 8 || (ls >> extra))
      throw std::runtime_error(path + ":" + std::to_string(k) + ": a TUM line has 8 numbers (t x y z qx qy qz qw)");
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (q.norm() < 1e-6) throw std::runtime_error(path + ":" + std::to_string(k) + ": zero quaternion");
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q.normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    rows.emplace_back(v[0], T);
  }
  if (rows.empty()) throw std::runtime_error(path + ": no poses");
  std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  TumTrajectory out;
  for (auto& r : rows) out.t.push_back(r.first), out.poses.push_back(r.second);
  return out;
}

}  // namespace bim
}  // namespace robobim
