// End to end on the simulator core (ROS-free): a calibration drive with true
// mounts a few cm / degrees off the URDF, the real odometry front-ends and
// floor extraction, the calibration, and its estimate against the
// simulator's truth. Also the floor-plane fit on its own.
#include "robobim/calibration/calibrator.h"
#include "robobim/calibration/frontend.h"
#include "robobim/calibration/sim_drive.h"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "calibration_test_util.h"

using namespace robobim;
using namespace robobim::calibration;
using robobim::calibration::test::names;
using robobim::calibration::test::unobservable;

namespace {

const std::vector<double> kHolds = {0.0, -0.35, 0.35};

// Long enough for turns both ways at every gimbal hold (about 3.3 figure-
// eights, 60 m); the simulation and both front-ends take ~4 min of CPU for
// it. At 90 s the nav_scan time offset came out at 1.5 ms (target 1 ms).
constexpr double DRIVE_SECONDS = 120;

// One drive for every test of this file (the simulation is the slow part).
const SimDriveResult& drive() {
  static const SimDriveResult r = [] {
    SimDriveConfig c;
    c.package_dir = ROBOBIM_SOURCE_DIR;
    c.true_mounts = std::string(ROBOBIM_SOURCE_DIR) + "/config/calibration/true_mounts_example.yaml";
    c.duration = DRIVE_SECONDS;
    c.gimbal_angles = kHolds;
    c.hold_time = 12;
    return runSimulatedCalibrationDrive(c);
  }();
  return r;
}

}  // namespace

TEST(FloorPlane, RecoversATiltedFloorAmongClutter) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::uniform_real_distribution<double> u(-6.0, 6.0);
  const Eigen::Vector3d n = Eigen::Vector3d(0.05, -0.12, 1.0).normalized();
  const double d = 1.25;
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector3d p(u(rng), u(rng), 0);
    p.z() = (-d - n.x() * p.x() - n.y() * p.y()) / n.z() + noise(rng);
    pts.push_back(p);
  }
  for (int i = 0; i < 2000; ++i) pts.emplace_back(u(rng), u(rng), u(rng) * 0.3);  // walls, boxes
  GroundPlaneObservation g;
  std::string why;
  // Guess: the floor 10 cm and 3 degrees off.
  const Eigen::Vector3d ng = Eigen::Vector3d(0.0, -0.07, 1.0).normalized();
  ASSERT_TRUE(fitFloorPlane(pts, Eigen::Vector4d(ng.x(), ng.y(), ng.z(), d + 0.1), 0.25, 0.04, 8.0, 200, &g, &why))
      << why;
  EXPECT_LT(std::acos(std::min(1.0, g.normal.dot(n))), 0.1 * M_PI / 180);
  EXPECT_NEAR(g.d, d, 0.003);
  // The covariance is rank 3 and says about as much as the scatter.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(g.covariance);
  EXPECT_LT(es.eigenvalues()[0], 1e-12);
  EXPECT_GT(es.eigenvalues()[1], 0.0);
  EXPECT_LT(std::sqrt(g.covariance(3, 3)), 0.003);
}

TEST(FloorPlane, SaysWhyWhenThereIsNoFloor) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 500; ++i) pts.emplace_back(3.0, 0.01 * i, 0.5);  // one wall line
  GroundPlaneObservation g;
  std::string why;
  EXPECT_FALSE(fitFloorPlane(pts, Eigen::Vector4d(0, 0, 1, 1.2), 0.25, 0.04, 8.0, 200, &g, &why));
  EXPECT_NE(why.find("floor points"), std::string::npos) << why;
  EXPECT_FALSE(fitFloorPlane(pts, Eigen::Vector4d(0, 0, 0, 0), 0.25, 0.04, 8.0, 200, &g, &why));
  EXPECT_NE(why.find("invalid"), std::string::npos) << why;
}

TEST(CalibrationOnSimulator, FrontEndsProduceAllStreams) {
  const SimDriveResult& d = drive();
  EXPECT_EQ(d.collisions, 0u);
  EXPECT_GT(d.distance, 0.4 * DRIVE_SECONDS);  // 0.5 m/s mean commanded
  EXPECT_GT(d.data.wheel.size(), static_cast<size_t>(49 * DRIVE_SECONDS));   // 50 Hz
  EXPECT_GT(d.data.nav.size(), static_cast<size_t>(9.5 * DRIVE_SECONDS));    // 10 Hz, none lost
  EXPECT_GT(d.data.lidar.size(), static_cast<size_t>(9.5 * DRIVE_SECONDS));  // 10 Hz
  EXPECT_GT(d.data.ground.size(), static_cast<size_t>(1.5 * DRIVE_SECONDS)); // one per 0.5 s, most sweeps
  EXPECT_EQ(d.stats.scans_lost, 0);
  EXPECT_EQ(d.stats.sweeps_rejected, 0);
  for (const auto& m : d.stats.messages) ADD_FAILURE() << m;
}

TEST(CalibrationOnSimulator, RecoversTheTrueMounts) {
  const SimDriveResult& d = drive();
  CalibrationOptions opt;
  const CalibrationResult r = calibrate(d.data, d.geometry, d.nominal, opt);
  const TruthErrors e = compareWithTruth(r, d.truth, d.nominal, d.geometry, kHolds);
  // The accuracy targets for observable parameters.
  EXPECT_LT(e.nav_xy_mm, 5.0);
  EXPECT_LT(e.nav_yaw_deg, 0.1);
  EXPECT_LT(e.gimbal_yaw_deg, 0.1);
  EXPECT_LT(e.lidar_rollpitch_deg, 0.1);
  EXPECT_LT(e.gimbal_zero_deg, 0.05);
  EXPECT_LT(e.gimbal_xyz_mm, 5.0);
  // Time offsets: nav_scan and velodyne_points to the 1 ms. The
  // gimbal's offset is seen only while the gimbal moves (between holds, a
  // few tenths of a second per hold on this drive): when the data call it
  // observable its sigma is several ms, and the estimate must then agree
  // with the truth within that sigma (an honest sigma, not the 1 ms target).
  {
    const Eigen::VectorXd ev = r.params.toVector(), tv = d.truth.toVector();
    for (int k : {kTimeOffsetNavScan, kTimeOffsetLidar}) {
      EXPECT_TRUE(r.estimates[k].observable) << paramName(k);
      EXPECT_LT(1e3 * std::abs(ev[k] - tv[k]), 1.0) << paramName(k) << " [ms]";
    }
    if (r.estimates[kTimeOffsetGimbal].observable) {
      EXPECT_LT(std::abs(ev[kTimeOffsetGimbal] - tv[kTimeOffsetGimbal]), 3 * r.estimates[kTimeOffsetGimbal].sigma)
          << "gimbal time offset outside 3 sigma";
    }
  }
  EXPECT_LT(e.wheel_pct, 0.2);
  // The perturbation was 3-4 cm / 2 degrees: the estimate moved off the URDF.
  EXPECT_GT((r.params.nav_laser.translation() - d.nominal.nav_laser.translation()).norm(), 0.02);
  // Planar motion: the 2D LiDAR's height and tilt are never observable.
  const std::set<int> u = unobservable(r);
  for (int p : {kNavZ, kNavRoll, kNavPitch}) EXPECT_TRUE(u.count(p)) << paramName(p) << " not flagged; " << names(u);
  for (int p : {kNavX, kNavY, kNavYaw, kGimbalX, kGimbalY, kGimbalYaw, kGimbalZeroOffset})
    EXPECT_FALSE(u.count(p)) << paramName(p) << " flagged; " << names(u);
  // Held parameters are the prior's, exactly.
  const Eigen::VectorXd pv = d.nominal.toVector();
  for (int p : u) EXPECT_NEAR(r.estimates[p].value, pv[p], 1e-12) << paramName(p);
  std::cout << "nav xy " << e.nav_xy_mm << " mm, nav yaw " << e.nav_yaw_deg << " deg, gimbal xyz "
            << e.gimbal_xyz_mm << " mm, gimbal yaw " << e.gimbal_yaw_deg << " deg, lidar roll/pitch "
            << e.lidar_rollpitch_deg << " deg, lidar xyz " << e.lidar_xyz_mm << " mm, zero "
            << e.gimbal_zero_deg << " deg, time " << e.time_offset_ms << " ms, wheel " << e.wheel_pct
            << " %, unobservable: " << names(u) << std::endl;
}

TEST(CalibrationOnSimulator, WithoutTheFloorTheGimbalHeightAndTiltAreFlagged) {
  const SimDriveResult& d = drive();
  CalibrationOptions opt;
  opt.use_ground_plane = false;
  const CalibrationResult r = calibrate(d.data, d.geometry, d.nominal, opt);
  const std::set<int> u = unobservable(r);
  for (int p : {kNavZ, kNavRoll, kNavPitch, kGimbalZ})
    EXPECT_TRUE(u.count(p)) << paramName(p) << " not flagged; " << names(u);
  const Eigen::VectorXd pv = d.nominal.toVector();
  for (int p : u) EXPECT_NEAR(r.estimates[p].value, pv[p], 1e-12) << paramName(p);
  // What stays observable is still estimated.
  const TruthErrors e = compareWithTruth(r, d.truth, d.nominal, d.geometry, kHolds);
  EXPECT_LT(e.nav_xy_mm, 5.0);
  EXPECT_LT(e.nav_yaw_deg, 0.1);
}

// The nav-LiDAR odometry as the calibration sees it (two passes, the second
// deskewing with the neighbouring scans' velocity and acceleration) has no
// lag: its 1 s relative motions match the ground truth best at the true
// stamp, not a few ms off. The one-pass odometry deskews with the previous
// interval's velocity and matched best ~5 ms late on this drive, which the
// calibration took for a nav_scan time offset error of 4-7 ms.
TEST(CalibrationOnSimulator, NavOdometryHasNoLag) {
  const SimDriveResult& d = drive();
  ASSERT_GT(d.ground_truth.size(), 1000u);
  const auto& g = d.ground_truth;
  auto truthAt = [&](double t) {
    auto it = std::lower_bound(g.begin(), g.end(), t,
                               [](const SimDriveResult::TruthPose& p, double x) { return p.time < x; });
    const size_t hi = std::min<size_t>(std::max<size_t>(1, it - g.begin()), g.size() - 1), lo = hi - 1;
    const double a = (t - g[lo].time) / (g[hi].time - g[lo].time);
    const double yaw = g[lo].yaw + a * std::remainder(g[hi].yaw - g[lo].yaw, 2 * M_PI);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() << g[lo].x + a * (g[hi].x - g[lo].x), g[lo].y + a * (g[hi].y - g[lo].y), 0;
    T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    return T;
  };
  // RMS yaw error [rad] of the 1 s relative motions of nav_laser with the
  // odometry's stamps shifted by `shift` [s].
  auto rmsYaw = [&](double shift, double* rms_xy) {
    const auto& s = d.data.nav;
    double sy = 0, sxy = 0;
    int n = 0;
    for (size_t i = 0; i + 10 < s.size(); i += 5) {
      const size_t j = i + 10;
      if (!s[j].connected) continue;
      const double t0 = s[i].stamp - d.truth.time_offset_nav_scan - shift;
      const double t1 = s[j].stamp - d.truth.time_offset_nav_scan - shift;
      const Eigen::Isometry3d A = (truthAt(t0) * d.truth.nav_laser).inverse() * (truthAt(t1) * d.truth.nav_laser);
      const Eigen::Isometry3d E = A.inverse() * (s[i].pose.inverse() * s[j].pose);
      sy += std::pow(std::atan2(E.linear()(1, 0), E.linear()(0, 0)), 2);
      sxy += E.translation().head<2>().squaredNorm();
      ++n;
    }
    if (rms_xy) *rms_xy = std::sqrt(sxy / n);
    return std::sqrt(sy / n);
  };
  double xy0 = 0;
  const double at0 = rmsYaw(0.0, &xy0), late = rmsYaw(0.004, nullptr), early = rmsYaw(-0.004, nullptr);
  EXPECT_LT(at0, late) << "the nav odometry lags (matches the truth better 4 ms later)";
  EXPECT_LT(at0, early) << "the nav odometry leads";
  EXPECT_LT(at0, 0.04 * M_PI / 180) << "1 s relative yaw error";
  EXPECT_LT(xy0, 0.005) << "1 s relative translation error [m]";
  std::cout << "nav odometry over 1 s: rms yaw " << at0 * 180 / M_PI << " deg (4 ms late " << late * 180 / M_PI
            << ", 4 ms early " << early * 180 / M_PI << "), rms xy " << 1e3 * xy0 << " mm" << std::endl;
}
