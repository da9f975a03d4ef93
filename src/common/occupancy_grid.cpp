#include "robobim/common/occupancy_grid.h"

#include "robobim/common/file_io.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

namespace robobim {

OccupancyGrid2D::OccupancyGrid2D(int w, int h, double res, const Pose2& o, int8_t fill)
    : width(w), height(h), resolution(res), origin(o),
      data(static_cast<size_t>(std::max(w, 0)) * static_cast<size_t>(std::max(h, 0)), fill) {}

bool OccupancyGrid2D::cellOf(const Eigen::Vector2d& p, int* i, int* j) const {
  double gx = p.x() - origin.x, gy = p.y() - origin.y;
  if (origin.yaw != 0) {
    const double c = std::cos(origin.yaw), s = std::sin(origin.yaw);
    const double rx = c * gx + s * gy, ry = -s * gx + c * gy;
    gx = rx;
    gy = ry;
  }
  const double fx = gx / resolution, fy = gy / resolution;
  if (!(fx >= 0 && fy >= 0)) return false;
  if (fx >= width || fy >= height) return false;
  *i = static_cast<int>(fx);
  *j = static_cast<int>(fy);
  return true;
}

Eigen::Vector2d OccupancyGrid2D::cellCenter(int i, int j) const {
  const double gx = resolution * (i + 0.5), gy = resolution * (j + 0.5);
  if (origin.yaw == 0) return {origin.x + gx, origin.y + gy};
  const double c = std::cos(origin.yaw), s = std::sin(origin.yaw);
  return {origin.x + c * gx - s * gy, origin.y + s * gx + c * gy};
}

size_t OccupancyGrid2D::countOccupied() const {
  return static_cast<size_t>(std::count(data.begin(), data.end(), kOccupied));
}

void OccupancyGrid2D::validate() const {
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("occupancy grid has no cells (" + std::to_string(width) + " x " +
                                std::to_string(height) + ")");
  if (!(resolution > 0) || !std::isfinite(resolution))
    throw std::invalid_argument("occupancy grid resolution must be > 0 (got " +
                                std::to_string(resolution) + ")");
  if (data.size() != static_cast<size_t>(width) * height)
    throw std::invalid_argument("occupancy grid data has " + std::to_string(data.size()) +
                                " values, expected width*height = " +
                                std::to_string(static_cast<size_t>(width) * height));
  if (!std::isfinite(origin.x) || !std::isfinite(origin.y) || !std::isfinite(origin.yaw))
    throw std::invalid_argument("occupancy grid origin is not finite");
}

namespace {

// Reads the next PGM header token, skipping whitespace and '#' comments.
bool nextToken(const std::string& b, size_t& pos, std::string& tok) {
  tok.clear();
  while (pos < b.size()) {
    const char c = b[pos];
    if (c == '#') {
      while (pos < b.size() && b[pos] != '\n') ++pos;
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      ++pos;
    } else {
      break;
    }
  }
  while (pos < b.size() && !std::isspace(static_cast<unsigned char>(b[pos])) && b[pos] != '#')
    tok.push_back(b[pos++]);
  return !tok.empty();
}

int headerInt(const std::string& b, size_t& pos, const std::string& src, const char* what) {
  std::string tok;
  if (!nextToken(b, pos, tok)) throw MapLoadError(src + ": PGM header ends before " + what);
  for (char c : tok)
    if (!std::isdigit(static_cast<unsigned char>(c)))
      throw MapLoadError(src + ": PGM " + what + " '" + tok + "' is not a number");
  try {
    return std::stoi(tok);
  } catch (const std::exception&) {
    throw MapLoadError(src + ": PGM " + what + " '" + tok + "' is out of range");
  }
}

}  // namespace

PgmImage parsePgm(const std::string& b, const std::string& src) {
  size_t pos = 0;
  std::string magic;
  if (!nextToken(b, pos, magic) || (magic != "P5" && magic != "P2"))
    throw MapLoadError(src + ": not a PGM image (magic '" + magic.substr(0, 8) +
                       "', expected P5 or P2)");
  PgmImage img;
  img.width = headerInt(b, pos, src, "width");
  img.height = headerInt(b, pos, src, "height");
  const int maxval = headerInt(b, pos, src, "maxval");
  if (img.width <= 0 || img.height <= 0)
    throw MapLoadError(src + ": PGM size " + std::to_string(img.width) + " x " +
                       std::to_string(img.height) + " has no pixels");
  if (maxval <= 0 || maxval > 65535)
    throw MapLoadError(src + ": PGM maxval " + std::to_string(maxval) + " not in 1..65535");
  const size_t n = static_cast<size_t>(img.width) * img.height;
  if (n > (size_t(1) << 31)) throw MapLoadError(src + ": PGM image too large");
  img.pixels.resize(n);
  auto scale = [maxval](unsigned v) -> uint8_t {
    if (v > static_cast<unsigned>(maxval)) v = maxval;
    return static_cast<uint8_t>(std::lround(255.0 * v / maxval));
  };
  if (magic == "P5") {
    ++pos;  // exactly one whitespace byte after maxval
    const size_t bpp = maxval > 255 ? 2 : 1;
    if (b.size() < pos + n * bpp)
      throw MapLoadError(src + ": PGM pixel data truncated (" + std::to_string(b.size() - pos) +
                         " bytes, expected " + std::to_string(n * bpp) + ")");
    for (size_t k = 0; k < n; ++k) {
      unsigned v = static_cast<uint8_t>(b[pos + k * bpp]);
      if (bpp == 2) v = (v << 8) | static_cast<uint8_t>(b[pos + k * bpp + 1]);
      img.pixels[k] = scale(v);
    }
  } else {
    std::string tok;
    for (size_t k = 0; k < n; ++k) {
      if (!nextToken(b, pos, tok))
        throw MapLoadError(src + ": PGM pixel data truncated after " + std::to_string(k) +
                           " of " + std::to_string(n) + " values");
      char* end = nullptr;
      const unsigned long v = std::strtoul(tok.c_str(), &end, 10);
      if (*end != '\0') throw MapLoadError(src + ": PGM value '" + tok + "' is not a number");
      img.pixels[k] = scale(static_cast<unsigned>(std::min<unsigned long>(v, 65535)));
    }
  }
  return img;
}

PgmImage readPgm(const std::string& path) {
  std::string bytes;
  try {
    bytes = readFile(path, "map image");
  } catch (const std::runtime_error& e) {
    throw MapLoadError(e.what());
  }
  return parsePgm(bytes, path);
}

namespace {

template <typename T>
T yamlValue(const YAML::Node& root, const char* key, const std::string& src) {
  if (!root[key]) throw MapLoadError(src + ": missing key '" + key + "'");
  try {
    return root[key].as<T>();
  } catch (const YAML::Exception&) {
    throw MapLoadError(src + ": key '" + key + "' has the wrong type");
  }
}

}  // namespace

OccupancyGrid2D loadMapServerMap(const std::string& yaml_path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(yaml_path);
  } catch (const YAML::BadFile&) {
    throw MapLoadError("cannot open map file '" + yaml_path + "'");
  } catch (const YAML::Exception& e) {
    throw MapLoadError(yaml_path + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) throw MapLoadError(yaml_path + ": not a map_server YAML mapping");
  const std::string image = yamlValue<std::string>(root, "image", yaml_path);
  OccupancyGrid2D grid;
  grid.resolution = yamlValue<double>(root, "resolution", yaml_path);
  if (!(grid.resolution > 0) || !std::isfinite(grid.resolution))
    throw MapLoadError(yaml_path + ": resolution must be > 0");
  const auto origin = yamlValue<std::vector<double>>(root, "origin", yaml_path);
  if (origin.size() != 3) throw MapLoadError(yaml_path + ": origin must be [x, y, yaw]");
  grid.origin = Pose2(origin[0], origin[1], origin[2]);
  const bool negate = root["negate"] ? yamlValue<int>(root, "negate", yaml_path) != 0 : false;
  const double occ_th = yamlValue<double>(root, "occupied_thresh", yaml_path);
  const double free_th = yamlValue<double>(root, "free_thresh", yaml_path);
  if (!(free_th >= 0 && free_th <= occ_th && occ_th <= 1))
    throw MapLoadError(yaml_path + ": need 0 <= free_thresh <= occupied_thresh <= 1");
  const std::string mode = root["mode"] ? yamlValue<std::string>(root, "mode", yaml_path)
                                        : std::string("trinary");
  if (mode != "trinary" && mode != "scale" && mode != "raw")
    throw MapLoadError(yaml_path + ": mode '" + mode + "' is not trinary, scale or raw");

  std::string image_path = image;
  if (!image.empty() && image[0] != '/') {
    const size_t slash = yaml_path.find_last_of('/');
    if (slash != std::string::npos) image_path = yaml_path.substr(0, slash + 1) + image;
  }
  const PgmImage img = readPgm(image_path);
  grid.width = img.width;
  grid.height = img.height;
  grid.data.resize(img.pixels.size());
  // map_server's image_loader semantics; the image's top row is the grid's last row.
  for (int r = 0; r < img.height; ++r) {
    for (int c = 0; c < img.width; ++c) {
      double v = img.pixels[static_cast<size_t>(r) * img.width + c];
      if (negate) v = 255.0 - v;
      int8_t cell;
      if (mode == "raw") {
        cell = static_cast<int8_t>(static_cast<int>(v) > 127 ? static_cast<int>(v) - 256
                                                             : static_cast<int>(v));
      } else {
        const double occ = (255.0 - v) / 255.0;
        if (occ > occ_th) cell = 100;
        else if (occ < free_th) cell = 0;
        else if (mode == "trinary") cell = -1;
        else cell = static_cast<int8_t>(1 + 98 * (occ - free_th) / std::max(occ_th - free_th, 1e-9));
      }
      grid.at(c, img.height - 1 - r) = cell;
    }
  }
  return grid;
}

void writeMapServer(const OccupancyGrid2D& g, const std::string& prefix, const std::string& comment) {
  g.validate();
  const std::string pgm = prefix + ".pgm", yaml = prefix + ".yaml";
  std::string image;
  {
    std::ostringstream out;
    out << "P5\n# " << (comment.empty() ? "RoboBIM occupancy grid" : comment) << "\n"
        << g.width << " " << g.height << "\n255\n";
    image = out.str();
  }
  const size_t header = image.size();
  image.resize(header + static_cast<size_t>(g.width) * g.height);
  size_t k = header;
  for (int j = g.height - 1; j >= 0; --j) {
    for (int i = 0; i < g.width; ++i) {
      const int8_t v = g.at(i, j);
      image[k++] = static_cast<char>(v >= 65 ? 0 : (v >= 0 && v <= 25 ? 254 : 205));
    }
  }
  std::ostringstream out;
  out.precision(10);
  const auto slash = pgm.find_last_of('/');
  if (!comment.empty()) out << "# " << comment << "\n";
  out << "image: " << (slash == std::string::npos ? pgm : pgm.substr(slash + 1)) << "\n"
      << "resolution: " << g.resolution << "\n"
      << "origin: [" << g.origin.x << ", " << g.origin.y << ", ";
  if (g.origin.yaw == 0)
    out << "0.0";
  else
    out << g.origin.yaw;
  out << "]\n"
      << "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  writeFileAtomic(pgm, image);
  writeFileAtomic(yaml, out.str());
}

}  // namespace robobim
