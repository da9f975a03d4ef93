// World files, mesh building, mesh I/O and the occupancy rasteriser.
#include "robobim/common/robot_model.h"
#include "robobim/sim/mesh.h"
#include "robobim/sim/rasterise.h"
#include "robobim/sim/robot_geometry.h"
#include "robobim/sim/world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

using namespace robobim::sim;
using robobim::OccupancyGrid2D;

namespace {

const std::string kRoot = ROBOBIM_SOURCE_DIR;

std::string tempPath(const std::string& name) {
  return ::testing::TempDir() + "/robobim_sim_" + name;
}

// Brute-force closest hit of a segment with the mesh (independent of the
// simulator's BVH): the reference for geometry checks.
double bruteForceHit(const TriangleMesh& m, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                     double tmax) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d a = m.vertices[t[0]].cast<double>();
    const Eigen::Vector3d e1 = m.vertices[t[1]].cast<double>() - a;
    const Eigen::Vector3d e2 = m.vertices[t[2]].cast<double>() - a;
    const Eigen::Vector3d p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-14) continue;
    const Eigen::Vector3d s = o - a;
    const double u = s.dot(p) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    const double tt = e2.dot(q) / det;
    if (tt > 0 && tt < tmax) best = std::min(best, tt);
  }
  return best;
}

std::string expectThrow(const std::string& yaml) {
  try {
    parseWorld(yaml, "bad.yaml");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no exception for:\n" << yaml;
  return "";
}

const char* kRoomHeader =
    "name: t\n"                                            // line 1
    "ceiling_height: 2.5\n"                                // 2
    "walls:\n"                                             // 3
    "  - {from: [0, 0], to: [4, 0], thickness: 0.2}\n"     // 4
    "  - {from: [4, 0], to: [4, 3], thickness: 0.2}\n"     // 5
    "  - {from: [4, 3], to: [0, 3], thickness: 0.2}\n"     // 6
    "  - {from: [0, 3], to: [0, 0], thickness: 0.2}\n";    // 7

}  // namespace

TEST(SimWorld, ShippedWorldsLoad) {
  const World room = loadWorld(kRoot + "/config/worlds/single_room.yaml");
  EXPECT_EQ(room.name, "single_room");
  EXPECT_EQ(room.walls.size(), 4u);
  EXPECT_EQ(room.openings.size(), 1u);
  EXPECT_EQ(room.boxes.size() + room.cylinders.size(), 2u);
  EXPECT_FALSE(room.route.empty());
  EXPECT_GT(room.mesh.size(), 50u);

  const World iamet = loadWorld(kRoot + "/config/worlds/iamet_2f.yaml");
  EXPECT_EQ(iamet.name, "iamet_2f");
  // Corridor clear length 19.5 m between the end walls' inner faces.
  const auto& s = iamet.walls[0];
  EXPECT_NEAR(s.length() - iamet.walls[2].thickness, 19.5, 1e-9);
  EXPECT_GE(iamet.route.size(), 3u);
  // Ceiling heights between 2.4 and 3.0 m.
  const Eigen::AlignedBox3f b = iamet.mesh.bounds();
  EXPECT_NEAR(b.max().z(), 3.0, 1e-6);
  for (size_t i = 0; i < iamet.mesh.size(); ++i)
    if (iamet.mesh.labels[i] == Surface::Ceiling)
      for (int k = 0; k < 3; ++k) {
        EXPECT_GE(iamet.mesh.vertices[iamet.mesh.triangles[i][k]].z(), 2.4 - 1e-6);
        EXPECT_LE(iamet.mesh.vertices[iamet.mesh.triangles[i][k]].z(), 3.0 + 1e-6);
      }
  // The slit between rooms A and B is narrower than the robot (0.62 m).
  bool slit = false;
  for (const auto& o : iamet.openings) slit = slit || (o.width < 0.62 && o.bottom == 0);
  EXPECT_TRUE(slit);
}

TEST(SimWorld, WallFacesAndOpeningsAreWhereTheFileSays) {
  const World w = loadWorld(kRoot + "/config/worlds/single_room.yaml");
  const double inf = std::numeric_limits<double>::infinity();
  // From the room centre at 1.2 m height: inner faces at x = 0, 6 and y = 0, 5.
  const Eigen::Vector3d c(3.0, 2.0, 1.2);
  EXPECT_NEAR(bruteForceHit(w.mesh, c, Eigen::Vector3d::UnitX(), 50), 3.0, 1e-5);
  EXPECT_NEAR(bruteForceHit(w.mesh, c, -Eigen::Vector3d::UnitY(), 50), 2.0, 1e-5);
  EXPECT_NEAR(bruteForceHit(w.mesh, Eigen::Vector3d(3.0, 1.0, 1.2), Eigen::Vector3d::UnitY(), 50),
              4.0, 1e-5);
  // Floor and ceiling.
  EXPECT_NEAR(bruteForceHit(w.mesh, c, -Eigen::Vector3d::UnitZ(), 50), 1.2, 1e-5);
  EXPECT_NEAR(bruteForceHit(w.mesh, c, Eigen::Vector3d::UnitZ(), 50), 2.6 - 1.2, 1e-5);
  // Through the door (west wall, centre y = 3.5, 0.9 wide, 2.1 high): nothing.
  EXPECT_EQ(bruteForceHit(w.mesh, Eigen::Vector3d(1.0, 3.5, 1.0), -Eigen::Vector3d::UnitX(), 0.9),
            inf);
  // Just beside the door the wall is there (inner face x = 0).
  EXPECT_NEAR(bruteForceHit(w.mesh, Eigen::Vector3d(1.0, 2.9, 1.0), -Eigen::Vector3d::UnitX(), 5),
              1.0, 1e-5);
  // Above the door: the lintel.
  EXPECT_NEAR(bruteForceHit(w.mesh, Eigen::Vector3d(1.0, 3.5, 2.3), -Eigen::Vector3d::UnitX(), 5),
              1.0, 1e-5);
  // Inside the door reveal, looking up at the lintel underside at z = 2.1.
  EXPECT_NEAR(bruteForceHit(w.mesh, Eigen::Vector3d(-0.1, 3.5, 1.0), Eigen::Vector3d::UnitZ(), 5),
              1.1, 1e-5);
  // Table top at z = 0.75 and the column's facets within 1 mm of its radius.
  EXPECT_NEAR(bruteForceHit(w.mesh, Eigen::Vector3d(4.2, 3.6, 2.0), -Eigen::Vector3d::UnitZ(), 5),
              1.25, 1e-5);
  const double col = bruteForceHit(w.mesh, Eigen::Vector3d(1.6, 2.0, 1.0), Eigen::Vector3d::UnitY(), 5);
  EXPECT_NEAR(col, 3.8 - 0.2 - 2.0, 1e-3);
}

TEST(SimWorld, WallAreaWithOpeningMatchesHandCount) {
  const World w = parseWorld(
      "floor: false\nceiling: false\nwalls:\n  - {from: [0, 0], to: [4, 0], thickness: 0.2, "
      "height: 2.5}\nopenings:\n  - {wall: 0, at: 2.0, width: 1.0, bottom: 0.5, top: 2.0}\n"
      "start: {x: 2, y: 1}\n",
      "one_wall.yaml");
  // Two faces (4.2 x 2.5 minus the 1.0 x 1.5 hole), two jambs 0.2 x 1.5,
  // lintel and sill 0.2 x 1.0, two ends 0.2 x 2.5, top 4.2 x 0.2.
  const double expected = 2 * (4.2 * 2.5 - 1.5) + 2 * 0.3 + 2 * 0.2 + 2 * 0.5 + 0.84;
  EXPECT_NEAR(w.mesh.area(), expected, 1e-4);
  for (size_t i = 0; i < w.mesh.size(); ++i) EXPECT_EQ(w.mesh.labels[i], Surface::Wall);
}

TEST(SimWorld, CeilingRegionsStepWithClosingFaces) {
  const World w = parseWorld(
      "ceiling_height: 3.0\nwalls:\n  - {from: [0, 0], to: [10, 0]}\n  - {from: [0, 4], to: [10, 4]}\n"
      "ceilings:\n  - {min: [0, 0], max: [5, 4], height: 2.4}\nstart: {x: 1, y: 2}\n",
      "ceil.yaml");
  EXPECT_NEAR(bruteForceHit(w.mesh, Eigen::Vector3d(2, 2, 1), Eigen::Vector3d::UnitZ(), 10), 1.4, 1e-5);
  EXPECT_NEAR(bruteForceHit(w.mesh, Eigen::Vector3d(7, 2, 1), Eigen::Vector3d::UnitZ(), 10), 2.0, 1e-5);
  // Looking west just below the high ceiling hits the step face at x = 5.
  EXPECT_NEAR(bruteForceHit(w.mesh, Eigen::Vector3d(7, 2, 2.7), -Eigen::Vector3d::UnitX(), 10), 2.0, 1e-5);
}

TEST(SimWorld, BadWorldsNameFileLineAndEntry) {
  const std::string h = kRoomHeader;
  const std::string start = "start: {x: 2, y: 1.5}\n";
  std::string e;

  e = expectThrow(h + "colour: red\n" + start);
  EXPECT_NE(e.find("bad.yaml:8:"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key 'colour'"), std::string::npos) << e;

  e = expectThrow("walls:\n  - {from: [0, 0], to: [4, 0], thikness: 0.2}\n" + start);
  EXPECT_NE(e.find("bad.yaml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("walls[0]"), std::string::npos) << e;
  EXPECT_NE(e.find("thikness"), std::string::npos) << e;

  e = expectThrow(h + "  - {from: [1, 1], to: [1, 1]}\n" + start);
  EXPECT_NE(e.find("bad.yaml:8:"), std::string::npos) << e;
  EXPECT_NE(e.find("walls[4]"), std::string::npos) << e;
  EXPECT_NE(e.find("zero length"), std::string::npos) << e;

  e = expectThrow(h + "openings:\n  - {wall: 1, at: 1.5, width: 3.5}\n" + start);
  EXPECT_NE(e.find("bad.yaml:9:"), std::string::npos) << e;
  EXPECT_NE(e.find("openings[0]"), std::string::npos) << e;
  EXPECT_NE(e.find("wider than its wall 1"), std::string::npos) << e;

  e = expectThrow(h + "openings:\n  - {wall: 0, at: 0.2, width: 1.0}\n" + start);
  EXPECT_NE(e.find("bad.yaml:9:"), std::string::npos) << e;
  EXPECT_NE(e.find("outside its wall 0"), std::string::npos) << e;

  e = expectThrow(h + "openings:\n  - {wall: 0, at: 3.8, width: 1.0}\n" + start);
  EXPECT_NE(e.find("outside its wall 0"), std::string::npos) << e;

  e = expectThrow(h + "openings:\n  - {wall: 7, at: 1, width: 0.5}\n" + start);
  EXPECT_NE(e.find("not a wall index"), std::string::npos) << e;

  e = expectThrow(h + "openings:\n  - {wall: 0, at: 1.5, width: 1}\n  - {wall: 0, at: 2.2, width: 1}\n" + start);
  EXPECT_NE(e.find("bad.yaml:10:"), std::string::npos) << e;
  EXPECT_NE(e.find("overlaps"), std::string::npos) << e;

  e = expectThrow(h + "openings:\n  - {wall: 0, at: 2, width: 1, top: 2.8}\n" + start);
  EXPECT_NE(e.find("above the wall's height"), std::string::npos) << e;

  e = expectThrow(h + "obstacles:\n  - {box: {center: [2, 1.5, 0.4], size: [1, 1, 0.8]}}\n"
                      "start: {x: 2.2, y: 1.4}\n");
  EXPECT_NE(e.find("bad.yaml:10:"), std::string::npos) << e;
  EXPECT_NE(e.find("start"), std::string::npos) << e;
  EXPECT_NE(e.find("inside an obstacle"), std::string::npos) << e;

  e = expectThrow(h + "obstacles:\n  - {cylinder: {center: [2, 1.5], radius: 0.3}}\n"
                      "start: {x: 2.1, y: 1.6}\n");
  EXPECT_NE(e.find("inside an obstacle"), std::string::npos) << e;

  e = expectThrow(h + "start: {x: 4.05, y: 1.5}\n");  // inside the east wall
  EXPECT_NE(e.find("bad.yaml:8:"), std::string::npos) << e;
  EXPECT_NE(e.find("inside an obstacle or a wall"), std::string::npos) << e;

  e = expectThrow(h + start + "route: [[1, 1], [0.0, 2]]\n");
  EXPECT_NE(e.find("route[1]"), std::string::npos) << e;

  e = expectThrow(h);
  EXPECT_NE(e.find("missing key 'start'"), std::string::npos) << e;

  e = expectThrow(h + "obstacles:\n  - {box: {center: [2, 1], size: [1, 1, 1]}}\n" + start);
  EXPECT_NE(e.find("obstacles[0].box.center"), std::string::npos) << e;
  EXPECT_NE(e.find("list of 3 numbers"), std::string::npos) << e;

  e = expectThrow(h + "obstacles:\n  - {sphere: {center: [2, 1, 1]}}\n" + start);
  EXPECT_NE(e.find("unknown key 'sphere'"), std::string::npos) << e;

  e = expectThrow("walls:\n  - {from: [0, 0], to: [4, zero]}\n" + start);
  EXPECT_NE(e.find("'zero' is not a number"), std::string::npos) << e;

  e = expectThrow("walls: [\n  {from: [0, 0]\n");
  EXPECT_NE(e.find("YAML syntax"), std::string::npos) << e;

  try {
    loadWorld("/nonexistent/world.yaml");
    ADD_FAILURE() << "no exception for a missing file";
  } catch (const std::runtime_error& ex) {
    EXPECT_NE(std::string(ex.what()).find("/nonexistent/world.yaml"), std::string::npos);
  }
}

TEST(SimMesh, PlyRoundTripBinaryAndAscii) {
  const World w = loadWorld(kRoot + "/config/worlds/single_room.yaml");
  for (bool binary : {true, false}) {
    const std::string p = tempPath(binary ? "b.ply" : "a.ply");
    writePly(w.mesh, p, binary);
    const TriangleMesh r = readPly(p);
    ASSERT_EQ(r.triangles.size(), w.mesh.triangles.size());
    ASSERT_EQ(r.vertices.size(), w.mesh.vertices.size());
    for (size_t i = 0; i < r.vertices.size(); ++i)
      EXPECT_LE((r.vertices[i] - w.mesh.vertices[i]).norm(), binary ? 0.f : 1e-6f);
    EXPECT_NEAR(r.area(), w.mesh.area(), 1e-3);
    std::remove(p.c_str());
  }
}

TEST(SimMesh, ReadsObjStlAndBigEndianPly) {
  // A unit square as an OBJ quad with negative (relative) indices.
  const std::string obj = tempPath("q.obj");
  std::ofstream(obj) << "# quad\no q\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\n"
                        "f -4//1 -3//1 -2//1 -1//1\n";
  TriangleMesh m = readObj(obj);
  EXPECT_EQ(m.triangles.size(), 2u);
  EXPECT_NEAR(m.area(), 1.0, 1e-9);

  const std::string stl_a = tempPath("t.stl");
  std::ofstream(stl_a) << "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 2 0 0\n"
                          "vertex 0 2 0\nendloop\nendfacet\nendsolid t\n";
  m = readStl(stl_a);
  EXPECT_EQ(m.triangles.size(), 1u);
  EXPECT_NEAR(m.area(), 2.0, 1e-9);

  // Binary STL whose header starts with "solid" (common in the wild).
  const std::string stl_b = tempPath("b.stl");
  {
    std::ofstream out(stl_b, std::ios::binary);
    char header[80] = {};
    std::strcpy(header, "solid but binary");
    out.write(header, 80);
    const uint32_t n = 1;
    out.write(reinterpret_cast<const char*>(&n), 4);
    const float tri[12] = {0, 0, 1, 0, 0, 0, 3, 0, 0, 0, 3, 0};
    out.write(reinterpret_cast<const char*>(tri), 48);
    const uint16_t attr = 0;
    out.write(reinterpret_cast<const char*>(&attr), 2);
  }
  m = readStl(stl_b);
  EXPECT_EQ(m.triangles.size(), 1u);
  EXPECT_NEAR(m.area(), 4.5, 1e-9);

  // Big-endian binary PLY with double vertices and an extra property.
  const std::string ply = tempPath("be.ply");
  {
    std::ofstream out(ply, std::ios::binary);
    out << "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\n"
           "property double y\nproperty double z\nproperty uchar red\nelement face 1\n"
           "property list uchar uint vertex_indices\nend_header\n";
    auto be = [&](const void* p, size_t n) {
      const char* c = static_cast<const char*>(p);
      for (size_t i = 0; i < n; ++i) out.put(c[n - 1 - i]);
    };
    const double v[9] = {0, 0, 0, 4, 0, 0, 0, 1, 0};
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) be(&v[3 * i + k], 8);
      out.put(static_cast<char>(200));
    }
    out.put(3);
    for (uint32_t i = 0; i < 3; ++i) be(&i, 4);
  }
  m = readPly(ply);
  EXPECT_EQ(m.triangles.size(), 1u);
  EXPECT_NEAR(m.area(), 2.0, 1e-9);

  // A mesh file is a world by itself; unknown extensions are refused.
  const World w = loadWorld(obj);
  EXPECT_EQ(w.mesh.triangles.size(), 2u);
  EXPECT_THROW(loadWorld(tempPath("x.dae")), std::runtime_error);
  for (const auto& p : {obj, stl_a, stl_b, ply}) std::remove(p.c_str());
}

TEST(SimMesh, CorruptMeshFilesAreRefusedWithReason) {
  const std::string p = tempPath("trunc.ply");
  std::ofstream(p, std::ios::binary) << "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
                                        "property float x\nproperty float y\nproperty float z\n"
                                        "end_header\n\x01\x02";
  try {
    readPly(p);
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  const std::string o = tempPath("bad.obj");
  std::ofstream(o) << "v 0 0 0\nv 1 0 0\nf 1 2 3\n";
  try {
    readObj(o);
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":3:"), std::string::npos) << e.what();
  }
  std::remove(p.c_str());
  std::remove(o.c_str());
}

TEST(SimGrid, SingleRoomInMapFrame) {
  const World w = loadWorld(kRoot + "/config/worlds/single_room.yaml");
  RasterOptions opt;
  opt.resolution = 0.05;
  opt.z_max = 1.3;
  const OccupancyGrid2D g = rasteriseWorld(w, w.mapFromWorld(), opt);
  // The map frame is the start pose (1, 1, 0): world (x, y) -> map (x-1, y-1).
  auto occ = [&](double wx, double wy) {
    int ix, iy;
    EXPECT_TRUE(g.cellOf(Eigen::Vector2d(wx - 1.0, wy - 1.0), &ix, &iy));
    return g.at(ix, iy) == OccupancyGrid2D::kOccupied;
  };
  EXPECT_FALSE(occ(3.0, 2.0));   // room centre
  EXPECT_FALSE(occ(1.0, 1.0));   // start
  EXPECT_TRUE(occ(6.1, 2.0));    // east wall
  EXPECT_TRUE(occ(3.0, -0.05));  // south wall
  EXPECT_TRUE(occ(4.2, 3.6));    // table (0.75 m high)
  EXPECT_TRUE(occ(1.6, 3.8));    // column
  EXPECT_FALSE(occ(-0.1, 3.5));  // in the door
  EXPECT_TRUE(occ(-0.1, 2.9));   // beside the door
  // The floor and the ceiling do not block.
  EXPECT_FALSE(occ(5.5, 4.5));
  // A wall is never leaky: every row between y = 0.2 and 4.8 has an occupied
  // cell at the east wall.
  for (double y = 0.2; y < 4.8; y += 0.05) EXPECT_TRUE(occ(6.05, y)) << y;
}

TEST(SimGrid, RotatedStartRotatesTheGrid) {
  const World w = parseWorld(
      "walls:\n  - {from: [0, 3], to: [10, 3], thickness: 0.2}\nstart: {x: 2, y: 1, yaw: 90}\n",
      "rot.yaml");
  RasterOptions opt;
  opt.resolution = 0.1;
  const OccupancyGrid2D g = rasteriseWorld(w, w.mapFromWorld(), opt);
  // The wall at world y = 3 lies 2 m ahead of the robot: map x = 2, running along map y.
  int ix, iy;
  ASSERT_TRUE(g.cellOf(Eigen::Vector2d(2.0, -4.0), &ix, &iy));
  EXPECT_EQ(g.at(ix, iy), OccupancyGrid2D::kOccupied);
  ASSERT_TRUE(g.cellOf(Eigen::Vector2d(1.5, -4.0), &ix, &iy));
  EXPECT_EQ(g.at(ix, iy), OccupancyGrid2D::kFree);
}

TEST(SimGrid, MapServerFilesAreReadable) {
  const World w = loadWorld(kRoot + "/config/worlds/single_room.yaml");
  RasterOptions opt;
  opt.resolution = 0.1;
  const OccupancyGrid2D g = rasteriseWorld(w, w.mapFromWorld(), opt);
  const std::string prefix = tempPath("grid");
  writeMapServer(g, prefix);
  std::ifstream pgm(prefix + ".pgm", std::ios::binary);
  std::string magic, comment;
  int width, height, maxval;
  pgm >> magic;
  pgm.get();
  std::getline(pgm, comment);
  pgm >> width >> height >> maxval;
  pgm.get();
  EXPECT_EQ(magic, "P5");
  EXPECT_EQ(width, g.width);
  EXPECT_EQ(height, g.height);
  std::vector<unsigned char> px(static_cast<size_t>(width) * height);
  pgm.read(reinterpret_cast<char*>(px.data()), px.size());
  ASSERT_TRUE(pgm.good());
  // Top PGM row is the highest y.
  for (int iy = 0; iy < g.height; ++iy)
    for (int ix = 0; ix < g.width; ++ix) {
      const unsigned char v = px[static_cast<size_t>(g.height - 1 - iy) * width + ix];
      EXPECT_EQ(v == 0, g.at(ix, iy) == OccupancyGrid2D::kOccupied);
    }
  std::ifstream yaml(prefix + ".yaml");
  std::stringstream ss;
  ss << yaml.rdbuf();
  EXPECT_NE(ss.str().find("resolution: 0.1"), std::string::npos);
  EXPECT_NE(ss.str().find("image: robobim_sim_grid.pgm"), std::string::npos);
  std::remove((prefix + ".pgm").c_str());
  std::remove((prefix + ".yaml").c_str());
}

TEST(SimGrid, RobotHeightAndChassisShapesFromTheUrdf) {
  const robobim::RobotModel model = robobim::RobotModel::loadDefault(kRoot);
  const double h = robotHeight(model);
  // The VLP-32C housing (r 0.0515, half height 0.0435, centre 0.0142 below
  // the gimbal axis at 1.27 m) reaches highest when tilted:
  // 1.27 + max over angle of (0.0435 - 0.0142) cos a + 0.0515 sin a.
  EXPECT_NEAR(h, 1.27 + std::hypot(0.0435 - 0.0142, 0.0515), 1e-5);  // sampled at 0.5 deg
  const auto shapes = chassisCollisionShapes(model);
  bool chassis = false, wheel = false;
  for (const auto& s : shapes) {
    chassis = chassis || s.shape.link == "chassis_link";
    wheel = wheel || s.shape.link.find("wheel") != std::string::npos;
  }
  EXPECT_TRUE(chassis);
  EXPECT_FALSE(wheel);
}
