// CloudAccumulator: voxel thinning, bounded memory, PLY/PCD output that PCL reads.
#include <gtest/gtest.h>

#include "robobim/deskew/cloud_accumulator.h"

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>

using robobim::deskew::CloudAccumulator;

namespace {

struct Rec {
  float x, y, z, intensity;
};

size_t addRecs(CloudAccumulator* a, const std::vector<Rec>& r,
               const Eigen::Isometry3d& T = Eigen::Isometry3d::Identity()) {
  return a->add(reinterpret_cast<const std::uint8_t*>(r.data()), r.size(), sizeof(Rec), 0, 4, 8, 12, T);
}

std::string tmpPath(const std::string& name) {
  return (::testing::TempDir().empty() ? std::string("/tmp/") : ::testing::TempDir()) + name;
}

}  // namespace

TEST(CloudAccumulator, OnePointPerVoxelIsTheMean) {
  CloudAccumulator acc(0.1, 1000);
  std::vector<Rec> r = {{0.01f, 0.01f, 0.01f, 10}, {0.09f, 0.05f, 0.03f, 20}, {0.15f, 0.0f, 0.0f, 5}};
  EXPECT_EQ(addRecs(&acc, r), 2u);
  ASSERT_EQ(acc.size(), 2u);
  const auto pts = acc.points();
  EXPECT_NEAR(pts[0].x, 0.05f, 1e-6);
  EXPECT_NEAR(pts[0].y, 0.03f, 1e-6);
  EXPECT_NEAR(pts[0].intensity, 15.0f, 1e-6);
  EXPECT_NEAR(pts[1].x, 0.15f, 1e-6);
  // Negative coordinates fall in their own voxels (floor, not truncation).
  std::vector<Rec> neg = {{-0.01f, 0.01f, 0.01f, 0}};
  EXPECT_EQ(addRecs(&acc, neg), 1u);
}

TEST(CloudAccumulator, AppliesTheTransformAndSkipsNaN) {
  CloudAccumulator acc(0.01, 1000);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(5, -2, 1);
  T.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Rec> r = {{1, 0, 0, 1}, {nan, 0, 0, 1}, {0, nan, 0, 1}};
  addRecs(&acc, r, T);
  ASSERT_EQ(acc.size(), 1u);
  const auto p = acc.points()[0];
  EXPECT_NEAR(p.x, 5.0f, 1e-5);
  EXPECT_NEAR(p.y, -1.0f, 1e-5);
  EXPECT_NEAR(p.z, 1.0f, 1e-5);
}

TEST(CloudAccumulator, MemoryIsBounded) {
  CloudAccumulator acc(0.05, 100);
  std::vector<Rec> r;
  for (int i = 0; i < 1000; ++i) r.push_back({0.05f * i + 0.025f, 0, 0, 0});  // voxel centres
  addRecs(&acc, r);
  EXPECT_EQ(acc.size(), 100u);
  EXPECT_TRUE(acc.full());
  EXPECT_EQ(acc.refused(), 900u);
  // Existing voxels still refine.
  std::vector<Rec> again = {{0.03f, 0, 0, 8}};
  addRecs(&acc, again);
  EXPECT_EQ(acc.size(), 100u);
  EXPECT_EQ(acc.refused(), 900u);
}

TEST(CloudAccumulator, WritesPlyAndPcdThatPclReads) {
  CloudAccumulator acc(0.02, 100000);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-5, 5);
  std::vector<Rec> r;
  for (int i = 0; i < 5000; ++i) r.push_back({u(rng), u(rng), u(rng), static_cast<float>(i % 255)});
  addRecs(&acc, r);
  const auto expected = acc.points();
  const std::string ply = tmpPath("robobim_acc_test.ply"), pcd = tmpPath("robobim_acc_test.pcd");
  acc.writePly(ply);
  acc.writePcd(pcd);

  const auto own_ply = robobim::readPlyXYZI(ply);
  const auto own_pcd = robobim::readPcdXYZI(pcd);
  ASSERT_EQ(own_ply.size(), expected.size());
  ASSERT_EQ(own_pcd.size(), expected.size());
  pcl::PointCloud<pcl::PointXYZI> a, b;
  ASSERT_EQ(pcl::io::loadPCDFile(pcd, a), 0);
  ASSERT_EQ(pcl::io::loadPLYFile(ply, b), 0);
  ASSERT_EQ(a.size(), expected.size());
  ASSERT_EQ(b.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    ASSERT_EQ(a[i].x, expected[i].x);
    ASSERT_EQ(a[i].intensity, expected[i].intensity);
    ASSERT_EQ(b[i].z, expected[i].z);
    ASSERT_EQ(own_ply[i].y, expected[i].y);
  }
  std::remove(ply.c_str());
  std::remove(pcd.c_str());

  try {
    acc.writePly("/nonexistent_dir/cloud.ply");
    FAIL() << "unwritable path accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir/cloud.ply"), std::string::npos);
  }
  EXPECT_THROW(CloudAccumulator(0.0, 10), std::runtime_error);
}

// With time and ring (the deskewed sweeps' fields): each voxel keeps its first
// point's absolute time (stamp + time field) and ring, and both files carry
// them after x y z intensity, readable by PCL and by our readers.
TEST(CloudAccumulator, KeepsTheFirstTimeAndRingOfEachVoxel) {
  struct RecT {
    float x, y, z, intensity, time;
    std::uint16_t ring;
    std::uint16_t pad;
  };
  CloudAccumulator acc(0.1, 1000);
  std::vector<RecT> r = {{0.01f, 0.01f, 0.01f, 10, 0.02f, 5, 0}, {0.05f, 0.05f, 0.03f, 20, 0.07f, 9, 0},
                         {0.15f, 0.0f, 0.0f, 5, 0.04f, 17, 0}};
  const auto* data = reinterpret_cast<const std::uint8_t*>(r.data());
  EXPECT_EQ(acc.add(data, r.size(), sizeof(RecT), 0, 4, 8, 12, 16, 20, 1000.5, Eigen::Isometry3d::Identity()), 2u);
  // a later sweep into the same voxels does not change their first time
  EXPECT_EQ(acc.add(data, 1, sizeof(RecT), 0, 4, 8, 12, 16, 20, 2000.0, Eigen::Isometry3d::Identity()), 0u);
  ASSERT_TRUE(acc.hasTime());
  ASSERT_TRUE(acc.hasRing());
  const auto t = acc.times();
  const auto ring = acc.rings();
  ASSERT_EQ(t.size(), 2u);
  EXPECT_NEAR(t[0], 1000.52, 1e-6);
  EXPECT_NEAR(t[1], 1000.54, 1e-6);
  EXPECT_EQ(ring[0], 5);
  EXPECT_EQ(ring[1], 17);
  EXPECT_NEAR(acc.points()[0].x, (0.01 + 0.05 + 0.01) / 3, 1e-6);

  const std::string ply = tmpPath("robobim_acc_time.ply"), pcd = tmpPath("robobim_acc_time.pcd");
  acc.writePly(ply);
  acc.writePcd(pcd);
  const auto own_ply = robobim::readPlyXYZI(ply);
  const auto own_pcd = robobim::readPcdXYZI(pcd);
  ASSERT_EQ(own_ply.size(), 2u);
  ASSERT_EQ(own_pcd.size(), 2u);
  EXPECT_FLOAT_EQ(own_ply[1].x, acc.points()[1].x);
  EXPECT_FLOAT_EQ(own_pcd[1].intensity, 5.0f);
  pcl::PointCloud<pcl::PointXYZI> a, b;
  ASSERT_EQ(pcl::io::loadPCDFile(pcd, a), 0);
  ASSERT_EQ(pcl::io::loadPLYFile(ply, b), 0);
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_FLOAT_EQ(a[1].intensity, 5.0f);
  EXPECT_FLOAT_EQ(b[0].y, acc.points()[0].y);
  // the PLY's extra properties as written (header names and the record bytes)
  std::ifstream f(ply, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const size_t h = text.find("end_header\n");
  ASSERT_NE(h, std::string::npos);
  EXPECT_NE(text.find("property double time\nproperty ushort ring\n"), std::string::npos);
  const char* rec1 = text.data() + h + 11 + 26;
  double t1;
  std::uint16_t r1;
  std::memcpy(&t1, rec1 + 16, 8);
  std::memcpy(&r1, rec1 + 24, 2);
  EXPECT_NEAR(t1, 1000.54, 1e-6);
  EXPECT_EQ(r1, 17);
  std::remove(ply.c_str());
  std::remove(pcd.c_str());
}
