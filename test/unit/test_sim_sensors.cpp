// The sensor models on the simulator core: VLP-32C geometry (to 1 mm),
// firing timing and rings, motion distortion (thesis Fig. 3.5 case), packets,
// truth points, determinism; RPLiDAR S2 geometry and per-sample timing; IMU;
// true mounts and time offsets.
#include "sim_test_util.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

using namespace robobim;
using namespace robobim::sim;
using namespace robobim::sim::test;

namespace {

const double kInf = std::numeric_limits<double>::infinity();

std::string roomWorld() { return root() + "/config/worlds/single_room.yaml"; }

// Analytic single_room.yaml: clear box x 0..6, y 0..5, z 0..2.6, a door in
// the west wall (y 3.05..3.95, z < 2.1), the table box and the column.
struct Room {
  enum Hit { None, Plane, Table, Column, Door };
  static Hit hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double* t_out) {
    const Eigen::Vector3d lo(0, 0, 0), hi(6, 5, 2.6);
    double t_exit = kInf;
    int axis = -1;
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0) continue;
      const double t = ((d[k] > 0 ? hi[k] : lo[k]) - o[k]) / d[k];
      if (t > 0 && t < t_exit) {
        t_exit = t;
        axis = k;
      }
    }
    Hit what = Plane;
    double t_best = t_exit;
    const Eigen::Vector3d e = o + t_exit * d;
    if (axis == 0 && d.x() < 0 && e.y() > 3.0 && e.y() < 4.0 && e.z() < 2.15) what = Door;
    // Table: slab test.
    const Eigen::Vector3d blo(3.6, 3.25, 0.0), bhi(4.8, 3.95, 0.75);
    double t0 = 0, t1 = kInf;
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0) {
        if (o[k] < blo[k] || o[k] > bhi[k]) t0 = kInf;
        continue;
      }
      double a = (blo[k] - o[k]) / d[k], b = (bhi[k] - o[k]) / d[k];
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
    }
    if (t0 <= t1 && t0 > 0 && t0 < t_best) {
      t_best = t0;
      what = Table;
    }
    // Column: r 0.2 at (1.6, 3.8), floor to ceiling.
    const Eigen::Vector2d c(1.6, 3.8), oc = o.head<2>() - c, dd = d.head<2>();
    const double qa = dd.squaredNorm(), qb = 2 * oc.dot(dd), qc = oc.squaredNorm() - 0.04;
    const double disc = qb * qb - 4 * qa * qc;
    if (qa > 0 && disc >= 0) {
      const double t = (-qb - std::sqrt(disc)) / (2 * qa);
      if (t > 0 && t < t_best) {
        t_best = t;
        what = Column;
      }
    }
    *t_out = t_best;
    return what;
  }
};

struct Recorder {
  std::vector<VelodyneCloud> clouds;
  std::vector<NavScan> scans;
  std::vector<GroundTruthSample> truth;
  std::vector<GimbalSample> gimbal;
  std::vector<ImuSample> imu;
  SimOutputs outputs() {
    SimOutputs o;
    o.velodyne = [this](const VelodyneCloud& c) { clouds.push_back(c); };
    o.nav_scan = [this](const NavScan& s) { scans.push_back(s); };
    o.ground_truth = [this](const GroundTruthSample& s) { truth.push_back(s); };
    o.joint_state = [this](const GimbalSample& s) { gimbal.push_back(s); };
    o.imu = [this](const ImuSample& s) { imu.push_back(s); };
    return o;
  }
  // Linear interpolation of the recorded truth (independent of the
  // simulator's own history).
  Pose2D poseAt(double t) const {
    for (size_t i = 1; i < truth.size(); ++i)
      if (truth[i].time >= t) {
        const auto& a = truth[i - 1];
        const auto& b = truth[i];
        const double u = (t - a.time) / (b.time - a.time);
        Pose2D p;
        p.x = a.pose.x + u * (b.pose.x - a.pose.x);
        p.y = a.pose.y + u * (b.pose.y - a.pose.y);
        p.yaw = a.pose.yaw + u * std::remainder(b.pose.yaw - a.pose.yaw, 2 * M_PI);
        return p;
      }
    ADD_FAILURE() << "no truth at " << t;
    return truth.back().pose;
  }
  double gimbalAt(double t) const {
    for (size_t i = 1; i < gimbal.size(); ++i)
      if (gimbal[i].true_time >= t) {
        const auto& a = gimbal[i - 1];
        const auto& b = gimbal[i];
        const double u = (t - a.true_time) / (b.true_time - a.true_time);
        return a.state.angle + u * (b.state.angle - a.state.angle);
      }
    ADD_FAILURE() << "no gimbal sample at " << t;
    return gimbal.back().state.angle;
  }
};

Eigen::Isometry3d velodyneInWorld(const Simulator& sim, const Pose2D& base, double gimbal) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(base.x, base.y, 0);
  t.linear() = Eigen::AngleAxisd(base.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return t * sim.trueModel().linkPose("velodyne", gimbal);
}

SimConfig lidarConfig(bool noise = false) {
  SimConfig c = baseConfig(roomWorld(), noise);
  c.velodyne = true;
  c.nav_lidar = true;
  return c;
}

GimbalCommandData sweepCommand() {
  GimbalCommandData g;
  g.mode = GimbalCommandData::SWEEP;
  g.sweep_min = -1.0472;
  g.sweep_max = 1.0472;
  g.sweep_rate = 0.5236;  // 30 deg/s
  g.arm = true;           // the firmware starts disarmed
  return g;
}

}  // namespace

TEST(SimVelodyne, EveryReturnLiesAtTheAnalyticRangeToAMillimetre) {
  Simulator sim(lidarConfig());
  Recorder rec;
  sim.setOutputs(rec.outputs());
  sim.runUntil(sim.time() + 0.21);
  ASSERT_GE(rec.clouds.size(), 2u);
  const VelodyneCloud& cloud = rec.clouds[1];
  // Robot and gimbal (disabled, at rest at 0) do not move: one sensor pose.
  const Eigen::Isometry3d pose = sim.trueLinkPose("velodyne");
  size_t checked = 0, column = 0;
  for (const auto& p : cloud.points) {
    const Eigen::Vector3d local(p.x, p.y, p.z);
    const double range = local.norm();
    const Eigen::Vector3d d = pose.linear() * local / range;
    double t;
    const Room::Hit h = Room::hit(pose.translation(), d, &t);
    ASSERT_NE(h, Room::None);
    if (h == Room::Door) continue;
    if (h == Room::Column) {
      // Faceted within 1 mm of the circle; grazing rays excepted.
      ++column;
      continue;
    }
    ASSERT_NEAR(range, t, 1e-3) << "ring " << p.ring << " time " << p.time;
    ++checked;
  }
  EXPECT_GT(checked, 50000u);
  EXPECT_GT(column, 100u);
  // The sensor sees all of the room: floor, ceiling and the four walls.
  EXPECT_GT(cloud.points.size(), 0.98 * cloud.firings);
}

TEST(SimVelodyne, FiringTimesFollowTheTimingTableAndRingsTheVerticalAngles) {
  for (const std::string timing : {"velodyne", "thesis"}) {
    SimConfig c = lidarConfig();
    c.vlp_timing = timing;
    Simulator sim(c);
    Recorder rec;
    sim.setOutputs(rec.outputs());
    sim.runUntil(sim.time() + 0.31);
    const Vlp32Config& v = sim.vlp32c();
    ASSERT_EQ(v.timing, timing);
    const double cycle = timing == "velodyne" ? 55.296e-6 : 46.08e-6;
    const double group = timing == "velodyne" ? 2.304e-6 : 1.152e-6;
    const int per_group = timing == "velodyne" ? 2 : 1;
    EXPECT_DOUBLE_EQ(v.cycle, cycle);
    std::vector<double> sorted = v.vertical_angles;
    std::sort(sorted.begin(), sorted.end());
    ASSERT_GE(rec.clouds.size(), 3u);
    for (size_t k = 1; k < 3; ++k) {
      const VelodyneCloud& cl = rec.clouds[k];
      // One revolution = 0.1 s of firings: 32 lasers x 0.1 / cycle.
      EXPECT_NEAR(static_cast<double>(cl.firings), 32 * 0.1 / cycle, 33.0);
      EXPECT_NEAR(cl.stamp - rec.clouds[k - 1].stamp, 0.1, cycle);
      float last = -1;
      for (const auto& p : cl.points) {
        ASSERT_GE(p.time, last);  // monotone in firing order
        ASSERT_GE(p.time, 0.f);
        ASSERT_LT(p.time, 0.1f);
        last = p.time;
        // Time since sim start modulo the cycle is one of the group offsets.
        const double since = cl.true_time - c.start_time + p.time;
        const double in_cycle = since - std::floor(since / cycle + 1e-6) * cycle;
        const double slot = in_cycle / group;
        ASSERT_NEAR(slot, std::round(slot), 0.02) << timing << " in_cycle " << in_cycle;
        // Slots past the last group only by float rounding at the cycle's end.
        const long slots_per_cycle = std::lround(cycle / group);
        ASSERT_LT(std::lround(slot) % slots_per_cycle, 32 / per_group);
        // Elevation in the sensor frame is the ring's vertical angle.
        const double elevation = std::atan2(p.z, std::hypot(p.x, p.y));
        ASSERT_NEAR(elevation, sorted[p.ring], 2e-5) << "ring " << p.ring;
      }
    }
    // Lasers 0..31 of one cycle fire in their id order: a whole cycle's
    // points (the room returns every ray) carry the table's rings in order.
    const VelodyneCloud& cl = rec.clouds[1];
    size_t i = 0;
    auto slotOf = [&](size_t j) {
      const double since = cl.true_time - c.start_time + cl.points[j].time;
      const double in_cycle = since - std::floor(since / cycle + 1e-6) * cycle;
      return std::lround(in_cycle / group) % std::lround(cycle / group);
    };
    while (i + 32 < cl.points.size() && !(slotOf(i) == 0 && slotOf(i + 31) == 32 / per_group - 1)) ++i;
    ASSERT_LT(i + 32, cl.points.size());
    for (int l = 0; l < 32; ++l) EXPECT_EQ(cl.points[i + l].ring, v.ring[l]) << timing << " laser " << l;
    EXPECT_EQ(v.ring[0], 0);   // laser 0 is -25 deg, the lowest
    EXPECT_EQ(v.ring[29], 31); // laser 29 is +15 deg, the highest
  }
}

// Thesis Fig. 3.5: robot at 1 m/s, gimbal sweeping at 30 deg/s. Points of
// one revolution transformed with the pose of the revolution's start deviate
// from the wall by exactly what the motion between the start and each
// point's firing predicts; with robot and gimbal still they lie on it.
TEST(SimVelodyne, MotionDistortionIsWhatTheMotionPredicts) {
  for (const bool moving : {true, false}) {
    SimConfig c = lidarConfig();
    // Truth at every physics step, so that the test's own interpolation of
    // the gimbal angle is exact to the step.
    c.joint_state_rate = c.ground_truth_rate = c.physics_rate;
    Simulator sim(c);
    Recorder rec;
    sim.setOutputs(rec.outputs());
    if (moving) {
      ASSERT_EQ(sim.commandGimbal(sweepCommand()), "");
    }
    drive(sim, moving ? 1.0 : 0.0, 0.0, 1.7);
    // A revolution while at constant 1 m/s (reached after 1 s) and mid-sweep.
    const VelodyneCloud* cl = nullptr;
    for (const auto& c : rec.clouds)
      if (c.true_time > sim.config().start_time + 1.2) {
        cl = &c;
        break;
      }
    ASSERT_NE(cl, nullptr);
    const Pose2D p0 = rec.poseAt(cl->true_time);
    const Eigen::Isometry3d t_start = velodyneInWorld(sim, p0, rec.gimbalAt(cl->true_time));
    if (moving) {
      EXPECT_NEAR(rec.truth.back().v, 1.0, 1e-9);
      // Either direction: from rest the firmware heads for the farther end (a tie: -60 deg).
      const double rate = (rec.gimbalAt(cl->true_time + 0.09) - rec.gimbalAt(cl->true_time)) / 0.09;
      EXPECT_NEAR(std::abs(rate), 0.5236, 0.01);
    }
    size_t on_wall = 0;
    double max_dev = 0;
    for (const auto& p : cl->points) {
      const double t = cl->true_time + p.time;
      const Eigen::Vector3d local(p.x, p.y, p.z);
      const Eigen::Isometry3d t_true = velodyneInWorld(sim, rec.poseAt(t), rec.gimbalAt(t));
      const Eigen::Vector3d w = t_true * local;
      // Which of the room's six planes the point lies on (away from edges
      // and the door): its normal axis and offset.
      const Eigen::Vector3d lo(0, 0, 0), hi(6, 5, 2.6);
      int axis = -1;
      double offset = 0;
      for (int k = 0; k < 3; ++k)
        for (const double b : {lo[k], hi[k]})
          if (std::abs(w[k] - b) < 2e-3) {
            axis = k;
            offset = b;
          }
      if (axis < 0) continue;  // table, column
      // Skip the feet of the table and the column (their sides meet the floor).
      if (w.x() > 3.55 && w.x() < 4.85 && w.y() > 3.2 && w.y() < 4.0) continue;
      if ((w.head<2>() - Eigen::Vector2d(1.6, 3.8)).norm() < 0.25) continue;
      bool inner = true;
      for (int k = 0; k < 3; ++k)
        if (k != axis && (w[k] < lo[k] + 0.2 || w[k] > hi[k] - 0.2)) inner = false;
      if (!inner || (axis == 0 && offset == 0 && w.y() > 2.8 && w.y() < 4.2)) continue;
      ++on_wall;
      ASSERT_NEAR(w[axis], offset, 1e-3);  // the truth poses put every point on its plane
      const double deviation = (t_start * local)[axis] - offset;
      // Predicted: the same sensor-frame point under the start pose minus
      // under its own pose, along the plane's normal.
      const double predicted = (t_start * local - t_true * local)[axis];
      ASSERT_NEAR(deviation, predicted, 1e-3);
      max_dev = std::max(max_dev, std::abs(deviation));
    }
    EXPECT_GT(on_wall, 20000u);
    if (moving) EXPECT_GT(max_dev, 0.05) << "the distortion must be real";
    else EXPECT_LT(max_dev, 1e-3);
  }
}

TEST(SimVelodyne, PacketModeHas384FiringsPerPacket) {
  SimConfig c = lidarConfig();
  c.vlp_packets = true;
  c.nav_lidar = false;
  Simulator sim(c);
  Recorder rec;
  sim.setOutputs(rec.outputs());
  sim.runUntil(sim.time() + 0.02);
  ASSERT_GT(rec.clouds.size(), 25u);
  for (size_t i = 0; i < rec.clouds.size(); ++i) {
    EXPECT_EQ(rec.clouds[i].firings, 384u);
    EXPECT_TRUE(rec.clouds[i].packet);
    for (const auto& p : rec.clouds[i].points) EXPECT_LT(p.time, 12 * 55.296e-6);
    if (i > 0) {
      EXPECT_NEAR(rec.clouds[i].stamp - rec.clouds[i - 1].stamp, 12 * 55.296e-6, 1e-9);
    }
  }
}

TEST(SimVelodyne, TruthPointsMatchTheCloudPointForPoint) {
  for (const bool noise : {false, true}) {
    SimConfig c = lidarConfig(noise);
    c.truth_points = true;
    c.nav_lidar = false;
    Simulator sim(c);
    Recorder rec;
    sim.setOutputs(rec.outputs());
    ASSERT_EQ(sim.commandGimbal(sweepCommand()), "");
    drive(sim, 0.8, 0.2, 1.5);
    const VelodyneCloud& cl = rec.clouds.back();
    ASSERT_EQ(cl.truth_world.size(), cl.points.size());
    double sum2 = 0;
    for (size_t i = 0; i < cl.points.size(); ++i) {
      const auto& p = cl.points[i];
      const double t = cl.true_time + p.time;
      const Eigen::Vector3d w = velodyneInWorld(sim, rec.poseAt(t), rec.gimbalAt(t)) *
                                Eigen::Vector3d(p.x, p.y, p.z);
      const double e = (w - cl.truth_world[i].cast<double>()).norm();
      sum2 += e * e;
      ASSERT_LT(e, noise ? 0.1 : 1e-3);
    }
    const double rms = std::sqrt(sum2 / cl.points.size());
    if (noise) EXPECT_NEAR(rms, sim.vlp32c().range_noise_sigma, 0.003);  // 1.5 cm range noise
    else EXPECT_LT(rms, 2e-4);
  }
}

TEST(SimVelodyne, DeterministicForASeed) {
  auto run = [](uint64_t seed) {
    SimConfig c = lidarConfig(true);
    c.seed = seed;
    Simulator sim(c);
    Recorder rec;
    sim.setOutputs(rec.outputs());
    EXPECT_EQ(sim.commandGimbal(sweepCommand()), "");
    drive(sim, 0.5, 0.1, 0.35);
    return rec;
  };
  const Recorder a = run(5), b = run(5), c = run(6);
  ASSERT_EQ(a.clouds.size(), b.clouds.size());
  auto same = [](const VelodynePoint& p, const VelodynePoint& q) {
    return p.x == q.x && p.y == q.y && p.z == q.z && p.intensity == q.intensity && p.ring == q.ring &&
           p.time == q.time;
  };
  for (size_t i = 0; i < a.clouds.size(); ++i) {
    ASSERT_EQ(a.clouds[i].points.size(), b.clouds[i].points.size());
    for (size_t j = 0; j < a.clouds[i].points.size(); ++j)
      ASSERT_TRUE(same(a.clouds[i].points[j], b.clouds[i].points[j])) << "cloud " << i << " point " << j;
  }
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (size_t i = 0; i < a.imu.size(); ++i)
    EXPECT_EQ(a.imu[i].linear_acceleration, b.imu[i].linear_acceleration);
  EXPECT_EQ(a.scans.back().ranges, b.scans.back().ranges);
  EXPECT_NE(a.scans.back().ranges, c.scans.back().ranges);
  size_t differ = 0;
  for (size_t j = 0; j < std::min(a.clouds.back().points.size(), c.clouds.back().points.size()); ++j)
    differ += !same(a.clouds.back().points[j], c.clouds.back().points[j]);
  EXPECT_GT(differ, a.clouds.back().points.size() / 2);  // another seed, other noise
}

TEST(SimNavLidar, RangesAreTheAnalyticDistancesAndEachSampleHasItsTime) {
  Simulator sim(lidarConfig());
  Recorder rec;
  sim.setOutputs(rec.outputs());
  sim.runUntil(sim.time() + 0.25);
  ASSERT_GE(rec.scans.size(), 2u);
  const NavScan& s = rec.scans[1];
  ASSERT_EQ(s.ranges.size(), 3200u);
  EXPECT_DOUBLE_EQ(s.time_increment, 0.1 / 3200);
  EXPECT_DOUBLE_EQ(s.scan_time, 0.1);
  EXPECT_NEAR(s.stamp - rec.scans[0].stamp, 0.1, 1e-9);
  const Eigen::Isometry3d nav = sim.trueLinkPose("nav_laser");
  size_t door = 0, checked = 0;
  for (size_t i = 0; i < s.ranges.size(); ++i) {
    const double a = s.angle_min + i * s.angle_increment;
    const Eigen::Vector3d d = nav.linear() * Eigen::Vector3d(std::cos(a), std::sin(a), 0);
    double t;
    const Room::Hit h = Room::hit(nav.translation(), d, &t);
    if (h == Room::Door) {
      // Straight out through the door into nothing: no return (+inf, REP 117).
      if (std::isinf(s.ranges[i])) ++door;
      continue;
    }
    if (h == Room::Column) continue;  // faceted cylinder: see the VLP-32C test
    ASSERT_NEAR(s.ranges[i], t, 1e-3) << "sample " << i;
    ++checked;
  }
  EXPECT_GT(door, 10u);
  EXPECT_GT(checked, 3000u);

  // Moving at 1 m/s: the sample straight ahead (index 1600, 50 ms into the
  // scan) measures from where the laser was at its own time.
  Simulator moving(lidarConfig());
  Recorder r2;
  moving.setOutputs(r2.outputs());
  drive(moving, 1.0, 0.0, 1.6);
  const NavScan& m = r2.scans.back();
  const size_t ahead = 1600;
  ASSERT_NEAR(m.angle_min + ahead * m.angle_increment, 0.0, 1e-9);
  const double t_sample = m.true_time + ahead * m.time_increment;
  const double x_laser = r2.poseAt(t_sample).x + 0.60;  // nav_laser 0.60 m ahead of base_link
  EXPECT_NEAR(m.ranges[ahead], 6.0 - x_laser, 1e-3);
  // ... and not from where it was at the scan's start (5 cm earlier).
  EXPECT_GT(std::abs(m.ranges[ahead] - (6.0 - r2.poseAt(m.true_time).x - 0.60)), 0.04);
}

TEST(SimImu, SpecificForceAndRateInATurnNoiseFree) {
  Simulator sim(baseConfig(hallWorld()));
  Recorder rec;
  sim.setOutputs(rec.outputs());
  drive(sim, 0.5, 0.25, 4.0);
  const ImuSample& s = rec.imu.back();
  // imu_link is 0.30 m ahead of base_link, axes aligned: yaw rate 0.25,
  // lateral v*omega, centripetal -omega^2 * 0.30 along x, gravity up.
  EXPECT_NEAR(s.angular_velocity.z(), 0.25, 1e-9);
  EXPECT_NEAR(s.angular_velocity.x(), 0.0, 1e-9);
  EXPECT_NEAR(s.linear_acceleration.x(), -0.25 * 0.25 * 0.30, 1e-9);
  EXPECT_NEAR(s.linear_acceleration.y(), 0.5 * 0.25, 1e-9);
  EXPECT_NEAR(s.linear_acceleration.z(), 9.80665, 1e-9);
  EXPECT_NEAR(s.stamp - rec.imu[rec.imu.size() - 2].stamp, 1.0 / 400, 1e-9);
}

TEST(SimImu, NoiseMatchesTheMti630Densities) {
  Simulator sim(baseConfig(hallWorld(), true));
  Recorder rec;
  sim.setOutputs(rec.outputs());
  sim.runUntil(sim.time() + 10.0);
  ASSERT_EQ(rec.imu.size(), 4000u);
  const ImuConfig& ic = sim.imuConfig();
  Eigen::Vector3d mean_w = Eigen::Vector3d::Zero(), mean_a = Eigen::Vector3d::Zero();
  for (const auto& s : rec.imu) {
    mean_w += s.angular_velocity / rec.imu.size();
    mean_a += s.linear_acceleration / rec.imu.size();
  }
  double var_w = 0, var_a = 0;
  for (const auto& s : rec.imu) {
    var_w += std::pow(s.angular_velocity.x() - mean_w.x(), 2) / rec.imu.size();
    var_a += std::pow(s.linear_acceleration.y() - mean_a.y(), 2) / rec.imu.size();
  }
  EXPECT_NEAR(std::sqrt(var_w), ic.gyro_noise_density * std::sqrt(ic.rate), 0.1 * ic.gyro_noise_density * 20);
  EXPECT_NEAR(std::sqrt(var_a), ic.accel_noise_density * std::sqrt(ic.rate), 0.1 * ic.accel_noise_density * 20);
  // Means are the bias (a few bias-stability sigmas) plus gravity.
  EXPECT_LT(mean_w.norm(), 6 * ic.gyro_bias_stability + 5e-4);
  EXPECT_NEAR(mean_a.z(), 9.80665, 6 * ic.accel_bias_stability + 1e-3);
}

TEST(SimTrueMounts, MountsOffsetsAndStampsAreTheTrueOnes) {
  const std::string mounts = writeTemp("true_mounts.yaml",
      "nav_laser:   {xyz: [0.30, 0.01, 0.45], rpy: [0.0, 0.0, 0.02]}\n"
      "gimbal_base: {xyz: [0.10, 0.00, 0.80], rpy: [0.005, -0.01, 0.0]}\n"
      "gimbal_zero_offset: 0.01\n"
      "time_offsets: {nav_scan: 0.004, velodyne_points: -0.002, gimbal: 0.001}\n"
      "wheel: {left_radius_scale: 1.004, right_radius_scale: 0.997, track_scale: 1.01}\n");
  SimConfig c = lidarConfig();
  c.true_mounts = mounts;
  Simulator sim(c);
  Recorder rec;
  sim.setOutputs(rec.outputs());
  GimbalCommandData hold;
  hold.mode = GimbalCommandData::ANGLE;
  hold.angle = 0.3;
  hold.arm = true;
  ASSERT_EQ(sim.commandGimbal(hold), "");
  sim.runUntil(sim.time() + 1.21);
  // The URDF is untouched; the truth has the file's mounts.
  EXPECT_NEAR(sim.nominalModel().jointOrigin("nav_laser").translation().x(), 0.60, 1e-12);
  EXPECT_NEAR(sim.trueModel().jointOrigin("nav_laser").translation().x(), 0.30, 1e-12);
  // Stamps = true time + offset.
  EXPECT_NEAR(rec.scans.back().stamp - rec.scans.back().true_time, 0.004, 1e-12);
  EXPECT_NEAR(rec.clouds.back().stamp - rec.clouds.back().true_time, -0.002, 1e-12);
  EXPECT_NEAR(rec.gimbal.back().stamp - rec.gimbal.back().true_time, 0.001, 1e-12);
  // The encoder reads truth + 0.01 (to one count of the firmware axis'
  // 8192-count encoder); the controller servoes the reading.
  const GimbalAxisState& g = rec.gimbal.back().state;
  EXPECT_NEAR(g.measured_angle - g.angle, 0.01, 2 * M_PI / 8192);
  EXPECT_NEAR(g.measured_angle, 0.3, 2e-3);
  // The scan is cast from the true nav_laser pose (0.30 m ahead, yawed 0.02 rad).
  const NavScan& s = rec.scans.back();
  const Eigen::Isometry3d nav = sim.trueLinkPose("nav_laser");
  EXPECT_NEAR(nav.translation().x(), 1.0 + 0.30, 1e-9);
  for (size_t i = 1500; i < 1700; ++i) {
    const double a = s.angle_min + i * s.angle_increment;
    const Eigen::Vector3d d = nav.linear() * Eigen::Vector3d(std::cos(a), std::sin(a), 0);
    double t;
    ASSERT_EQ(Room::hit(nav.translation(), d, &t), Room::Plane);
    EXPECT_NEAR(s.ranges[i], t, 1e-3);
  }
  EXPECT_DOUBLE_EQ(sim.trueMounts().track_scale, 1.01);
}

TEST(SimTrueMounts, BadFilesNameTheLine) {
  const RobotModel model = RobotModel::loadDefault(root());
  auto err = [&](const std::string& text) {
    try {
      CalibrationFile::parse(text, "tm.yaml", &model);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(err("nav_laser: {xyz: [0, 0, 0]}\nlidar_top: {xyz: [0, 0, 1]}\n").find("tm.yaml:2: unknown key 'lidar_top'"),
            std::string::npos);
  EXPECT_NE(err("time_offsets: {camera: 0.1}\n").find("unknown stream 'camera'"), std::string::npos);
  EXPECT_NE(err("nav_laser: {xyz: [0, 0]}\n").find("list of 3 numbers"), std::string::npos);
  EXPECT_NE(err("wheel: {left_radius_scale: 0}\n").find("between 0.5 and 2"), std::string::npos);
  EXPECT_NE(err("base_link: {xyz: [0, 0, 0]}\n").find("root link"), std::string::npos);
  EXPECT_NE(err("gimbal_zero_offset: abc\n").find("not a number"), std::string::npos);
  EXPECT_EQ(err(""), "");
}
