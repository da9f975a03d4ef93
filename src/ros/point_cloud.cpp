#include "robobim/ros/point_cloud.h"

#include "robobim/deskew/deskewer.h"

#include <algorithm>
#include <cmath>

namespace robobim {
namespace ros_adapter {

using sensor_msgs::PointField;

const char* pointFieldTypeName(uint8_t datatype) {
  switch (datatype) {
    case PointField::INT8: return "int8";
    case PointField::UINT8: return "uint8";
    case PointField::INT16: return "int16";
    case PointField::UINT16: return "uint16";
    case PointField::INT32: return "int32";
    case PointField::UINT32: return "uint32";
    case PointField::FLOAT32: return "float32";
    case PointField::FLOAT64: return "float64";
  }
  return "unknown";
}

size_t pointFieldSize(uint8_t datatype) {
  switch (datatype) {
    case PointField::INT8: case PointField::UINT8: return 1;
    case PointField::INT16: case PointField::UINT16: return 2;
    case PointField::INT32: case PointField::UINT32: case PointField::FLOAT32: return 4;
    case PointField::FLOAT64: return 8;
  }
  return 0;
}

double CloudField::read(const uint8_t* p) const {
  p += offset;
  switch (datatype) {
    case PointField::INT8: { int8_t x; std::memcpy(&x, p, 1); return x; }
    case PointField::UINT8: { uint8_t x; std::memcpy(&x, p, 1); return x; }
    case PointField::INT16: { int16_t x; std::memcpy(&x, p, 2); return x; }
    case PointField::UINT16: { uint16_t x; std::memcpy(&x, p, 2); return x; }
    case PointField::INT32: { int32_t x; std::memcpy(&x, p, 4); return x; }
    case PointField::UINT32: { uint32_t x; std::memcpy(&x, p, 4); return x; }
    case PointField::FLOAT32: { float x; std::memcpy(&x, p, 4); return x; }
    case PointField::FLOAT64: { double x; std::memcpy(&x, p, 8); return x; }
  }
  return std::nan("");
}

std::string fieldNames(const sensor_msgs::PointCloud2& msg) {
  std::string have;
  for (const auto& f : msg.fields) have += (have.empty() ? "" : " ") + f.name;
  return have.empty() ? "none" : have;
}

namespace {
std::string typeList(FieldTypes types) {
  if (types == kAnyNumeric) return "a number";
  std::string s;
  for (uint8_t t = PointField::INT8; t <= PointField::FLOAT64; ++t)
    if (types & fieldTypeBit(t)) s += std::string(s.empty() ? "" : " or ") + pointFieldTypeName(t);
  return s;
}
}  // namespace

CloudView::CloudView(const sensor_msgs::PointCloud2& msg, std::initializer_list<FieldRequest> requests)
    : msg_(msg) {
  for (const FieldRequest& r : requests) {
    const PointField* f = nullptr;
    for (const auto& g : msg.fields)
      if (g.name == r.name) {
        f = &g;
        break;
      }
    if (!f) {
      if (r.required) {
        error_ = std::string("cloud has no '") + r.name + "' field (fields: " + fieldNames(msg) + ")";
        return;
      }
      continue;
    }
    const size_t size = pointFieldSize(f->datatype);
    if (size == 0) {
      error_ = std::string("field '") + r.name + "' has unknown datatype " + std::to_string(f->datatype);
      return;
    }
    if (!(r.types & fieldTypeBit(f->datatype))) {
      error_ = std::string("field '") + r.name + "' must be " + typeList(r.types) + " (is " +
               pointFieldTypeName(f->datatype) + ")";
      return;
    }
    if (f->offset + size > msg.point_step) {
      error_ = std::string("field '") + r.name + "' (offset " + std::to_string(f->offset) +
               ") does not fit in point_step " + std::to_string(msg.point_step);
      return;
    }
    fields_.push_back({r.name, f->offset, f->datatype});
  }
  if (msg.is_bigendian) {
    error_ = "big-endian clouds are not supported";
    return;
  }
  const size_t n = size();
  if (n > 0 && msg.point_step == 0) {
    error_ = "point_step is 0";
    return;
  }
  const size_t min_row = static_cast<size_t>(msg.width) * msg.point_step;
  row_step_ = msg.height > 1 || msg.row_step >= min_row ? msg.row_step : min_row;
  if (msg.height > 1 && row_step_ < min_row) {
    error_ = "row_step " + std::to_string(msg.row_step) + " is smaller than width * point_step = " +
             std::to_string(min_row);
    return;
  }
  if (row_step_ < min_row) row_step_ = min_row;
  const size_t need = n == 0 ? 0 : (static_cast<size_t>(msg.height) - 1) * row_step_ + min_row;
  if (msg.data.size() < need)
    error_ = "cloud data has " + std::to_string(msg.data.size()) + " bytes, width " + std::to_string(msg.width) +
             " x height " + std::to_string(msg.height) + " x point_step " + std::to_string(msg.point_step) +
             " needs " + std::to_string(need);
}

const CloudField* CloudView::field(const std::string& name) const {
  for (const auto& f : fields_)
    if (f.name == name) return &f;
  return nullptr;
}

XyzirtOffsets xyzirtOffsets(XyzirtLayout layout) {
  if (layout == XyzirtLayout::Packed) return {0, 4, 8, 12, 16, 18, 22};
  return {0, 4, 8, 16, 20, 24, 32};
}

void setXyzirtLayout(sensor_msgs::PointCloud2* msg, XyzirtLayout layout, size_t points) {
  const XyzirtOffsets o = xyzirtOffsets(layout);
  const char* names[] = {"x", "y", "z", "intensity", "ring", "time"};
  const uint8_t types[] = {PointField::FLOAT32, PointField::FLOAT32, PointField::FLOAT32,
                           PointField::FLOAT32, PointField::UINT16,  PointField::FLOAT32};
  const uint32_t offsets[] = {o.x, o.y, o.z, o.intensity, o.ring, o.time};
  msg->fields.resize(6);
  for (int i = 0; i < 6; ++i) {
    msg->fields[i].name = names[i];
    msg->fields[i].datatype = types[i];
    msg->fields[i].offset = offsets[i];
    msg->fields[i].count = 1;
  }
  msg->point_step = o.point_step;
  msg->is_bigendian = false;
  msg->is_dense = true;
  msg->height = 1;
  msg->width = static_cast<uint32_t>(points);
  msg->row_step = o.point_step * msg->width;
  msg->data.assign(static_cast<size_t>(msg->row_step), 0);
}

void setFloat32Layout(sensor_msgs::PointCloud2* msg, std::initializer_list<const char*> names, size_t points) {
  msg->fields.clear();
  uint32_t offset = 0;
  for (const char* name : names) {
    sensor_msgs::PointField f;
    f.name = name;
    f.offset = offset;
    f.datatype = PointField::FLOAT32;
    f.count = 1;
    msg->fields.push_back(f);
    offset += 4;
  }
  msg->point_step = offset;
  msg->is_bigendian = false;
  msg->is_dense = true;
  msg->height = 1;
  msg->width = static_cast<uint32_t>(points);
  msg->row_step = offset * msg->width;
  msg->data.assign(static_cast<size_t>(msg->row_step), 0);
}

std::string fromMsg(const sensor_msgs::PointCloud2& msg, filtering::Cloud* out, bool require_irt) {
  out->clear();
  const CloudView v(msg, {{"x", kFloat}, {"y", kFloat}, {"z", kFloat}, {"intensity", kAnyNumeric, require_irt},
                          {"ring", kAnyNumeric, require_irt}, {"time", kAnyNumeric, require_irt}});
  if (!v.ok()) return v.error();
  const CloudField* f[6] = {v.field("x"), v.field("y"), v.field("z"),
                            v.field("intensity"), v.field("ring"), v.field("time")};
  const bool fast = f[0]->datatype == PointField::FLOAT32 && f[1]->datatype == PointField::FLOAT32 &&
                    f[2]->datatype == PointField::FLOAT32 &&
                    (!f[3] || f[3]->datatype == PointField::FLOAT32) &&
                    (!f[4] || f[4]->datatype == PointField::UINT16) &&
                    (!f[5] || f[5]->datatype == PointField::FLOAT32);
  const size_t n = v.size();
  out->resize(n);
  for (size_t k = 0; k < n; ++k) {
    const uint8_t* p = v.point(k);
    filtering::Point& q = (*out)[k];
    if (fast) {
      std::memcpy(&q.x, p + f[0]->offset, 4);
      std::memcpy(&q.y, p + f[1]->offset, 4);
      std::memcpy(&q.z, p + f[2]->offset, 4);
      if (f[3]) std::memcpy(&q.intensity, p + f[3]->offset, 4);
      if (f[4]) std::memcpy(&q.ring, p + f[4]->offset, 2);
      if (f[5]) std::memcpy(&q.time, p + f[5]->offset, 4);
      continue;
    }
    q.x = static_cast<float>(f[0]->read(p));
    q.y = static_cast<float>(f[1]->read(p));
    q.z = static_cast<float>(f[2]->read(p));
    if (f[3]) q.intensity = static_cast<float>(f[3]->read(p));
    if (f[4]) {
      const double r = f[4]->read(p);
      q.ring = static_cast<std::uint16_t>(r < 0 ? 0 : (r > 65535 ? 65535 : r));
    }
    if (f[5]) q.time = static_cast<float>(f[5]->read(p));
  }
  return "";
}

void toMsg(const filtering::Cloud& cloud, const std_msgs::Header& header, sensor_msgs::PointCloud2* msg) {
  msg->header = header;
  setXyzirtLayout(msg, XyzirtLayout::Aligned, cloud.size());
  uint8_t* d = msg->data.data();
  bool dense = true;
  for (const auto& p : cloud) {
    dense = dense && filtering::isFinite(p);
    std::memcpy(d + 0, &p.x, 4);
    std::memcpy(d + 4, &p.y, 4);
    std::memcpy(d + 8, &p.z, 4);
    std::memcpy(d + 16, &p.intensity, 4);
    std::memcpy(d + 20, &p.ring, 2);
    std::memcpy(d + 24, &p.time, 4);
    d += 32;
  }
  msg->is_dense = dense;
}

std::string xyzTimePoints(const sensor_msgs::PointCloud2& msg, std::vector<Eigen::Vector4f>* out,
                          bool require_time, const std::string& time_field) {
  out->clear();
  const CloudView v(msg, {{"x", kFloat32}, {"y", kFloat32}, {"z", kFloat32},
                          {time_field.c_str(), kFloat, require_time}});
  if (!v.ok()) {
    if (!require_time || v.error().find("'" + time_field + "' field") == std::string::npos) return v.error();
    return v.error() + "; the gimbal LiDAR's points need their time after header.stamp, as "
                       "velodyne_pointcloud's PointXYZIRT";
  }
  const CloudField *fx = v.field("x"), *fy = v.field("y"), *fz = v.field("z"), *ft = v.field(time_field);
  const size_t n = v.size();
  out->reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = v.point(i);
    const float t = !ft ? 0.0f
                        : ft->datatype == PointField::FLOAT32 ? ft->as<float>(p)
                                                              : static_cast<float>(ft->as<double>(p));
    out->emplace_back(fx->as<float>(p), fy->as<float>(p), fz->as<float>(p), t);
  }
  return "";
}

std::string toCloudLayout(const sensor_msgs::PointCloud2& msg, const std::string& time_field,
                          deskew::CloudLayout* l) {
  const CloudView v(msg, {{"x", kFloat32}, {"y", kFloat32}, {"z", kFloat32}, {time_field.c_str(), kAnyNumeric},
                          {"ring", kAnyNumeric, false}});
  if (!v.ok()) return v.error();
  for (const auto& f : msg.fields)
    if (f.name == time_field && f.count != 1)
      return "field '" + time_field + "' has count " + std::to_string(f.count);
  l->width = msg.width;
  l->height = msg.height;
  l->point_step = msg.point_step;
  l->row_step = msg.row_step;
  l->is_bigendian = msg.is_bigendian;
  l->x_offset = v.field("x")->offset;
  l->y_offset = v.field("y")->offset;
  l->z_offset = v.field("z")->offset;
  l->time_offset = v.field(time_field)->offset;
  l->time_type = v.field(time_field)->datatype;
  // A float ring field is not a ring index: ignored.
  const CloudField* ring = v.field("ring");
  if (ring && (kInteger & fieldTypeBit(ring->datatype))) {
    l->ring_offset = static_cast<int>(ring->offset);
    l->ring_type = ring->datatype;
  }
  return "";
}

sensor_msgs::PointCloud2Ptr cloudLike(const sensor_msgs::PointCloud2& like, const std::string& frame) {
  sensor_msgs::PointCloud2Ptr out(new sensor_msgs::PointCloud2);
  out->header.frame_id = frame;
  out->header.seq = like.header.seq;
  out->fields = like.fields;
  out->is_bigendian = like.is_bigendian;
  out->point_step = like.point_step;
  out->data.resize(like.data.size());
  return out;
}

}  // namespace ros_adapter
}  // namespace robobim
