// rostest node for deskew_sim.test: the simulator in the iamet_2f corridor,
// this node driving the scenario on /cmd_vel (1.0 m/s with +/-0.5
// rad/s turns, a slalom that stays in the corridor) with the gimbal sweeping;
// robobim/Deskew runs in the simulator's manager.
//  - wall thickness (RMS distance of the points of each true wall to their own
//    fitted plane) of the deskewed sweeps vs the same sweeps not deskewed
//    (every point with the sensor pose at the stamp, from the same streams);
//  - partial data: this node relays /wheel_odom to the two other deskew
//    instances with a 0.5 s blackout; the drop instance must not publish the
//    sweeps that overlap it, the partial one publishes them without the
//    points of the blackout.
#include <gtest/gtest.h>

#include "robobim/common/robot_model.h"
#include "robobim/deskew/cloud_accumulator.h"
#include "robobim/deskew/evaluation.h"
#include "robobim/deskew/motion_model.h"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>
#include <tf2_eigen/tf2_eigen.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <set>

using namespace robobim;
using namespace robobim::deskew;

namespace {

std::vector<Eigen::Vector3d> xyzOf(const sensor_msgs::PointCloud2& c, std::vector<float>* times = nullptr) {
  std::vector<Eigen::Vector3d> out(static_cast<size_t>(c.width) * c.height);
  int ox = -1, oy = -1, oz = -1, ot = -1;
  for (const auto& f : c.fields) {
    if (f.name == "x") ox = f.offset;
    if (f.name == "y") oy = f.offset;
    if (f.name == "z") oz = f.offset;
    if (f.name == "time") ot = f.offset;
  }
  if (times) times->assign(out.size(), std::numeric_limits<float>::quiet_NaN());
  for (size_t i = 0; i < out.size(); ++i) {
    const uint8_t* p = c.data.data() + i * c.point_step;
    float v[3];
    std::memcpy(&v[0], p + ox, 4);
    std::memcpy(&v[1], p + oy, 4);
    std::memcpy(&v[2], p + oz, 4);
    out[i] = Eigen::Vector3d(v[0], v[1], v[2]);
    if (times && ot >= 0) std::memcpy(&(*times)[i], p + ot, 4);
  }
  return out;
}

class SimDeskew : public ::testing::Test {
 protected:
  void SetUp() override {
    ros::NodeHandle nh, pnh("~");
    pnh.param("revolutions", revolutions_, 12);
    pnh.param("min_speed", min_speed_, 0.6);
    const std::string pkg = ros::package::getPath("robobim");
    model_ = RobotModel::loadDefault(pkg);
    MotionConfig mc;
    mc.use_imu = false;
    motion_.reset(new MotionModel(SensorChain::fromRobotModel(model_, "velodyne"), mc));
    relay_pub_ = nh.advertise<nav_msgs::Odometry>("/deskew_test/odom", 200);
    cmd_pub_ = nh.advertise<geometry_msgs::Twist>("/cmd_vel", 10);
    sub_odom_ = nh.subscribe("/wheel_odom", 200, &SimDeskew::onOdom, this);
    sub_joint_ = nh.subscribe("/gimbal/joint_states", 500, &SimDeskew::onJoint, this);
    sub_raw_ = nh.subscribe("/velodyne_points", 20, &SimDeskew::onRaw, this);
    sub_truth_ = nh.subscribe("/sim/ground_truth/points", 20, &SimDeskew::onTruth, this);
    sub_ours_ = nh.subscribe("/deskew/points", 20, &SimDeskew::onOurs, this);
    sub_drop_ = nh.subscribe("/deskew_relay_drop/points", 20, &SimDeskew::onRelayDrop, this);
    sub_partial_ = nh.subscribe("/deskew_relay_partial/points", 20, &SimDeskew::onRelayPartial, this);
    sub_diag_ = nh.subscribe("/diagnostics", 50, &SimDeskew::onDiag, this);
    spinner_.reset(new ros::AsyncSpinner(2));
    spinner_->start();
    // Drive: 2 s for the gimbal to reach its sweep, then 1 m/s with +/-0.5
    // rad/s turns, switched on the odometry's lateral position and heading
    // (with hysteresis) so the slalom stays in the 2.4 m corridor.
    drive_timer_ = nh.createWallTimer(ros::WallDuration(0.02), [this](const ros::WallTimerEvent&) {
      const double t = ros::Time::now().toSec();
      if (t <= 0) return;
      if (drive_from_ < 0) drive_from_ = t + 2.0;
      geometry_msgs::Twist cmd;
      if (t >= drive_from_) {
        std::lock_guard<std::mutex> l(mutex_);
        cmd.linear.x = 1.0;
        const double s = odom_y_ + 1.0 * std::sin(odom_yaw_);
        if (s > 0.1) turn_ = -0.5;
        if (s < -0.1) turn_ = 0.5;
        cmd.angular.z = turn_;
      }
      cmd_pub_.publish(cmd);
    });
  }
  void TearDown() override { spinner_->stop(); }

  void onOdom(const nav_msgs::OdometryConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex_);
    motion_->addPose(m->header.stamp.toSec(), [&] {
      Eigen::Isometry3d p;
      tf2::fromMsg(m->pose.pose, p);
      return p;
    }());
    speed_ = std::abs(m->twist.twist.linear.x);
    odom_x_ = m->pose.pose.position.x;
    odom_y_ = m->pose.pose.position.y;
    odom_yaw_ = 2 * std::atan2(m->pose.pose.orientation.z, m->pose.pose.orientation.w);
    const double t = m->header.stamp.toSec();
    last_odom_stamp_ = std::max(last_odom_stamp_, t);
    if (blackout_start_ > 0 && t >= blackout_start_ && t < blackout_start_ + kBlackout) {
      ++withheld_;
      return;
    }
    relay_pub_.publish(m);
  }
  void onJoint(const sensor_msgs::JointStateConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex_);
    for (size_t i = 0; i < m->name.size() && i < m->position.size(); ++i)
      if (m->name[i] == "gimbal_joint") motion_->addGimbalReading(m->header.stamp.toSec(), m->position[i]);
  }
  void store(std::map<double, sensor_msgs::PointCloud2ConstPtr>* m, const sensor_msgs::PointCloud2ConstPtr& c) {
    std::lock_guard<std::mutex> l(mutex_);
    (*m)[c->header.stamp.toSec()] = c;
  }
  void onRaw(const sensor_msgs::PointCloud2ConstPtr& c) { store(&raw_, c); }
  void onTruth(const sensor_msgs::PointCloud2ConstPtr& c) { store(&truth_, c); }
  void onOurs(const sensor_msgs::PointCloud2ConstPtr& c) { store(&ours_, c); }
  void onRelayDrop(const sensor_msgs::PointCloud2ConstPtr& c) { store(&relay_drop_, c); }
  void onRelayPartial(const sensor_msgs::PointCloud2ConstPtr& c) { store(&relay_partial_, c); }
  void onDiag(const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex_);
    for (const auto& s : m->status) diag_[s.name] = s;
  }

  template <typename F>
  bool waitFor(F pred, double wall_seconds) {
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(wall_seconds);
    while (ros::ok() && ros::WallTime::now() < until) {
      {
        std::lock_guard<std::mutex> l(mutex_);
        if (pred()) return true;
      }
      ros::WallDuration(0.02).sleep();
    }
    return false;
  }

  static sensor_msgs::PointCloud2ConstPtr near(const std::map<double, sensor_msgs::PointCloud2ConstPtr>& m,
                                               double stamp) {
    auto it = m.lower_bound(stamp - 1e-6);
    return it != m.end() && std::abs(it->first - stamp) < 1e-6 ? it->second : nullptr;
  }

  static constexpr double kBlackout = 0.5;
  int revolutions_ = 12;
  double min_speed_ = 0.6, speed_ = 0, blackout_start_ = -1, drive_from_ = -1;
  size_t withheld_ = 0;
  double last_odom_stamp_ = 0;
  double odom_x_ = 0, odom_y_ = 0, odom_yaw_ = 0, turn_ = 0.5;
  RobotModel model_;
  std::unique_ptr<MotionModel> motion_;
  ros::Publisher relay_pub_, cmd_pub_;
  ros::WallTimer drive_timer_;
  ros::Subscriber sub_odom_, sub_joint_, sub_raw_, sub_truth_, sub_ours_, sub_drop_, sub_partial_, sub_diag_;
  std::unique_ptr<ros::AsyncSpinner> spinner_;
  std::mutex mutex_;
  std::map<double, sensor_msgs::PointCloud2ConstPtr> raw_, truth_, ours_, relay_drop_, relay_partial_;
  std::map<std::string, diagnostic_msgs::DiagnosticStatus> diag_;
};

}  // namespace

TEST_F(SimDeskew, WallsAreThinAndPartialDataIsNeverPassedAsDeskewed) {
  // Moving at speed with the gimbal sweeping.
  ASSERT_TRUE(waitFor([&] { return speed_ > min_speed_; }, 90.0)) << "the robot never reached speed";
  double start = 0;
  {
    std::lock_guard<std::mutex> l(mutex_);
    start = raw_.empty() ? 0 : raw_.rbegin()->first;
  }
  // Thickness over `revolutions_` sweeps that all three streams have. The
  // sweeps and their "at the stamp" sensor poses are taken under the lock;
  // the work is done outside it (the odometry relay must not stall).
  struct Job {
    sensor_msgs::PointCloud2ConstPtr raw, truth, ours;
    Eigen::Isometry3d at_stamp;
  };
  std::vector<Job> jobs;
  std::set<double> used;
  ASSERT_TRUE(waitFor([&] {
    for (const auto& kv : ours_) {
      if (kv.first <= start || used.count(kv.first) || static_cast<int>(jobs.size()) >= revolutions_) continue;
      const auto raw = near(raw_, kv.first), truth = near(truth_, kv.first);
      Job job{raw, truth, kv.second, Eigen::Isometry3d::Identity()};
      // The pose "at the stamp" is the first firing's.
      if (!raw || !truth || motion_->sensorPose(kv.first, &job.at_stamp) != DataStatus::Ok) continue;
      used.insert(kv.first);
      jobs.push_back(job);
    }
    return static_cast<int>(jobs.size()) >= revolutions_;
  }, 90.0)) << "only " << jobs.size() << " sweeps with raw, truth and deskewed clouds";
  double sum_raw = 0, sum_ours = 0, all_raw = 0, all_ours = 0;
  size_t n_raw = 0, n_ours = 0, n_all = 0, sweeps = 0;
  for (const Job& job : jobs) {
    const std::vector<Eigen::Vector3d> sensor = xyzOf(*job.raw), t = xyzOf(*job.truth), o = xyzOf(*job.ours);
    if (t.size() != sensor.size() || o.size() != sensor.size()) continue;
    std::vector<Eigen::Vector3d> r(sensor.size());
    for (size_t i = 0; i < sensor.size(); ++i) r[i] = job.at_stamp * sensor[i];
    for (const auto& wall : findTruePlanes(t, 800, 6, 0.002, true)) {
      size_t a = 0, b = 0;
      const double th_raw = planeRms(r, wall.indices, &a), th_ours = planeRms(o, wall.indices, &b);
      sum_raw += th_raw * th_raw * a, n_raw += a;
      sum_ours += th_ours * th_ours * b, n_ours += b;
    }
    // Every large plane (floor and ceiling too: the gimbal's pitch shows there).
    for (const auto& plane : findTruePlanes(t, 800, 8, 0.002, false)) {
      size_t a = 0;
      const double th_raw = planeRms(r, plane.indices, &a), th_ours = planeRms(o, plane.indices);
      all_raw += th_raw * th_raw * a, all_ours += th_ours * th_ours * a, n_all += a;
    }
    ++sweeps;
  }
  ASSERT_GT(n_raw, 0u);
  const double raw_mm = std::sqrt(sum_raw / n_raw) * 1e3, ours_mm = std::sqrt(sum_ours / n_ours) * 1e3;
  const double all_raw_mm = std::sqrt(all_raw / n_all) * 1e3, all_ours_mm = std::sqrt(all_ours / n_all) * 1e3;
  RecordProperty("wall_rms_mm_raw", std::to_string(raw_mm));
  RecordProperty("wall_rms_mm_ours", std::to_string(ours_mm));
  std::printf("over %zu sweeps: wall thickness (%zu points) not deskewed %.2f mm, deskewed %.3f mm; "
              "all planes (%zu points) %.2f mm vs %.3f mm\n",
              sweeps, n_ours, raw_mm, ours_mm, n_all, all_raw_mm, all_ours_mm);
  EXPECT_GT(n_ours, 20000u);
  EXPECT_GT(raw_mm, 3.0) << "the scenario must distort the raw sweeps";
  EXPECT_LT(ours_mm * 10, raw_mm) << "deskewed walls must be >= 10x thinner";
  EXPECT_LT(all_ours_mm * 10, all_raw_mm) << "deskewed planes (floor, ceiling, walls) must be >= 10x thinner";

  // Partial data: cut the relayed odometry for 0.5 s.
  double cut = 0;
  {
    std::lock_guard<std::mutex> l(mutex_);
    // Mid-sweep (sweeps are 0.1 s apart): the sweeps at both ends are partly
    // covered. After the newest relayed odometry too: on a loaded machine the
    // raw clouds reach this node later than the odometry, and odometry that is
    // already relayed cannot be withheld any more.
    const double last_raw = raw_.rbegin()->first;
    const double behind = std::max(0.0, last_odom_stamp_ - last_raw);
    cut = last_raw + 0.1 * std::ceil(behind / 0.1) + 0.35;
    blackout_start_ = cut;
  }
  const double cut_end = cut + kBlackout;
  // Wait until sweeps after the blackout come through again.
  ASSERT_TRUE(waitFor([&] { return !relay_partial_.empty() && relay_partial_.rbegin()->first > cut_end + 0.3; }, 60.0));
  ASSERT_TRUE(waitFor([&] { return !relay_drop_.empty() && relay_drop_.rbegin()->first > cut_end + 0.3; }, 20.0));
  std::lock_guard<std::mutex> l(mutex_);
  size_t overlapping = 0, partial_seen = 0;
  for (const auto& kv : raw_) {
    const double t0 = kv.first, t1 = t0 + 0.1;
    if (t1 < cut - 0.02 || t0 > cut_end + 0.02) continue;  // sweeps overlapping the blackout (+ odom period)
    if (t0 > cut + 0.03 && t1 < cut_end - 0.03) {
      // Entirely inside: nothing to deskew from.
      EXPECT_FALSE(near(relay_drop_, t0)) << "sweep at " << t0 << " inside the blackout was published";
      ++overlapping;
      continue;
    }
    if (!(t0 < cut && t1 > cut + 0.03) && !(t0 < cut_end - 0.03 && t1 > cut_end)) continue;
    ++overlapping;
    EXPECT_FALSE(near(relay_drop_, t0)) << "drop instance published the partially covered sweep at " << t0;
    const auto p = near(relay_partial_, t0);
    if (!p) continue;
    ++partial_seen;
    std::vector<float> times;
    const auto pts = xyzOf(*p, &times);
    ASSERT_EQ(pts.size(), kv.second->width * kv.second->height);  // keep_dropped_as_nan keeps the layout
    size_t nan = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
      const double t = p->header.stamp.toSec() + times[i];
      if (!pts[i].allFinite()) {
        ++nan;
        continue;
      }
      EXPECT_FALSE(t > cut + 0.021 && t < cut_end - 0.001) << "point at " << t << " deskewed without pose data";
    }
    EXPECT_GT(nan, 100u);
  }
  std::printf("blackout %.3f .. %.3f: %zu odometry messages withheld, %zu sweeps overlapping, %zu partial\n",
              cut, cut_end, withheld_, overlapping, partial_seen);
  EXPECT_GE(withheld_, 20u);
  EXPECT_GE(overlapping, 2u);
  EXPECT_GE(partial_seen, 1u) << "the partial instance published no partially covered sweep (withheld "
                               << withheld_ << " odometry messages, " << overlapping << " sweeps overlapping, "
                               << relay_partial_.size() << " partial-instance outputs, blackout " << cut << " .. "
                               << cut_end << ")";
  bool drop_counted = false;
  for (const auto& kv : diag_)
    if (kv.first.find("deskew_relay_drop") != std::string::npos)
      for (const auto& v : kv.second.values)
        if (v.key == "clouds dropped" && v.value != "0") drop_counted = true;
  EXPECT_TRUE(drop_counted) << "the drop instance's diagnostics must count the dropped sweeps";
}

TEST_F(SimDeskew, AccumulatorWritesTheDeskewedMap) {
  ros::NodeHandle pnh("~");
  std::string ply;
  pnh.param<std::string>("ply", ply, "");
  ASSERT_FALSE(ply.empty());
  // The robot has driven at speed into the floor patch checked below (x 0.5
  // .. 6 m), so the map holds sweeps taken in motion, and deskewed sweeps keep
  // coming. Not "at speed now": after the other test on a loaded machine the
  // slalom may have ended against a wall or at the corridor's end.
  ASSERT_TRUE(waitFor([&] { return odom_x_ > 2.0 && ours_.size() > 20; }, 90.0))
      << "odometry x " << odom_x_ << " m, " << ours_.size() << " deskewed sweeps";
  std_srvs::Trigger srv;
  ASSERT_TRUE(ros::service::waitForService("/cloud_accumulator/save", ros::Duration(10.0)));
  ASSERT_TRUE(ros::service::call("/cloud_accumulator/save", srv));
  EXPECT_TRUE(srv.response.success) << srv.response.message;
  const auto pts = readPlyXYZI(ply);
  EXPECT_GT(pts.size(), 100000u);
  EXPECT_EQ(readPcdXYZI(ply.substr(0, ply.size() - 3) + "pcd").size(), pts.size());
  // The corridor floor (map frame = the start pose): flat to a few mm with
  // range noise off, over every sweep accumulated so far.
  double sum = 0, sum2 = 0;
  size_t n = 0;
  for (const auto& p : pts)
    if (std::abs(p.z) < 0.05 && p.x > 0.5 && p.x < 6.0 && std::abs(p.y) < 0.9) sum += p.z, sum2 += p.z * p.z, ++n;
  ASSERT_GT(n, 5000u);
  const double mean = sum / n, sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
  EXPECT_LT(std::abs(mean), 0.005);
  EXPECT_LT(sd, 0.005) << "floor thickness of the accumulated map " << sd;
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_deskew_sim");
  return RUN_ALL_TESTS();
}
