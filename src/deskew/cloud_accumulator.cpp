#include "robobim/deskew/cloud_accumulator.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace robobim {
namespace deskew {

CloudAccumulator::CloudAccumulator(double voxel, size_t max_points)
    : voxel_(voxel), inv_voxel_(1.0 / voxel), max_points_(max_points) {
  if (!(voxel > 0)) throw std::runtime_error("CloudAccumulator: voxel size must be > 0");
  index_.reserve(std::min<size_t>(max_points, 1u << 20));
}

std::uint64_t CloudAccumulator::key(std::int64_t i, std::int64_t j, std::int64_t k) {
  // 21 bits per axis (two's complement): +/- 1 048 576 voxels, 20 km at 2 cm.
  const std::uint64_t m = (1ull << 21) - 1;
  return (static_cast<std::uint64_t>(i) & m) | ((static_cast<std::uint64_t>(j) & m) << 21) |
         ((static_cast<std::uint64_t>(k) & m) << 42);
}

size_t CloudAccumulator::add(const std::uint8_t* records, size_t count, size_t step,
                             std::uint32_t xo, std::uint32_t yo, std::uint32_t zo, int io,
                             const Eigen::Isometry3d& map_T_cloud) {
  return add(records, count, step, xo, yo, zo, io, -1, -1, 0.0, map_T_cloud);
}

size_t CloudAccumulator::add(const std::uint8_t* records, size_t count, size_t step,
                             std::uint32_t xo, std::uint32_t yo, std::uint32_t zo, int io, int to, int ro,
                             double stamp, const Eigen::Isometry3d& map_T_cloud) {
  size_t created = 0;
  if (to >= 0 && count > 0) has_time_ = true;
  if (ro >= 0 && count > 0) has_ring_ = true;
  const Eigen::Matrix3d R = map_T_cloud.linear();
  const Eigen::Vector3d t = map_T_cloud.translation();
  for (size_t n = 0; n < count; ++n) {
    const std::uint8_t* p = records + n * step;
    float x, y, z, in = 0;
    std::memcpy(&x, p + xo, 4);
    std::memcpy(&y, p + yo, 4);
    std::memcpy(&z, p + zo, 4);
    if (io >= 0) std::memcpy(&in, p + io, 4);
    if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z))) continue;
    const Eigen::Vector3d q = R * Eigen::Vector3d(x, y, z) + t;
    const std::uint64_t k = key(static_cast<std::int64_t>(std::floor(q.x() * inv_voxel_)),
                                static_cast<std::int64_t>(std::floor(q.y() * inv_voxel_)),
                                static_cast<std::int64_t>(std::floor(q.z() * inv_voxel_)));
    auto it = index_.find(k);
    if (it == index_.end()) {
      if (points_.size() >= max_points_) {
        ++refused_;
        continue;
      }
      index_.emplace(k, static_cast<std::uint32_t>(points_.size()));
      double t = std::numeric_limits<double>::quiet_NaN();
      std::uint16_t ring = 0;
      if (to >= 0) {
        float dt;
        std::memcpy(&dt, p + to, 4);
        t = stamp + dt;
      }
      if (ro >= 0) std::memcpy(&ring, p + ro, 2);
      points_.push_back({q.x(), q.y(), q.z(), std::isfinite(in) ? in : 0.0, 1, t, ring});
      ++created;
    } else {
      Cell& c = points_[it->second];
      c.x += q.x(), c.y += q.y(), c.z += q.z(), c.intensity += std::isfinite(in) ? in : 0.0;
      ++c.n;
    }
    ++added_;
  }
  return created;
}

std::vector<CloudAccumulator::Point> CloudAccumulator::points() const {
  std::vector<Point> out;
  out.reserve(points_.size());
  for (const Cell& c : points_)
    out.push_back({static_cast<float>(c.x / c.n), static_cast<float>(c.y / c.n),
                   static_cast<float>(c.z / c.n), static_cast<float>(c.intensity / c.n)});
  return out;
}

std::vector<double> CloudAccumulator::times() const {
  std::vector<double> out;
  out.reserve(points_.size());
  for (const Cell& c : points_) out.push_back(c.time);
  return out;
}

std::vector<std::uint16_t> CloudAccumulator::rings() const {
  std::vector<std::uint16_t> out;
  out.reserve(points_.size());
  for (const Cell& c : points_) out.push_back(c.ring);
  return out;
}

void CloudAccumulator::clear() {
  index_.clear();
  points_.clear();
  added_ = refused_ = 0;
  has_time_ = has_ring_ = false;
}

namespace {

// x y z intensity (float32), then time (float64) and ring (uint16) when present.
void writeBinary(std::ofstream& f, const CloudAccumulator& acc, const std::vector<CloudAccumulator::Point>& pts) {
  static_assert(sizeof(CloudAccumulator::Point) == 16, "x y z intensity float32");
  if (!acc.hasTime() && !acc.hasRing()) {
    f.write(reinterpret_cast<const char*>(pts.data()), static_cast<std::streamsize>(pts.size() * 16));
    return;
  }
  const std::vector<double> times = acc.times();
  const std::vector<std::uint16_t> rings = acc.rings();
  const size_t rec = 16 + (acc.hasTime() ? 8 : 0) + (acc.hasRing() ? 2 : 0);
  std::vector<char> buf;
  const size_t chunk = 65536;
  for (size_t i0 = 0; i0 < pts.size(); i0 += chunk) {
    const size_t m = std::min(chunk, pts.size() - i0);
    buf.resize(m * rec);
    for (size_t i = 0; i < m; ++i) {
      char* r = buf.data() + i * rec;
      std::memcpy(r, &pts[i0 + i], 16);
      size_t o = 16;
      if (acc.hasTime()) std::memcpy(r + o, &times[i0 + i], 8), o += 8;
      if (acc.hasRing()) std::memcpy(r + o, &rings[i0 + i], 2);
    }
    f.write(buf.data(), static_cast<std::streamsize>(buf.size()));
  }
}

std::ofstream openOut(const std::string& path) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
  return f;
}

// Binary payload after a text header ending with `end_marker\n`; records of
// `record` bytes whose first 16 are x y z intensity (float32).
std::vector<CloudAccumulator::Point> readAfterHeader(const std::string& path, const std::string& end_marker,
                                                     const std::string& count_key,
                                                     size_t (*record_size)(const std::string& header)) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot open '" + path + "'");
  std::string line, header;
  size_t n = 0;
  bool found = false;
  while (std::getline(f, line)) {
    header += line + "\n";
    std::istringstream ls(line);
    std::string a, b;
    ls >> a;
    if (a == count_key.substr(0, count_key.find(' '))) {
      if (count_key.find(' ') != std::string::npos) ls >> b;  // "element vertex"
      ls >> n;
    }
    if (line.rfind(end_marker, 0) == 0) {
      found = true;
      break;
    }
  }
  if (!found) throw std::runtime_error(path + ": no '" + end_marker + "' header line");
  const size_t rec = record_size(header);
  if (rec < 16) throw std::runtime_error(path + ": records of " + std::to_string(rec) + " bytes, need x y z intensity");
  std::vector<char> raw(n * rec);
  f.read(raw.data(), static_cast<std::streamsize>(raw.size()));
  if (static_cast<size_t>(f.gcount()) != raw.size()) throw std::runtime_error(path + ": truncated data");
  std::vector<CloudAccumulator::Point> pts(n);
  for (size_t i = 0; i < n; ++i) std::memcpy(&pts[i], raw.data() + i * rec, 16);
  return pts;
}

size_t plyRecordSize(const std::string& header) {
  std::istringstream in(header);
  std::string line;
  size_t rec = 0;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string a, type;
    ls >> a >> type;
    if (a != "property") continue;
    if (type == "float" || type == "int" || type == "uint") rec += 4;
    else if (type == "double") rec += 8;
    else if (type == "ushort" || type == "short") rec += 2;
    else if (type == "uchar" || type == "char") rec += 1;
    else throw std::runtime_error("PLY property type '" + type + "' not supported");
  }
  return rec;
}

size_t pcdRecordSize(const std::string& header) {
  std::istringstream in(header);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string a;
    ls >> a;
    if (a != "SIZE") continue;
    size_t rec = 0, s;
    while (ls >> s) rec += s;
    return rec;
  }
  return 16;
}

}  // namespace

void CloudAccumulator::writePly(const std::string& path) const {
  const std::vector<Point> pts = points();
  std::ofstream f = openOut(path);
  f << "ply\nformat binary_little_endian 1.0\ncomment RoboBIM accumulated deskewed cloud, frame map, voxel "
    << voxel_ << " m\n";
  if (has_time_) f << "comment time: ROS time [s] of the voxel's first point\n";
  f << "element vertex " << pts.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nproperty float intensity\n"
    << (has_time_ ? "property double time\n" : "") << (has_ring_ ? "property ushort ring\n" : "") << "end_header\n";
  writeBinary(f, *this, pts);
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
}

void CloudAccumulator::writePcd(const std::string& path) const {
  const std::vector<Point> pts = points();
  std::ofstream f = openOut(path);
  f << "# .PCD v0.7 - RoboBIM accumulated deskewed cloud (frame map)\nVERSION 0.7\n"
    << "FIELDS x y z intensity" << (has_time_ ? " time" : "") << (has_ring_ ? " ring" : "")
    << "\nSIZE 4 4 4 4" << (has_time_ ? " 8" : "") << (has_ring_ ? " 2" : "")
    << "\nTYPE F F F F" << (has_time_ ? " F" : "") << (has_ring_ ? " U" : "")
    << "\nCOUNT 1 1 1 1" << (has_time_ ? " 1" : "") << (has_ring_ ? " 1" : "") << "\nWIDTH " << pts.size()
    << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << pts.size() << "\nDATA binary\n";
  writeBinary(f, *this, pts);
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
}

std::vector<CloudAccumulator::Point> readPly(const std::string& path) {
  return readAfterHeader(path, "end_header", "element vertex", plyRecordSize);
}

std::vector<CloudAccumulator::Point> readPcd(const std::string& path) {
  return readAfterHeader(path, "DATA binary", "POINTS", pcdRecordSize);
}

}  // namespace deskew
}  // namespace robobim
