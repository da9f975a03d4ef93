#include "robobim/ros/sim_conversions.h"

#include "robobim/ros/point_cloud.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>

namespace robobim {
namespace ros_adapter {

namespace {

// The packed layout's offsets are those of VelodynePoint's x y z intensity
// (16 contiguous bytes), ring and time.
static_assert(offsetof(sim::VelodynePoint, intensity) == 12, "x y z intensity are 16 contiguous bytes");
void packPoints(const sim::VelodyneCloud& c, const std::string& frame, sensor_msgs::PointCloud2* m) {
  setXyzirtLayout(m, XyzirtLayout::Packed, c.points.size());
  m->header.stamp = fromSec(c.stamp);
  m->header.frame_id = frame;
  const XyzirtOffsets o = xyzirtOffsets(XyzirtLayout::Packed);
  uint8_t* p = m->data.data();
  for (const auto& q : c.points) {
    std::memcpy(p + o.x, &q.x, 16);
    std::memcpy(p + o.ring, &q.ring, 2);
    std::memcpy(p + o.time, &q.time, 4);
    p += o.point_step;
  }
}

}  // namespace

void toMsg(const sim::VelodyneCloud& c, const std::string& frame, sensor_msgs::PointCloud2* m) {
  packPoints(c, frame, m);
}

void truthToMsg(const sim::VelodyneCloud& c, const std::string& world_frame, sensor_msgs::PointCloud2* m) {
  packPoints(c, world_frame, m);
  const XyzirtOffsets o = xyzirtOffsets(XyzirtLayout::Packed);
  uint8_t* d = m->data.data();
  const size_t n = std::min(c.truth_world.size(), c.points.size());
  for (size_t i = 0; i < n; ++i, d += o.point_step) std::memcpy(d + o.x, c.truth_world[i].data(), 12);
}

sensor_msgs::Imu toMsg(const sim::ImuSample& s, const std::string& frame, const sim::ImuConfig& ic) {
  sensor_msgs::Imu m;
  m.header.stamp = fromSec(s.stamp);
  m.header.frame_id = frame;
  m.orientation.x = s.orientation.x();
  m.orientation.y = s.orientation.y();
  m.orientation.z = s.orientation.z();
  m.orientation.w = s.orientation.w();
  const double gv = ic.gyro_noise_density * ic.gyro_noise_density * ic.rate;
  const double av = ic.accel_noise_density * ic.accel_noise_density * ic.rate;
  for (int i = 0; i < 3; ++i) {
    m.angular_velocity_covariance[4 * i] = gv;
    m.linear_acceleration_covariance[4 * i] = av;
  }
  // Roll/pitch from gravity ~0.2 deg; heading integrated (drifts): 2 deg.
  m.orientation_covariance[0] = m.orientation_covariance[4] = std::pow(0.2 * M_PI / 180, 2);
  m.orientation_covariance[8] = std::pow(2.0 * M_PI / 180, 2);
  m.angular_velocity.x = s.angular_velocity.x();
  m.angular_velocity.y = s.angular_velocity.y();
  m.angular_velocity.z = s.angular_velocity.z();
  m.linear_acceleration.x = s.linear_acceleration.x();
  m.linear_acceleration.y = s.linear_acceleration.y();
  m.linear_acceleration.z = s.linear_acceleration.z();
  return m;
}

namespace {

nav_msgs::Odometry planarOdometry(double stamp, const std::string& frame, const std::string& child,
                                  const sim::Pose2D& pose, double v, double omega) {
  nav_msgs::Odometry m;
  m.header.stamp = fromSec(stamp);
  m.header.frame_id = frame;
  m.child_frame_id = child;
  m.pose.pose = toPoseMsg(Pose2(pose.x, pose.y, pose.yaw));
  m.twist.twist.linear.x = v;
  m.twist.twist.angular.z = omega;
  return m;
}

}  // namespace

nav_msgs::Odometry toMsg(const sim::WheelOdomSample& s, const std::string& odom_frame,
                         const std::string& base_frame) {
  nav_msgs::Odometry m = planarOdometry(s.stamp, odom_frame, base_frame, s.pose, s.v, s.omega);
  // Dead reckoning: covariance grows with the distance (1 % of it, 0.5 deg
  // per metre in yaw); z, roll, pitch fixed by the floor.
  const double d = s.distance;
  m.pose.covariance[0] = m.pose.covariance[7] = std::pow(0.01 * d + 0.001, 2);
  m.pose.covariance[14] = m.pose.covariance[21] = m.pose.covariance[28] = 1e-6;
  m.pose.covariance[35] = std::pow(0.0087 * d + 0.001, 2);
  m.twist.covariance[0] = 1e-4;
  m.twist.covariance[7] = m.twist.covariance[14] = m.twist.covariance[21] = m.twist.covariance[28] = 1e-6;
  m.twist.covariance[35] = 1e-3;
  return m;
}

nav_msgs::Odometry toMsg(const sim::GroundTruthSample& s, const std::string& world_frame,
                         const std::string& base_frame) {
  return planarOdometry(s.time, world_frame, base_frame, s.pose, s.v, s.omega);
}

namespace {

sensor_msgs::JointState jointState(double stamp, const std::string& joint, double position, double velocity,
                                   double effort) {
  sensor_msgs::JointState m;
  m.header.stamp = fromSec(stamp);
  m.name.push_back(joint);
  m.position.push_back(position);
  m.velocity.push_back(velocity);
  m.effort.push_back(effort);
  return m;
}

}  // namespace

sensor_msgs::JointState toJointStateMsg(const sim::GimbalSample& s, const std::string& joint) {
  return jointState(s.stamp, joint, s.state.measured_angle, s.state.measured_velocity, s.state.torque);
}

sensor_msgs::JointState toTruthJointStateMsg(const sim::GimbalSample& s, const std::string& joint) {
  return jointState(s.true_time, joint, s.state.angle, s.state.velocity, s.state.torque);
}

robobim::GimbalStatus toGimbalStatusMsg(const sim::GimbalSample& s, const std::string& frame) {
  robobim::GimbalStatus m;
  m.header.stamp = fromSec(s.stamp);
  m.header.frame_id = frame;
  m.mode = s.state.mode;
  m.armed = s.state.armed;
  m.angle = s.state.measured_angle;
  m.velocity = s.state.measured_velocity;
  m.angle_setpoint = s.state.angle_setpoint;
  m.velocity_setpoint = s.state.velocity_setpoint;
  m.motor_command = s.state.motor_command;
  m.faults = s.state.faults;
  m.mcu_time_us = s.state.mcu_time_us;
  m.reset_cause = "sim";
  return m;
}

sim::GimbalCommandData fromMsg(const robobim::GimbalCommand& msg) {
  sim::GimbalCommandData c;
  c.mode = msg.mode;
  c.angle = msg.angle;
  c.velocity = msg.velocity;
  c.sweep_min = msg.sweep_min;
  c.sweep_max = msg.sweep_max;
  c.sweep_rate = msg.sweep_rate;
  c.arm = msg.arm;
  return c;
}

robobim::SimExtrinsics toExtrinsicsMsg(const sim::Simulator& sim) {
  const RobotModel& nominal = sim.nominalModel();
  const CalibrationFile& tm = sim.trueMounts();
  robobim::SimExtrinsics m;
  m.header.stamp = fromSec(sim.time());
  m.header.frame_id = nominal.rootLink();
  m.world = sim.world().source;
  m.start = toPoseMsg(sim.world().start.isometry());
  m.true_mounts_file = tm.source;
  std::vector<std::string> links{sim.config().nav_link, nominal.gimbal().parent_link, sim.config().imu_link,
                                 nominal.gimbal().child_link};
  for (const auto& kv : tm.mounts)
    if (std::find(links.begin(), links.end(), kv.first) == links.end()) links.push_back(kv.first);
  for (const auto& l : links) {
    m.links.push_back(l);
    m.parents.push_back(nominal.parentLink(l));
    m.true_poses.push_back(toPoseMsg(sim.trueModel().jointOrigin(l)));
    m.nominal_poses.push_back(toPoseMsg(nominal.jointOrigin(l)));
  }
  m.gimbal_zero_offset = tm.gimbal_zero_offset.value_or(0.0);
  for (const auto& s : CalibrationFile::streams()) {
    m.time_offset_streams.push_back(s);
    m.time_offsets.push_back(tm.timeOffset(s));
  }
  m.wheel_radius = 0.5 * nominal.chassis().wheel_diameter;
  m.track = nominal.chassis().track;
  m.left_radius_scale = tm.left_radius_scale;
  m.right_radius_scale = tm.right_radius_scale;
  m.track_scale = tm.track_scale;
  return m;
}

visualization_msgs::MarkerArray toMarkerArray(const sim::World& w, const std::string& map_frame) {
  const Eigen::Isometry3f map_T_world = w.mapFromWorld().cast<float>();
  visualization_msgs::MarkerArray arr;
  const struct {
    sim::Surface s;
    float r, g, b, a;
  } kinds[] = {{sim::Surface::Floor, 0.45f, 0.45f, 0.48f, 1.0f},
               {sim::Surface::Ceiling, 0.8f, 0.8f, 0.85f, 0.15f},
               {sim::Surface::Wall, 0.85f, 0.82f, 0.7f, 0.5f},
               {sim::Surface::Obstacle, 0.2f, 0.45f, 0.8f, 0.9f},
               {sim::Surface::Mesh, 0.7f, 0.7f, 0.7f, 0.6f}};
  int id = 0;
  for (const auto& k : kinds) {
    visualization_msgs::Marker m;
    m.header.frame_id = map_frame;
    m.header.stamp = ros::Time(0);
    m.ns = std::string("world/") + sim::toString(k.s);
    m.id = id++;
    m.type = visualization_msgs::Marker::TRIANGLE_LIST;
    m.action = visualization_msgs::Marker::ADD;
    m.pose.orientation.w = 1;
    m.scale.x = m.scale.y = m.scale.z = 1;
    m.color.r = k.r;
    m.color.g = k.g;
    m.color.b = k.b;
    m.color.a = k.a;
    for (size_t i = 0; i < w.mesh.size(); ++i) {
      if (w.mesh.labels[i] != k.s) continue;
      for (int j = 0; j < 3; ++j) {
        const Eigen::Vector3f v = map_T_world * w.mesh.vertices[w.mesh.triangles[i][j]];
        geometry_msgs::Point p;
        p.x = v.x();
        p.y = v.y();
        p.z = v.z();
        m.points.push_back(p);
      }
    }
    if (!m.points.empty()) arr.markers.push_back(m);
  }
  return arr;
}

void toDiagnostics(const sim::Simulator& sim, const sim::SimNodeStats& n,
                   diagnostic_updater::DiagnosticStatusWrapper* s) {
  const sim::ChassisModel& ch = sim.chassis();
  if (sim.inCollision())
    s->summary(diagnostic_msgs::DiagnosticStatus::WARN, "robot in collision with the world");
  else if (n.last_gimbal.faults)
    s->summary(diagnostic_msgs::DiagnosticStatus::WARN, "gimbal fault");
  else if (n.requested_rtf > 0 && n.measured_rtf < 0.9 * n.requested_rtf)
    s->summary(diagnostic_msgs::DiagnosticStatus::WARN, "slower than the requested real-time factor");
  else
    s->summary(diagnostic_msgs::DiagnosticStatus::OK, "running");
  s->add("sim time [s]", sim.time());
  s->add("real-time factor (requested, 0 = max)", n.requested_rtf);
  s->add("real-time factor (measured)", n.measured_rtf);
  s->add("collisions", sim.collisions());
  s->add("distance driven [m]", sim.distanceDriven());
  s->add("steering clamps", ch.steeringClamps());
  s->add("speed clamps", ch.speedClamps());
  s->add("cmd_vel timed out", ch.commandTimedOut(sim.time()));
  s->add("rejected cmd_vel", n.rejected_cmd_vel);
  s->add("rejected gimbal commands", n.rejected_gimbal);
  s->add("gimbal model", sim.config().gimbal_model);
  s->add("gimbal mode", sim::gimbalModeName(n.last_gimbal.mode));
  s->add("gimbal armed", n.last_gimbal.armed);
  s->addf("gimbal faults", "0x%x", n.last_gimbal.faults);
  s->add("velodyne revolutions", n.clouds);
  s->add("velodyne points per revolution", n.clouds ? n.points / n.clouds : 0);
}

}  // namespace ros_adapter
}  // namespace robobim
