// The simulator's messages (robobim/ros/sim_conversions.h) from a real
// simulator run: cloud layouts and values, the truth cloud, scans, IMU and
// odometry covariances, joint states, status, extrinsics from a true mounts
// file, markers and diagnostics. No roscore needed.
#include "robobim/ros/point_cloud.h"
#include "robobim/ros/sim_conversions.h"
#include "sim_test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

using namespace robobim;
using namespace robobim::sim;
namespace ra = robobim::ros_adapter;

namespace {

struct SimRun {
  std::vector<VelodyneCloud> clouds;
  std::vector<NavScan> scans;
  std::vector<ImuSample> imu;
  std::vector<WheelOdomSample> odom;
  std::vector<GimbalSample> gimbal;
};

// single_room with the example true mounts, every sensor, truth points.
SimRun run(Simulator& sim, double seconds) {
  SimRun r;
  SimOutputs o;
  o.velodyne = [&](const VelodyneCloud& c) { r.clouds.push_back(c); };
  o.nav_scan = [&](const NavScan& s) { r.scans.push_back(s); };
  o.imu = [&](const ImuSample& s) { r.imu.push_back(s); };
  o.wheel_odom = [&](const WheelOdomSample& s) { r.odom.push_back(s); };
  o.joint_state = [&](const GimbalSample& s) { r.gimbal.push_back(s); };
  sim.setOutputs(o);
  test::drive(sim, 0.5, 0.1, seconds);
  return r;
}

SimConfig config() {
  SimConfig c = test::baseConfig(test::root() + "/config/worlds/single_room.yaml", true);
  c.velodyne = c.nav_lidar = c.truth_points = true;
  c.true_mounts = test::root() + "/config/calibration/true_mounts_example.yaml";
  return c;
}

}  // namespace

TEST(SimRos, CloudsArePackedXyzirtWithTheSimulatorsValues) {
  Simulator sim(config());
  const SimRun r = run(sim, 0.25);
  ASSERT_FALSE(r.clouds.empty());
  const VelodyneCloud& c = r.clouds.back();
  ASSERT_GT(c.points.size(), 1000u);
  sensor_msgs::PointCloud2 m, t;
  ra::toMsg(c, "velodyne", &m);
  ra::truthToMsg(c, "world", &t);
  EXPECT_EQ(m.header.frame_id, "velodyne");
  EXPECT_EQ(t.header.frame_id, "world");
  EXPECT_DOUBLE_EQ(m.header.stamp.toSec(), ros::Time(c.stamp).toSec());
  EXPECT_EQ(m.point_step, 22u);
  EXPECT_EQ(m.width, c.points.size());
  EXPECT_EQ(m.height, 1u);
  EXPECT_EQ(m.data.size(), 22u * c.points.size());
  const ra::CloudView view(m, {{"x", ra::kFloat32}, {"y", ra::kFloat32}, {"z", ra::kFloat32},
                               {"intensity", ra::kFloat32}, {"ring", ra::fieldTypeBit(sensor_msgs::PointField::UINT16)},
                               {"time", ra::kFloat32}});
  ASSERT_TRUE(view.ok()) << view.error();
  const ra::CloudView truth(t, {{"x", ra::kFloat32}, {"ring", ra::kInteger}, {"time", ra::kFloat32}});
  ASSERT_TRUE(truth.ok()) << truth.error();
  ASSERT_EQ(c.truth_world.size(), c.points.size());
  for (size_t i = 0; i < c.points.size(); i += 97) {
    const VelodynePoint& p = c.points[i];
    const uint8_t* q = view.point(i);
    EXPECT_EQ(view.field("x")->as<float>(q), p.x);
    EXPECT_EQ(view.field("y")->as<float>(q), p.y);
    EXPECT_EQ(view.field("z")->as<float>(q), p.z);
    EXPECT_EQ(view.field("intensity")->as<float>(q), p.intensity);
    EXPECT_EQ(view.field("ring")->as<uint16_t>(q), p.ring);
    EXPECT_EQ(view.field("time")->as<float>(q), p.time);
    const uint8_t* w = truth.point(i);
    float xyz[3];
    std::memcpy(xyz, w, 12);
    EXPECT_EQ(xyz[0], c.truth_world[i].x());
    EXPECT_EQ(xyz[1], c.truth_world[i].y());
    EXPECT_EQ(xyz[2], c.truth_world[i].z());
    EXPECT_EQ(truth.field("ring")->as<uint16_t>(w), p.ring);
    EXPECT_EQ(truth.field("time")->as<float>(w), p.time);
  }
}

TEST(SimRos, ScanImuOdometryAndGimbalMessages) {
  Simulator sim(config());
  const SimRun r = run(sim, 1.0);
  ASSERT_FALSE(r.scans.empty());
  const NavScan& s = r.scans.back();
  const sensor_msgs::LaserScan scan = ra::toMsg(s, "nav_laser");
  EXPECT_EQ(scan.header.frame_id, "nav_laser");
  EXPECT_NEAR(scan.header.stamp.toSec(), s.stamp, 1e-9);
  EXPECT_NEAR(scan.header.stamp.toSec() - s.true_time, 0.012, 1e-6);  // the file's nav_scan offset
  ASSERT_EQ(scan.ranges.size(), s.ranges.size());
  EXPECT_FLOAT_EQ(scan.angle_max, static_cast<float>(s.angle_min + s.angle_increment * (s.ranges.size() - 1)));
  EXPECT_EQ(scan.ranges, s.ranges);
  EXPECT_EQ(scan.intensities, s.intensities);

  ASSERT_FALSE(r.imu.empty());
  const sensor_msgs::Imu imu = ra::toMsg(r.imu.back(), "imu_link", sim.imuConfig());
  const ImuConfig& ic = sim.imuConfig();
  EXPECT_DOUBLE_EQ(imu.angular_velocity_covariance[4], ic.gyro_noise_density * ic.gyro_noise_density * ic.rate);
  EXPECT_DOUBLE_EQ(imu.linear_acceleration_covariance[8],
                   ic.accel_noise_density * ic.accel_noise_density * ic.rate);
  EXPECT_EQ(imu.angular_velocity_covariance[1], 0.0);
  EXPECT_DOUBLE_EQ(imu.linear_acceleration.z, r.imu.back().linear_acceleration.z());
  EXPECT_DOUBLE_EQ(imu.orientation.w, r.imu.back().orientation.w());

  ASSERT_GT(r.odom.size(), 10u);
  const WheelOdomSample& w = r.odom.back();
  ASSERT_GT(w.distance, 0.3);
  const nav_msgs::Odometry odom = ra::toMsg(w, "odom", "base_link");
  EXPECT_EQ(odom.header.frame_id, "odom");
  EXPECT_EQ(odom.child_frame_id, "base_link");
  EXPECT_DOUBLE_EQ(odom.pose.covariance[0], std::pow(0.01 * w.distance + 0.001, 2));
  EXPECT_DOUBLE_EQ(odom.pose.covariance[35], std::pow(0.0087 * w.distance + 0.001, 2));
  EXPECT_NEAR(ra::yawOf(odom.pose.pose.orientation), w.pose.yaw, 1e-12);
  EXPECT_DOUBLE_EQ(odom.twist.twist.angular.z, w.omega);
  const geometry_msgs::TransformStamped tf = ra::toTransformStamped(odom);
  EXPECT_EQ(tf.child_frame_id, "base_link");
  EXPECT_DOUBLE_EQ(tf.transform.translation.x, w.pose.x);
  EXPECT_EQ(tf.transform.rotation.z, odom.pose.pose.orientation.z);

  ASSERT_FALSE(r.gimbal.empty());
  const GimbalSample& g = r.gimbal.back();
  const sensor_msgs::JointState js = ra::toJointStateMsg(g, "gimbal_joint");
  const sensor_msgs::JointState truth = ra::toTruthJointStateMsg(g, "gimbal_joint");
  EXPECT_EQ(js.name, std::vector<std::string>{"gimbal_joint"});
  EXPECT_DOUBLE_EQ(js.position[0], g.state.measured_angle);
  EXPECT_DOUBLE_EQ(truth.position[0], g.state.angle);
  EXPECT_NEAR(js.header.stamp.toSec() - truth.header.stamp.toSec(), 0.004, 1e-6);  // gimbal offset
  const robobim::GimbalStatus st = ra::toGimbalStatusMsg(g, "gimbal_base");
  EXPECT_EQ(st.reset_cause, "sim");
  EXPECT_EQ(st.header.frame_id, "gimbal_base");
  EXPECT_EQ(st.faults, g.state.faults);

  robobim::GimbalCommand cmd;
  cmd.mode = robobim::GimbalCommand::SWEEP;
  cmd.sweep_min = -0.4;
  cmd.sweep_max = 0.6;
  cmd.sweep_rate = 0.2;
  cmd.arm = true;
  const GimbalCommandData d = ra::fromMsg(cmd);
  EXPECT_EQ(d.mode, GimbalCommandData::SWEEP);
  EXPECT_DOUBLE_EQ(d.sweep_min, -0.4);
  EXPECT_DOUBLE_EQ(d.sweep_max, 0.6);
  EXPECT_DOUBLE_EQ(d.sweep_rate, 0.2);
  EXPECT_TRUE(d.arm);
}

TEST(SimRos, ExtrinsicsMarkersAndDiagnostics) {
  Simulator sim(config());
  const robobim::SimExtrinsics ex = ra::toExtrinsicsMsg(sim);
  ASSERT_EQ(ex.links.size(), ex.true_poses.size());
  ASSERT_EQ(ex.links.size(), ex.nominal_poses.size());
  ASSERT_EQ(ex.links.size(), ex.parents.size());
  EXPECT_EQ(ex.links[0], "nav_laser");
  EXPECT_EQ(ex.parents[0], "base_link");
  // true_mounts_example.yaml: nav_laser xyz [0.632, -0.021, 1.07]; the URDF's 0.60 0 1.07.
  EXPECT_NEAR(ex.true_poses[0].position.x, 0.632, 1e-12);
  EXPECT_NEAR(ex.nominal_poses[0].position.x, 0.60, 1e-12);
  EXPECT_EQ(std::count(ex.links.begin(), ex.links.end(), "gimbal_base"), 1);
  EXPECT_EQ(std::count(ex.links.begin(), ex.links.end(), "imu_link"), 1);
  EXPECT_DOUBLE_EQ(ex.gimbal_zero_offset, 0.02);
  ASSERT_EQ(ex.time_offset_streams.size(), ex.time_offsets.size());
  for (size_t i = 0; i < ex.time_offsets.size(); ++i) {
    const std::string& s = ex.time_offset_streams[i];
    EXPECT_DOUBLE_EQ(ex.time_offsets[i], s == "nav_scan" ? 0.012 : s == "velodyne_points" ? -0.008
                                                                 : s == "gimbal" ? 0.004 : 0.0) << s;
  }
  EXPECT_DOUBLE_EQ(ex.track_scale, 1.015);
  EXPECT_DOUBLE_EQ(ex.left_radius_scale, 1.006);
  EXPECT_DOUBLE_EQ(ex.track, sim.nominalModel().chassis().track);
  EXPECT_NEAR(ex.start.position.x, sim.world().start.x, 1e-12);

  const visualization_msgs::MarkerArray arr = ra::toMarkerArray(sim.world(), "map");
  size_t points = 0;
  for (const auto& m : arr.markers) {
    EXPECT_EQ(m.header.frame_id, "map");
    EXPECT_EQ(m.type, visualization_msgs::Marker::TRIANGLE_LIST);
    points += m.points.size();
  }
  EXPECT_EQ(points, 3 * sim.world().mesh.size());
  // The start pose is the map's origin: single_room's east wall (outer face
  // x = 6.2 in the world) lies at 6.2 - start.x in map.
  double max_x = -1e9;
  for (const auto& m : arr.markers)
    for (const auto& p : m.points) max_x = std::max(max_x, p.x);
  EXPECT_NEAR(max_x, 6.2 - sim.world().start.x, 1e-3);

  SimNodeStats stats;
  stats.requested_rtf = 1.0;
  stats.measured_rtf = 0.5;
  stats.rejected_gimbal = 3;
  stats.clouds = 4;
  stats.points = 400;
  diagnostic_updater::DiagnosticStatusWrapper d;
  ra::toDiagnostics(sim, stats, &d);
  EXPECT_EQ(d.level, diagnostic_msgs::DiagnosticStatus::WARN);
  EXPECT_NE(d.message.find("slower than the requested"), std::string::npos);
  std::map<std::string, std::string> values;
  for (const auto& kv : d.values) values[kv.key] = kv.value;
  EXPECT_EQ(values["rejected gimbal commands"], "3");
  EXPECT_EQ(values["velodyne points per revolution"], "100");
  EXPECT_EQ(values["gimbal model"], "firmware");
  stats.measured_rtf = 1.0;
  diagnostic_updater::DiagnosticStatusWrapper ok;
  ra::toDiagnostics(sim, stats, &ok);
  EXPECT_EQ(ok.level, diagnostic_msgs::DiagnosticStatus::OK);
}
