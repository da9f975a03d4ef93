// rostest node for launch/deskew.launch on synthetic data (deskew_pipeline.test):
// two robobim/Deskew nodelets in one manager (drop and partial policies) fed
// with analytic sweeps and the motion streams that produced them, on sim
// time driven by this node's /clock.
#include <gtest/gtest.h>

#include "../unit/deskew_test_util.h"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include <atomic>
#include <map>
#include <mutex>
#include <thread>

using namespace robobim::deskew;
using namespace robobim::deskew::test_support;

namespace {

const std::vector<Plane> kRoom = boxRoom(-3.0, 6.0, -3.0, 4.0, 2.7);

class Pipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ros::NodeHandle nh;
    clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", 10);
    // Sim time runs at real time from 100 s, published by this node.
    start_wall_ = ros::WallTime::now();
    clock_thread_ = std::thread([] {
      while (!stop_ && ros::ok()) {
        rosgraph_msgs::Clock c;
        c.clock = ros::Time(100.0 + (ros::WallTime::now() - start_wall_).toSec());
        clock_pub_.publish(c);
        ros::WallDuration(0.002).sleep();
      }
    });
  }
  static void TearDownTestSuite() {
    stop_ = true;
    clock_thread_.join();
  }

  void SetUp() override {
    ros::NodeHandle nh;
    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("/velodyne_points", 4);
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("/wheel_odom", 2000);
    joint_pub_ = nh.advertise<sensor_msgs::JointState>("/gimbal/joint_states", 2000);
    imu_pub_ = nh.advertise<sensor_msgs::Imu>("/imu/data", 4000);
    sub_drop_ = nh.subscribe("/deskew/points", 10, &Pipeline::onDrop, this);
    sub_partial_ = nh.subscribe("/deskew_partial/points", 10, &Pipeline::onPartial, this);
    sub_base_ = nh.subscribe("/deskew_partial/points_base", 10, &Pipeline::onBase, this);
    sub_tf_out_ = nh.subscribe("/deskew_tf/points", 10, &Pipeline::onTf, this);
    tf_pub_ = nh.advertise<tf2_msgs::TFMessage>("/tf", 2000);
    tf_static_pub_ = nh.advertise<tf2_msgs::TFMessage>("/tf_static", 1, /*latch=*/true);
    map_T_odom_ = Eigen::Isometry3d::Identity();
    map_T_odom_.translation() = Eigen::Vector3d(10.0, -2.0, 0.0);
    map_T_odom_.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    geometry_msgs::TransformStamped st = tf2::eigenToTransform(map_T_odom_);
    st.header.frame_id = "map";
    st.child_frame_id = "odom";
    tf2_msgs::TFMessage statics;
    statics.transforms.push_back(st);
    tf_static_pub_.publish(statics);
    sub_diag_ = nh.subscribe("/diagnostics", 50, &Pipeline::onDiagnostics, this);
    truth_.base = [](double t) { return unicycle(1.0, 0.5, 0.5, 0.0, 0.2)(t - 100.0); };
    // A smooth sweep (up to 30 deg/s), as a real gimbal reverses: gimbal_smoothing
    // assumes at most constant acceleration within its window.
    truth_.beta = [](double t) { return 0.9 * std::sin(0.5236 / 0.9 * (t - 100.0)); };
    chain_ = velodyneChain();
    // Wait for the nodelets to connect (both live in one manager: one
    // connection per topic) and to advertise their outputs.
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(30.0);
    while (ros::ok() && ros::WallTime::now() < until &&
           (cloud_pub_.getNumSubscribers() < 1 || odom_pub_.getNumSubscribers() < 1 ||
            joint_pub_.getNumSubscribers() < 1 || imu_pub_.getNumSubscribers() < 1 ||
            sub_drop_.getNumPublishers() < 1 || sub_partial_.getNumPublishers() < 1 ||
            sub_base_.getNumPublishers() < 1 || sub_tf_out_.getNumPublishers() < 1 ||
            tf_pub_.getNumSubscribers() < 1))
      ros::WallDuration(0.05).sleep();
    ASSERT_GE(cloud_pub_.getNumSubscribers(), 1u) << "deskew nodelets did not come up";
    ASSERT_GE(sub_partial_.getNumPublishers(), 1u) << "deskew_partial did not come up";
  }

  // The sim time this node publishes (no spinning needed to know it).
  double now() const { return 100.0 + (ros::WallTime::now() - start_wall_).toSec(); }

  // Status of one nodelet ("deskew" or "deskew_partial"), with or without a leading '/'.
  const diagnostic_msgs::DiagnosticStatus* status(const std::string& nodelet) {
    for (const auto& kv : diagnostics_)
      if (kv.first == nodelet + ": Deskew" || kv.first == "/" + nodelet + ": Deskew") return &kv.second;
    return nullptr;
  }

  // Motion streams on [t0, t1]: odometry 50 Hz, joint states 200 Hz, IMU 400 Hz.
  void publishMotion(double t0, double t1, bool odom = true, bool joints = true) {
    for (double t = t0; odom && t <= t1 + 1e-9; t += 0.02) {
      if (t <= last_odom_ + 1e-9) continue;
      nav_msgs::Odometry o;
      o.header.stamp = ros::Time(t);
      o.header.frame_id = "odom";
      o.child_frame_id = "base_link";
      o.pose.pose = tf2::toMsg(truth_.base(t));
      odom_pub_.publish(o);
      // The same pose as TF odom -> base_link, for the pose_source tf instance.
      geometry_msgs::TransformStamped tf = tf2::eigenToTransform(truth_.base(t));
      tf.header = o.header;
      tf.child_frame_id = "base_link";
      tf2_msgs::TFMessage m;
      m.transforms.push_back(tf);
      tf_pub_.publish(m);
      last_odom_ = t;
    }
    for (double t = t0; joints && t <= t1 + 1e-9; t += 0.005) {
      if (t <= last_joint_ + 1e-9) continue;
      sensor_msgs::JointState j;
      j.header.stamp = ros::Time(t);
      j.name = {"gimbal_joint"};
      j.position = {truth_.beta(t)};
      joint_pub_.publish(j);
      last_joint_ = t;
    }
    for (double t = t0; odom && t <= t1 + 1e-9; t += 0.0025) {
      if (t <= last_imu_ + 1e-9) continue;
      sensor_msgs::Imu m;
      m.header.stamp = ros::Time(t);
      m.header.frame_id = "imu_link";
      const Eigen::Matrix3d base_R_imu = robotModel().linkPose("imu_link").linear();
      const Eigen::Vector3d w = base_R_imu.transpose() * Eigen::Vector3d(0, 0, 0.5);
      m.angular_velocity.x = w.x(), m.angular_velocity.y = w.y(), m.angular_velocity.z = w.z();
      imu_pub_.publish(m);
      last_imu_ = t;
    }
  }

  static sensor_msgs::PointCloud2Ptr toMsg(const std::vector<VelodynePoint>& pts, double stamp,
                                           bool with_time = true) {
    sensor_msgs::PointCloud2Ptr c(new sensor_msgs::PointCloud2);
    c->header.stamp = ros::Time(stamp);
    c->header.frame_id = "velodyne";
    c->height = 1;
    c->width = static_cast<uint32_t>(pts.size());
    auto field = [&](const char* name, uint32_t off, uint8_t type) {
      sensor_msgs::PointField f;
      f.name = name, f.offset = off, f.datatype = type, f.count = 1;
      c->fields.push_back(f);
    };
    field("x", 0, sensor_msgs::PointField::FLOAT32);
    field("y", 4, sensor_msgs::PointField::FLOAT32);
    field("z", 8, sensor_msgs::PointField::FLOAT32);
    field("intensity", 16, sensor_msgs::PointField::FLOAT32);
    field("ring", 20, sensor_msgs::PointField::UINT16);
    if (with_time) field("time", 24, sensor_msgs::PointField::FLOAT32);
    c->point_step = 32;
    c->row_step = 32 * c->width;
    c->is_dense = true;
    c->data.resize(pts.size() * 32);
    std::memcpy(c->data.data(), pts.data(), c->data.size());
    return c;
  }

  static std::vector<VelodynePoint> fromMsg(const sensor_msgs::PointCloud2& c) {
    std::vector<VelodynePoint> pts(c.width * c.height);
    std::memcpy(pts.data(), c.data.data(), std::min(c.data.size(), pts.size() * 32));
    return pts;
  }

  void onDrop(const sensor_msgs::PointCloud2ConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex_);
    drop_out_[m->header.stamp.toSec()] = m;
  }
  void onPartial(const sensor_msgs::PointCloud2ConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex_);
    partial_out_[m->header.stamp.toSec()] = m;
  }
  void onBase(const sensor_msgs::PointCloud2ConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex_);
    base_out_[m->header.stamp.toSec()] = m;
  }
  void onTf(const sensor_msgs::PointCloud2ConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex_);
    tf_out_[m->header.stamp.toSec()] = m;
  }
  void onDiagnostics(const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex_);
    for (const auto& s : m->status) diagnostics_[s.name] = s;
  }

  // Waits (wall time) until pred() holds, spinning callbacks.
  template <typename F>
  bool waitFor(F pred, double seconds) {
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(seconds);
    while (ros::ok() && ros::WallTime::now() < until) {
      ros::spinOnce();
      {
        std::lock_guard<std::mutex> l(mutex_);
        if (pred()) return true;
      }
      ros::WallDuration(0.01).sleep();
    }
    return false;
  }

  sensor_msgs::PointCloud2ConstPtr find(const std::map<double, sensor_msgs::PointCloud2ConstPtr>& m,
                                        double stamp) {
    for (const auto& kv : m)
      if (std::abs(kv.first - stamp) < 1e-6) return kv.second;
    return nullptr;
  }

  SyntheticSweep sweepAt(double t0) {
    return makeSweep(vlp32c(), kRoom, t0, [&](double t) { return truth_.sensor(chain_, t); });
  }

  static ros::Publisher clock_pub_;
  static std::thread clock_thread_;
  static std::atomic<bool> stop_;
  static ros::WallTime start_wall_;
  static double last_odom_, last_joint_, last_imu_;
  ros::Publisher cloud_pub_, odom_pub_, joint_pub_, imu_pub_;
  ros::Subscriber sub_drop_, sub_partial_, sub_base_, sub_diag_, sub_tf_out_;
  ros::Publisher tf_pub_, tf_static_pub_;
  Eigen::Isometry3d map_T_odom_;
  TrueMotion truth_;
  SensorChain chain_;
  std::mutex mutex_;
  std::map<double, sensor_msgs::PointCloud2ConstPtr> drop_out_, partial_out_, base_out_, tf_out_;
  std::map<std::string, diagnostic_msgs::DiagnosticStatus> diagnostics_;
};

ros::Publisher Pipeline::clock_pub_;
std::thread Pipeline::clock_thread_;
std::atomic<bool> Pipeline::stop_{false};
ros::WallTime Pipeline::start_wall_;
double Pipeline::last_odom_ = 0, Pipeline::last_joint_ = 0, Pipeline::last_imu_ = 0;

std::string diagValue(const diagnostic_msgs::DiagnosticStatus& s, const std::string& key) {
  for (const auto& kv : s.values)
    if (kv.key == key) return kv.value;
  return "";
}

}  // namespace

TEST_F(Pipeline, DeskewsAnAnalyticSweepInTheManager) {
  const double t0 = std::ceil(now()) + 1.0;
  const SyntheticSweep s = sweepAt(t0);
  publishMotion(t0 - 0.5, t0 + 0.3);
  ros::WallDuration(0.2).sleep();
  cloud_pub_.publish(toMsg(s.points, t0));
  ASSERT_TRUE(waitFor([&] { return find(drop_out_, t0) && find(partial_out_, t0); }, 20.0))
      << "no deskewed cloud for stamp " << t0;
  const auto out = find(drop_out_, t0);
  EXPECT_EQ(out->header.frame_id, "odom");
  EXPECT_EQ(out->width, s.points.size());
  EXPECT_TRUE(out->is_dense);
  const ErrorStats e = compare(fromMsg(*out), s.truth);
  EXPECT_EQ(e.n, s.points.size());
  EXPECT_LT(e.rms, 5e-5) << "deskewed through the nodelet: RMS " << e.rms << " m";
  // The base_link output of the partial instance: truth seen from base_link at the stamp.
  ASSERT_TRUE(waitFor([&] { return find(base_out_, t0) != nullptr; }, 5.0));
  const auto base = fromMsg(*find(base_out_, t0));
  const Eigen::Isometry3d ref_T_world = truth_.base(t0).inverse();
  double worst = 0;
  for (size_t i = 0; i < base.size(); ++i)
    worst = std::max(worst, (xyz(base[i]) - ref_T_world * s.truth[i]).norm());
  EXPECT_LT(worst, 5e-4);
  // Poses from TF (sampled every 5 ms), output in map through map -> odom.
  ASSERT_TRUE(waitFor([&] { return find(tf_out_, t0) != nullptr; }, 10.0)) << "no output from deskew_tf";
  const auto in_map = find(tf_out_, t0);
  EXPECT_EQ(in_map->header.frame_id, "map");
  std::vector<Eigen::Vector3d> truth_map;
  for (const auto& q : s.truth) truth_map.push_back(map_T_odom_ * q);
  EXPECT_LT(compare(fromMsg(*in_map), truth_map).rms, 5e-4);
}

TEST_F(Pipeline, PartialPoseDataIsDroppedOrPublishedPartially) {
  const double t0 = std::ceil(now()) + 2.0;
  const SyntheticSweep s = sweepAt(t0);
  publishMotion(t0 - 0.5, t0 + 0.3, /*odom=*/false, /*joints=*/true);
  publishMotion(t0 - 0.5, t0 + 0.04, /*odom=*/true, /*joints=*/false);  // poses stop mid-sweep
  ros::WallDuration(0.2).sleep();
  cloud_pub_.publish(toMsg(s.points, t0));
  ASSERT_TRUE(waitFor([&] { return find(partial_out_, t0) != nullptr; }, 20.0));
  const auto part = fromMsg(*find(partial_out_, t0));
  EXPECT_LT(part.size(), s.points.size() * 0.6);
  EXPECT_GT(part.size(), s.points.size() * 0.3);
  for (const auto& p : part) ASSERT_LE(p.time, 0.04f + 1e-5f);
  EXPECT_LT(compare(part, s.truth).rms, 5e-5);  // the kept prefix is still exact
  // The drop instance publishes nothing for this sweep and says why.
  ros::WallDuration(1.0).sleep();
  ros::spinOnce();
  EXPECT_FALSE(find(drop_out_, t0)) << "a partially covered sweep must not pass as deskewed";
  ASSERT_TRUE(waitFor([&] {
    const auto* d = status("deskew");
    const auto* p = status("deskew_partial");
    return d && diagValue(*d, "clouds dropped") != "0" && p &&
           diagValue(*p, "clouds published partially") != "0";
  }, 10.0)) << "diagnostics must count the dropped and the partial cloud";
  std::lock_guard<std::mutex> l(mutex_);
  const auto* d = status("deskew");
  EXPECT_EQ(d->level, diagnostic_msgs::DiagnosticStatus::ERROR);
  EXPECT_NE(diagValue(*d, "last error").find("without pose data"), std::string::npos)
      << diagValue(*d, "last error");
  const auto* p = status("deskew_partial");
  ASSERT_TRUE(p);
  EXPECT_NE(diagValue(*p, "clouds published partially"), "0");
}

TEST_F(Pipeline, MissingTimeFieldAndNanPoints) {
  const double t0 = std::ceil(now()) + 2.0;
  SyntheticSweep s = sweepAt(t0);
  publishMotion(t0 - 0.5, t0 + 1.5);
  ros::WallDuration(0.2).sleep();
  cloud_pub_.publish(toMsg(s.points, t0, /*with_time=*/false));
  ASSERT_TRUE(waitFor([&] {
    const auto* d = status("deskew");
    return d && diagValue(*d, "last error").find("no 'time' field") != std::string::npos;
  }, 10.0)) << "the missing field must be named in the diagnostics";
  EXPECT_FALSE(find(drop_out_, t0));
  EXPECT_FALSE(find(partial_out_, t0));

  // A non-dense cloud: no-returns as NaN keep their place.
  const double t1 = t0 + 1.0;
  s = sweepAt(t1);
  for (size_t i = 0; i < s.points.size(); i += 50) s.points[i].x = std::numeric_limits<float>::quiet_NaN();
  auto msg = toMsg(s.points, t1);
  msg->is_dense = false;
  cloud_pub_.publish(msg);
  ASSERT_TRUE(waitFor([&] { return find(drop_out_, t1) != nullptr; }, 20.0));
  const auto out = find(drop_out_, t1);
  EXPECT_FALSE(out->is_dense);
  const auto pts = fromMsg(*out);
  ASSERT_EQ(pts.size(), s.points.size());
  for (size_t i = 0; i < pts.size(); i += 50) EXPECT_FALSE(std::isfinite(pts[i].x));
  EXPECT_LT(compare(pts, s.truth).rms, 5e-5);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_deskew_pipeline");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
