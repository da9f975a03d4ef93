// map_server maps: PGM reader and YAML semantics (thresholds, negate, modes,
// row order), and the errors for bad files.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

#include "robobim/common/occupancy_grid.h"

using namespace robobim;

namespace {

class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/robobim_grid_XXXXXX";
    path_ = mkdtemp(tmpl);
  }
  ~TempDir() { std::system(("rm -rf " + path_).c_str()); }
  std::string file(const std::string& name, const std::string& content) const {
    const std::string p = path_ + "/" + name;
    std::ofstream(p, std::ios::binary) << content;
    return p;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string yaml(const std::string& image, const std::string& extra = "") {
  return "image: " + image +
         "\nresolution: 0.1\norigin: [1.5, -2.0, 0.25]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n" +
         extra;
}

// 3 x 2 image, top row: black, white, grey(205); bottom row: white, black, 128.
std::string pgm3x2() {
  std::string s = "P5\n# a comment\n3 2\n255\n";
  s += std::string{char(0), char(254), char(205), char(254), char(0), char(128)};
  return s;
}

}  // namespace

TEST(PgmTest, ParsesBinaryWithComments) {
  const PgmImage img = parsePgm(pgm3x2());
  ASSERT_EQ(img.width, 3);
  ASSERT_EQ(img.height, 2);
  EXPECT_EQ(img.pixels[0], 0);
  EXPECT_EQ(img.pixels[1], 254);
  EXPECT_EQ(img.pixels[5], 128);
}

TEST(PgmTest, ParsesAsciiAndRescales16Bit) {
  const PgmImage a = parsePgm("P2\n2 1\n# max\n1000\n0 1000\n");
  ASSERT_EQ(a.pixels.size(), 2u);
  EXPECT_EQ(a.pixels[0], 0);
  EXPECT_EQ(a.pixels[1], 255);
  std::string b = "P5 1 1 65535\n";
  b += std::string{char(0x80), char(0x00)};
  EXPECT_EQ(parsePgm(b).pixels[0], 128);
}

TEST(PgmTest, RejectsBadMagicAndTruncatedData) {
  EXPECT_THROW(parsePgm("P6\n1 1\n255\nabc"), MapLoadError);
  try {
    parsePgm("P5\n4 4\n255\n" + std::string(5, '\0'), "short.pgm");
    FAIL() << "truncated image accepted";
  } catch (const MapLoadError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("short.pgm"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parsePgm("P5\n0 3\n255\n"), MapLoadError);
  EXPECT_THROW(parsePgm("P2\n2 1\n255\n7 x\n"), MapLoadError);
}

TEST(MapServerTest, TrinaryValuesRowOrderAndOrigin) {
  TempDir d;
  d.file("m.pgm", pgm3x2());
  const OccupancyGrid2D g = loadMapServerMap(d.file("m.yaml", yaml("m.pgm")));
  ASSERT_EQ(g.width, 3);
  ASSERT_EQ(g.height, 2);
  EXPECT_DOUBLE_EQ(g.resolution, 0.1);
  EXPECT_DOUBLE_EQ(g.origin.x, 1.5);
  EXPECT_DOUBLE_EQ(g.origin.y, -2.0);
  EXPECT_DOUBLE_EQ(g.origin.yaw, 0.25);
  // The image's top row is the grid's last row (y grows upwards).
  EXPECT_EQ(g.at(0, 1), 100);
  EXPECT_EQ(g.at(1, 1), 0);
  EXPECT_EQ(g.at(2, 1), -1);  // 205 -> occ 0.196..: unknown in trinary mode
  EXPECT_EQ(g.at(0, 0), 0);
  EXPECT_EQ(g.at(1, 0), 100);
  EXPECT_EQ(g.at(2, 0), -1);
  EXPECT_NO_THROW(g.validate());
}

TEST(MapServerTest, NegateAndScaleMode) {
  TempDir d;
  d.file("m.pgm", pgm3x2());
  const OccupancyGrid2D n = loadMapServerMap(d.file("n.yaml", yaml("m.pgm", "negate: 1\n")));
  EXPECT_EQ(n.at(0, 1), 0);    // black is free when negated
  EXPECT_EQ(n.at(1, 1), 100);
  const OccupancyGrid2D s = loadMapServerMap(d.file("s.yaml", yaml("m.pgm", "mode: scale\n")));
  EXPECT_GT(s.at(2, 0), 0);    // 128: occupancy between the thresholds, scaled
  EXPECT_LT(s.at(2, 0), 100);
  const OccupancyGrid2D r = loadMapServerMap(d.file("r.yaml", yaml("m.pgm", "mode: raw\n")));
  EXPECT_EQ(r.at(2, 0), -128);  // raw: the pixel value as a signed byte
}

TEST(MapServerTest, ImagePathRelativeToYaml) {
  TempDir d;
  d.file("m.pgm", pgm3x2());
  ASSERT_EQ(std::system(("mkdir -p " + d.path() + "/sub").c_str()), 0);
  const OccupancyGrid2D g = loadMapServerMap(d.file("sub/m.yaml", yaml("../m.pgm")));
  EXPECT_EQ(g.width, 3);
}

TEST(MapServerTest, ErrorsNameTheProblem) {
  TempDir d;
  d.file("m.pgm", pgm3x2());
  auto message = [](const std::string& path) {
    try {
      loadMapServerMap(path);
    } catch (const MapLoadError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(d.path() + "/missing.yaml").find("cannot open"), std::string::npos);
  EXPECT_NE(message(d.file("a.yaml", "image: m.pgm\norigin: [0,0,0]\noccupied_thresh: 0.6\nfree_thresh: 0.2\n"))
                .find("'resolution'"),
            std::string::npos);
  EXPECT_NE(message(d.file("b.yaml", yaml("nothere.pgm"))).find("nothere.pgm"), std::string::npos);
  EXPECT_NE(message(d.file("c.yaml", yaml("m.pgm", "mode: fancy\n"))).find("fancy"), std::string::npos);
  EXPECT_NE(message(d.file("e.yaml", "image: m.pgm\nresolution: 0.1\norigin: [0, 0]\noccupied_thresh: 0.6\nfree_thresh: 0.2\n"))
                .find("origin"),
            std::string::npos);
  EXPECT_NE(message(d.file("f.yaml", "{ not: [valid")).find("YAML"), std::string::npos);
}

TEST(OccupancyGridTest, ValidateCatchesInconsistentGrids) {
  OccupancyGrid2D g;
  g.width = 3;
  g.height = 2;
  g.resolution = 0.05;
  g.data.assign(5, 0);
  EXPECT_THROW(g.validate(), std::invalid_argument);
  g.data.assign(6, 0);
  EXPECT_NO_THROW(g.validate());
  g.resolution = 0;
  EXPECT_THROW(g.validate(), std::invalid_argument);
}
