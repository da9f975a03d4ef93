// Analytic tests of the deskew core: sweeps cast against planes from the true
// sensor pose at every firing time, deskewed from sampled motion streams,
// compared with the true hit points.
#include <gtest/gtest.h>

#include "deskew_test_util.h"

#include <algorithm>
#include <random>
#include <set>

using namespace robobim::deskew;
using namespace robobim::deskew::test_support;

namespace {

const std::vector<Plane> kRoom = boxRoom(-2.0, 6.0, -3.0, 4.0, 2.8);
constexpr double kT0 = 100.0;  // stamp of the sweep

// Distance of the deskewed points that truly lie on plane k to that plane.
double maxPlaneDistance(const std::vector<VelodynePoint>& out, const SyntheticSweep& s,
                        const Plane& plane, size_t* count) {
  double worst = 0;
  *count = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    if (std::abs(plane.n.dot(s.truth[i]) - plane.d) > 1e-6) continue;
    worst = std::max(worst, std::abs(plane.n.dot(xyz(out[i])) - plane.d));
    ++*count;
  }
  return worst;
}

MotionConfig defaultMotionConfig() {
  MotionConfig c;
  c.use_imu = false;
  return c;
}

}  // namespace

TEST(SensorChain, MatchesTheUrdfAtEveryAngle) {
  const SensorChain chain = velodyneChain();
  EXPECT_TRUE(chain.on_gimbal);
  for (double beta : {-1.2, -0.3, 0.0, 0.7, 1.5}) {
    const Eigen::Isometry3d a = chain.baseTSensor(beta);
    const Eigen::Isometry3d b = robotModel().linkPose("velodyne", beta);
    EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), 1e-12) << "beta " << beta;
  }
  // A LiDAR off the gimbal has no joint term.
  const SensorChain fixed = SensorChain::fromRobotModel(robotModel(), "livox_frame");
  EXPECT_FALSE(fixed.on_gimbal);
  EXPECT_LT((fixed.baseTSensor(0.8).matrix() - robotModel().linkPose("livox_frame").matrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-12);
  EXPECT_THROW(SensorChain::fromRobotModel(robotModel(), "no_such_frame"), std::runtime_error);
}

TEST(Deskew, PureGimbalRotationKeepsPlanesPlanar) {
  // Robot still, gimbal at a constant 30 deg/s: every plane must stay a plane.
  const SensorChain chain = velodyneChain();
  TrueMotion truth;
  truth.base = [](double) { return planarPose(1.0, 0.5, 0.3); };
  truth.beta = [](double t) { return -0.4 + 0.5236 * (t - kT0); };
  const SyntheticSweep s =
      makeSweep(vlp32c(), kRoom, kT0, [&](double t) { return truth.sensor(chain, t); });
  ASSERT_GT(s.points.size(), 50000u);  // closed room: every ray hits

  MotionModel motion(chain, defaultMotionConfig());
  feed(&motion, truth, kT0 - 0.1, kT0 + 0.2, 50, 200);
  const DeskewRun run = deskew(DeskewConfig(), motion, s.points, kT0);
  ASSERT_TRUE(run.ok) << run.result.error;
  EXPECT_EQ(run.result.deskewed, s.points.size());
  EXPECT_EQ(run.result.dropped, 0u);

  std::vector<VelodynePoint> raw = s.points;
  const Eigen::Isometry3d at_stamp = truth.sensor(chain, kT0);
  for (auto& p : raw) {
    const Eigen::Vector3d q = at_stamp * xyz(p);
    p.x = q.x(), p.y = q.y(), p.z = q.z();
  }
  size_t planes_checked = 0;
  for (const Plane& plane : kRoom) {
    size_t n = 0, n_raw = 0;
    const double ours = maxPlaneDistance(run.target, s, plane, &n);
    const double before = maxPlaneDistance(raw, s, plane, &n_raw);
    if (n < 500) continue;
    ++planes_checked;
    EXPECT_LT(ours, 1e-5) << "plane d=" << plane.d << " n=" << plane.n.transpose();
    EXPECT_GT(before, 5e-3) << "the raw sweep should be visibly warped";
  }
  EXPECT_GE(planes_checked, 4u);
  EXPECT_LT(compare(run.target, s.truth).rms, 5e-6);
}

TEST(Deskew, ConstantVelocityStraightMotion) {
  const SensorChain chain = velodyneChain();
  TrueMotion truth;
  truth.base = unicycle(1.0, 0.0, 0.0, 0.5, 0.0);
  truth.beta = [](double) { return 0.25; };
  const SyntheticSweep s =
      makeSweep(vlp32c(), kRoom, kT0, [&](double t) { return truth.sensor(chain, t - kT0); });
  // The motion functions use t - kT0; feed them on the same clock.
  TrueMotion shifted;
  shifted.base = [&](double t) { return truth.base(t - kT0); };
  shifted.beta = truth.beta;
  MotionModel motion(chain, defaultMotionConfig());
  feed(&motion, shifted, kT0 - 0.1, kT0 + 0.2, 50, 200);

  DeskewConfig cfg;
  cfg.stamp_at = StampAt::Last;
  const DeskewRun run = deskew(cfg, motion, s.points, kT0, /*with_base=*/true);
  ASSERT_TRUE(run.ok) << run.result.error;
  const ErrorStats e = compare(run.target, s.truth);
  const ErrorStats raw = rawError(s, shifted.base(kT0) * chain.baseTSensor(0.25));
  EXPECT_LT(e.rms, 5e-6);
  EXPECT_LT(e.max, 2e-5);
  EXPECT_GT(raw.max, 0.09);  // 1 m/s over a 0.1 s sweep
  EXPECT_GT(raw.rms, 100 * e.rms);

  // Stamped at the last firing; the time field says so; base output is the
  // target output seen from base_link at that instant.
  EXPECT_NEAR(run.result.t_ref, s.times.back(), 1e-9);
  ASSERT_TRUE(run.result.base_written);
  const Eigen::Isometry3d ref_T_world = shifted.base(run.result.t_ref).inverse();
  double worst = 0;
  for (size_t i = 0; i < s.points.size(); ++i) {
    EXPECT_LE(run.target[i].time, 1e-7f);
    worst = std::max(worst, (xyz(run.base[i]) - ref_T_world * s.truth[i]).norm());
    ASSERT_NEAR(run.result.t_ref + run.target[i].time, s.times[i], 1e-6);
  }
  EXPECT_LT(worst, 1e-4);
}

TEST(Deskew, IssueScenarioKnotsMatchTheExactModel) {
  // 1 m/s with a 0.5 rad/s turn, gimbal at 30 deg/s (between reversals).
  const SensorChain chain = velodyneChain();
  TrueMotion truth;
  truth.base = [](double t) { return unicycle(1.0, 0.5, 2.0, 0.5, 0.2)(t - kT0); };
  truth.beta = [](double t) { return triangleSweep(1.0472, 0.5236, -0.5)(t - kT0); };
  const SyntheticSweep s =
      makeSweep(vlp32c(), kRoom, kT0, [&](double t) { return truth.sensor(chain, t); });
  MotionModel motion(chain, defaultMotionConfig());
  feed(&motion, truth, kT0 - 0.1, kT0 + 0.2, 100, 250);

  DeskewConfig knots, exact;
  exact.knot_interval = 0;
  const DeskewRun a = deskew(knots, motion, s.points, kT0);
  const DeskewRun b = deskew(exact, motion, s.points, kT0);
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_GT(a.result.knots, 200u);
  EXPECT_EQ(b.result.knots, 0u);
  double diff = 0;
  for (size_t i = 0; i < s.points.size(); ++i)
    diff = std::max(diff, (xyz(a.target[i]) - xyz(b.target[i])).norm());
  EXPECT_LT(diff, 3e-6);  // knot interpolation error is micrometres
  // Both within the interpolation error of 100 Hz poses (chord of the arc).
  EXPECT_LT(compare(a.target, s.truth).rms, 1e-5);
  EXPECT_LT(compare(b.target, s.truth).rms, 1e-5);
}

TEST(Deskew, FiringGroupsShareOneTransformAndOrderDoesNotMatter) {
  const SensorChain chain = velodyneChain();
  TrueMotion truth;
  truth.base = [](double t) { return unicycle(0.8, 0.4)(t - kT0); };
  truth.beta = [](double t) { return 0.1 + 0.5236 * (t - kT0); };
  const SyntheticSweep s =
      makeSweep(vlp32c(), kRoom, kT0, [&](double t) { return truth.sensor(chain, t); });
  MotionModel motion(chain, defaultMotionConfig());
  feed(&motion, truth, kT0 - 0.1, kT0 + 0.2, 50, 200);

  DeskewConfig cfg;
  cfg.check_monotone = false;  // the shuffled cloud is legitimately out of order
  const DeskewRun sorted = deskew(cfg, motion, s.points, kT0);
  ASSERT_TRUE(sorted.ok);
  std::set<float> distinct;
  for (const auto& p : s.points) distinct.insert(p.time);
  EXPECT_EQ(sorted.result.groups, distinct.size());
  EXPECT_EQ(sorted.result.groups * 2, s.points.size());  // VLP-32C fires in pairs

  std::vector<size_t> perm(s.points.size());
  for (size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), std::mt19937(7));
  std::vector<VelodynePoint> shuffled(s.points.size());
  for (size_t i = 0; i < perm.size(); ++i) shuffled[i] = s.points[perm[i]];
  const DeskewRun mixed = deskew(cfg, motion, shuffled, kT0);
  ASSERT_TRUE(mixed.ok);
  for (size_t i = 0; i < perm.size(); ++i) {
    const VelodynePoint& a = mixed.target[i];
    const VelodynePoint& b = sorted.target[perm[i]];
    ASSERT_EQ(a.x, b.x);
    ASSERT_EQ(a.y, b.y);
    ASSERT_EQ(a.z, b.z);
    ASSERT_EQ(a.ring, b.ring);
    ASSERT_EQ(a.intensity, b.intensity);
  }
}

TEST(Deskew, InterpolationAcrossAPoseGapIsRefused) {
  const SensorChain chain = velodyneChain();
  TrueMotion truth;
  truth.base = [](double t) { return unicycle(1.0, 0.0)(t - kT0); };
  truth.beta = [](double) { return 0.0; };
  const SyntheticSweep s =
      makeSweep(vlp32c(), kRoom, kT0, [&](double t) { return truth.sensor(chain, t); });
  MotionConfig mc = defaultMotionConfig();
  mc.pose_max_gap = 0.03;
  MotionModel motion(chain, mc);
  // Pose samples every 20 ms, but none between +20 ms and +80 ms (60 ms gap).
  for (double t : {-0.04, -0.02, 0.0, 0.02, 0.08, 0.1, 0.12})
    motion.addPose(kT0 + t, truth.base(kT0 + t));
  for (double t = -0.05; t < 0.2; t += 0.005) motion.addGimbalReading(kT0 + t, 0.0);

  DeskewConfig cfg;
  const DeskewRun dropped = deskew(cfg, motion, s.points, kT0);
  EXPECT_FALSE(dropped.ok);
  EXPECT_TRUE(dropped.result.causes & kCauseMissingPose);
  EXPECT_EQ(dropped.result.pose_problem, DataStatus::PoseGap);
  EXPECT_NE(dropped.result.error.find("gap in the pose stream"), std::string::npos)
      << dropped.result.error;

  cfg.on_bad_data = OnBadData::Partial;
  cfg.keep_dropped_as_nan = true;
  const DeskewRun partial = deskew(cfg, motion, s.points, kT0);
  ASSERT_TRUE(partial.ok) << partial.result.error;
  ASSERT_EQ(partial.target.size(), s.points.size());
  size_t in_gap = 0;
  for (size_t i = 0; i < s.points.size(); ++i) {
    const double rel = s.times[i] - kT0;
    const bool nan = !std::isfinite(partial.target[i].x);
    if (rel > 0.02 + 1e-9 && rel < 0.08 - 1e-9) {
      ++in_gap;
      EXPECT_TRUE(nan) << "point at +" << rel << " s lies in the gap and must not be deskewed";
    } else if (rel <= 0.02 || rel > 0.0806) {
      // Outside the gap (one knot interval after it may go too: the lookup
      // exactly at the sample that ends a gap reports the gap).
      EXPECT_FALSE(nan) << "point at +" << rel << " s has pose data";
      if (!nan) {
        EXPECT_LT((xyz(partial.target[i]) - s.truth[i]).norm(), 1e-4);
      }
    }
  }
  EXPECT_GT(in_gap, 25000u);
  EXPECT_GE(partial.result.missing_pose, in_gap);
  EXPECT_LE(partial.result.missing_pose, in_gap + 400);
  EXPECT_EQ(partial.result.dropped, partial.result.missing_pose);

  cfg.keep_dropped_as_nan = false;  // unorganised: removed instead
  const DeskewRun removed = deskew(cfg, motion, s.points, kT0);
  ASSERT_TRUE(removed.ok);
  EXPECT_EQ(removed.target.size(), s.points.size() - removed.result.dropped);
  for (const auto& p : removed.target) EXPECT_TRUE(std::isfinite(p.x));
}

TEST(Deskew, ImuRefinesRotationBetweenSparsePoses) {
  // Yaw oscillating at 4 Hz, poses only at 10 Hz: slerp between poses misses
  // the oscillation, the 400 Hz gyro follows it.
  const SensorChain chain = velodyneChain();
  TrueMotion truth;
  truth.base = [](double t) {
    return planarPose(0.5, 0.0, 0.06 * std::sin(2 * M_PI * 4.0 * (t - kT0) + 0.3));
  };
  truth.beta = [](double) { return -0.2; };
  const SyntheticSweep s =
      makeSweep(vlp32c(), kRoom, kT0, [&](double t) { return truth.sensor(chain, t); });
  MotionConfig with_imu;
  with_imu.use_imu = true;
  MotionConfig without = with_imu;
  without.use_imu = false;
  MotionModel m_imu(chain, with_imu), m_plain(chain, without);
  for (MotionModel* m : {&m_imu, &m_plain}) feed(m, truth, kT0 - 0.2, kT0 + 0.3, 10, 200, 400);

  const DeskewRun a = deskew(DeskewConfig(), m_imu, s.points, kT0);
  const DeskewRun b = deskew(DeskewConfig(), m_plain, s.points, kT0);
  ASSERT_TRUE(a.ok && b.ok);
  const double e_imu = compare(a.target, s.truth).rms, e_plain = compare(b.target, s.truth).rms;
  EXPECT_GT(e_plain, 5e-3);
  EXPECT_LT(e_imu, e_plain / 10) << "imu " << e_imu << " plain " << e_plain;
  EXPECT_EQ(m_imu.imuFallbacks(), 0u);
}

TEST(Deskew, GimbalLatencyAndZeroOffsetAreApplied) {
  const SensorChain chain = velodyneChain();
  TrueMotion truth;
  truth.base = [](double) { return planarPose(1.0, 0.0, 0.0); };
  truth.beta = [](double t) { return 0.3 + 0.5236 * (t - kT0); };
  const SyntheticSweep s =
      makeSweep(vlp32c(), kRoom, kT0, [&](double t) { return truth.sensor(chain, t); });
  const double latency = 0.008, zero = 0.02;
  MotionConfig mc = defaultMotionConfig();
  MotionModel naive(chain, mc);
  mc.gimbal_time_offset = latency;
  mc.gimbal_zero_offset = zero;
  MotionModel calibrated(chain, mc);
  for (MotionModel* m : {&naive, &calibrated})
    feed(m, truth, kT0 - 0.1, kT0 + 0.2, 50, 200, 0, latency, zero);
  const DeskewRun a = deskew(DeskewConfig(), calibrated, s.points, kT0);
  const DeskewRun b = deskew(DeskewConfig(), naive, s.points, kT0);
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_LT(compare(a.target, s.truth).rms, 2e-5);
  EXPECT_GT(compare(b.target, s.truth).rms, 1e-2);
  // Live change of the offsets through setConfig.
  naive.setConfig(mc);
  const DeskewRun c = deskew(DeskewConfig(), naive, s.points, kT0);
  EXPECT_LT(compare(c.target, s.truth).rms, 2e-5);
}

TEST(Deskew, GimbalExtrapolationBeyondTheBoundIsRefused) {
  const SensorChain chain = velodyneChain();
  TrueMotion truth;
  truth.base = [](double) { return planarPose(0.0, 0.0, 0.0); };
  truth.beta = [](double t) { return 0.5236 * (t - kT0); };
  const SyntheticSweep s =
      makeSweep(vlp32c(), kRoom, kT0, [&](double t) { return truth.sensor(chain, t); });
  MotionConfig mc = defaultMotionConfig();
  mc.gimbal_max_extrapolation = 0.005;
  MotionModel motion(chain, mc);
  for (double t = -0.1; t < 0.3; t += 0.02) motion.addPose(kT0 + t, truth.base(kT0 + t));
  for (double t = -0.05; t <= 0.06 + 1e-9; t += 0.005)
    motion.addGimbalReading(kT0 + t, truth.beta(kT0 + t));
  EXPECT_NEAR(motion.coveredUntil(), kT0 + 0.065, 1e-9);

  DeskewConfig cfg;
  const DeskewRun d = deskew(cfg, motion, s.points, kT0);
  EXPECT_FALSE(d.ok);
  EXPECT_TRUE(d.result.causes & kCauseMissingGimbal);
  EXPECT_EQ(d.result.gimbal_problem, DataStatus::GimbalAfterEnd);
  EXPECT_NE(d.result.error.find("gimbal"), std::string::npos);

  cfg.on_bad_data = OnBadData::Partial;
  const DeskewRun p = deskew(cfg, motion, s.points, kT0);
  ASSERT_TRUE(p.ok);
  size_t beyond = 0;
  for (double t : s.times) beyond += (t - kT0 > 0.065 + 1e-9);
  EXPECT_EQ(p.result.missing_gimbal, beyond);  // the coverage end is a knot: exact split
  for (const auto& q : p.target) EXPECT_LE(q.time, 0.065f + 1e-6f);
  // Within the bound, extrapolated at the last rate: still accurate.
  EXPECT_LT(compare(p.target, s.truth).rms, 1e-4);
}

TEST(Deskew, FixedLidarNeedsNoGimbalData) {
  const SensorChain chain = SensorChain::fromRobotModel(robotModel(), "livox_frame");
  TrueMotion truth;
  truth.base = [](double t) { return unicycle(1.0, 0.5)(t - kT0); };
  truth.beta = [](double) { return 0.0; };
  const SyntheticSweep s =
      makeSweep(vlp32c(), kRoom, kT0, [&](double t) { return truth.sensor(chain, t); });
  MotionModel motion(chain, defaultMotionConfig());
  for (double t = -0.1; t < 0.3; t += 0.01) motion.addPose(kT0 + t, truth.base(kT0 + t));
  const DeskewRun run = deskew(DeskewConfig(), motion, s.points, kT0);
  ASSERT_TRUE(run.ok) << run.result.error;
  EXPECT_LT(compare(run.target, s.truth).rms, 3e-5);
}

TEST(Deskew, GyroRotationBeatsSlippingOdometryWithinASweep) {
  // Wheel odometry whose yaw rate is 4 % off (slip, track error) while the
  // gyro is right: ImuMode::Sweep takes the sweep's rotation from the gyro,
  // Interval pins it to the odometry at every pose sample.
  const SensorChain chain = velodyneChain();
  TrueMotion truth;
  truth.base = [](double t) { return unicycle(1.0, 0.5, 1.0, 0.5, 0.1)(t - kT0); };
  truth.beta = [](double t) { return -0.2 + 0.5236 * (t - kT0); };
  const SyntheticSweep s =
      makeSweep(vlp32c(), kRoom, kT0, [&](double t) { return truth.sensor(chain, t); });
  TrueMotion odom = truth;
  odom.base = [](double t) { return unicycle(1.0, 0.52, 1.0, 0.5, 0.1)(t - kT0); };
  MotionConfig sweep_mode;
  sweep_mode.imu_mode = MotionConfig::ImuMode::Sweep;
  MotionConfig interval_mode = sweep_mode;
  interval_mode.imu_mode = MotionConfig::ImuMode::Interval;
  MotionModel a(chain, sweep_mode), b(chain, interval_mode);
  for (MotionModel* m : {&a, &b}) {
    feed(m, odom, kT0 - 0.2, kT0 + 0.3, 50, 250);                 // poses + gimbal
    feedImu(m, truth, kT0 - 0.2, kT0 + 0.3, 400);                  // the gyro (true)
  }
  DeskewConfig cfg;
  cfg.stamp_at = StampAt::First;
  const DeskewRun ra = deskew(cfg, a, s.points, kT0, true), rb = deskew(cfg, b, s.points, kT0, true);
  ASSERT_TRUE(ra.ok && rb.ok);
  // Compare in base_link at the stamp (the odometry's absolute pose is off anyway).
  auto baseError = [&](const DeskewRun& r) {
    std::vector<Eigen::Vector3d> truth_base;
    const Eigen::Isometry3d ref_T_world = truth.base(kT0).inverse();
    for (const auto& q : s.truth) truth_base.push_back(ref_T_world * q);
    double sum = 0;
    for (size_t i = 0; i < s.points.size(); ++i) sum += (xyz(r.base[i]) - truth_base[i]).squaredNorm();
    return std::sqrt(sum / s.points.size());
  };
  const double e_sweep = baseError(ra), e_interval = baseError(rb);
  EXPECT_GT(e_interval, 2e-3);
  EXPECT_LT(e_sweep, e_interval / 20) << "sweep " << e_sweep << " interval " << e_interval;
}

TEST(Deskew, GimbalSmoothingReducesEncoderQuantisation) {
  // A 14-bit encoder (0.38 mrad steps) read at 250 Hz while the gimbal turns at 30 deg/s.
  const SensorChain chain = velodyneChain();
  TrueMotion truth;
  truth.base = [](double) { return planarPose(1.0, 0.3, 0.0); };
  truth.beta = [](double t) { return 0.1 + 0.5236 * (t - kT0); };
  const SyntheticSweep s =
      makeSweep(vlp32c(), kRoom, kT0, [&](double t) { return truth.sensor(chain, t); });
  const double q = 2 * M_PI / 16384;
  MotionConfig smooth, raw;
  smooth.use_imu = raw.use_imu = false;
  smooth.gimbal_smoothing = 9;
  raw.gimbal_smoothing = 1;
  MotionModel a(chain, smooth), b(chain, raw);
  for (MotionModel* m : {&a, &b}) {
    for (double t = kT0 - 0.2; t < kT0 + 0.3; t += 0.02) m->addPose(t, truth.base(t));
    for (double t = kT0 - 0.2; t < kT0 + 0.3; t += 0.004) m->addGimbalReading(t, std::round(truth.beta(t) / q) * q);
  }
  const DeskewRun ra = deskew(DeskewConfig(), a, s.points, kT0), rb = deskew(DeskewConfig(), b, s.points, kT0);
  ASSERT_TRUE(ra.ok && rb.ok);
  const double e_smooth = compare(ra.target, s.truth).rms, e_raw = compare(rb.target, s.truth).rms;
  EXPECT_GT(e_raw, 1.5e-4);
  EXPECT_LT(e_smooth, 0.7 * e_raw) << "smoothed " << e_smooth << " raw " << e_raw;
}
