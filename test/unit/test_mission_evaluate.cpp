// `robobim evaluate` on a synthetic cloud sampled from config/worlds/
// single_room.yaml with a known error: Gaussian noise along the surface
// normal (accuracy), a removed patch (completeness), a 0.1 % scale
// (measurements), an unknown strip in the 2D map (explored share), and the
// readers of the run folder's files.
#include <gtest/gtest.h>

#include "robobim/common/file_io.h"
#include "robobim/mission/evaluation.h"
#include "robobim/sim/rasterise.h"
#include "robobim/sim/world.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

using namespace robobim;
using namespace robobim::mission;

namespace {

const std::string kWorld = std::string(ROBOBIM_SOURCE_DIR) + "/config/worlds/single_room.yaml";

// Area-uniform random points on every triangle (map frame), offset along the
// normal by N(0, sigma).
std::vector<Eigen::Vector3f> sampleWorld(const sim::World& w, double density, double sigma, unsigned seed) {
  sim::TriangleMesh m = w.mesh;
  m.transform(w.mapFromWorld());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::normal_distribution<double> N(0, sigma);
  std::vector<Eigen::Vector3f> out;
  for (size_t t = 0; t < m.size(); ++t) {
    const Eigen::Vector3d a = m.vertices[m.triangles[t][0]].cast<double>(), b = m.vertices[m.triangles[t][1]].cast<double>(),
                          c = m.vertices[m.triangles[t][2]].cast<double>();
    const Eigen::Vector3d cr = (b - a).cross(c - a);
    const double area = 0.5 * cr.norm();
    if (area < 1e-9) continue;
    const Eigen::Vector3d n = cr.normalized();
    const double expect = area * density;
    int k = static_cast<int>(expect);
    if (U(rng) < expect - k) ++k;
    for (int i = 0; i < k; ++i) {
      double u = U(rng), v = U(rng);
      if (u + v > 1) u = 1 - u, v = 1 - v;
      const Eigen::Vector3d p = a + u * (b - a) + v * (c - a) + N(rng) * n;
      out.push_back(p.cast<float>());
    }
  }
  return out;
}

// Viewpoints 1 m apart (the tool: 0.5 m): the room is convex but for a
// column and a table, and four times fewer viewpoints are four times fewer
// rays for the surfaces nothing sees (the walls' outer faces), which keeps
// this file in seconds.
EvaluationConfig config() {
  EvaluationConfig c;
  c.lidar_height = 1.0;
  c.robot_radius = 0.36;
  c.viewpoint_spacing = 1.0;
  return c;
}

// The cloud and, evaluated once for the tests that share it, the unchanged
// cloud with the world's own 2D map.
struct Fixture {
  sim::World world = sim::loadWorld(kWorld);
  std::vector<Eigen::Vector3f> cloud = sampleWorld(world, 6000, 0.005, 1);
  OccupancyGrid2D map = sim::rasteriseWorld(world, world.mapFromWorld(), sim::RasterOptions());
  EvaluationResult base = evaluate(world, cloud, map);
  static EvaluationResult evaluate(const sim::World& w, const std::vector<Eigen::Vector3f>& cloud,
                                   const OccupancyGrid2D& map) {
    EvaluationInputs in;
    in.cloud = cloud;
    in.has_map = true;
    in.map = map;
    return evaluateRun(in, w, config());
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

}  // namespace

TEST(MissionEvaluate, AccuracyOfAKnownNoise) {
  const Fixture& f = fixture();
  const EvaluationResult& r = f.base;
  EXPECT_EQ(r.points, f.cloud.size());
  EXPECT_EQ(r.outliers, 0u);
  // |N(0, 5 mm)|: median 0.674 sigma = 3.37 mm, p95 1.96 sigma = 9.8 mm (a little less near edges).
  EXPECT_NEAR(r.accuracy_median, 0.6745 * 0.005, 0.0003);
  EXPECT_NEAR(r.accuracy_p95, 1.96 * 0.005, 0.0006);
  // Completeness of a dense cloud on every surface: all of the observable area.
  EXPECT_GT(r.completeness, 0.995) << r.table();
  // Observable: the room's inner faces (not the walls' outer faces nor their tops).
  EXPECT_GT(r.wall.observable_area, 45.0);
  EXPECT_LT(r.wall.observable_area, 62.0);
  EXPECT_GT(r.floor.observable_area, 25.0);
  EXPECT_LT(r.floor.observable_area, 31.0);
  EXPECT_GT(r.ceiling.observable_area, 25.0);
  EXPECT_LT(r.ceiling.observable_area, 31.0);
  std::cerr << r.table();
}

TEST(MissionEvaluate, CompletenessSeesAMissingPatch) {
  const Fixture& f = fixture();
  const EvaluationResult& r0 = f.base;
  // Remove a 1 x 1 m patch of the east wall's inner face (world x = 6, y 1..2, z 1..2).
  EvaluationInputs holed;
  const Eigen::Isometry3d m = f.world.mapFromWorld();
  for (const auto& p : f.cloud) {
    const Eigen::Vector3d w = m.inverse() * p.cast<double>();
    if (std::abs(w.x() - 6.0) < 0.05 && w.y() > 1.0 && w.y() < 2.0 && w.z() > 1.0 && w.z() < 2.0) continue;
    holed.cloud.push_back(p);
  }
  ASSERT_LT(holed.cloud.size(), f.cloud.size());
  const EvaluationResult r1 = evaluateRun(holed, f.world, config());
  const double lost = r0.total.covered_area - r1.total.covered_area;
  // The patch less the 2 cm rim its neighbours still cover: (1 - 0.04)^2 = 0.92 m^2.
  EXPECT_NEAR(lost, 0.92, 0.05);
  EXPECT_NEAR(r0.wall.covered_area - r1.wall.covered_area, lost, 1e-6);  // on the wall only
  EXPECT_NEAR(r1.completeness, r0.completeness - lost / r0.total.observable_area, 1e-6);
}

TEST(MissionEvaluate, MeasurementsSeeAScaleError) {
  const Fixture& f = fixture();
  EvaluationInputs in;
  for (const auto& p : f.cloud) in.cloud.push_back(p * 1.001f);  // 0.1 % too long everywhere
  const EvaluationResult r = evaluateRun(in, f.world, config());
  ASSERT_GE(r.lines.size(), 2u) << r.table();
  bool x_line = false, y_line = false;
  for (const auto& l : r.lines) {
    ASSERT_TRUE(std::isfinite(l.measured)) << l.name << ": " << l.note;
    EXPECT_NEAR(l.error_pct, 0.1, 0.02) << l.name;
    EXPECT_GT(l.error, 0) << l.name;
    x_line |= std::abs(l.truth - 6.0) < 0.01;  // west to east inner faces
    y_line |= std::abs(l.truth - 5.0) < 0.01;  // south to north
  }
  EXPECT_TRUE(x_line && y_line) << r.table();
  EXPECT_NEAR(r.measurement_err_pct_max, 0.1, 0.02);
  // Unscaled: far below the thesis' 0.149 %.
  EXPECT_LT(f.base.measurement_err_pct_max, 0.02) << f.base.table();
  ASSERT_EQ(f.base.lines.size(), r.lines.size());
  for (const auto& l : f.base.lines) EXPECT_LT(l.error_pct, 0.02) << l.name;
}

TEST(MissionEvaluate, TruthLinesFromAFile) {
  const Fixture& f = fixture();
  const std::string path = "/tmp/mission_eval_lines_" + std::to_string(::getpid()) + ".yaml";
  writeFileAtomic(path,
                  "lines:\n"
                  "  - {name: room length, from: [0, 2.5, 1.2], to: [6, 2.5, 1.2], truth: 6.0}\n"
                  "  - {name: room width, from: [3, 0, 1.2], to: [3, 5, 1.2]}\n");
  EvaluationInputs in;
  in.cloud = f.cloud;
  in.lines = readMeasurementLines(path, f.world);
  ASSERT_EQ(in.lines.size(), 2u);
  const EvaluationResult r = evaluateRun(in, f.world, config());
  ASSERT_EQ(r.lines.size(), 2u);
  EXPECT_EQ(r.lines[0].name, "room length");
  EXPECT_NEAR(r.lines[0].measured, 6.0, 0.003);
  EXPECT_NEAR(r.lines[1].truth, 5.0, 1e-4);  // from the world's surfaces
  EXPECT_NEAR(r.lines[1].measured, 5.0, 0.003);
  writeFileAtomic(path, "lines:\n  - {name: x, from: [0, 0, 1], to: [0, 0, 1]}\n");
  EXPECT_THROW(readMeasurementLines(path, f.world), std::runtime_error);
  std::remove(path.c_str());
}

TEST(MissionEvaluate, ExploredShareAndTrajectories) {
  const Fixture& f = fixture();
  EXPECT_NEAR(f.base.explored_share, 1.0, 1e-9);  // the world's own map
  EvaluationInputs in;
  in.cloud = f.cloud;
  in.has_map = true;
  in.map = f.map;
  // The east metre of the room unknown: world x 5..6 = map x 4..5.
  for (int j = 0; j < in.map.height; ++j)
    for (int i = 0; i < in.map.width; ++i) {
      const Eigen::Vector2d c = in.map.cellCenter(i, j);
      if (c.x() > 4.0 && c.x() < 5.0) in.map.at(i, j) = -1;
    }
  // A square drive of 4 x 2 m, truth 2 cm to the side.
  for (int k = 0; k <= 120; ++k) {
    const double s = 12.0 * k / 120;
    Eigen::Vector3d p;
    if (s <= 4) p = {s, 0, 0};
    else if (s <= 6) p = {4, s - 4, 0};
    else if (s <= 10) p = {4 - (s - 6), 2, 0};
    else p = {0, 2 - (s - 10), 0};
    in.trajectory.push_back({0.5 * k, p});
    in.truth.push_back({0.5 * k, p + Eigen::Vector3d(0, 0.02, 0)});
  }
  const EvaluationResult r = evaluateRun(in, f.world, config());
  EXPECT_NEAR(r.explored_share, 1.0 - 5.0 / r.reachable_free_area, 0.03) << r.reachable_free_area;
  EXPECT_GT(r.reachable_free_area, 27.0);
  EXPECT_LT(r.reachable_free_area, 30.5);
  EXPECT_NEAR(r.path_length, 12.0, 1e-9);
  EXPECT_NEAR(r.ate_rmse, 0.02, 1e-9);
  EXPECT_NEAR(r.mission_time, 60.0, 1e-9);
  const std::string json = r.toJson();
  for (const char* key : {"\"accuracy_median_mm\"", "\"completeness_pct\"", "\"measurements\"", "\"explored_free_pct\"",
                          "\"path_length_m\"", "\"mission_time_s\""})
    EXPECT_NE(json.find(key), std::string::npos) << key;
}

TEST(MissionEvaluate, ReadsTheRunFolderFiles) {
  const std::string dir = "/tmp/mission_eval_" + std::to_string(::getpid());
  std::system(("mkdir -p " + dir).c_str());
  const std::vector<Eigen::Vector3f> pts = {{1, 2, 3}, {-4.5f, 0.25f, 1e-3f}, {7, 8, 9}};
  {  // binary little-endian as the cloud accumulator writes it
    std::ofstream f(dir + "/cloud.ply", std::ios::binary);
    f << "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
         "property float z\nproperty float intensity\nend_header\n";
    for (const auto& p : pts) {
      const float v[4] = {p.x(), p.y(), p.z(), 42.f};
      f.write(reinterpret_cast<const char*>(v), sizeof(v));
    }
  }
  const auto a = readCloudXyz(dir + "/cloud.ply");
  ASSERT_EQ(a.size(), 3u);
  for (size_t k = 0; k < 3; ++k) EXPECT_EQ(a[k], pts[k]);
  {  // ascii with a double and an int property
    std::ofstream f(dir + "/ascii.ply");
    f << "ply\nformat ascii 1.0\nelement vertex 2\nproperty int id\nproperty double x\nproperty double y\n"
         "property double z\nend_header\n7 1 2 3\n8 4 5 6\n";
  }
  const auto b = readCloudXyz(dir + "/ascii.ply");
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[1], Eigen::Vector3f(4, 5, 6));
  {  // PCD binary
    std::ofstream f(dir + "/cloud.pcd", std::ios::binary);
    f << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 3\n"
         "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA binary\n";
    for (const auto& p : pts) {
      const float v[4] = {p.x(), p.y(), p.z(), 42.f};
      f.write(reinterpret_cast<const char*>(v), sizeof(v));
    }
  }
  const auto c = readCloudXyz(dir + "/cloud.pcd");
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[2], pts[2]);
  {  // truncated
    std::ofstream f(dir + "/bad.ply", std::ios::binary);
    f << "ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
         "property float z\nend_header\n0123";
  }
  try {
    readCloudXyz(dir + "/bad.ply");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  writeFileAtomic(dir + "/t.tum", "# t x y z qx qy qz qw\n0 0 0 0 0 0 0 1\n1 1 0 0 0 0 0 1\n");
  EXPECT_EQ(readTum(dir + "/t.tum").size(), 2u);
  writeFileAtomic(dir + "/bad.tum", "0 0 0 0 0 0 0 1\n1 1 0\n");
  EXPECT_THROW(readTum(dir + "/bad.tum"), std::runtime_error);
  std::system(("rm -rf " + dir).c_str());
}
