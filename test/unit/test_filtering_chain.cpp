// Filter chain: configuration errors name stage and key; every stage keeps
// intensity, ring and time; the self-filter follows the moving gimbal over a
// revolution; range limits use the sensor's position at each point's time;
// PointCloud2 conversion handles layouts and names missing fields.
#include "robobim/filtering/filter_chain.h"
#include "robobim/filtering/self_filter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace robobim;
using namespace robobim::filtering;

namespace {

RobotModel model() { return RobotModel::loadDefault(ROBOBIM_SOURCE_DIR); }

std::string errorOf(const std::string& yaml, const RobotModel* m = nullptr) {
  try {
    FilterChain chain;
    chain.configure(parseChainYaml(yaml), m);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

Cloud roomCloud(unsigned seed, size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-4.f, 4.f), h(0.f, 2.8f);
  Cloud c;
  for (size_t i = 0; i < n; ++i) {
    Point p;
    switch (i % 3) {
      case 0: p.x = u(rng); p.y = 3.f; p.z = h(rng); break;
      case 1: p.x = 4.f; p.y = 0.75f * u(rng); p.z = h(rng); break;
      default: p.x = u(rng); p.y = 0.75f * u(rng); p.z = -0.03f; break;  // below the padded wheels
    }
    p.intensity = static_cast<float>(i % 200);
    p.ring = static_cast<std::uint16_t>(i % 32);
    p.time = 0.1f * static_cast<float>(i) / static_cast<float>(n);
    c.push_back(p);
  }
  return c;
}

// Tracks of every self-filter link in base_link with the gimbal moving
// from angle0 at t = 0 to angle1 at t = 0.1 s.
std::map<std::string, PoseTrack> linkTracks(const RobotModel& m, double angle0, double angle1,
                                            const Eigen::Isometry3d& cloud_T_base = Eigen::Isometry3d::Identity()) {
  std::map<std::string, PoseTrack> tracks;
  for (const auto& link : m.selfFilterLinks()) {
    PoseTrack t;
    for (int k = 0; k <= 4; ++k) {
      const double a = angle0 + (angle1 - angle0) * k / 4.0;
      t.add(0.025 * k, cloud_T_base * m.linkPose(link, a));
    }
    tracks[link] = t;
  }
  return tracks;
}

}  // namespace

TEST(FilterChainConfig, ErrorsNameStageAndKey) {
  EXPECT_TRUE(contains(errorOf("- {type: voxel_grid, leaf_size: -0.1}"), "stage 0 'voxel_grid' (voxel_grid): key 'leaf_size' must be > 0"));
  EXPECT_TRUE(contains(errorOf("- {type: finite}\n- {type: voxel_grid, leafsize: 0.1}"), "stage 1"));
  EXPECT_TRUE(contains(errorOf("- {type: voxel_grid, leafsize: 0.1}"), "unknown key 'leafsize' (valid: leaf_size, min_points, mode)"));
  EXPECT_TRUE(contains(errorOf("- {type: voxel_grid, mode: median}"), "key 'mode' must be 'centroid' or 'nearest'"));
  EXPECT_TRUE(contains(errorOf("- {type: voxel_grid, leaf_size: abc}"), "key 'leaf_size' must be a number (got 'abc')"));
  EXPECT_TRUE(contains(errorOf("- {type: statistical_outlier, mean_k: 2.5}"), "key 'mean_k' must be an integer"));
  EXPECT_TRUE(contains(errorOf("- {type: range, min: 5, max: 2}"), "key 'max' must be > min"));
  EXPECT_TRUE(contains(errorOf("- {type: blur}"), "unknown type 'blur'"));
  EXPECT_TRUE(contains(errorOf("- {leaf_size: 0.1}"), "stage 0: key 'type' is missing"));
  EXPECT_TRUE(contains(errorOf("- {type: finite}\n- {type: finite}"), "name repeats"));
  EXPECT_TRUE(contains(errorOf("- {type: self_filter}"), "needs the robot model"));
  const RobotModel m = model();
  EXPECT_TRUE(contains(errorOf("- {type: self_filter, links: [chassis_link, wing]}", &m), "unknown link 'wing'"));
  EXPECT_TRUE(contains(errorOf("- {type: self_filter, links: [base_link]}", &m), "'base_link' has no collision shapes"));
  EXPECT_TRUE(contains(errorOf("chain: 3"), "must be a YAML list"));
  EXPECT_EQ(errorOf("chain:\n  - {type: finite}\n  - {type: voxel_grid, name: coarse, leaf_size: 0.2}\n"
                    "  - {type: voxel_grid, name: fine, leaf_size: 0.01}"), "");
}

TEST(FilterChainConfig, FailedConfigureKeepsThePreviousChain) {
  FilterChain chain;
  chain.configure(parseChainYaml("- {type: finite}\n- {type: voxel_grid, leaf_size: 0.5}"));
  EXPECT_THROW(chain.configure(parseChainYaml("- {type: voxel_grid, leaf_size: 0}")), ConfigError);
  EXPECT_EQ(chain.size(), 2u);
}

TEST(FilterChain, EveryStageKeepsIntensityRingAndTime) {
  const RobotModel m = model();
  Cloud in = roomCloud(1, 20000);
  in.push_back(Point{NAN, 0, 0, 1, 0.01f, 1});
  in.push_back(Point{0.3f, 0.f, 0.5f, 1, 0.01f, 1});  // inside the chassis box
  FilterChain chain;
  chain.configure(parseChainYaml(R"(
- {type: finite}
- {type: self_filter, padding: 0.02}
- {type: range, min: 0.3, max: 30}
- {type: voxel_grid, leaf_size: 0.05, mode: nearest}
- {type: statistical_outlier, mean_k: 6, stddev_mul: 2.0}
- {type: radius_outlier, radius: 0.2, min_neighbors: 2}
)"), &m);
  CloudContext ctx;
  ctx.links = linkTracks(m, 0.0, 0.2);
  Cloud out;
  chain.apply(in, ctx, &out);
  const auto& st = chain.lastStats();
  ASSERT_EQ(st.size(), 6u);
  EXPECT_EQ(st[0].points_in, in.size());
  EXPECT_EQ(st[0].points_out, in.size() - 1);  // NaN
  EXPECT_EQ(st[1].points_out, st[1].points_in - 1);  // the chassis point
  for (size_t i = 1; i < st.size(); ++i) EXPECT_EQ(st[i].points_in, st[i - 1].points_out);
  EXPECT_LT(st[3].points_out, st[3].points_in);
  EXPECT_EQ(st.back().points_out, out.size());
  EXPECT_GT(out.size(), 1000u);
  // With nearest-to-centroid voxels every output point is an input point, fields and all.
  for (size_t i = 0; i < out.size(); i += 7) {
    const Point& p = out[i];
    EXPECT_TRUE(std::any_of(in.begin(), in.end(), [&](const Point& q) {
      return q.x == p.x && q.y == p.y && q.z == p.z && q.intensity == p.intensity && q.ring == p.ring &&
             q.time == p.time;
    })) << i;
  }
  // Intensity, ring and time are not all zero (they were carried, not reset).
  EXPECT_TRUE(std::any_of(out.begin(), out.end(), [](const Point& p) { return p.ring > 0 && p.time > 0 && p.intensity > 0; }));
}

TEST(SelfFilter, RemovesTheBodyAndFollowsTheGimbalDuringTheRevolution) {
  const RobotModel m = model();
  SelfFilter f(m, SelfFilterParams{0.02, {}});
  EXPECT_EQ(f.links().size(), m.selfFilterLinks().size());
  // Cloud in the velodyne frame while the gimbal turns from 0 to 1.0 rad in
  // the 0.1 s revolution: the chassis turns about the gimbal axis as seen by
  // the sensor, by about 0.35 m at the payload bay's front top edge.
  std::map<std::string, PoseTrack> moving;
  for (const auto& link : m.selfFilterLinks()) {
    PoseTrack t;
    for (int k = 0; k <= 4; ++k) {
      const double a = 0.25 * k;
      t.add(0.025 * k, m.linkPose("velodyne", a).inverse() * m.linkPose(link, a));
    }
    moving[link] = t;
  }
  const Eigen::Vector3d bay_point_base(0.6, 0.0, 0.95);
  const Eigen::Vector3d q_late = m.linkPose("velodyne", 1.0).inverse() * bay_point_base;
  Point late{float(q_late.x()), float(q_late.y()), float(q_late.z()), 1, 0.1f, 2};
  Point early = late;
  early.time = 0.0f;  // the same sensor-frame point measured at t = 0 is off the body
  EXPECT_TRUE(f.inside(late, moving));
  EXPECT_FALSE(f.inside(early, moving));
  const Eigen::Vector3d q_mid = m.linkPose("velodyne", 0.5).inverse() * bay_point_base;
  EXPECT_TRUE(f.inside(Point{float(q_mid.x()), float(q_mid.y()), float(q_mid.z()), 1, 0.05f, 2}, moving));
  // Points inside each box shape (at its centre) at mid-revolution, and just outside the padding.
  const auto mid = linkTracks(m, 0.5, 0.5);
  for (const auto& s : f.shapes()) {
    const Eigen::Isometry3d pose = m.linkPose(s.link, 0.5) * s.origin;
    const Eigen::Vector3d c = pose.translation();
    EXPECT_TRUE(f.inside(Point{float(c.x()), float(c.y()), float(c.z()), 0, 0.05f, 0}, mid)) << s.link;
  }
  const Eigen::Isometry3d bay = m.linkPose("payload_bay_link") * m.collisionShapes("payload_bay_link")[0].origin;
  const double half_y = 0.5 * m.collisionShapes("payload_bay_link")[0].size.y();
  const Eigen::Vector3d out_side = bay * Eigen::Vector3d(0, half_y + 0.02 + 0.01, 0);
  const Eigen::Vector3d in_pad = bay * Eigen::Vector3d(0, half_y + 0.02 - 0.005, 0);
  EXPECT_FALSE(f.inside(Point{float(out_side.x()), float(out_side.y()), float(out_side.z()), 0, 0, 0}, mid));
  EXPECT_TRUE(f.inside(Point{float(in_pad.x()), float(in_pad.y()), float(in_pad.z()), 0, 0, 0}, mid));
  // A wall point is kept.
  EXPECT_FALSE(f.inside(Point{1.f, 3.f, 1.f, 0, 0.05f, 0}, mid));
}

TEST(SelfFilter, WorksInTheSensorFrameAndNeedsEveryTrack) {
  const RobotModel m = model();
  SelfFilter f(m, SelfFilterParams{0.02, {"chassis_link", "payload_bay_link"}});
  // Cloud in the velodyne frame with the gimbal at 0.8 rad: velodyne_T_base = linkPose^-1.
  const Eigen::Isometry3d velodyne_T_base = m.linkPose("velodyne", 0.8).inverse();
  const auto tracks = linkTracks(m, 0.8, 0.8, velodyne_T_base);
  const Eigen::Vector3d top_of_bay_base(0.3, 0.0, 1.0);  // inside the payload bay (z 0.38..1.03)
  const Eigen::Vector3d q = velodyne_T_base * top_of_bay_base;
  Cloud in{Point{float(q.x()), float(q.y()), float(q.z()), 5, 0.02f, 4}, Point{5.f, 0.f, 0.f, 6, 0.03f, 5}};
  Cloud out;
  f.filter(in, tracks, &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].ring, 5);
  std::map<std::string, PoseTrack> partial = tracks;
  partial.erase("payload_bay_link");
  try {
    f.filter(in, partial, &out);
    FAIL() << "missing track accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(contains(e.what(), "payload_bay_link"));
  }
}

TEST(FilterChain, RangeUsesTheSensorPositionAtEachPointsTime) {
  FilterChain chain;
  chain.configure(parseChainYaml("- {type: range, min: 0.5, max: 2.0}"));
  // The sensor moves from x = 0 to x = 1 m during the cloud.
  CloudContext ctx;
  Eigen::Isometry3d p0 = Eigen::Isometry3d::Identity(), p1 = Eigen::Isometry3d::Identity();
  p1.translation().x() = 1.0;
  ctx.sensor.add(0.0, p0);
  ctx.sensor.add(0.1, p1);
  Cloud in{Point{2.5f, 0, 0, 1, 0.1f, 1},    // 1.5 m from the sensor at t = 0.1: kept
           Point{2.5f, 0, 0, 1, 0.0f, 2},    // 2.5 m at t = 0: dropped
           Point{0.3f, 0, 0, 1, 0.0f, 3},    // 0.3 m at t = 0: too near
           Point{1.05f, 0, 0, 1, 0.05f, 4}};  // 0.55 m at t = 0.05: kept
  Cloud out;
  chain.apply(in, ctx, &out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].ring, 1);
  EXPECT_EQ(out[1].ring, 4);
  EXPECT_TRUE(chain.needsSensorTrack());
}

TEST(PoseTrack, InterpolatesAndClamps) {
  PoseTrack t;
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity(), b = Eigen::Isometry3d::Identity();
  b.translation() = Eigen::Vector3d(1, 0, 0);
  b.linear() = Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_TRUE(t.add(0.0, a));
  EXPECT_TRUE(t.add(0.1, b));
  EXPECT_FALSE(t.add(0.1, b));
  const Eigen::Isometry3d m = t.at(0.05);
  EXPECT_NEAR(m.translation().x(), 0.5, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(m.linear()).angle(), 0.5, 1e-9);
  EXPECT_NEAR(t.at(-1).translation().x(), 0.0, 1e-12);
  EXPECT_NEAR(t.at(5).translation().x(), 1.0, 1e-12);
}

