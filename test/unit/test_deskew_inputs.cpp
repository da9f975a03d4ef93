// Input checking of the deskew core: every bad case of the issue gives a
// clear cause, drop or partial output per the policy, never a pass-through.
#include <gtest/gtest.h>

#include "deskew_test_util.h"
#include "robobim/common/calibration_file.h"

#include <cstdio>
#include <fstream>
#include <limits>

using namespace robobim::deskew;
using namespace robobim::deskew::test_support;

namespace {

const std::vector<Plane> kRoom = boxRoom(-3.0, 5.0, -3.0, 4.0, 2.6);
constexpr double kT0 = 50.0;

struct Fixture {
  SensorChain chain = velodyneChain();
  TrueMotion truth;
  SyntheticSweep sweep;
  std::unique_ptr<MotionModel> motion;
  Fixture() {
    truth.base = [](double t) { return unicycle(1.0, 0.5, 0.5, 0.2, 0.1)(t - kT0); };
    truth.beta = [](double t) { return -0.3 + 0.5236 * (t - kT0); };
    sweep = makeSweep(vlp32c(), kRoom, kT0, [&](double t) { return truth.sensor(chain, t); });
    MotionConfig mc;
    mc.use_imu = false;
    motion.reset(new MotionModel(chain, mc));
    feed(motion.get(), truth, kT0 - 0.1, kT0 + 0.2, 50, 200);
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

DeskewConfig partial() {
  DeskewConfig c;
  c.on_bad_data = OnBadData::Partial;
  return c;
}

// A generic record: x y z float32, ring uint16 at 12, time of type T at 16.
template <typename T>
std::vector<std::uint8_t> encode(const SyntheticSweep& s, std::function<T(size_t)> time_of,
                                 CloudLayout* layout) {
  const std::uint32_t step = 24;
  std::vector<std::uint8_t> data(s.points.size() * step, 0);
  for (size_t i = 0; i < s.points.size(); ++i) {
    std::uint8_t* p = data.data() + i * step;
    std::memcpy(p, &s.points[i].x, 12);
    std::memcpy(p + 12, &s.points[i].ring, 2);
    const T t = time_of(i);
    std::memcpy(p + 16, &t, sizeof(T));
  }
  *layout = CloudLayout();
  layout->width = static_cast<std::uint32_t>(s.points.size());
  layout->point_step = step;
  layout->row_step = layout->width * step;
  layout->time_offset = 16;
  layout->ring_offset = 12;
  layout->ring_type = kUInt16;
  return data;
}

std::vector<Eigen::Vector3d> runGeneric(const DeskewConfig& cfg, const CloudLayout& l,
                                        const std::vector<std::uint8_t>& data, double stamp,
                                        DeskewResult* r) {
  Deskewer d(cfg);
  std::vector<std::uint8_t> out(data.size());
  std::vector<Eigen::Vector3d> pts;
  if (!d.prepare(l, data.data(), data.size(), stamp, r)) return pts;
  if (!d.finish(*fixture().motion, out.data(), nullptr, r)) return pts;
  for (size_t i = 0; i < r->out_width * r->out_height; ++i) {
    float v[3];
    std::memcpy(v, out.data() + i * l.point_step, 12);
    pts.emplace_back(v[0], v[1], v[2]);
  }
  return pts;
}

}  // namespace

TEST(DeskewInputs, NonFiniteTimesAreNamedAndDroppedOrRemoved) {
  Fixture& f = fixture();
  std::vector<VelodynePoint> pts = f.sweep.points;
  for (size_t i = 100; i < 110; ++i) pts[i].time = std::numeric_limits<float>::quiet_NaN();
  pts[5000].time = std::numeric_limits<float>::infinity();
  const DeskewRun drop = deskew(DeskewConfig(), *f.motion, pts, kT0);
  EXPECT_FALSE(drop.ok);
  EXPECT_EQ(drop.result.time_non_finite, 11u);
  EXPECT_TRUE(drop.result.causes & kCauseTimeNonFinite);
  EXPECT_NE(drop.result.error.find("11 points with a non-finite time"), std::string::npos)
      << drop.result.error;

  const DeskewRun part = deskew(partial(), *f.motion, pts, kT0);
  ASSERT_TRUE(part.ok) << part.result.error;
  EXPECT_EQ(part.result.dropped, 11u);
  EXPECT_EQ(part.result.deskewed, pts.size() - 11);
  EXPECT_EQ(part.target.size(), pts.size() - 11);
  EXPECT_FALSE(part.result.error.empty());  // partial output still reports the cause
}

TEST(DeskewInputs, OutOfRangeTimesNameTheUnitAndReference) {
  Fixture& f = fixture();
  // Times written in microseconds while the node expects seconds.
  std::vector<VelodynePoint> us = f.sweep.points;
  for (auto& p : us) p.time *= 1e6f;
  const DeskewRun wrong = deskew(DeskewConfig(), *f.motion, us, kT0);
  EXPECT_FALSE(wrong.ok);
  EXPECT_TRUE(wrong.result.causes & kCauseTimeOutOfRange);
  EXPECT_NE(wrong.result.error.find("time_unit s"), std::string::npos) << wrong.result.error;
  EXPECT_NE(wrong.result.error.find("time_reference first"), std::string::npos);

  DeskewConfig cfg;
  cfg.time_unit = TimeUnit::Microseconds;
  const DeskewRun right = deskew(cfg, *f.motion, us, kT0);
  ASSERT_TRUE(right.ok) << right.result.error;
  EXPECT_LT(compare(right.target, f.sweep.truth).rms, 5e-5);

  // Negative times with reference "first" are out of range, too.
  std::vector<VelodynePoint> neg = f.sweep.points;
  neg[42].time = -0.01f;
  const DeskewRun n = deskew(partial(), *f.motion, neg, kT0);
  ASSERT_TRUE(n.ok);
  EXPECT_EQ(n.result.time_out_of_range, 1u);
}

TEST(DeskewInputs, NonMonotoneTimesAlongARingAreRefused) {
  Fixture& f = fixture();
  std::vector<VelodynePoint> pts = f.sweep.points;
  // A later point of the same ring carries an early time (e.g. a packet of
  // the previous revolution spliced in).
  const std::uint16_t ring = pts[30000].ring;
  size_t changed = 0;
  for (size_t i = 30000; i < pts.size() && changed < 5; ++i)
    if (pts[i].ring == ring) pts[i].time = 0.001f, ++changed;
  const DeskewRun drop = deskew(DeskewConfig(), *f.motion, pts, kT0);
  EXPECT_FALSE(drop.ok);
  EXPECT_EQ(drop.result.time_non_monotone, 5u);
  EXPECT_NE(drop.result.error.find("decreases along their ring"), std::string::npos);
  const DeskewRun part = deskew(partial(), *f.motion, pts, kT0);
  ASSERT_TRUE(part.ok);
  EXPECT_EQ(part.result.dropped, 5u);
  DeskewConfig off;
  off.check_monotone = false;
  const DeskewRun unchecked = deskew(off, *f.motion, pts, kT0);
  EXPECT_TRUE(unchecked.ok);
  EXPECT_EQ(unchecked.result.dropped, 0u);
}

TEST(DeskewInputs, OrganisedRingMajorCloudIsMonotonePerRing) {
  // velodyne_pointcloud's organised layout: one row per ring.
  Fixture& f = fixture();
  const std::vector<VelodynePoint>& pts = f.sweep.points;
  std::vector<std::vector<size_t>> rows(32);
  for (size_t i = 0; i < pts.size(); ++i) rows[pts[i].ring].push_back(i);
  const size_t width = rows[0].size();
  std::vector<VelodynePoint> organised;
  std::vector<Eigen::Vector3d> truth;
  for (const auto& r : rows) {
    ASSERT_EQ(r.size(), width);
    for (size_t i : r) organised.push_back(pts[i]), truth.push_back(f.sweep.truth[i]);
  }
  organised[3].x = std::numeric_limits<float>::quiet_NaN();  // a no-return
  Deskewer d{DeskewConfig()};
  CloudLayout l = velodyneLayout(width);
  l.height = 32;
  DeskewResult r;
  ASSERT_TRUE(d.prepare(l, bytes(organised), organised.size() * 32, kT0, &r)) << r.error;
  std::vector<VelodynePoint> out(organised.size());
  ASSERT_TRUE(d.finish(*f.motion, reinterpret_cast<std::uint8_t*>(out.data()), nullptr, &r));
  EXPECT_EQ(r.out_height, 32u);
  EXPECT_EQ(r.out_width, width);
  EXPECT_EQ(r.invalid, 1u);
  EXPECT_FALSE(std::isfinite(out[3].x));
  EXPECT_LT(compare(out, truth).rms, 5e-5);
}

TEST(DeskewInputs, MissingPoseForPartOfTheSweep) {
  Fixture& f = fixture();
  MotionConfig mc;
  mc.use_imu = false;
  MotionModel short_pose(f.chain, mc);
  for (double t = -0.1; t <= 0.05 + 1e-9; t += 0.01) short_pose.addPose(kT0 + t, f.truth.base(kT0 + t));
  for (double t = -0.1; t < 0.2; t += 0.005) short_pose.addGimbalReading(kT0 + t, f.truth.beta(kT0 + t));
  const DeskewRun drop = deskew(DeskewConfig(), short_pose, f.sweep.points, kT0);
  EXPECT_FALSE(drop.ok);
  EXPECT_TRUE(drop.result.causes & kCauseMissingPose);
  EXPECT_EQ(drop.result.pose_problem, DataStatus::PoseAfterEnd);
  EXPECT_NE(drop.result.error.find("after the last pose sample"), std::string::npos)
      << drop.result.error;
  const DeskewRun part = deskew(partial(), short_pose, f.sweep.points, kT0);
  ASSERT_TRUE(part.ok);
  EXPECT_GT(part.result.missing_pose, 20000u);
  EXPECT_LT(part.result.missing_pose, 32000u);
  for (const auto& p : part.target) EXPECT_LE(p.time, 0.05f + 1e-6f);
  EXPECT_LT(compare(part.target, f.sweep.truth).rms, 5e-5);  // sorted: kept prefix aligns

  MotionModel empty(f.chain, mc);
  const DeskewRun none = deskew(partial(), empty, f.sweep.points, kT0);
  EXPECT_FALSE(none.ok);
  EXPECT_EQ(none.result.pose_problem, DataStatus::NoPose);
  EXPECT_TRUE(none.result.causes & kCauseEmpty);
}

TEST(DeskewInputs, NanPointsPassThroughAndAllNanIsAClearError) {
  Fixture& f = fixture();
  std::vector<VelodynePoint> pts = f.sweep.points;
  for (size_t i = 0; i < pts.size(); i += 97) pts[i].y = std::numeric_limits<float>::quiet_NaN();
  const DeskewRun run = deskew(DeskewConfig(), *f.motion, pts, kT0);
  ASSERT_TRUE(run.ok) << run.result.error;
  EXPECT_EQ(run.result.invalid, (pts.size() + 96) / 97);
  EXPECT_EQ(run.target.size(), pts.size());
  for (size_t i = 0; i < pts.size(); i += 97) EXPECT_FALSE(std::isfinite(run.target[i].y));
  EXPECT_LT(compare(run.target, f.sweep.truth).rms, 5e-5);

  for (auto& p : pts) p.x = std::numeric_limits<float>::quiet_NaN();
  const DeskewRun all_nan = deskew(partial(), *f.motion, pts, kT0);
  EXPECT_FALSE(all_nan.ok);
  EXPECT_TRUE(all_nan.result.causes & kCauseEmpty);
  EXPECT_NE(all_nan.result.error.find("no point could be deskewed"), std::string::npos);
}

TEST(DeskewInputs, BadLayoutsNameTheProblem) {
  CloudLayout l = velodyneLayout(10);
  EXPECT_EQ(Deskewer::checkLayout(l, 320), "");
  EXPECT_NE(Deskewer::checkLayout(l, 100).find("needs 320"), std::string::npos);
  CloudLayout t = l;
  t.time_offset = 30;
  EXPECT_NE(Deskewer::checkLayout(t, 320).find("time field extends beyond"), std::string::npos);
  CloudLayout be = l;
  be.is_bigendian = true;
  EXPECT_NE(Deskewer::checkLayout(be, 320).find("big-endian"), std::string::npos);
  CloudLayout ring = l;
  ring.ring_type = kFloat32;
  EXPECT_NE(Deskewer::checkLayout(ring, 320).find("ring field"), std::string::npos);
  CloudLayout rs = l;
  rs.row_step = 100;
  EXPECT_NE(Deskewer::checkLayout(rs, 320).find("row_step"), std::string::npos);

  Deskewer d;
  DeskewResult r;
  std::vector<std::uint8_t> small(100);
  EXPECT_FALSE(d.prepare(l, small.data(), small.size(), kT0, &r));
  EXPECT_TRUE(r.causes & kCauseLayout);
  // finish() after a failed prepare never writes.
  std::vector<std::uint8_t> out(320, 0xAB);
  EXPECT_FALSE(d.finish(*fixture().motion, out.data(), nullptr, &r));
  EXPECT_EQ(out[0], 0xAB);
}

TEST(DeskewInputs, TimeUnitsTypesAndReferencesAgree) {
  Fixture& f = fixture();
  const SyntheticSweep& s = f.sweep;
  DeskewResult r;
  CloudLayout l;
  // float32 seconds from the first firing (velodyne default).
  auto a_data = encode<float>(s, [&](size_t i) { return s.points[i].time; }, &l);
  l.time_type = kFloat32;
  const auto a = runGeneric(DeskewConfig(), l, a_data, kT0, &r);
  ASSERT_EQ(a.size(), s.points.size()) << r.error;

  // uint32 nanoseconds from the first firing (Ouster style).
  auto b_data = encode<std::uint32_t>(
      s, [&](size_t i) { return static_cast<std::uint32_t>(std::llround((s.times[i] - kT0) * 1e9)); },
      &l);
  l.time_type = kUInt32;
  DeskewConfig ns;
  ns.time_unit = TimeUnit::Nanoseconds;
  const auto b = runGeneric(ns, l, b_data, kT0, &r);
  ASSERT_EQ(b.size(), s.points.size()) << r.error;
  EXPECT_TRUE(r.time_rewritten);

  // float64 absolute times (Hesai style).
  auto c_data = encode<double>(s, [&](size_t i) { return s.times[i]; }, &l);
  l.time_type = kFloat64;
  DeskewConfig abs;
  abs.time_reference = TimeReference::Absolute;
  const auto c = runGeneric(abs, l, c_data, kT0, &r);
  ASSERT_EQ(c.size(), s.points.size()) << r.error;

  // float32 seconds relative to the last firing, header.stamp = last firing.
  const double t_last = s.times.back();
  auto d_data = encode<float>(s, [&](size_t i) { return static_cast<float>(s.times[i] - t_last); }, &l);
  l.time_type = kFloat32;
  DeskewConfig last;
  last.time_reference = TimeReference::LastFiring;
  const auto d = runGeneric(last, l, d_data, t_last, &r);
  ASSERT_EQ(d.size(), s.points.size()) << r.error;
  EXPECT_NEAR(r.t_first, kT0, 1e-6);

  double worst = 0;
  for (size_t i = 0; i < s.points.size(); ++i) {
    worst = std::max(worst, (a[i] - s.truth[i]).norm());
    worst = std::max(worst, (b[i] - s.truth[i]).norm());
    worst = std::max(worst, (c[i] - s.truth[i]).norm());
    worst = std::max(worst, (d[i] - s.truth[i]).norm());
  }
  EXPECT_LT(worst, 2e-4);
}

TEST(DeskewInputs, UnsignedTimeIsNotRewrittenBelowZero) {
  Fixture& f = fixture();
  const SyntheticSweep& s = f.sweep;
  CloudLayout l;
  auto data = encode<std::uint32_t>(
      s, [&](size_t i) { return static_cast<std::uint32_t>(std::llround((s.times[i] - kT0) * 1e9)); },
      &l);
  l.time_type = kUInt32;
  DeskewConfig cfg;
  cfg.time_unit = TimeUnit::Nanoseconds;
  cfg.stamp_at = StampAt::Middle;  // would need negative times
  DeskewResult r;
  const auto pts = runGeneric(cfg, l, data, kT0, &r);
  ASSERT_EQ(pts.size(), s.points.size());
  EXPECT_FALSE(r.time_rewritten);
}

TEST(Calibration, ParsesTheInterfaceKeysAndAppliesMounts) {
  // The one calibration.yaml parser (common/calibration_file.h) as the deskew
  // nodelet uses it: mounts onto the model, offsets by stream name.
  const std::string text =
      "gimbal_base: {xyz: [0.16, 0.01, 1.02], rpy: [0.0, 0.01, 0.0]}\n"
      "gimbal_zero_offset: {value: 0.015, sigma: 0.001, observable: true}\n"
      "time_offsets: {gimbal: 0.004, velodyne_points: {value: -0.001, sigma: 0.0001}}\n"
      "wheel: {left_radius_scale: 1.01}\n";
  const robobim::CalibrationFile cal = robobim::CalibrationFile::parse(text, "cal.yaml");
  ASSERT_TRUE(cal.gimbal_zero_offset.has_value());
  EXPECT_DOUBLE_EQ(*cal.gimbal_zero_offset, 0.015);
  EXPECT_DOUBLE_EQ(cal.timeOffset("gimbal", 0), 0.004);
  EXPECT_DOUBLE_EQ(cal.timeOffset("velodyne_points", 0), -0.001);
  EXPECT_DOUBLE_EQ(cal.timeOffset("imu", 7.0), 7.0);
  ASSERT_EQ(cal.mounts.count("gimbal_base"), 1u);
  robobim::RobotModel model = robotModel();
  cal.applyTo(&model);
  EXPECT_NEAR(model.linkPose("gimbal_base").translation().x(), 0.16, 1e-12);
  const SensorChain chain = SensorChain::fromRobotModel(model, "velodyne");
  EXPECT_LT((chain.baseTSensor(0.3).matrix() - model.linkPose("velodyne", 0.3).matrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-12);

  try {
    robobim::CalibrationFile::parse("gimbal_base: {xyz: [0, 0], rpy: [0, 0, 0]}\n", "bad.yaml");
    FAIL() << "short xyz accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml:1: gimbal_base.xyz"), std::string::npos) << e.what();
  }
  EXPECT_THROW(robobim::CalibrationFile::parse("gimbal_zero_offset: abc\n"), std::runtime_error);
  EXPECT_THROW(robobim::CalibrationFile::load("/nonexistent/calibration.yaml"), std::runtime_error);
  const robobim::CalibrationFile unknown =
      robobim::CalibrationFile::parse("no_such_link: {xyz: [0, 0, 0], rpy: [0, 0, 0]}\n", "u.yaml");
  EXPECT_THROW(unknown.applyTo(&model), std::runtime_error);
  // With the model given, an unknown link is refused at once, with its line.
  try {
    robobim::CalibrationFile::parse("gimbal_zero_offset: 0\nno_such_link: {xyz: [0, 0, 0]}\n", "u.yaml", &model);
    FAIL() << "unknown link accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("u.yaml:2: unknown key 'no_such_link'"), std::string::npos) << e.what();
  }
}
