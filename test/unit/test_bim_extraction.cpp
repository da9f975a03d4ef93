// bim core: plane segmentation on synthetic walls with noise and clutter,
// face pairing into walls, hole vs occlusion, opening sizes, columns, the run
// folder readers. Scenes are ray cast (bim_test_util.h), so occlusions are real.
#include <gtest/gtest.h>

#include "bim_test_util.h"
#include "robobim/bim/model.h"
#include "robobim/bim/run_io.h"
#include "robobim/common/cloud_io.h"
#include "robobim/common/file_io.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <random>

using namespace robobim::bim;
using robobim::bim::test::Scan;
using robobim::bim::test::Scene;

namespace {

// A 6 x 5 m room (clear faces x 0..6, y 0..5), walls 0.2 m thick outside,
// ceiling 2.6 m; north wall (y 5.0 .. 5.2) with a door (x 2.0 .. 2.9, up to
// 2.1 m) and a window (x 4.0 .. 5.2, sill 0.9, head 2.1); a cabinet in front
// of the south wall (x 1 .. 2, 1.9 m tall); a column (r 0.2 at (4.5, 3.5)).
Scene room(bool cabinet = true, bool column = true) {
  Scene s;
  s.wallX(-0.2, 6.2, -0.2, 0.2, 2.6);
  s.wallX(-0.2, 6.2, 5.0, 0.2, 2.6, {{2.0, 2.9, 0.0, 2.1}, {4.0, 5.2, 0.9, 2.1}});
  s.wallY(0.0, 5.0, -0.2, 0.2, 2.6);
  s.wallY(0.0, 5.0, 6.0, 0.2, 2.6);
  s.add({-0.2, -0.2, -0.1}, {6.2, 5.2, 0.0});  // floor
  s.add({-0.2, -0.2, 2.6}, {6.2, 5.2, 2.7});   // ceiling
  if (cabinet) s.add({1.0, 0.05, 0.0}, {2.0, 0.6, 1.9});
  if (column) s.cylinder({4.5, 3.5}, 0.2, 0.0, 2.6);
  s.add({0.6, 3.0, 0.0}, {1.6, 3.6, 0.75});  // a table
  return s;
}

std::vector<Eigen::Vector3d> roomPath() {
  std::vector<Eigen::Vector3d> p;
  for (double x = 0.8; x <= 5.3; x += 0.5) p.emplace_back(x, 2.0, 1.27);
  p.emplace_back(3.0, 3.8, 1.27);
  p.emplace_back(1.5, 4.2, 1.27);
  return p;
}

const Scan& roomScan() {
  static const Scan s = robobim::bim::test::scanScene(room(), roomPath());
  if (const char* dump = std::getenv("BIM_TEST_DUMP_CLOUD")) {  // for tuning: the scan as a PLY
    robobim::CloudFile f;
    for (const auto& p : s.points) f.points.push_back({p.x(), p.y(), p.z(), 0.0f});
    f.times = s.times;
    robobim::writeCloudPly(dump, f, "bim test room scan");
  }
  return s;
}

const WallFace* faceWithNormal(const Model& m, const Eigen::Vector2d& n, double d, double tol = 0.02) {
  for (const auto& f : m.faces)
    if (f.normal.dot(n) > 0.999 && std::abs(f.d - d) < tol) return &f;
  return nullptr;
}

const Wall* wallAlong(const Model& m, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double tol = 0.05) {
  for (const auto& w : m.walls) {
    if (((w.start - a).norm() < tol && (w.end - b).norm() < tol) || ((w.start - b).norm() < tol && (w.end - a).norm() < tol))
      return &w;
  }
  return nullptr;
}

}  // namespace

TEST(BimSegmentation, FindsTheWallPlanesDespiteNoiseAndClutter) {
  const Scan& s = roomScan();
  std::vector<Eigen::Vector3f> pts = s.points;
  // clutter: random points in the room's volume
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> ux(0.2f, 5.8f), uy(0.2f, 4.8f), uz(0.1f, 2.5f);
  for (int i = 0; i < 3000; ++i) pts.emplace_back(ux(rng), uy(rng), uz(rng));
  const auto segs = segmentPlanes(pts, BimParams());
  // The four inner wall faces x = 0, x = 6, y = 0, y = 5, the floor and the ceiling.
  struct Want {
    Eigen::Vector3d n;
    double d;
  };
  const std::vector<Want> want = {{{1, 0, 0}, 0.0}, {{1, 0, 0}, 6.0}, {{0, 1, 0}, 0.0},
                                  {{0, 1, 0}, 5.0}, {{0, 0, 1}, 0.0}, {{0, 0, 1}, 2.6}};
  for (const Want& w : want) {
    double best = 1e9;
    size_t n = 0;
    for (const auto& seg : segs) {
      const double sgn = seg.normal.dot(w.n) < 0 ? -1 : 1;
      if (std::abs(seg.normal.dot(w.n)) < 0.9995) continue;
      const double err = std::abs(sgn * seg.d - w.d);
      if (err < best) best = err, n = seg.indices.size();
    }
    EXPECT_LT(best, 0.003) << "plane n " << w.n.transpose() << " d " << w.d;
    EXPECT_GT(n, 2000u) << "plane n " << w.n.transpose() << " d " << w.d;
  }
}

TEST(BimModel, RoomWallsSlabsOpeningsColumn) {
  const Scan& s = roomScan();
  const Model m = extractModel(s.points, s.times, s.path, BimParams());
  EXPECT_NEAR(m.floor_z, 0.0, 0.005);
  int ceilings = 0;
  for (const auto& slab : m.slabs)
    if (slab.kind == "ceiling") {
      ++ceilings;
      EXPECT_NEAR(slab.height, 2.6, 0.005);
    }
  EXPECT_EQ(ceilings, 1);
  // four exterior walls, each seen from inside only: default thickness, centre
  // lines 0.1 m behind the faces, ends joined at the corners
  ASSERT_EQ(m.walls.size(), 4u);
  const Wall* south = wallAlong(m, {-0.1, -0.1}, {6.1, -0.1});
  const Wall* north = wallAlong(m, {-0.1, 5.1}, {6.1, 5.1});
  const Wall* west = wallAlong(m, {-0.1, -0.1}, {-0.1, 5.1});
  const Wall* east = wallAlong(m, {6.1, -0.1}, {6.1, 5.1});
  ASSERT_TRUE(south && north && west && east);
  for (const Wall* w : {south, north, west, east}) {
    EXPECT_TRUE(w->one_sided);
    EXPECT_TRUE(w->start_joined && w->end_joined);
    EXPECT_NEAR(w->thickness, 0.2, 1e-9);
  }
  EXPECT_NEAR(south->length(), 6.2, 0.01);
  EXPECT_NEAR(west->length(), 5.2, 0.01);
  // The cabinet hides part of the south wall: an occlusion, not an opening.
  EXPECT_TRUE(south->openings.empty()) << south->openings.size() << " openings, first at "
                                       << (south->openings.empty() ? 0 : south->openings[0].center.x());
  if (const char* dump = std::getenv("BIM_TEST_DUMP")) robobim::writeFileAtomic(dump, modelJson(m, BimParams(), "synthetic"));
  ASSERT_EQ(north->openings.size(), 2u);
  const Opening *door = nullptr, *window = nullptr;
  for (const auto& o : north->openings) (o.kind == "door" ? door : window) = &o;
  ASSERT_TRUE(door && window);
  EXPECT_NEAR(door->center.x(), 2.45, 0.02);
  EXPECT_NEAR(door->width, 0.9, 0.02);
  EXPECT_NEAR(door->bottom, 0.0, 1e-9);
  EXPECT_NEAR(door->top, 2.1, 0.02);
  EXPECT_NEAR(window->center.x(), 4.6, 0.02);
  EXPECT_NEAR(window->width, 1.2, 0.02);
  EXPECT_NEAR(window->bottom, 0.9, 0.02);
  EXPECT_NEAR(window->top, 2.1, 0.02);
  // The column, not the table nor the cabinet.
  ASSERT_EQ(m.columns.size(), 1u);
  EXPECT_EQ(m.columns[0].shape, "cylinder");
  EXPECT_NEAR(m.columns[0].center.x(), 4.5, 0.02);
  EXPECT_NEAR(m.columns[0].center.y(), 3.5, 0.02);
  EXPECT_NEAR(m.columns[0].radius, 0.2, 0.02);
  const std::string json = modelJson(m, BimParams(), "synthetic");
  if (const char* dump = std::getenv("BIM_TEST_DUMP")) robobim::writeFileAtomic(dump, json);
  EXPECT_NE(json.find("\"kind\": \"door\""), std::string::npos);
  EXPECT_NE(json.find("\"shape\": \"cylinder\""), std::string::npos);
}

// The same empty face region is an occlusion while the cabinet's points are
// in the cloud (its rays are blocked) and a hole once they are gone (nothing
// blocks the line of sight, and the face has no points there).
TEST(BimOpenings, HoleVersusOcclusion) {
  const Scan& s = roomScan();
  const Model m = extractModel(s.points, s.times, s.path, BimParams());
  const WallFace* south = faceWithNormal(m, {0, 1}, 0.0);
  ASSERT_TRUE(south);
  SensorPath path;
  for (const auto& p : s.path.positions) path.positions.push_back(p);
  {
    VisibilityMap vis(s.points, 0.05);
    EXPECT_TRUE(findOpenings(s.points, *south, path, vis, 0.0, BimParams()).empty());
  }
  // the cabinet's points moved far away (the face's point indices stay valid)
  std::vector<Eigen::Vector3f> without = s.points;
  for (auto& p : without)
    if (p.x() > 0.95f && p.x() < 2.05f && p.y() > 0.03f && p.y() < 0.65f && p.z() < 1.95f) p = {100, 100, 100};
  VisibilityMap vis(without, 0.05);
  const auto holes = findOpenings(without, *south, path, vis, 0.0, BimParams());
  for (const auto& h : holes)
    std::cerr << "hole " << h.kind << " at " << h.center.transpose() << " w " << h.width << " " << h.bottom << ".." << h.top << "\n";
  ASSERT_EQ(holes.size(), 1u);
  EXPECT_NEAR(holes[0].center.x(), 1.5, 0.1);
  EXPECT_EQ(holes[0].kind, "door");  // reaches the floor
}

// Two rooms with a 0.15 m partition (door in it): the partition is seen from
// both sides and becomes one wall with its measured thickness.
TEST(BimWalls, PairsTheTwoFacesOfAPartition) {
  Scene sc;
  sc.wallX(-0.2, 8.2, -0.2, 0.2, 2.8);
  sc.wallX(-0.2, 8.2, 4.0, 0.2, 2.8);
  sc.wallY(0.0, 4.0, -0.2, 0.2, 2.8);
  sc.wallY(0.0, 4.0, 8.0, 0.2, 2.8);
  // partition x 3.925 .. 4.075 with a door y 1.5 .. 2.4
  sc.add({3.925, 0.0, 0.0}, {4.075, 1.5, 2.8});
  sc.add({3.925, 2.4, 0.0}, {4.075, 4.0, 2.8});
  sc.add({3.925, 1.5, 2.1}, {4.075, 2.4, 2.8});
  sc.add({-0.2, -0.2, -0.1}, {8.2, 4.2, 0.0});
  sc.add({-0.2, -0.2, 2.8}, {8.2, 4.2, 2.9});
  std::vector<Eigen::Vector3d> path;
  for (double x = 1.0; x <= 7.0; x += 0.5) path.emplace_back(x, 1.95, 1.27);
  const Scan s = robobim::bim::test::scanScene(sc, path, 0.6);
  const Model m = extractModel(s.points, s.times, s.path, BimParams());
  const Wall* part = nullptr;
  for (const auto& w : m.walls)
    if (!w.one_sided) part = &w;
  ASSERT_TRUE(part) << m.walls.size() << " walls, none paired";
  EXPECT_NEAR(part->thickness, 0.15, 0.01);
  EXPECT_NEAR(0.5 * (part->start.x() + part->end.x()), 4.0, 0.005);
  EXPECT_NEAR(std::min(part->start.y(), part->end.y()), -0.1, 0.02);  // joined to the outer walls' centre lines
  EXPECT_NEAR(std::max(part->start.y(), part->end.y()), 4.1, 0.02);
  ASSERT_EQ(part->openings.size(), 1u);
  EXPECT_EQ(part->openings[0].kind, "door");
  EXPECT_NEAR(part->openings[0].width, 0.9, 0.02);
  EXPECT_NEAR(part->openings[0].center.y(), 1.95, 0.02);
  int paired = 0;
  for (const auto& w : m.walls) paired += !w.one_sided;
  EXPECT_EQ(paired, 1);
  EXPECT_EQ(m.walls.size(), 5u);
}

// pairFaces on its own: anti-parallel faces 0.05..0.5 m apart that overlap
// pair; too far apart, facing each other (a corridor) or not overlapping, not.
TEST(BimWalls, PairingRules) {
  auto face = [](Eigen::Vector2d n, double d, double u0, double u1) {
    WallFace f;
    f.normal = n, f.d = d, f.u_min = u0, f.u_max = u1, f.z_min = 0, f.z_max = 2.5, f.points = 1000;
    return f;
  };
  BimParams p;
  // wall between y = 0 (face normal -y) and y = 0.12 (normal +y): d = n . p
  std::vector<WallFace> f = {face({0, -1}, 0.0, -5, 0), face({0, 1}, 0.12, 0, 5)};
  auto w = pairFaces(f, 0.0, p);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NEAR(w[0].thickness, 0.12, 1e-9);
  EXPECT_NEAR(w[0].start.y(), 0.06, 1e-9);
  EXPECT_FALSE(w[0].one_sided);
  // 0.6 m apart: two one-sided walls
  f = {face({0, -1}, 0.0, -5, 0), face({0, 1}, 0.6, 0, 5)};
  w = pairFaces(f, 0.0, p);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_TRUE(w[0].one_sided && w[1].one_sided);
  // facing each other (normals toward each other: a 0.3 m gap, not a wall)
  f = {face({0, 1}, 0.0, 0, 5), face({0, -1}, -0.3, -5, 0)};
  w = pairFaces(f, 0.0, p);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_TRUE(w[0].one_sided && w[1].one_sided);
  // no overlap along the wall
  f = {face({0, -1}, 0.0, -5, -3), face({0, 1}, 0.12, 0, 2)};
  EXPECT_EQ(pairFaces(f, 0.0, p).size(), 2u);
}

TEST(BimRunIo, ReadsTimeAndRefusesTruncatedClouds) {
  const std::string path = (::testing::TempDir().empty() ? std::string("/tmp/") : ::testing::TempDir()) + "bim_io.ply";
  std::string head = "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                     "property float z\nproperty float intensity\nproperty double time\nend_header\n";
  std::string body;
  for (int i = 0; i < 2; ++i) {
    const float v[4] = {1.0f + i, 2.0f, 3.0f, 10.0f};
    const double t = 100.5 + i;
    body.append(reinterpret_cast<const char*>(v), 16);
    body.append(reinterpret_cast<const char*>(&t), 8);
  }
  robobim::writeFileAtomic(path, head + body);
  const RunCloud c = readRunCloud(path);
  ASSERT_EQ(c.points.size(), 2u);
  ASSERT_EQ(c.times.size(), 2u);
  EXPECT_FLOAT_EQ(c.points[1].x(), 2.0f);
  EXPECT_DOUBLE_EQ(c.times[1], 101.5);
  robobim::writeFileAtomic(path, head + body.substr(0, 30));
  try {
    readRunCloud(path);
    FAIL() << "truncated cloud accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}
