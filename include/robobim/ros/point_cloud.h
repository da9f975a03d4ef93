// sensor_msgs/PointCloud2: typed, checked read access and the writers of the
// layouts RoboBIM publishes. The one place that reads cloud fields (issue
// 12): deskew, filtering, odometry, calibration and the simulator use it.
//
//   CloudView view(msg, {{"x", kFloat}, {"y", kFloat}, {"z", kFloat},
//                        {"time", kAnyNumeric}, {"ring", kInteger, false}});
//   if (!view.ok()) return reject(view.error());  // names the field and what is wrong
//   for (size_t i = 0; i < view.size(); ++i) { const uint8_t* p = view.point(i); ... }
#pragma once

#include "robobim/filtering/cloud.h"

#include <sensor_msgs/PointCloud2.h>

#include <Eigen/Core>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <string>
#include <vector>

namespace robobim {
namespace ros_adapter {

// Accepted sensor_msgs/PointField datatypes as a bit set (bit = datatype).
using FieldTypes = uint16_t;
constexpr FieldTypes fieldTypeBit(uint8_t datatype) { return static_cast<FieldTypes>(1u << datatype); }
constexpr FieldTypes kFloat32 = fieldTypeBit(sensor_msgs::PointField::FLOAT32);
constexpr FieldTypes kFloat = kFloat32 | fieldTypeBit(sensor_msgs::PointField::FLOAT64);
constexpr FieldTypes kInteger =
    fieldTypeBit(sensor_msgs::PointField::INT8) | fieldTypeBit(sensor_msgs::PointField::UINT8) |
    fieldTypeBit(sensor_msgs::PointField::INT16) | fieldTypeBit(sensor_msgs::PointField::UINT16) |
    fieldTypeBit(sensor_msgs::PointField::INT32) | fieldTypeBit(sensor_msgs::PointField::UINT32);
constexpr FieldTypes kAnyNumeric = kFloat | kInteger;

const char* pointFieldTypeName(uint8_t datatype);  // "float32", ...; "unknown"
size_t pointFieldSize(uint8_t datatype);            // bytes; 0 for an unknown type

// One field of a checked cloud.
struct CloudField {
  std::string name;
  uint32_t offset = 0;
  uint8_t datatype = 0;
  // The value as double, whatever its type.
  double read(const uint8_t* point) const;
  // The raw value of a field known to have type T.
  template <typename T>
  T as(const uint8_t* point) const {
    T v;
    std::memcpy(&v, point + offset, sizeof v);
    return v;
  }
};

struct FieldRequest {
  const char* name;
  FieldTypes types = kAnyNumeric;
  bool required = true;
};

class CloudView {
 public:
  // Checks the layout once: each requested field that is required exists,
  // every requested field present has an accepted type and fits inside
  // point_step, the buffer holds height rows of row_step >= width *
  // point_step, and the cloud is little-endian. Never throws.
  CloudView(const sensor_msgs::PointCloud2& msg, std::initializer_list<FieldRequest> fields);

  bool ok() const { return error_.empty(); }
  // "" or e.g. "cloud has no 'time' field (fields: x y z intensity ring)".
  const std::string& error() const { return error_; }

  size_t size() const { return static_cast<size_t>(msg_.width) * msg_.height; }
  uint32_t width() const { return msg_.width; }
  uint32_t height() const { return msg_.height; }
  // Point i in row-major order (honours row_step). Only when ok().
  const uint8_t* point(size_t i) const {
    const size_t r = msg_.width ? i / msg_.width : 0, c = msg_.width ? i % msg_.width : 0;
    return msg_.data.data() + r * row_step_ + c * msg_.point_step;
  }
  // A requested field that the cloud has; nullptr otherwise.
  const CloudField* field(const std::string& name) const;
  bool has(const std::string& name) const { return field(name) != nullptr; }
  const sensor_msgs::PointCloud2& msg() const { return msg_; }
  size_t rowStep() const { return row_step_; }

 private:
  const sensor_msgs::PointCloud2& msg_;
  std::vector<CloudField> fields_;
  size_t row_step_ = 0;
  std::string error_;
};

// Names of the cloud's fields, "x y z ..." (for messages).
std::string fieldNames(const sensor_msgs::PointCloud2& msg);

// velodyne_pointcloud's PointXYZIRT: x y z intensity (float32), ring
// (uint16), time (float32 s since header.stamp). Packed: 22-byte points as
// the driver publishes; Aligned: 32-byte points as pcl::toROSMsg writes
// robobim::PointXYZIRT (x 0, y 4, z 8, intensity 16, ring 20, time 24).
enum class XyzirtLayout { Packed, Aligned };
struct XyzirtOffsets {
  uint32_t x, y, z, intensity, ring, time, point_step;
};
XyzirtOffsets xyzirtOffsets(XyzirtLayout layout);
// Sets the fields, point_step, an unorganised shape of `points` points
// (height 1, row_step) and a zeroed buffer of that size.
void setXyzirtLayout(sensor_msgs::PointCloud2* msg, XyzirtLayout layout, size_t points);
// The same for packed float32 fields (e.g. {"x", "y", "z", "intensity"}).
void setFloat32Layout(sensor_msgs::PointCloud2* msg, std::initializer_list<const char*> names, size_t points);

// The filtering core's cloud. fromMsg returns "" or what is wrong (then out
// is empty); with require_irt, intensity, ring and time must exist (else they
// are 0). toMsg writes the Aligned layout.
std::string fromMsg(const sensor_msgs::PointCloud2& msg, filtering::Cloud* out, bool require_irt = true);
void toMsg(const filtering::Cloud& cloud, const std_msgs::Header& header, sensor_msgs::PointCloud2* msg);

// x, y, z and the time field as (x, y, z, t) per point: the gimbal LiDAR's
// sweep for odometry and calibration. `require_time` false: t = 0 where the
// cloud has no time field. Returns "" or what is wrong.
std::string xyzTimePoints(const sensor_msgs::PointCloud2& msg, std::vector<Eigen::Vector4f>* out,
                          bool require_time = true, const std::string& time_field = "time");

}  // namespace ros_adapter
}  // namespace robobim

namespace robobim {
namespace deskew {
struct CloudLayout;
}  // namespace deskew
namespace ros_adapter {

// Where the deskewer finds x, y, z (float32), the time field (any numeric
// type, count 1) and an optional integer ring field in `msg`. Returns "" or
// what is wrong with the cloud.
std::string toCloudLayout(const sensor_msgs::PointCloud2& msg, const std::string& time_field,
                          deskew::CloudLayout* layout);

}  // namespace ros_adapter
}  // namespace robobim

namespace robobim {
namespace ros_adapter {

// A cloud with the fields, layout and seq of `like`, `frame` as frame_id and
// a buffer of like's size (the output of a point-wise transform).
sensor_msgs::PointCloud2Ptr cloudLike(const sensor_msgs::PointCloud2& like, const std::string& frame);

}  // namespace ros_adapter
}  // namespace robobim
