// calibration.yaml (same keys as the simulator's true_mounts) and the
// calibrated URDF written with urdfdom.
#include "robobim/common/file_io.h"
#include "robobim/calibration/calibration_io.h"
#include "robobim/calibration/geometry.h"
#include "robobim/common/robot_model.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <fstream>
#include <sstream>

using namespace robobim;
using namespace robobim::calibration;

namespace {


CalibrationResult someResult(const CalibrationParameters& p) {
  CalibrationResult r;
  r.params = p;
  const Eigen::VectorXd v = p.toVector();
  for (int i = 0; i < kNumParams; ++i) {
    r.estimates[i].value = v[i];
    r.estimates[i].sigma = 1e-4 * (i + 1);
    r.estimates[i].observable = i != kNavZ && i != kGimbalPitch;
  }
  r.verdict = {"The drive is too short (12 s, 3.0 m): drive at least 2 minutes of figure-eights."};
  r.drive_ok = false;
  return r;
}

}  // namespace

TEST(CalibrationYaml, HasTheTrueMountsKeysAndRoundTrips) {
  CalibrationParameters p;
  p.nav_laser = poseFromXyzRpy(Eigen::Vector3d(0.61, 0.012, 1.07), Eigen::Vector3d(0.001, -0.002, 0.03));
  p.gimbal_base = poseFromXyzRpy(Eigen::Vector3d(0.16, -0.01, 1.04), Eigen::Vector3d(0.01, 0.0, -0.02));
  p.gimbal_zero_offset = 0.0412;
  p.time_offset_nav_scan = 0.012;
  p.time_offset_lidar = -0.007;
  p.time_offset_gimbal = 0.003;
  p.left_radius_scale = 1.004;
  p.right_radius_scale = 0.997;
  p.track_scale = 1.021;
  const std::string text = calibrationYaml(someResult(p), CalibrationParameters{});
  const YAML::Node y = YAML::Load(text);
  for (const char* k : {"nav_laser", "gimbal_base"}) {
    ASSERT_TRUE(y[k]) << k;
    EXPECT_EQ(y[k]["xyz"].size(), 3u);
    EXPECT_EQ(y[k]["rpy"].size(), 3u);
    for (const char* a : {"x", "y", "z", "roll", "pitch", "yaw"}) {
      EXPECT_TRUE(y[k]["sigma"][a]) << k << ".sigma." << a;
      EXPECT_TRUE(y[k]["observable"][a]) << k << ".observable." << a;
    }
  }
  EXPECT_FALSE(y["nav_laser"]["observable"]["z"].as<bool>());
  EXPECT_TRUE(y["nav_laser"]["observable"]["yaw"].as<bool>());
  for (const char* s : {"nav_scan", "velodyne_points", "gimbal"})
    for (const char* f : {"value", "sigma", "observable"}) EXPECT_TRUE(y["time_offsets"][s][f]) << s << f;
  for (const char* s : {"left_radius_scale", "right_radius_scale", "track_scale"})
    EXPECT_TRUE(y["wheel"][s]["value"]) << s;
  EXPECT_NEAR(y["gimbal_zero_offset"]["value"].as<double>(), 0.0412, 1e-9);
  EXPECT_FALSE(y["verdict"]["drive_ok"].as<bool>());
  EXPECT_EQ(y["verdict"]["fix"].size(), 1u);

  const CalibrationParameters back = parseCalibrationParameters(text, CalibrationParameters{});
  EXPECT_LT((back.toVector() - p.toVector()).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(CalibrationYaml, ReadsTrueMountsWithPlainScalars) {
  const std::string truth = R"(
nav_laser: {xyz: [0.62, 0.02, 1.06], rpy: [0.0, 0.01, 0.03]}
gimbal_base: {xyz: [0.14, 0.01, 1.05], rpy: [0.01, 0.0, -0.02]}
gimbal_zero_offset: 0.05
time_offsets: {nav_scan: 0.015, velodyne_points: -0.01, gimbal: 0.004, wheel_odom: 0.001}
wheel: {left_radius_scale: 1.01, right_radius_scale: 0.99, track_scale: 1.02}
)";
  double wheel_offset = 0;
  const CalibrationParameters p = parseCalibrationParameters(truth, CalibrationParameters{}, "t.yaml", &wheel_offset);
  EXPECT_NEAR(p.nav_laser.translation().x(), 0.62, 1e-12);
  EXPECT_NEAR(rpyFromRotation(p.gimbal_base.linear()).z(), -0.02, 1e-12);
  EXPECT_NEAR(p.gimbal_zero_offset, 0.05, 1e-12);
  EXPECT_NEAR(p.time_offset_lidar, -0.01, 1e-12);
  EXPECT_NEAR(p.track_scale, 1.02, 1e-12);
  EXPECT_NEAR(wheel_offset, 0.001, 1e-12);
}

TEST(CalibrationYaml, MalformedInputNamesFileAndKey) {
  const char* bad[] = {"nav_laser: {xyz: [1, 2]}", "time_offsets: {nav_scan: fast}", "[1, 2, 3]",
                       "wheel: {track_scale: [1]}", "nav_laser: {xyz: [1, 2, 3"};
  const char* expect[] = {"nav_laser.xyz", "time_offsets.nav_scan", "map", "wheel.track_scale", "YAML"};
  for (int i = 0; i < 5; ++i) {
    try {
      parseCalibrationParameters(bad[i], CalibrationParameters{}, "bad.yaml");
      ADD_FAILURE() << "accepted: " << bad[i];
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(expect[i]), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(readCalibrationParameters("/nonexistent/calibration.yaml", CalibrationParameters{}),
               std::runtime_error);
}

TEST(CalibratedUrdf, ParsesBackAndPutsTheLidarWhereItIs) {
  const std::string urdf = readFile(std::string(ROBOBIM_SOURCE_DIR) + "/urdf/robobim.urdf");
  const std::string yaml = readFile(std::string(ROBOBIM_SOURCE_DIR) + "/config/robot.yaml");
  const RobotModel nominal = RobotModel::fromStrings(urdf, yaml);
  const SensorGeometry g = SensorGeometry::fromRobotModel(nominal);
  CalibrationParameters p = CalibrationParameters::fromRobotModel(nominal);
  p.nav_laser = poseFromXyzRpy(Eigen::Vector3d(0.62, 0.015, 1.07), Eigen::Vector3d(0, 0, 0.025));
  p.gimbal_base = poseFromXyzRpy(Eigen::Vector3d(0.17, -0.01, 1.04), Eigen::Vector3d(0.01, 0.0, -0.02));
  p.gimbal_zero_offset = 0.07;
  const std::string out = calibratedUrdf(urdf, p);
  EXPECT_NE(out.find("Calibrated by robobim calibrate"), std::string::npos);
  const RobotModel cal = RobotModel::fromStrings(out, yaml, "calibrated.urdf");
  // Same links, limits and collision geometry as before.
  EXPECT_EQ(cal.links(), nominal.links());
  EXPECT_EQ(cal.collisionShapes("chassis_link").size(), nominal.collisionShapes("chassis_link").size());
  EXPECT_NEAR(cal.gimbal().upper, nominal.gimbal().upper, 1e-12);
  // Untouched joints keep full precision (urdfdom alone prints 6 digits).
  EXPECT_LT((cal.linkPose("realsense_link").matrix() - nominal.linkPose("realsense_link").matrix())
                .cwiseAbs().maxCoeff(), 1e-12);
  // nav_laser at the estimate.
  EXPECT_LT((cal.linkPose("nav_laser").matrix() - g.navPose(p).matrix()).cwiseAbs().maxCoeff(), 1e-9);
  // Fed the raw encoder reading, the calibrated URDF puts the LiDAR at the
  // true pose (zero offset folded into the joint).
  for (double reading : {-0.5, 0.0, 0.9}) {
    const Eigen::Isometry3d want = g.lidarPose(p, reading);
    EXPECT_LT((cal.linkPose("velodyne", reading).matrix() - want.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  }
  EXPECT_THROW(calibratedUrdf(urdf, p, "no_such_link"), std::runtime_error);
  EXPECT_THROW(calibratedUrdf("<robot", p), std::runtime_error);
}
