// The shared file layer of common/: atomic writes, the YAML reader, the one
// calibration-file type and the one occupancy grid (round trips), the cloud
// files (headers checked before allocating).
#include "robobim/common/calibration_file.h"
#include "robobim/common/cloud_io.h"
#include "robobim/common/file_io.h"
#include "robobim/common/geometry.h"
#include "robobim/common/occupancy_grid.h"
#include "robobim/common/robot_model.h"
#include "robobim/common/yaml_reader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <functional>
#include <fstream>
#include <sys/stat.h>
#include <unistd.h>

using namespace robobim;

namespace {

std::string tempDir() {
  char tmpl[] = "/tmp/robobim_common_XXXXXX";
  return mkdtemp(tmpl);
}

bool exists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

size_t filesIn(const std::string& dir) {
  size_t n = 0;
  FILE* p = popen(("ls -A " + dir + " | wc -l").c_str(), "r");
  if (p && fscanf(p, "%zu", &n) != 1) n = 0;
  if (p) pclose(p);
  return n;
}

}  // namespace

TEST(FileIo, AtomicWriteReplacesOrKeepsTheOldFile) {
  const std::string d = tempDir(), f = d + "/out.txt";
  writeFileAtomic(f, "first");
  EXPECT_EQ(readFile(f), "first");
  {
    AtomicFileWriter w(f);
    w.stream() << "half of a second file";
    // destroyed without commit(): an exception in the writer
  }
  EXPECT_EQ(readFile(f), "first");
  EXPECT_EQ(filesIn(d), 1u) << "no temporary file may be left";
  writeFileAtomic(f, "second");
  EXPECT_EQ(readFile(f), "second");
  EXPECT_TRUE(contains(errorOf([&] { writeFileAtomic(d + "/no/such/dir/x", "x"); }), "cannot write"));
  EXPECT_TRUE(contains(errorOf([&] { writeFileAtomic(d, "x"); }), "is a directory"));
  EXPECT_TRUE(contains(errorOf([&] { readFile(d, "world file"); }), "world file '" + d + "': it is a directory"));
  EXPECT_TRUE(contains(errorOf([&] { readFile(d + "/missing", "URDF"); }), "cannot read URDF"));
  EXPECT_TRUE(contains(errorOf([&] { readFile(f, "x", 3); }), "more than the limit"));
}

TEST(YamlReader, RefusesDuplicateAndUnknownKeysWithTheLine) {
  EXPECT_TRUE(contains(errorOf([] { YamlReader::parse("a: 1\nb: 2\na: 3\n", "f.yaml"); }),
                       "f.yaml:3: key 'a' is given twice"));
  EXPECT_TRUE(contains(errorOf([] { YamlReader::parse("x: {p: 1, p: 2}\n", "f.yaml"); }), "key 'p' is given twice"));
  const YamlReader r = YamlReader::parse("w: {from: [0, 0], too: [1, 1]}\n", "w.yaml");
  EXPECT_TRUE(contains(errorOf([&] { r.checkKeys(r.root()["w"], "walls[0]", {"from", "to"}); }),
                       "w.yaml:1: walls[0]: unknown key 'too' (allowed: from, to)"));
  EXPECT_TRUE(contains(errorOf([&] { r.vector(r.root()["w"]["from"], "from", 3); }), "list of 3 numbers"));
  EXPECT_TRUE(contains(errorOf([] { YamlReader::parse("a: [1, 2\n", "s.yaml"); }), "s.yaml:"));
  const YamlReader n = YamlReader::parse("v: .nan\n");
  EXPECT_TRUE(contains(errorOf([&] { n.number(n.root()["v"], "v"); }), "not finite"));
}

TEST(CalibrationFile, RoundTripsAndAppliesPartialMounts) {
  const RobotModel nominal = RobotModel::loadDefault(ROBOBIM_SOURCE_DIR);
  CalibrationFile c;
  c.mounts["nav_laser"].xyz = Eigen::Vector3d(0.61, 0.012, 1.07);
  c.mounts["nav_laser"].rpy = Eigen::Vector3d(0.001, -0.002, 0.03);
  c.mounts["gimbal_base"].rpy = Eigen::Vector3d(0.01, 0, -0.02);  // xyz stays the URDF's
  c.gimbal_zero_offset = 0.0412;
  c.time_offsets["nav_scan"] = 0.012;
  c.time_offsets["wheel_odom"] = -0.001;
  c.track_scale = 1.021;
  const CalibrationFile back = CalibrationFile::parse(c.toYaml(), "rt.yaml", &nominal);
  EXPECT_EQ(back.toYaml(), c.toYaml());
  RobotModel a = nominal, b = nominal;
  c.applyTo(&a);
  back.applyTo(&b);
  for (const char* link : {"nav_laser", "gimbal_base", "velodyne"})
    EXPECT_LT((a.linkPose(link, 0.2).matrix() - b.linkPose(link, 0.2).matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(a.jointOrigin("gimbal_base").translation().x(), nominal.jointOrigin("gimbal_base").translation().x(),
              1e-12);
  EXPECT_NEAR(rpyFromRotation(a.jointOrigin("gimbal_base").linear()).z(), -0.02, 1e-12);
  EXPECT_DOUBLE_EQ(back.timeOffset("wheel_odom"), -0.001);
  EXPECT_DOUBLE_EQ(back.timeOffset("gimbal", 5.0), 5.0);
  // The report sections of calibrate are skipped; garbage is not.
  EXPECT_NO_THROW(CalibrationFile::parse("verdict: {drive_ok: true}\nsolver: {iterations: 3}\n", "c.yaml", &nominal));
  EXPECT_TRUE(contains(errorOf([&] { CalibrationFile::parse("navlaser: {xyz: [0, 0, 1]}\n", "c.yaml", &nominal); }),
                       "c.yaml:1: unknown key 'navlaser'"));
  EXPECT_TRUE(contains(errorOf([&] { CalibrationFile::parse("nav_laser: {xyz: [.nan, 0, 1]}\n", "c.yaml", &nominal); }),
                       "not finite"));
  EXPECT_TRUE(contains(errorOf([&] { CalibrationFile::parse("gimbal_zero_offset: 1\ngimbal_zero_offset: 2\n", "c.yaml"); }),
                       "c.yaml:2: key 'gimbal_zero_offset' is given twice"));
  // A world file is not a calibration file.
  EXPECT_FALSE(errorOf([&] { CalibrationFile::load(std::string(ROBOBIM_SOURCE_DIR) + "/config/worlds/single_room.yaml",
                                                   &nominal); }).empty());
}

TEST(OccupancyGrid2D, MapServerRoundTrip) {
  const std::string d = tempDir();
  OccupancyGrid2D g(7, 5, 0.05, Pose2(-1.25, 2.5, 0.0), OccupancyGrid2D::kUnknown);
  for (int i = 0; i < 7; ++i) g.at(i, 0) = OccupancyGrid2D::kFree;
  g.at(3, 4) = OccupancyGrid2D::kOccupied;
  g.at(6, 2) = OccupancyGrid2D::kOccupied;
  writeMapServer(g, d + "/map", "test grid");
  const OccupancyGrid2D back = loadMapServerMap(d + "/map.yaml");
  EXPECT_EQ(back.width, 7);
  EXPECT_EQ(back.height, 5);
  EXPECT_DOUBLE_EQ(back.resolution, 0.05);
  EXPECT_DOUBLE_EQ(back.origin.x, -1.25);
  EXPECT_DOUBLE_EQ(back.origin.y, 2.5);
  EXPECT_EQ(back.data, g.data);
  int i = -1, j = -1;
  ASSERT_TRUE(g.cellOf(g.cellCenter(3, 4), &i, &j));
  EXPECT_EQ(i, 3);
  EXPECT_EQ(j, 4);
  EXPECT_FALSE(g.cellOf(Eigen::Vector2d(-2, 0), &i, &j));
  EXPECT_EQ(g.countOccupied(), 2u);
  // A rotated grid keeps its cells under the rotation.
  OccupancyGrid2D r(4, 4, 0.1, Pose2(1, 1, M_PI / 2), OccupancyGrid2D::kFree);
  ASSERT_TRUE(r.cellOf(r.cellCenter(2, 1), &i, &j));
  EXPECT_EQ(i, 2);
  EXPECT_EQ(j, 1);
  EXPECT_NEAR(r.cellCenter(0, 0).x(), 0.95, 1e-12);
}

TEST(CloudFiles, RoundTripAndLyingHeaders) {
  const std::string d = tempDir();
  std::vector<PointXYZI> pts{{1, 2, 3, 4}, {5, 6, 7, 8}, {-1, -2, -3, 0}};
  writePlyXYZI(d + "/c.ply", pts, "frame map\nsecond line");
  writePcdXYZI(d + "/c.pcd", pts, "frame map");
  const auto ply = readPlyXYZI(d + "/c.ply"), pcd = readPcdXYZI(d + "/c.pcd");
  ASSERT_EQ(ply.size(), 3u);
  ASSERT_EQ(pcd.size(), 3u);
  EXPECT_EQ(ply[2].z, -3.0f);
  EXPECT_EQ(pcd[1].intensity, 8.0f);
  // A header that claims 10^9 points is refused before anything is allocated.
  std::ofstream(d + "/lie.pcd") << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\n"
                                   "COUNT 1 1 1 1\nWIDTH 1000000000\nHEIGHT 1\nPOINTS 1000000000\nDATA binary\n0123";
  EXPECT_TRUE(contains(errorOf([&] { readPcdXYZI(d + "/lie.pcd"); }), "claims 1000000000 points"));
  std::ofstream(d + "/empty.ply");
  EXPECT_TRUE(contains(errorOf([&] { readPlyXYZI(d + "/empty.ply"); }), "empty.ply"));
  std::ofstream(d + "/text.ply") << "hello\nworld\n";
  EXPECT_TRUE(contains(errorOf([&] { readPlyXYZI(d + "/text.ply"); }), "not a PLY file"));
  EXPECT_TRUE(contains(errorOf([&] { readPlyXYZI(d); }), "is a directory"));
}

TEST(CloudFiles, TimeAndRingRoundTripAndForeignLayouts) {
  const std::string d = tempDir();
  CloudFile c;
  c.points = {{1, 2, 3, 4}, {5, 6, 7, 8}};
  c.times = {1700000000.125, 1700000000.25};  // needs double: float would lose the millisecond
  c.rings = {3, 31};
  writeCloudPly(d + "/t.ply", c, "frame map");
  writeCloudPcd(d + "/t.pcd", c, "frame map");
  for (const std::string f : {"/t.ply", "/t.pcd"}) {
    const CloudFile r = readCloudFile(d + f);
    ASSERT_EQ(r.points.size(), 2u) << f;
    ASSERT_EQ(r.times.size(), 2u) << f;
    ASSERT_EQ(r.rings.size(), 2u) << f;
    EXPECT_EQ(r.times[0], 1700000000.125) << f;
    EXPECT_EQ(r.rings[1], 31) << f;
    EXPECT_EQ(r.points[1].intensity, 8.0f) << f;
    EXPECT_EQ(r.fields, (std::vector<std::string>{"x", "y", "z", "intensity", "time", "ring"})) << f;
  }
  // Without intensity, with a uchar one: x y z still read, intensity 0 or converted.
  {
    std::ofstream o(d + "/u.ply", std::ios::binary);
    o << "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
         "property float z\nproperty uchar intensity\nend_header\n";
    const float xyz[3] = {1, 2, 3};
    o.write(reinterpret_cast<const char*>(xyz), 12);
    o.put(static_cast<char>(200));
  }
  const CloudFile u = readCloudFile(d + "/u.ply");
  ASSERT_EQ(u.points.size(), 1u);
  EXPECT_EQ(u.points[0].intensity, 200.0f);
  EXPECT_TRUE(u.times.empty());
  // Other tools' layouts: ASCII PCD with a multi-count field before x y z,
  // big-endian binary PLY with double coordinates.
  std::ofstream(d + "/a.pcd") << "# .PCD v0.7\nVERSION 0.7\nFIELDS normal x y z\nSIZE 4 4 4 4\nTYPE F F F F\n"
                                  "COUNT 3 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n0 0 1 1.5 2.5 3.5\n0 0 1 4 5 6\n";
  const CloudFile a = readCloudFile(d + "/a.pcd");
  ASSERT_EQ(a.points.size(), 2u);
  EXPECT_EQ(a.points[0].x, 1.5f);
  EXPECT_EQ(a.points[1].z, 6.0f);
  std::ofstream(d + "/a_short.pcd") << "# .PCD v0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 2\nDATA ascii\n1 2 3\n";
  EXPECT_TRUE(contains(errorOf([&] { readCloudFile(d + "/a_short.pcd"); }), "truncated ASCII data at point 1"));
  {
    std::ofstream o(d + "/be.ply", std::ios::binary);
    o << "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\n"
         "property double z\nend_header\n";
    for (double v : {1.25, -2.0, 3.0}) {
      char b[8];
      std::memcpy(b, &v, 8);
      std::reverse(b, b + 8);
      o.write(b, 8);
    }
  }
  const CloudFile be = readCloudFile(d + "/be.ply");
  ASSERT_EQ(be.points.size(), 1u);
  EXPECT_EQ(be.points[0].x, 1.25f);
  EXPECT_EQ(be.points[0].y, -2.0f);
  // Truncated (a byte short) and trailing garbage are both named.
  const std::string ply = readFile(d + "/t.ply", "cloud");
  std::ofstream(d + "/short.ply", std::ios::binary) << ply.substr(0, ply.size() - 1);
  EXPECT_TRUE(contains(errorOf([&] { readCloudFile(d + "/short.ply"); }), "truncated"));
  std::ofstream(d + "/long.ply", std::ios::binary) << ply << "xyz";
  EXPECT_TRUE(contains(errorOf([&] { readCloudFile(d + "/long.ply"); }), "3 bytes after"));
  c.rings.pop_back();
  EXPECT_TRUE(contains(errorOf([&] { writeCloudPly(d + "/bad.ply", c, ""); }), "1 rings for 2 points"));
  EXPECT_TRUE(contains(errorOf([&] { readCloudFile(d + "/t.xyz"); }), "unknown cloud format"));
}

TEST(Geometry, OneDefinitionOfEach) {
  EXPECT_DOUBLE_EQ(wrapAngle(M_PI), M_PI);
  EXPECT_NEAR(wrapAngle(-M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrapAngle(3 * M_PI + 0.5), -M_PI + 0.5, 1e-12);
  EXPECT_NEAR(wrapAngle(1e10), std::remainder(1e10, 2 * M_PI), 1e-6);
  EXPECT_DOUBLE_EQ(sinc(0), 1.0);
  EXPECT_NEAR(sinc(0.5), std::sin(0.5) / 0.5, 1e-15);
  const Eigen::Vector3d rpy(0.1, -0.4, 2.9);
  EXPECT_LT((rpyFromRotation(rotationFromRpy(rpy)) - rpy).norm(), 1e-12);
  const Eigen::Vector3d w(0.3, -0.2, 0.1);
  EXPECT_LT((logSO3(expSO3(w)) - w).norm(), 1e-12);
  const Pose2 a(1, 2, 0.5), b(-0.3, 0.4, 3.0);
  const Pose2 r = relative(a, compose(a, b));
  EXPECT_NEAR(r.x, b.x, 1e-12);
  EXPECT_NEAR(r.yaw, wrapAngle(b.yaw), 1e-12);
}
