// The ROS adapter (src/ros): every message <-> core conversion, checked
// without a roscore.
#include "robobim/deskew/deskewer.h"
#include "robobim/ros/conversions.h"
#include "robobim/ros/parameters.h"
#include "robobim/ros/point_cloud.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

using namespace robobim;
using namespace robobim::ros_adapter;
using robobim::filtering::Cloud;

namespace {

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

Cloud someCloud(size_t n) {
  Cloud c(n);
  for (size_t i = 0; i < n; ++i) {
    c[i].x = 0.01f * i;
    c[i].y = std::sin(0.1f * i);
    c[i].z = 1.5f;
    c[i].intensity = static_cast<float>(i % 256);
    c[i].ring = static_cast<uint16_t>(i % 32);
    c[i].time = 1e-4f * i;
  }
  return c;
}

}  // namespace

TEST(RosPointCloud, FilteringCloudRoundTripAndOtherLayouts) {
  const Cloud in = someCloud(800);
  std_msgs::Header h;
  h.frame_id = "odom";
  sensor_msgs::PointCloud2 msg;
  toMsg(in, h, &msg);
  EXPECT_EQ(msg.point_step, 32u);
  Cloud back;
  ASSERT_EQ(fromMsg(msg, &back), "");
  ASSERT_EQ(back.size(), in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(back[i].x, in[i].x);
    EXPECT_EQ(back[i].ring, in[i].ring);
    EXPECT_EQ(back[i].time, in[i].time);
    EXPECT_EQ(back[i].intensity, in[i].intensity);
  }
  // A packed, organized cloud with float64 time and uint8 intensity.
  sensor_msgs::PointCloud2 odd;
  odd.height = 2;
  odd.width = 2;
  odd.point_step = 23;  // x y z (12) intensity u8 (1) ring u16 (2) time f64 (8)
  odd.row_step = 50;    // padding at the end of each row
  auto add = [&](const char* n, uint32_t off, uint8_t type) {
    sensor_msgs::PointField f;
    f.name = n;
    f.offset = off;
    f.datatype = type;
    f.count = 1;
    odd.fields.push_back(f);
  };
  add("x", 0, sensor_msgs::PointField::FLOAT32);
  add("y", 4, sensor_msgs::PointField::FLOAT32);
  add("z", 8, sensor_msgs::PointField::FLOAT32);
  add("intensity", 12, sensor_msgs::PointField::UINT8);
  add("ring", 13, sensor_msgs::PointField::UINT16);
  add("time", 15, sensor_msgs::PointField::FLOAT64);
  odd.data.assign(100, 0);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c) {
      uint8_t* p = odd.data.data() + r * 50 + c * 23;
      const float x = 1.0f + r * 2 + c;
      const uint8_t inten = static_cast<uint8_t>(10 * (r * 2 + c));
      const uint16_t ring = static_cast<uint16_t>(r * 2 + c + 3);
      const double t = 0.01 * (r * 2 + c);
      std::memcpy(p, &x, 4);
      std::memcpy(p + 12, &inten, 1);
      std::memcpy(p + 13, &ring, 2);
      std::memcpy(p + 15, &t, 8);
    }
  ASSERT_EQ(fromMsg(odd, &back), "");
  ASSERT_EQ(back.size(), 4u);
  EXPECT_EQ(back[3].x, 4.0f);
  EXPECT_EQ(back[3].intensity, 30.0f);
  EXPECT_EQ(back[3].ring, 6);
  EXPECT_FLOAT_EQ(back[3].time, 0.03f);
  // Missing field, short buffer and wrong xyz type are reported by name.
  sensor_msgs::PointCloud2 bad = msg;
  bad.fields.erase(bad.fields.begin() + 4);  // ring
  EXPECT_TRUE(contains(fromMsg(bad, &back), "no 'ring' field"));
  EXPECT_TRUE(back.empty());
  EXPECT_EQ(fromMsg(bad, &back, false), "");  // quality needs x y z only
  bad = msg;
  bad.data.resize(bad.data.size() - 10);
  EXPECT_FALSE(fromMsg(bad, &back).empty());
  bad = msg;
  bad.fields[0].datatype = sensor_msgs::PointField::UINT8;
  EXPECT_TRUE(contains(fromMsg(bad, &back), "'x' must be float32 or float64"));
}

TEST(RosPointCloud, ViewChecksFieldsTypesAndSizes) {
  sensor_msgs::PointCloud2 msg;
  setXyzirtLayout(&msg, XyzirtLayout::Packed, 10);
  EXPECT_EQ(msg.point_step, 22u);
  {
    const CloudView v(msg, {{"x", kFloat32}, {"time", kFloat}, {"ring", kInteger}});
    ASSERT_TRUE(v.ok()) << v.error();
    EXPECT_EQ(v.size(), 10u);
    EXPECT_EQ(v.field("ring")->offset, 16u);
    EXPECT_EQ(v.point(3) - v.point(0), 66);
  }
  EXPECT_TRUE(contains(CloudView(msg, {{"stamp", kFloat}}).error(), "no 'stamp' field (fields: x y z intensity ring time)"));
  EXPECT_TRUE(CloudView(msg, {{"stamp", kFloat, false}}).ok());
  EXPECT_TRUE(contains(CloudView(msg, {{"ring", kFloat}}).error(), "'ring' must be float32 or float64 (is uint16)"));
  sensor_msgs::PointCloud2 big = msg;
  big.is_bigendian = true;
  EXPECT_TRUE(contains(CloudView(big, {{"x", kFloat}}).error(), "big-endian"));
  sensor_msgs::PointCloud2 shrt = msg;
  shrt.data.resize(100);
  EXPECT_TRUE(contains(CloudView(shrt, {{"x", kFloat}}).error(), "needs 220"));
  sensor_msgs::PointCloud2 off = msg;
  off.fields[5].offset = 20;  // time would run past point_step 22
  EXPECT_TRUE(contains(CloudView(off, {{"time", kFloat}}).error(), "does not fit in point_step 22"));
}

TEST(RosPointCloud, DeskewLayoutAndTimedPoints) {
  sensor_msgs::PointCloud2 msg;
  setXyzirtLayout(&msg, XyzirtLayout::Aligned, 4);
  for (size_t i = 0; i < 4; ++i) {
    const float xyz[3] = {1.0f * i, 2.0f, 3.0f}, t = 0.025f * i;
    std::memcpy(msg.data.data() + 32 * i, xyz, 12);
    std::memcpy(msg.data.data() + 32 * i + 24, &t, 4);
  }
  deskew::CloudLayout l;
  ASSERT_EQ(toCloudLayout(msg, "time", &l), "");
  EXPECT_EQ(l.time_offset, 24u);
  EXPECT_EQ(l.ring_offset, 20);
  EXPECT_EQ(l.point_step, 32u);
  EXPECT_EQ(deskew::Deskewer::checkLayout(l, msg.data.size()), "");
  EXPECT_TRUE(contains(toCloudLayout(msg, "t", &l), "no 't' field"));
  std::vector<Eigen::Vector4f> pts;
  ASSERT_EQ(xyzTimePoints(msg, &pts), "");
  ASSERT_EQ(pts.size(), 4u);
  EXPECT_FLOAT_EQ(pts[3].x(), 3.0f);
  EXPECT_FLOAT_EQ(pts[3].w(), 0.075f);
  sensor_msgs::PointCloud2 no_time = msg;
  no_time.fields.pop_back();  // time is the last field
  EXPECT_TRUE(contains(xyzTimePoints(no_time, &pts), "no 'time' field"));
  EXPECT_EQ(xyzTimePoints(no_time, &pts, false), "");
  EXPECT_FLOAT_EQ(pts[3].w(), 0.0f);
}

TEST(RosConversions, LaserScanRoundTripAndBadScans) {
  LaserScan2D s;
  s.stamp = 12.5;
  s.angle_min = -M_PI;
  s.angle_increment = 2 * M_PI / 8;
  s.time_increment = 1e-4;
  s.scan_time = 0.1;
  s.range_min = 0.2;
  s.range_max = 30;
  s.ranges = {1, 2, 3, std::numeric_limits<float>::infinity(), 5, 6, 7, 8};
  const sensor_msgs::LaserScan m = toMsg(s, "nav_laser");
  EXPECT_EQ(m.header.frame_id, "nav_laser");
  EXPECT_NEAR(m.angle_max, -M_PI + 7 * 2 * M_PI / 8, 1e-6);
  LaserScan2D back;
  ASSERT_EQ(fromMsg(m, &back), "");
  EXPECT_DOUBLE_EQ(back.stamp, 12.5);
  EXPECT_EQ(back.ranges.size(), 8u);
  EXPECT_TRUE(std::isinf(back.ranges[3]));
  EXPECT_NEAR(back.time_increment, 1e-4, 1e-9);
  sensor_msgs::LaserScan bad = m;
  bad.angle_increment = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(contains(fromMsg(bad, &back), "not finite"));
  bad = m;
  bad.ranges.clear();
  EXPECT_TRUE(contains(fromMsg(bad, &back), "no ranges"));
  bad = m;
  bad.intensities.assign(3, 1.0f);
  EXPECT_TRUE(contains(fromMsg(bad, &back), "3 intensities for 8 ranges"));
}

TEST(RosConversions, PosesOdometryAndGrids) {
  const Eigen::Isometry3d T = poseFromXyzRpy({1, -2, 0.5}, {0.1, -0.2, 2.5});
  EXPECT_LT((toEigen(toPoseMsg(T)).matrix() - T.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((toEigen(toTransformMsg(T)).matrix() - T.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  const Pose2 p = toPose2(toPoseMsg(Pose2(3, 4, -2.0)));
  EXPECT_NEAR(p.x, 3, 1e-12);
  EXPECT_NEAR(p.yaw, -2.0, 1e-12);
  const nav_msgs::Odometry o = toOdometryMsg(T, {0.5, 0, 0}, {0, 0, 0.1}, ros::Time(3), "odom", "base_link");
  EXPECT_EQ(o.child_frame_id, "base_link");
  EXPECT_DOUBLE_EQ(o.twist.twist.angular.z, 0.1);

  OccupancyGrid2D g(4, 3, 0.05, Pose2(1, 2, 0.3), OccupancyGrid2D::kFree);
  g.at(2, 1) = OccupancyGrid2D::kOccupied;
  const nav_msgs::OccupancyGrid m = toMsg(g, "map", ros::Time(1));
  OccupancyGrid2D back;
  ASSERT_EQ(fromMsg(m, &back), "");
  EXPECT_EQ(back.width, 4);
  EXPECT_NEAR(back.origin.yaw, 0.3, 1e-6);
  EXPECT_EQ(back.at(2, 1), OccupancyGrid2D::kOccupied);
  nav_msgs::OccupancyGrid bad = m;
  bad.data.pop_back();
  EXPECT_TRUE(contains(fromMsg(bad, &back), "expected width*height = 12"));
  bad = m;
  bad.info.origin.orientation = toPoseMsg(poseFromXyzRpy({0, 0, 0}, {0.3, 0, 0})).orientation;
  EXPECT_TRUE(contains(fromMsg(bad, &back), "tilted"));
}

TEST(RosParameters, XmlRpcBecomesYaml) {
  XmlRpc::XmlRpcValue v;
  v[0]["type"] = std::string("voxel_grid");
  v[0]["leaf_size"] = 0.05;
  v[0]["enabled"] = true;
  v[1]["type"] = std::string("range");
  v[1]["max"] = 30;
  const YAML::Node y = toYaml(v);
  ASSERT_TRUE(y.IsSequence());
  EXPECT_EQ(y[0]["type"].as<std::string>(), "voxel_grid");
  EXPECT_DOUBLE_EQ(y[0]["leaf_size"].as<double>(), 0.05);
  EXPECT_TRUE(y[0]["enabled"].as<bool>());
  EXPECT_EQ(y[1]["max"].as<int>(), 30);
}
