// Chassis kinematics, limits, wheel odometry errors and collisions, on the
// simulator core.
#include "robobim/sim/route_follower.h"
#include "sim_test_util.h"

#include <cmath>
#include <vector>

using namespace robobim::sim;
using namespace robobim::sim::test;

namespace {

// Algebraic (Kasa) circle fit; returns the radius.
double fitRadius(const std::vector<Eigen::Vector2d>& p, Eigen::Vector2d* centre = nullptr) {
  Eigen::MatrixXd a(p.size(), 3);
  Eigen::VectorXd b(p.size());
  for (size_t i = 0; i < p.size(); ++i) {
    a.row(i) << 2 * p[i].x(), 2 * p[i].y(), 1;
    b[i] = p[i].squaredNorm();
  }
  const Eigen::Vector3d x = a.colPivHouseholderQr().solve(b);
  if (centre) *centre = x.head<2>();
  return std::sqrt(x[2] + x.head<2>().squaredNorm());
}

std::vector<Eigen::Vector2d> circlePoses(Simulator& sim, double v, double omega, double settle, double seconds) {
  std::vector<Eigen::Vector2d> pts;
  SimOutputs o;
  o.ground_truth = [&](const GroundTruthSample& s) { pts.emplace_back(s.pose.x, s.pose.y); };
  drive(sim, v, omega, settle);
  sim.setOutputs(o);
  drive(sim, v, omega, seconds);
  return pts;
}

// Pose error of the wheel odometry against the truth after a drive.
double odometryError(const std::string& mounts, bool noise) {
  SimConfig c = baseConfig(hallWorld(), noise);
  c.true_mounts = mounts;
  Simulator sim(c);
  drive(sim, 0.8, 0.0, 5.0);
  drive(sim, 0.8, 0.3, 6.0);
  drive(sim, 0.8, -0.2, 6.0);
  drive(sim, 0.0, 0.0, 1.5);
  const Pose2D truth = sim.chassis().state().pose;
  const Pose2D start = sim.world().start;
  // Truth in the odom frame (= base_link at start).
  const Eigen::Vector3d t = start.isometry().inverse() * Eigen::Vector3d(truth.x, truth.y, 0);
  const Pose2D& odom = sim.wheelOdometry().pose();
  return std::hypot(odom.x - t.x(), odom.y - t.y());
}

}  // namespace

TEST(SimChassis, CommandedCircleHasTheBicycleModelRadius) {
  Simulator sim(baseConfig(hallWorld()));
  const double v = 0.5, omega = 0.25;  // R = v / omega = 2 m, steering 16.7 deg
  const auto pts = circlePoses(sim, v, omega, 3.0, 26.0);
  ASSERT_GT(pts.size(), 2000u);
  EXPECT_NEAR(fitRadius(pts), v / omega, 1e-3);
  EXPECT_NEAR(sim.chassis().state().v, v, 1e-9);
  EXPECT_NEAR(sim.chassis().state().steering, std::atan(0.6 * omega / v), 1e-9);
  EXPECT_EQ(sim.chassis().steeringClamps(), 0u);
  EXPECT_EQ(sim.collisions(), 0u);
}

TEST(SimChassis, SteeringBeyondTheLimitIsClampedAndReported) {
  Simulator sim(baseConfig(hallWorld()));
  // omega 1.0 at 0.5 m/s needs atan(1.2) = 50 deg; the limit is 30 deg.
  const auto pts = circlePoses(sim, 0.5, 1.0, 3.0, 8.0);
  EXPECT_GT(sim.chassis().steeringClamps(), 0u);
  EXPECT_NEAR(sim.chassis().lastRequestedSteering(), std::atan(1.2), 1e-9);
  EXPECT_NEAR(sim.chassis().state().steering, 0.5236, 1e-9);
  EXPECT_NEAR(fitRadius(pts), 0.6 / std::tan(0.5236), 1e-3);
}

TEST(SimChassis, SpeedAndAccelerationLimits) {
  Simulator sim(baseConfig(hallWorld()));
  ASSERT_EQ(sim.commandVelocity(3.0, 0.0), "");
  EXPECT_EQ(sim.chassis().speedClamps(), 1u);
  sim.runUntil(sim.time() + 0.5);
  // max_acceleration 1.0 m/s^2.
  EXPECT_NEAR(sim.chassis().state().v, 0.5, 1e-6);
  drive(sim, 3.0, 0.0, 2.0);
  EXPECT_NEAR(sim.chassis().state().v, 1.5, 1e-9);
  drive(sim, -2.0, 0.0, 0.5);  // braking at max_deceleration 1.5 m/s^2
  EXPECT_NEAR(sim.chassis().state().v, 0.75, 1e-6);
  drive(sim, -2.0, 0.0, 3.0);
  EXPECT_NEAR(sim.chassis().state().v, -0.5, 1e-9);  // max_reverse_speed
}

TEST(SimChassis, StaleCommandsStopTheRobot) {
  Simulator sim(baseConfig(hallWorld()));
  drive(sim, 1.0, 0.0, 2.0);
  ASSERT_NEAR(sim.chassis().state().v, 1.0, 1e-9);
  ASSERT_EQ(sim.commandVelocity(1.0, 0.0), "");
  // No more commands: after cmd_vel_timeout (0.5 s) the robot brakes at 1.5 m/s^2.
  sim.runUntil(sim.time() + 0.45);
  EXPECT_NEAR(sim.chassis().state().v, 1.0, 1e-9);
  EXPECT_FALSE(sim.chassis().commandTimedOut(sim.time()));
  sim.runUntil(sim.time() + 1.0);
  EXPECT_TRUE(sim.chassis().commandTimedOut(sim.time()));
  EXPECT_EQ(sim.chassis().state().v, 0.0);
}

TEST(SimChassis, BadVelocityCommandsAreRejected) {
  Simulator sim(baseConfig(hallWorld()));
  drive(sim, 0.5, 0.0, 1.0);
  const std::string e = sim.commandVelocity(std::nan(""), 0.1);
  EXPECT_NE(e.find("non-finite"), std::string::npos) << e;
  EXPECT_NE(sim.commandVelocity(0.2, INFINITY), "");
  // The last good command is still in force.
  sim.runUntil(sim.time() + 0.2);
  EXPECT_NEAR(sim.chassis().state().v, 0.5, 1e-9);
}

TEST(SimChassis, DriveIntoAWallStopsAtItAndCountsOneCollision) {
  const std::string world = writeTemp("wall.yaml",
      "walls:\n  - {from: [4.1, -3], to: [4.1, 6], thickness: 0.2}\n"   // inner face x = 4.0
      "  - {from: [-2, -3], to: [-2, 6]}\nstart: {x: 1.0, y: 1.5, yaw: 0}\n");
  Simulator sim(baseConfig(world));
  double max_x = -1e9;
  std::vector<uint64_t> events;
  SimOutputs o;
  o.ground_truth = [&](const GroundTruthSample& s) { max_x = std::max(max_x, s.pose.x); };
  o.collision = [&](uint64_t n, double) { events.push_back(n); };
  sim.setOutputs(o);
  drive(sim, 0.5, 0.0, 12.0);  // keeps pushing for several seconds after the hit
  // The chassis box's front face is 0.75 m ahead of base_link.
  EXPECT_NEAR(sim.chassis().state().pose.x, 4.0 - 0.75, 2e-3);
  EXPECT_LE(max_x, 4.0 - 0.75 + 2e-3);
  EXPECT_EQ(sim.chassis().state().v, 0.0);
  EXPECT_EQ(sim.collisions(), 1u);
  EXPECT_EQ(events, std::vector<uint64_t>{1});
  EXPECT_TRUE(sim.inCollision());
  // Back off and hit it again: a second collision.
  drive(sim, -0.3, 0.0, 1.0);
  EXPECT_FALSE(sim.inCollision());
  drive(sim, 0.5, 0.0, 3.0);
  EXPECT_EQ(sim.collisions(), 2u);
  EXPECT_LE(max_x, 4.0 - 0.75 + 2e-3);
}

TEST(SimChassis, ObstacleCornerStopsATurningRobot) {
  const std::string world = writeTemp("box.yaml",
      "walls:\n  - {from: [-5, -5], to: [15, -5]}\n"
      "obstacles:\n  - {box: {center: [3.0, 0.9, 0.5], size: [1.0, 1.0, 1.0]}}\n"
      "start: {x: 0.0, y: 0.0, yaw: 0}\n");
  Simulator sim(baseConfig(world));
  drive(sim, 0.5, 0.2, 10.0);  // curves left into the box
  EXPECT_EQ(sim.collisions(), 1u);
  // The body never entered the box: the box's near face is at x = 2.5.
  EXPECT_TRUE(sim.inCollision());
}

TEST(SimChassis, StartPoseWhereTheBodyTouchesAWallIsRefused) {
  const std::string world = writeTemp("tight.yaml",
      "walls:\n  - {from: [2.0, -3], to: [2.0, 3], thickness: 0.2}\n"
      "start: {x: 1.5, y: 0, yaw: 0}\n");  // point outside the wall, chassis reaches x = 2.25
  try {
    Simulator sim(baseConfig(world));
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("tight.yaml:3:"), std::string::npos) << m;
    EXPECT_NE(m.find("start"), std::string::npos) << m;
  }
}

TEST(SimChassis, OdometryDriftGrowsWithTheConfiguredErrors) {
  const double exact = odometryError("", false);
  const double small = odometryError(writeTemp("m1.yaml",
      "wheel: {left_radius_scale: 1.004, right_radius_scale: 0.997, track_scale: 1.01}\n"), false);
  const double large = odometryError(writeTemp("m2.yaml",
      "wheel: {left_radius_scale: 1.012, right_radius_scale: 0.99, track_scale: 1.03}\n"), false);
  const double slip = odometryError("", true);
  EXPECT_LT(exact, 0.005);  // encoder quantisation only
  EXPECT_GT(small, 10 * exact);
  EXPECT_GT(large, 2 * small);
  EXPECT_GT(slip, exact);
}

TEST(SimChassis, WheelRadiusScaleScalesTheOdometry) {
  SimConfig c = baseConfig(hallWorld());
  c.true_mounts = writeTemp("m3.yaml", "wheel: {left_radius_scale: 1.01, right_radius_scale: 1.01}\n");
  Simulator sim(c);
  drive(sim, 1.0, 0.0, 6.0);
  drive(sim, 0.0, 0.0, 1.0);
  const double truth = sim.chassis().state().pose.x - sim.world().start.x;
  // Wheels 1 % larger than nominal turn 1 % less: odometry reads 1 % short.
  EXPECT_NEAR(sim.wheelOdometry().pose().x / truth, 1.0 / 1.01, 2e-4);
}

TEST(SimRoute, BundledRoutesAreDrivenWithoutCollision) {
  for (const std::string name : {"single_room", "iamet_2f"}) {
    Simulator sim(baseConfig(root() + "/config/worlds/" + name + ".yaml"));
    RouteFollowerParams p;
    RouteFollower follower(sim.world().route, p);
    RouteCommand c;
    double max_cross = 0;
    while (sim.time() < 120 && !c.done) {
      c = follower.update(sim.chassis().state().pose);
      if (sim.time() > 3) max_cross = std::max(max_cross, c.cross_track);
      ASSERT_EQ(sim.commandVelocity(c.v, c.omega), "");
      sim.runUntil(sim.time() + 0.05);
    }
    EXPECT_TRUE(c.done) << name;
    EXPECT_EQ(sim.collisions(), 0u) << name;
    EXPECT_EQ(sim.chassis().steeringClamps(), 0u) << name;  // the follower never asks too much
    const Eigen::Vector2d end(sim.chassis().state().pose.x, sim.chassis().state().pose.y);
    EXPECT_LT((end - sim.world().route.back()).norm(), p.goal_tolerance + 0.05) << name;
    EXPECT_LT(max_cross, 0.3) << name;
  }
}

TEST(SimRoute, ALoopRouteIsNotDoneWherePassingItsEndEarly) {
  // corridor_loop's shape: the last leg runs 5 cm beside the first one, and
  // the last waypoint lies beside it too. Driving the first leg 4 cm off
  // it, the last leg is the nearer one, but it is a lap ahead.
  RouteFollowerParams p;
  RouteFollower f({Eigen::Vector2d(10, 0), Eigen::Vector2d(10, 3), Eigen::Vector2d(0, 3), Eigen::Vector2d(0, 0.05),
                   Eigen::Vector2d(5, 0.05)},
                  p);
  Pose2D pose;
  pose.y = 0.04;
  for (pose.x = 0; pose.x < 9.0; pose.x += 0.05) {
    const RouteCommand c = f.update(pose);
    ASSERT_FALSE(c.done) << "at x = " << pose.x;
    ASSERT_GT(c.remaining, 15.0) << "at x = " << pose.x;  // still on the first leg
  }
  // Driven round the loop, it is done at the end.
  for (double x = 9.0; x <= 10.0; x += 0.2) pose.x = x, pose.y = 0, f.update(pose);
  for (double y = 0; y <= 3.0; y += 0.2) pose.x = 10, pose.y = y, f.update(pose);
  for (double x = 10; x >= 0; x -= 0.2) pose.x = x, pose.y = 3, f.update(pose);
  for (double y = 3; y >= 0.05; y -= 0.2) {
    pose.x = 0, pose.y = y;
    EXPECT_FALSE(f.update(pose).done);
  }
  for (double x = 0; x < 4.8; x += 0.2) {
    pose.x = x, pose.y = 0.05;
    EXPECT_FALSE(f.update(pose).done);
  }
  pose.x = 4.95, pose.y = 0.05;
  EXPECT_TRUE(f.update(pose).done);
}

TEST(SimRoute, FollowerSlowsDownAndStopsAtTheGoal) {
  RouteFollowerParams p;
  RouteFollower f({Eigen::Vector2d(5, 0)}, p);
  Pose2D pose;
  RouteCommand c = f.update(pose);
  EXPECT_NEAR(c.v, p.speed, 1e-9);
  EXPECT_NEAR(c.omega, 0, 1e-9);
  pose.x = 4.9;
  c = f.update(pose);
  EXPECT_LT(c.v, p.speed);
  pose.x = 4.95;
  EXPECT_TRUE(f.update(pose).done);
  // A goal to the left makes it turn left.
  RouteFollower g({Eigen::Vector2d(2, 2)}, p);
  EXPECT_GT(g.update(Pose2D()).omega, 0);
  EXPECT_THROW(RouteFollower({}, p), std::runtime_error);
}
