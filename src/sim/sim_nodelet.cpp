// robobim/Simulator: the ROS face of robobim::sim::Simulator. Runs the
// simulation on its own thread, publishes /clock and every sensor and
// ground-truth topic (docs/sim.md), takes /cmd_vel and /gimbal/command.
#include "robobim/sim/simulator.h"

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/UInt32.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>

#include <robobim/GimbalCommand.h>
#include <robobim/GimbalStatus.h>
#include <robobim/SimExtrinsics.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <mutex>
#include <thread>

namespace robobim {

namespace {

geometry_msgs::Pose toPose(const Eigen::Isometry3d& t) {
  geometry_msgs::Pose p;
  p.position.x = t.translation().x();
  p.position.y = t.translation().y();
  p.position.z = t.translation().z();
  const Eigen::Quaterniond q(t.linear());
  p.orientation.x = q.x();
  p.orientation.y = q.y();
  p.orientation.z = q.z();
  p.orientation.w = q.w();
  return p;
}

geometry_msgs::Quaternion yawQuaternion(double yaw) {
  geometry_msgs::Quaternion q;
  q.z = std::sin(0.5 * yaw);
  q.w = std::cos(0.5 * yaw);
  return q;
}

// velodyne_pointcloud's PointXYZIRT layout: x y z intensity (float32),
// ring (uint16), time (float32), packed (point_step 22), unorganised.
void setVelodyneFields(sensor_msgs::PointCloud2& c) {
  const char* names[] = {"x", "y", "z", "intensity", "ring", "time"};
  const uint8_t types[] = {sensor_msgs::PointField::FLOAT32, sensor_msgs::PointField::FLOAT32,
                           sensor_msgs::PointField::FLOAT32, sensor_msgs::PointField::FLOAT32,
                           sensor_msgs::PointField::UINT16, sensor_msgs::PointField::FLOAT32};
  const uint32_t offsets[] = {0, 4, 8, 12, 16, 18};
  c.fields.resize(6);
  for (int i = 0; i < 6; ++i) {
    c.fields[i].name = names[i];
    c.fields[i].datatype = types[i];
    c.fields[i].offset = offsets[i];
    c.fields[i].count = 1;
  }
  c.point_step = 22;
  c.is_bigendian = false;
  c.is_dense = true;
  c.height = 1;
}

}  // namespace

class SimulatorNodelet : public nodelet::Nodelet {
 public:
  ~SimulatorNodelet() override {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string package_dir;
    if (!pnh.getParam("package_dir", package_dir)) {
      NODELET_FATAL("robobim/Simulator: parameter ~package_dir (the robobim package path, "
                    "$(find robobim)) is required");
      return;
    }
    sim::SimConfig c;
    pnh.param<std::string>("world", c.world, "");
    pnh.param<std::string>("urdf", c.urdf, "");
    pnh.param<std::string>("robot_config", c.robot_yaml, "");
    pnh.param<std::string>("vlp32c_config", c.vlp32c_yaml, "");
    pnh.param<std::string>("nav_lidar_config", c.nav_lidar_yaml, "");
    pnh.param<std::string>("imu_config", c.imu_yaml, "");
    pnh.param<std::string>("true_mounts", c.true_mounts, "");
    c.setDefaults(package_dir);
    int seed = 1, threads = 2;
    pnh.param("seed", seed, 1);
    c.seed = static_cast<uint64_t>(seed);
    pnh.param("noise", c.noise, true);
    pnh.param("start_time", c.start_time, 1.0);
    pnh.param("physics_rate", c.physics_rate, 2000.0);
    pnh.param("threads", threads, 2);
    c.threads = threads;
    pnh.param("wheel_odom_rate", c.wheel_odom_rate, 50.0);
    pnh.param("ground_truth_rate", c.ground_truth_rate, 100.0);
    pnh.param("joint_state_rate", c.joint_state_rate, 250.0);
    pnh.param("gimbal_status_rate", c.gimbal_status_rate, 50.0);
    pnh.param("velodyne/enabled", c.velodyne, true);
    pnh.param("velodyne/rpm", c.vlp_rpm, 0.0);
    pnh.param<std::string>("velodyne/timing", c.vlp_timing, "");
    pnh.param("velodyne/packets", c.vlp_packets, false);
    pnh.param("nav_lidar/enabled", c.nav_lidar, true);
    pnh.param("imu/enabled", c.imu, true);
    pnh.param("truth_points", c.truth_points, false);
    pnh.param("wheel/slip_sigma", c.slip_sigma, 0.002);
    pnh.param("wheel/slip_correlation_time", c.slip_correlation_time, 0.5);
    // The gimbal axis and its parameters: ~gimbal/firmware/* or
    // ~gimbal/simple/* (~gimbal/model/* is the old name of the latter).
    pnh.param<std::string>("gimbal_model", c.gimbal_model, "firmware");
    pnh.param<std::string>("gimbal_config", c.gimbal_yaml, package_dir + "/config/gimbal.yaml");
    std::vector<std::string> gimbal_keys{"gimbal/" + c.gimbal_model};
    if (c.gimbal_model == "simple") gimbal_keys.push_back("gimbal/model");
    for (const auto& key : gimbal_keys) {
      XmlRpc::XmlRpcValue gimbal_params;
      if (!pnh.getParam(key, gimbal_params)) continue;
      if (gimbal_params.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
        NODELET_FATAL("robobim/Simulator: ~%s must be a map of parameter names to numbers", key.c_str());
        return;
      }
      for (auto it = gimbal_params.begin(); it != gimbal_params.end(); ++it) {
        XmlRpc::XmlRpcValue& v = it->second;
        double d;
        if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) d = static_cast<double>(v);
        else if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) d = static_cast<int>(v);
        else if (v.getType() == XmlRpc::XmlRpcValue::TypeBoolean) d = static_cast<bool>(v) ? 1.0 : 0.0;
        else {
          NODELET_FATAL("robobim/Simulator: ~%s/%s must be a number", key.c_str(), it->first.c_str());
          return;
        }
        c.gimbal_overrides.emplace_back(it->first, d);
      }
    }
    std::string initial_mode;
    pnh.param<std::string>("gimbal/initial_mode", initial_mode, "disabled");
    if (initial_mode != "disabled") {
      c.gimbal_initial_command = true;
      sim::GimbalCommandData& g = c.gimbal_initial;
      g.arm = true;
      pnh.param("gimbal/initial_angle", g.angle, 0.0);
      pnh.param("gimbal/sweep_min", g.sweep_min, -1.0472);
      pnh.param("gimbal/sweep_max", g.sweep_max, 1.0472);
      pnh.param("gimbal/sweep_rate", g.sweep_rate, 0.5236);
      if (initial_mode == "hold") g.mode = sim::GimbalCommandData::HOLD;
      else if (initial_mode == "angle") g.mode = sim::GimbalCommandData::ANGLE;
      else if (initial_mode == "sweep") g.mode = sim::GimbalCommandData::SWEEP;
      else {
        NODELET_FATAL("robobim/Simulator: ~gimbal/initial_mode '%s' is not one of disabled, hold, "
                      "angle, sweep", initial_mode.c_str());
        return;
      }
    }
    pnh.param("real_time_factor", real_time_factor_, 1.0);
    if (real_time_factor_ < 0) {
      NODELET_FATAL("robobim/Simulator: ~real_time_factor must be >= 0 (0 = as fast as possible)");
      return;
    }
    double clock_rate;
    pnh.param("clock_rate", clock_rate, 1000.0);
    pnh.param<std::string>("world_frame", world_frame_, "world");
    pnh.param<std::string>("map_frame", map_frame_, "map");
    pnh.param<std::string>("odom_frame", odom_frame_, "odom");
    pnh.param<std::string>("base_frame", base_frame_, "base_link");
    pnh.param("publish_tf", publish_tf_, true);
    // false when another node publishes odom -> base_link (sim.launch chassis:=can: the chassis driver)
    pnh.param("publish_odom_tf", publish_odom_tf_, publish_tf_);
    pnh.param("publish_map_to_odom", publish_map_to_odom_, true);
    pnh.param("duration", duration_, 0.0);

    try {
      sim_.reset(new sim::Simulator(c));
    } catch (const std::exception& e) {
      NODELET_FATAL("robobim/Simulator: %s", e.what());
      ros::shutdown();
      return;
    }
    clock_every_ = std::max<uint64_t>(1, static_cast<uint64_t>(std::llround(c.physics_rate / clock_rate)));
    gimbal_joint_ = sim_->nominalModel().gimbal().joint;
    velodyne_frame_ = c.velodyne_link;
    nav_frame_ = c.nav_link;
    imu_frame_ = c.imu_link;

    // Queues hold ~2 s of messages at full rate: a recorder or a slow
    // subscriber that stalls briefly (while it writes a cloud) loses nothing.
    clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", 4000);
    imu_pub_ = nh.advertise<sensor_msgs::Imu>("imu/data", 2000);
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("wheel_odom", 500);
    scan_pub_ = nh.advertise<sensor_msgs::LaserScan>("nav_scan", 50);
    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("velodyne_points", c.vlp_packets ? 2000 : 20);
    joint_pub_ = nh.advertise<sensor_msgs::JointState>("gimbal/joint_states", 2000);
    status_pub_ = nh.advertise<robobim::GimbalStatus>("gimbal/status", 500);
    gt_odom_pub_ = nh.advertise<nav_msgs::Odometry>("sim/ground_truth/odom", 1000);
    gt_gimbal_pub_ = nh.advertise<sensor_msgs::JointState>("sim/ground_truth/gimbal", 2000);
    gt_extrinsics_pub_ = nh.advertise<robobim::SimExtrinsics>("sim/ground_truth/extrinsics", 1, true);
    if (c.truth_points)
      gt_points_pub_ = nh.advertise<sensor_msgs::PointCloud2>("sim/ground_truth/points", c.vlp_packets ? 2000 : 20);
    collisions_pub_ = nh.advertise<std_msgs::UInt32>("sim/collisions", 10, true);
    world_marker_pub_ = nh.advertise<visualization_msgs::MarkerArray>("sim/world_marker", 1, true);
    cmd_sub_ = nh.subscribe("cmd_vel", 10, &SimulatorNodelet::onCmdVel, this);
    gimbal_sub_ = nh.subscribe("gimbal/command", 10, &SimulatorNodelet::onGimbalCommand, this);

    diagnostics_.reset(new diagnostic_updater::Updater(nh, pnh, getName()));
    diagnostics_->setHardwareID("robobim_sim");
    diagnostics_->add("simulator", this, &SimulatorNodelet::diagnose);

    connectOutputs();
    publishExtrinsics();
    publishWorldMarker();
    publishCollisions(0);
    if (publish_tf_ && publish_map_to_odom_) {
      geometry_msgs::TransformStamped t;
      t.header.stamp = ros::Time(sim_->time());
      t.header.frame_id = map_frame_;
      t.child_frame_id = odom_frame_;
      t.transform.rotation.w = 1;
      static_tf_.sendTransform(t);
    }
    NODELET_INFO("robobim/Simulator: world '%s' (%zu triangles), start (%.2f, %.2f, %.1f deg), seed %d, "
                 "noise %s, real_time_factor %.2f, VLP-32C %.0f rpm (%s timing), %d threads, gimbal axis: %s",
                 sim_->world().source.c_str(), sim_->world().mesh.size(), sim_->world().start.x,
                 sim_->world().start.y, sim_->world().start.yaw * 180 / M_PI, seed, c.noise ? "on" : "off",
                 real_time_factor_, sim_->vlp32c().rpm, sim_->vlp32c().timing.c_str(), threads,
                 c.gimbal_model == "firmware" ? "the firmware's controller on its plant model"
                                              : "the simple model");
    running_ = true;
    thread_ = std::thread(&SimulatorNodelet::loop, this);
  }

  // ------------------------------------------------------------- inputs --
  void onCmdVel(const geometry_msgs::Twist::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(input_mutex_);
    pending_cmd_vel_ = *msg;
    have_cmd_vel_ = true;
  }
  void onGimbalCommand(const robobim::GimbalCommand::ConstPtr& msg) {
    sim::GimbalCommandData c;
    c.mode = msg->mode;
    c.angle = msg->angle;
    c.velocity = msg->velocity;
    c.sweep_min = msg->sweep_min;
    c.sweep_max = msg->sweep_max;
    c.sweep_rate = msg->sweep_rate;
    c.arm = msg->arm;
    std::lock_guard<std::mutex> lock(input_mutex_);
    pending_gimbal_.push_back(c);
  }
  void applyInputs() {
    geometry_msgs::Twist cmd;
    bool have_cmd;
    std::vector<sim::GimbalCommandData> gimbal;
    {
      std::lock_guard<std::mutex> lock(input_mutex_);
      have_cmd = have_cmd_vel_;
      have_cmd_vel_ = false;
      cmd = pending_cmd_vel_;
      gimbal.swap(pending_gimbal_);
    }
    if (have_cmd) {
      const uint64_t clamps = sim_->chassis().steeringClamps();
      const std::string err = sim_->commandVelocity(cmd.linear.x, cmd.angular.z);
      if (!err.empty()) {
        ++rejected_cmd_vel_;
        NODELET_WARN_THROTTLE(2.0, "robobim/Simulator: /cmd_vel rejected: %s", err.c_str());
      } else if (sim_->chassis().steeringClamps() != clamps) {
        NODELET_WARN_THROTTLE(5.0, "robobim/Simulator: /cmd_vel (v %.2f, omega %.2f) needs steering %.1f deg; "
                              "clamped to the %.1f deg limit (%lu clamps so far)",
                              cmd.linear.x, cmd.angular.z, sim_->chassis().lastRequestedSteering() * 180 / M_PI,
                              sim_->chassis().params().max_steering_angle * 180 / M_PI,
                              static_cast<unsigned long>(sim_->chassis().steeringClamps()));
      }
    }
    for (const auto& g : gimbal) {
      const std::string err = sim_->commandGimbal(g);
      if (!err.empty()) {
        ++rejected_gimbal_;
        NODELET_WARN_THROTTLE(2.0, "robobim/Simulator: /gimbal/command (mode %s) rejected: %s",
                              sim::gimbalModeName(g.mode), err.c_str());
      }
    }
  }

  // ------------------------------------------------------------ outputs --
  void connectOutputs() {
    sim::SimOutputs o;
    o.imu = [this](const sim::ImuSample& s) {
      if (imu_pub_.getNumSubscribers() == 0) return;
      sensor_msgs::ImuPtr m(new sensor_msgs::Imu);
      m->header.stamp = ros::Time(s.stamp);
      m->header.frame_id = imu_frame_;
      m->orientation.x = s.orientation.x();
      m->orientation.y = s.orientation.y();
      m->orientation.z = s.orientation.z();
      m->orientation.w = s.orientation.w();
      const sim::ImuConfig& ic = sim_->imuConfig();
      const double gv = ic.gyro_noise_density * ic.gyro_noise_density * ic.rate;
      const double av = ic.accel_noise_density * ic.accel_noise_density * ic.rate;
      for (int i = 0; i < 3; ++i) {
        m->angular_velocity_covariance[4 * i] = gv;
        m->linear_acceleration_covariance[4 * i] = av;
      }
      // Roll/pitch from gravity ~0.2 deg; heading integrated (drifts): 2 deg.
      m->orientation_covariance[0] = m->orientation_covariance[4] = std::pow(0.2 * M_PI / 180, 2);
      m->orientation_covariance[8] = std::pow(2.0 * M_PI / 180, 2);
      m->angular_velocity.x = s.angular_velocity.x();
      m->angular_velocity.y = s.angular_velocity.y();
      m->angular_velocity.z = s.angular_velocity.z();
      m->linear_acceleration.x = s.linear_acceleration.x();
      m->linear_acceleration.y = s.linear_acceleration.y();
      m->linear_acceleration.z = s.linear_acceleration.z();
      imu_pub_.publish(m);
    };
    o.wheel_odom = [this](const sim::WheelOdomSample& s) {
      nav_msgs::OdometryPtr m(new nav_msgs::Odometry);
      m->header.stamp = ros::Time(s.stamp);
      m->header.frame_id = odom_frame_;
      m->child_frame_id = base_frame_;
      m->pose.pose.position.x = s.pose.x;
      m->pose.pose.position.y = s.pose.y;
      m->pose.pose.orientation = yawQuaternion(s.pose.yaw);
      // Dead reckoning: covariance grows with the distance (1 % of it, 0.5
      // deg per metre in yaw); z, roll, pitch fixed by the floor.
      const double d = s.distance;
      m->pose.covariance[0] = m->pose.covariance[7] = std::pow(0.01 * d + 0.001, 2);
      m->pose.covariance[14] = m->pose.covariance[21] = m->pose.covariance[28] = 1e-6;
      m->pose.covariance[35] = std::pow(0.0087 * d + 0.001, 2);
      m->twist.twist.linear.x = s.v;
      m->twist.twist.angular.z = s.omega;
      m->twist.covariance[0] = 1e-4;
      m->twist.covariance[7] = m->twist.covariance[14] = m->twist.covariance[21] = m->twist.covariance[28] = 1e-6;
      m->twist.covariance[35] = 1e-3;
      odom_pub_.publish(m);
      last_odom_ = s;
      if (publish_tf_ && publish_odom_tf_) {
        geometry_msgs::TransformStamped t;
        t.header = m->header;
        t.child_frame_id = base_frame_;
        t.transform.translation.x = s.pose.x;
        t.transform.translation.y = s.pose.y;
        t.transform.rotation = m->pose.pose.orientation;
        tf_.sendTransform(t);
      }
    };
    o.ground_truth = [this](const sim::GroundTruthSample& s) {
      last_truth_ = s;
      nav_msgs::OdometryPtr m(new nav_msgs::Odometry);
      m->header.stamp = ros::Time(s.time);
      m->header.frame_id = world_frame_;
      m->child_frame_id = base_frame_;
      m->pose.pose.position.x = s.pose.x;
      m->pose.pose.position.y = s.pose.y;
      m->pose.pose.orientation = yawQuaternion(s.pose.yaw);
      m->twist.twist.linear.x = s.v;
      m->twist.twist.angular.z = s.omega;
      gt_odom_pub_.publish(m);
    };
    o.joint_state = [this](const sim::GimbalSample& s) {
      sensor_msgs::JointStatePtr m(new sensor_msgs::JointState);
      m->header.stamp = ros::Time(s.stamp);
      m->name.push_back(gimbal_joint_);
      m->position.push_back(s.state.measured_angle);
      m->velocity.push_back(s.state.measured_velocity);
      m->effort.push_back(s.state.torque);
      joint_pub_.publish(m);
      sensor_msgs::JointStatePtr g(new sensor_msgs::JointState);
      g->header.stamp = ros::Time(s.true_time);
      g->name.push_back(gimbal_joint_);
      g->position.push_back(s.state.angle);
      g->velocity.push_back(s.state.velocity);
      g->effort.push_back(s.state.torque);
      gt_gimbal_pub_.publish(g);
    };
    o.gimbal_status = [this](const sim::GimbalSample& s) {
      robobim::GimbalStatusPtr m(new robobim::GimbalStatus);
      m->header.stamp = ros::Time(s.stamp);
      m->header.frame_id = sim_->nominalModel().gimbal().parent_link;
      m->mode = s.state.mode;
      m->armed = s.state.armed;
      m->angle = s.state.measured_angle;
      m->velocity = s.state.measured_velocity;
      m->angle_setpoint = s.state.angle_setpoint;
      m->velocity_setpoint = s.state.velocity_setpoint;
      m->motor_command = s.state.motor_command;
      m->faults = s.state.faults;
      m->mcu_time_us = s.state.mcu_time_us;
      m->reset_cause = "sim";
      status_pub_.publish(m);
      last_gimbal_ = s.state;
    };
    o.nav_scan = [this](const sim::NavScan& s) {
      sensor_msgs::LaserScanPtr m(new sensor_msgs::LaserScan);
      m->header.stamp = ros::Time(s.stamp);
      m->header.frame_id = nav_frame_;
      m->angle_min = s.angle_min;
      m->angle_max = s.angle_min + s.angle_increment * (s.ranges.size() - 1);
      m->angle_increment = s.angle_increment;
      m->time_increment = s.time_increment;
      m->scan_time = s.scan_time;
      m->range_min = s.range_min;
      m->range_max = s.range_max;
      m->ranges = s.ranges;
      m->intensities = s.intensities;
      scan_pub_.publish(m);
    };
    o.velodyne = [this](const sim::VelodyneCloud& c) {
      ++clouds_;
      points_ += c.points.size();
      sensor_msgs::PointCloud2Ptr m(new sensor_msgs::PointCloud2);
      m->header.stamp = ros::Time(c.stamp);
      m->header.frame_id = velodyne_frame_;
      setVelodyneFields(*m);
      m->width = static_cast<uint32_t>(c.points.size());
      m->row_step = m->width * m->point_step;
      m->data.resize(m->row_step);
      uint8_t* p = m->data.data();
      for (const auto& q : c.points) {
        std::memcpy(p, &q.x, 16);
        std::memcpy(p + 16, &q.ring, 2);
        std::memcpy(p + 18, &q.time, 4);
        p += 22;
      }
      if (gt_points_pub_) {
        sensor_msgs::PointCloud2Ptr t(new sensor_msgs::PointCloud2(*m));
        t->header.frame_id = world_frame_;
        uint8_t* d = t->data.data();
        for (const auto& w : c.truth_world) {
          std::memcpy(d, w.data(), 12);
          d += 22;
        }
        gt_points_pub_.publish(t);
      }
      cloud_pub_.publish(m);
    };
    o.collision = [this](uint64_t n, double t) {
      NODELET_WARN("robobim/Simulator: collision %lu at t = %.3f s: the robot's body touches the world at "
                   "(%.2f, %.2f); it stopped", static_cast<unsigned long>(n), t,
                   sim_->chassis().state().pose.x, sim_->chassis().state().pose.y);
      publishCollisions(n);
    };
    sim_->setOutputs(o);
  }

  void publishCollisions(uint64_t n) {
    std_msgs::UInt32 m;
    m.data = static_cast<uint32_t>(n);
    collisions_pub_.publish(m);
  }

  void publishExtrinsics() {
    robobim::SimExtrinsics m;
    m.header.stamp = ros::Time(sim_->time());
    m.header.frame_id = sim_->nominalModel().rootLink();
    m.world = sim_->world().source;
    m.start = toPose(sim_->world().start.isometry());
    const sim::TrueMounts& tm = sim_->trueMounts();
    m.true_mounts_file = tm.source;
    std::vector<std::string> links{nav_frame_, sim_->nominalModel().gimbal().parent_link, imu_frame_,
                                   sim_->nominalModel().gimbal().child_link};
    for (const auto& kv : tm.mounts)
      if (std::find(links.begin(), links.end(), kv.first) == links.end()) links.push_back(kv.first);
    for (const auto& l : links) {
      m.links.push_back(l);
      m.parents.push_back(sim_->nominalModel().parentLink(l));
      m.true_poses.push_back(toPose(sim_->trueModel().jointOrigin(l)));
      m.nominal_poses.push_back(toPose(sim_->nominalModel().jointOrigin(l)));
    }
    m.gimbal_zero_offset = tm.gimbal_zero_offset;
    for (const auto& s : sim::TrueMounts::streams()) {
      m.time_offset_streams.push_back(s);
      m.time_offsets.push_back(tm.timeOffset(s));
    }
    m.wheel_radius = 0.5 * sim_->nominalModel().chassis().wheel_diameter;
    m.track = sim_->nominalModel().chassis().track;
    m.left_radius_scale = tm.left_radius_scale;
    m.right_radius_scale = tm.right_radius_scale;
    m.track_scale = tm.track_scale;
    gt_extrinsics_pub_.publish(m);
  }

  // The world's triangles for rviz, in the map frame (ground truth stays out
  // of TF), one TRIANGLE_LIST per surface kind so each gets its colour.
  void publishWorldMarker() {
    const sim::World& w = sim_->world();
    const Eigen::Isometry3f map_T_world = w.mapFromWorld().cast<float>();
    visualization_msgs::MarkerArray arr;
    const struct {
      sim::Surface s;
      float r, g, b, a;
    } kinds[] = {{sim::Surface::Floor, 0.45f, 0.45f, 0.48f, 1.0f}, {sim::Surface::Ceiling, 0.8f, 0.8f, 0.85f, 0.15f},
                 {sim::Surface::Wall, 0.85f, 0.82f, 0.7f, 0.5f},   {sim::Surface::Obstacle, 0.2f, 0.45f, 0.8f, 0.9f},
                 {sim::Surface::Mesh, 0.7f, 0.7f, 0.7f, 0.6f}};
    int id = 0;
    for (const auto& k : kinds) {
      visualization_msgs::Marker m;
      m.header.frame_id = map_frame_;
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
    world_marker_pub_.publish(arr);
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& s) {
    const auto& ch = sim_->chassis();
    if (sim_->inCollision())
      s.summary(diagnostic_msgs::DiagnosticStatus::WARN, "robot in collision with the world");
    else if (last_gimbal_.faults)
      s.summary(diagnostic_msgs::DiagnosticStatus::WARN, "gimbal fault");
    else if (real_time_factor_ > 0 && measured_rtf_ < 0.9 * real_time_factor_)
      s.summary(diagnostic_msgs::DiagnosticStatus::WARN, "slower than the requested real-time factor");
    else
      s.summary(diagnostic_msgs::DiagnosticStatus::OK, "running");
    s.add("sim time [s]", sim_->time());
    s.add("real-time factor (requested, 0 = max)", real_time_factor_);
    s.add("real-time factor (measured)", measured_rtf_);
    s.add("collisions", sim_->collisions());
    s.add("distance driven [m]", sim_->distanceDriven());
    s.add("steering clamps", ch.steeringClamps());
    s.add("speed clamps", ch.speedClamps());
    s.add("cmd_vel timed out", ch.commandTimedOut(sim_->time()));
    s.add("rejected cmd_vel", rejected_cmd_vel_);
    s.add("rejected gimbal commands", rejected_gimbal_);
    s.add("gimbal model", sim_->config().gimbal_model);
    s.add("gimbal mode", sim::gimbalModeName(last_gimbal_.mode));
    s.add("gimbal armed", last_gimbal_.armed);
    s.addf("gimbal faults", "0x%x", last_gimbal_.faults);
    s.add("velodyne revolutions", clouds_);
    s.add("velodyne points per revolution", clouds_ ? points_ / clouds_ : 0);
  }

  // --------------------------------------------------------------- loop --
  void loop() {
    using clock = std::chrono::steady_clock;
    auto wall0 = clock::now();
    const auto loop_start = wall0;
    double sim0 = sim_->time();
    const double loop_sim_start = sim0;
    auto rtf_wall = clock::now();
    double rtf_sim = sim0;
    double next_diag = sim0;
    const double end = duration_ > 0 ? sim0 + duration_ : std::numeric_limits<double>::infinity();
    while (running_ && ros::ok() && sim_->time() < end) {
      applyInputs();
      sim_->step();
      if (sim_->steps() % clock_every_ == 0) {
        rosgraph_msgs::ClockPtr c(new rosgraph_msgs::Clock);
        c->clock = ros::Time(sim_->time());
        clock_pub_.publish(c);
        if (real_time_factor_ > 0) {
          const auto due = wall0 + std::chrono::duration_cast<clock::duration>(
                                       std::chrono::duration<double>((sim_->time() - sim0) / real_time_factor_));
          const auto now = clock::now();
          if (due > now) std::this_thread::sleep_until(due);
          else if (now - due > std::chrono::seconds(1)) {
            // Far behind (loaded machine): do not try to catch up in a burst.
            wall0 = now;
            sim0 = sim_->time();
          }
        }
      }
      if (sim_->time() >= next_diag) {
        const auto now = clock::now();
        const double wall = std::chrono::duration<double>(now - rtf_wall).count();
        if (wall > 0) measured_rtf_ = (sim_->time() - rtf_sim) / wall;
        rtf_wall = now;
        rtf_sim = sim_->time();
        next_diag = sim_->time() + 1.0;
        diagnostics_->force_update();
        publishCollisions(sim_->collisions());
      }
    }
    const double wall_total = std::chrono::duration<double>(clock::now() - loop_start).count();
    const double sim_total = sim_->time() - loop_sim_start;
    NODELET_INFO("robobim/Simulator: %.2f s of sim time in %.2f s wall: real-time factor %.3f "
                 "(requested %.2f, 0 = as fast as possible)", sim_total, wall_total,
                 wall_total > 0 ? sim_total / wall_total : 0.0, real_time_factor_);
    if (running_ && ros::ok() && duration_ > 0) {
      NODELET_INFO("robobim/Simulator: ran the requested %.1f s of sim time; stopping", duration_);
      ros::shutdown();
    }
  }

  std::unique_ptr<sim::Simulator> sim_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  double real_time_factor_ = 1.0, measured_rtf_ = 0, duration_ = 0;
  uint64_t clock_every_ = 2;
  std::string world_frame_, map_frame_, odom_frame_, base_frame_, velodyne_frame_, nav_frame_, imu_frame_,
      gimbal_joint_;
  bool publish_tf_ = true, publish_map_to_odom_ = true, publish_odom_tf_ = true;

  ros::Publisher clock_pub_, imu_pub_, odom_pub_, scan_pub_, cloud_pub_, joint_pub_, status_pub_, gt_odom_pub_,
      gt_gimbal_pub_, gt_extrinsics_pub_, gt_points_pub_, collisions_pub_, world_marker_pub_;
  ros::Subscriber cmd_sub_, gimbal_sub_;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  std::unique_ptr<diagnostic_updater::Updater> diagnostics_;

  std::mutex input_mutex_;
  geometry_msgs::Twist pending_cmd_vel_;
  bool have_cmd_vel_ = false;
  std::vector<sim::GimbalCommandData> pending_gimbal_;
  uint64_t rejected_cmd_vel_ = 0, rejected_gimbal_ = 0, clouds_ = 0, points_ = 0;
  sim::WheelOdomSample last_odom_;
  sim::GroundTruthSample last_truth_;
  sim::GimbalAxisState last_gimbal_;
};

}  // namespace robobim

PLUGINLIB_EXPORT_CLASS(robobim::SimulatorNodelet, nodelet::Nodelet)
