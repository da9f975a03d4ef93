#include "robobim/sim/simulator.h"

#include "robobim/common/file_io.h"
#include "robobim/common/geometry.h"
#include "robobim/sim/firmware_gimbal_axis.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace robobim {
namespace sim {

void SimConfig::setDefaults(const std::string& dir) {
  if (world.empty()) world = dir + "/config/worlds/single_room.yaml";
  if (urdf.empty()) urdf = dir + "/urdf/robobim.urdf";
  if (robot_yaml.empty()) robot_yaml = dir + "/config/robot.yaml";
  if (vlp32c_yaml.empty()) vlp32c_yaml = dir + "/config/sensors/vlp32c.yaml";
  if (nav_lidar_yaml.empty()) nav_lidar_yaml = dir + "/config/sensors/rplidar_s2.yaml";
  if (imu_yaml.empty()) imu_yaml = dir + "/config/sensors/imu.yaml";
  if (gimbal_yaml.empty()) gimbal_yaml = dir + "/config/gimbal.yaml";
}

namespace {

constexpr double kGravity = 9.80665;
// A robot that collided must move this far [m] (translation plus rotation x
// body radius) from where it stopped before a new contact counts again.
constexpr double kContactRelease = 0.02;

// Counter-based noise: the same (seed, stream, index) always gives the same
// value, independent of threads and of which other outputs are enabled.
inline uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
// Box-Muller gives two independent normals per pair of uniforms: index 2k
// takes the cosine branch, 2k + 1 the sine branch of the same pair.
inline double gaussian(uint64_t seed, uint64_t stream, uint64_t index) {
  const uint64_t a = splitmix64(seed ^ splitmix64(stream * 0x632BE59BD9B4E019ull + (index >> 1)));
  const uint64_t b = splitmix64(a);
  const double u1 = (static_cast<double>(a >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = static_cast<double>(b >> 11) * (1.0 / 9007199254740992.0);
  const double r = std::sqrt(-2.0 * std::log(u1));
  return (index & 1) ? r * std::sin(2.0 * M_PI * u2) : r * std::cos(2.0 * M_PI * u2);
}
// Uniform in [0, 1) from the same counter-based generator.
inline double uniform01(uint64_t seed, uint64_t stream, uint64_t index) {
  return static_cast<double>(splitmix64(seed ^ splitmix64(stream * 0x632BE59BD9B4E019ull + index)) >> 11) *
         (1.0 / 9007199254740992.0);
}
enum NoiseStream : uint64_t {
  kStreamVelodyne = 1, kStreamNav = 2, kStreamImu = 3, kStreamWheel = 4, kStreamVelodyneDrop = 5, kStreamNavDrop = 6
};

// Lambertian-looking return strength by surface (documented in docs/sim.md).
inline float reflectivity(Surface s) {
  switch (s) {
    case Surface::Floor: return 0.30f;
    case Surface::Ceiling: return 0.55f;
    case Surface::Wall: return 0.65f;
    case Surface::Obstacle: return 0.45f;
    case Surface::Mesh: return 0.50f;
  }
  return 0.5f;
}

struct HistoryEntry {
  double x = 0, y = 0, yaw = 0, gimbal = 0;
  // World poses of the two LiDARs at this step: the rays interpolate these
  // (cheaper per firing than composing the chain; identical to 1e-8 m over
  // a 0.5 ms step).
  Eigen::Quaterniond vlp_q = Eigen::Quaterniond::Identity(), nav_q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d vlp_p = Eigen::Vector3d::Zero(), nav_p = Eigen::Vector3d::Zero();
};

struct Firing {
  double t;        // true time
  uint64_t index;  // global firing number (cycle * lasers + laser)
  int laser;
};

Eigen::Isometry3d planar(double x, double y, double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, 0);
  t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return t;
}

}  // namespace

struct Simulator::Impl {
  SimConfig cfg;
  World world;
  RobotModel nominal, truth;
  CalibrationFile mounts;  // the true mounts (calibration.yaml format)
  Vlp32Config vlp;
  NavLidarConfig nav;
  ImuConfig imu;
  std::unique_ptr<RayCaster> caster;
  std::unique_ptr<WorkerPool> pool;
  std::unique_ptr<ChassisModel> chassis;
  std::unique_ptr<ChassisCollider> collider;
  std::unique_ptr<GimbalAxis> gimbal;
  std::unique_ptr<WheelEncoders> encoders;
  std::unique_ptr<WheelOdometry> odom;
  SimOutputs out;

  double dt = 0.0005, t0 = 1.0;
  uint64_t k = 0;  // current step index; time = t0 + k dt
  uint64_t imu_every = 5, odom_every = 40, gt_every = 20, js_every = 8, status_every = 40;

  std::vector<HistoryEntry> history;  // ring, entry of step j at j % size
  uint64_t vlp_next = 0;              // next revolution / packet
  uint64_t nav_next = 0;
  uint64_t collisions = 0;
  bool in_contact = false;
  Pose2D contact_pose;  // where the last collision stopped the robot
  bool blocked = false;  // the last step was stopped by a collision
  double distance = 0;

  // Geometry of the true robot.
  Eigen::Isometry3d vlp_a = Eigen::Isometry3d::Identity(), vlp_b = Eigen::Isometry3d::Identity();
  Eigen::Vector3d gimbal_axis = Eigen::Vector3d::UnitY();
  Eigen::Isometry3d base_T_nav = Eigen::Isometry3d::Identity(), base_T_imu = Eigen::Isometry3d::Identity();
  std::vector<float> cos_vert, sin_vert;
  std::vector<double> cos_azoff, sin_azoff;

  // IMU state.
  std::mt19937_64 imu_rng;
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero(), accel_bias = Eigen::Vector3d::Zero();
  double imu_yaw = 0;
  bool imu_started = false;

  // Scratch for the LiDARs (reused between revolutions).
  std::vector<Firing> firings;
  std::vector<Ray> rays;
  std::vector<RayHit> hits;
  std::vector<Eigen::Vector3f> normals;  // of the world's triangles (hot path: no bounds checks)
  std::vector<Surface> labels;
  std::vector<VelodynePoint> firing_points;
  std::vector<uint8_t> firing_valid;
  std::vector<Eigen::Vector3f> firing_truth;

  double time() const { return t0 + static_cast<double>(k) * dt; }

  HistoryEntry& entry(uint64_t j) { return history[j % history.size()]; }

  // State at true time t in [time of the oldest kept step, time()].
  // Steps j, j + 1 around true time t (in the kept history) and the fraction.
  void bracket(double t, uint64_t* j, double* a) const {
    const double f = (t - t0) / dt;
    *j = f <= 0 ? 0 : static_cast<uint64_t>(std::floor(f));
    if (*j >= k) {
      *j = k;
      *a = 0;
      return;
    }
    const uint64_t oldest = k >= history.size() - 1 ? k - (history.size() - 1) : 0;
    if (*j < oldest)
      throw std::logic_error("simulator history too short for a sample at t = " + std::to_string(t));
    *a = f - static_cast<double>(*j);
  }

  // World pose of a LiDAR at true time t: linear in translation, normalised
  // linear in rotation between the two steps.
  Eigen::Isometry3d lidarPoseAt(double t, bool velodyne) {
    uint64_t j;
    double a;
    bracket(t, &j, &a);
    const HistoryEntry& p = entry(j);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    const Eigen::Quaterniond& qa = velodyne ? p.vlp_q : p.nav_q;
    const Eigen::Vector3d& ta = velodyne ? p.vlp_p : p.nav_p;
    if (a == 0) {
      pose.linear() = qa.toRotationMatrix();
      pose.translation() = ta;
      return pose;
    }
    const HistoryEntry& q = entry(j + 1);
    Eigen::Quaterniond qb = velodyne ? q.vlp_q : q.nav_q;
    if (qa.dot(qb) < 0) qb.coeffs() = -qb.coeffs();
    const Eigen::Quaterniond qi(((1 - a) * qa.coeffs() + a * qb.coeffs()).normalized());
    pose.linear() = qi.toRotationMatrix();
    pose.translation() = (1 - a) * ta + a * (velodyne ? q.vlp_p : q.nav_p);
    return pose;
  }

  void record() {
    HistoryEntry& e = entry(k);
    const Pose2D& p = chassis->state().pose;
    e.x = p.x;
    e.y = p.y;
    e.yaw = p.yaw;
    e.gimbal = gimbal->state().angle;
    const Eigen::Isometry3d base = planar(p.x, p.y, p.yaw);
    const Eigen::Isometry3d v = base * vlp_a * Eigen::AngleAxisd(e.gimbal, gimbal_axis) * vlp_b;
    const Eigen::Isometry3d n = base * base_T_nav;
    e.vlp_q = Eigen::Quaterniond(v.linear());
    e.vlp_p = v.translation();
    e.nav_q = Eigen::Quaterniond(n.linear());
    e.nav_p = n.translation();
  }

  uint64_t every(double rate, const char* what) const {
    if (!(rate > 0)) throw std::runtime_error(std::string("simulator: ") + what + " rate must be > 0");
    return std::max<uint64_t>(1, static_cast<uint64_t>(std::llround(1.0 / (rate * dt))));
  }

  void applyGimbalOverrides(GimbalAxisParams& p) {
    const std::pair<const char*, double*> fields[] = {
        {"inertia", &p.inertia}, {"viscous_damping", &p.viscous_damping},
        {"coulomb_friction", &p.coulomb_friction}, {"torque_limit", &p.torque_limit},
        {"velocity_filter_tau", &p.velocity_filter_tau}, {"control_rate", &p.control_rate},
        {"position_kp", &p.position_kp}, {"position_ki", &p.position_ki}, {"position_kd", &p.position_kd},
        {"velocity_kp", &p.velocity_kp}, {"velocity_ki", &p.velocity_ki}, {"velocity_kd", &p.velocity_kd},
        {"acceleration_feedforward", &p.acceleration_feedforward}, {"soft_limit", &p.soft_limit},
        {"hard_limit", &p.hard_limit}, {"max_velocity", &p.max_velocity},
        {"max_acceleration", &p.max_acceleration}, {"default_slew_rate", &p.default_slew_rate},
        {"command_timeout", &p.command_timeout}, {"hold_before_disable", &p.hold_before_disable},
        {"plant_step", &p.plant_step}};
    for (const auto& kv : cfg.gimbal_overrides) {
      bool found = false;
      for (const auto& f : fields)
        if (kv.first == f.first) {
          *f.second = kv.second;
          found = true;
        }
      if (kv.first == "encoder_counts") {
        p.encoder_counts = static_cast<int>(kv.second);
        found = true;
      }
      if (!found) {
        std::string names = "encoder_counts";
        for (const auto& f : fields) names += std::string(", ") + f.first;
        throw std::runtime_error("gimbal parameter '" + kv.first + "' is unknown for the simple axis (known: " +
                                 names + ")");
      }
    }
  }

  // ------------------------------------------------------------------ IMU --
  void imuSample(double t) {
    const ChassisState& s = chassis->state();
    const double idt = 1.0 / imu.rate;
    const Eigen::Matrix3d r_wb = Eigen::AngleAxisd(s.pose.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d r_wi = r_wb * base_T_imu.linear();
    const Eigen::Vector3d w_w(0, 0, s.yaw_rate), alpha_w(0, 0, s.yaw_accel);
    const Eigen::Vector3d r_w = r_wb * base_T_imu.translation();
    // base_link accelerates along its heading (dv/dt) and towards the turn
    // centre (v * yaw rate): the non-holonomic rear-axle point.
    const Eigen::Vector3d a_base_w = r_wb * Eigen::Vector3d(s.accel, s.v * s.yaw_rate, 0);
    const Eigen::Vector3d a_imu_w = a_base_w + alpha_w.cross(r_w) + w_w.cross(w_w.cross(r_w));
    Eigen::Vector3d f_i = r_wi.transpose() * (a_imu_w + Eigen::Vector3d(0, 0, kGravity));
    Eigen::Vector3d w_i = r_wi.transpose() * w_w;
    ImuSample out_s;
    out_s.true_time = t;
    out_s.stamp = t + mounts.timeOffset("imu");
    if (cfg.noise) {
      std::normal_distribution<double> n(0.0, 1.0);
      if (!imu_started) {
        for (int i = 0; i < 3; ++i) {
          gyro_bias[i] = imu.gyro_bias_stability * n(imu_rng);
          accel_bias[i] = imu.accel_bias_stability * n(imu_rng);
        }
      }
      for (int i = 0; i < 3; ++i) {
        gyro_bias[i] += imu.gyro_bias_random_walk * std::sqrt(idt) * n(imu_rng);
        accel_bias[i] += imu.accel_bias_random_walk * std::sqrt(idt) * n(imu_rng);
        w_i[i] += gyro_bias[i] + imu.gyro_noise_density / std::sqrt(idt) * n(imu_rng);
        f_i[i] += accel_bias[i] + imu.accel_noise_density / std::sqrt(idt) * n(imu_rng);
      }
    }
    for (int i = 0; i < 3; ++i) {
      w_i[i] = std::max(-imu.gyro_range, std::min(imu.gyro_range, w_i[i]));
      f_i[i] = std::max(-imu.accel_range, std::min(imu.accel_range, f_i[i]));
    }
    // Orientation like an AHRS without magnetometer: roll and pitch from
    // gravity (true), heading integrated from the measured rate (drifts).
    const Eigen::Vector3d rpy = rpyFromRotation(r_wi);
    if (!imu_started || !cfg.noise) imu_yaw = rpy.z();
    else imu_yaw = std::remainder(imu_yaw + (r_wi * w_i).z() * idt, 2 * M_PI);
    imu_started = true;
    out_s.orientation = Eigen::Quaterniond(rotationFromRpy(Eigen::Vector3d(rpy.x(), rpy.y(), imu_yaw)));
    out_s.angular_velocity = w_i;
    out_s.linear_acceleration = f_i;
    if (out.imu) out.imu(out_s);
  }

  // ------------------------------------------------------------ Velodyne --


  // Firings of segment `seg` (a revolution, or a 12-cycle packet).
  void velodyneFirings(uint64_t seg, bool packet) {
    firings.clear();
    const int lasers = vlp.lasers();
    if (packet) {
      for (uint64_t c = 12 * seg; c < 12 * seg + 12; ++c)
        for (int i = 0; i < lasers; ++i)
          firings.push_back({t0 + static_cast<double>(c) * vlp.cycle + vlp.firingOffset(i),
                             c * lasers + i, i});
      return;
    }
    // A revolution is every firing whose rotor azimuth lies in turn `seg`
    // (cut exactly at azimuth 0), so 0 <= time < 1/rate holds strictly.
    const double period = vlp.revolutionPeriod();
    const double ws = t0 + static_cast<double>(seg) * period, we = ws + period;
    const double span = vlp.firingOffset(lasers - 1);
    const int64_t c0 = std::max<int64_t>(0, static_cast<int64_t>(std::floor((ws - t0 - span) / vlp.cycle)));
    const int64_t c1 = static_cast<int64_t>(std::ceil((we - t0) / vlp.cycle));
    for (int64_t c = c0; c <= c1; ++c)
      for (int i = 0; i < lasers; ++i) {
        const double t = t0 + static_cast<double>(c) * vlp.cycle + vlp.firingOffset(i);
        if (t >= ws && t < we) firings.push_back({t, static_cast<uint64_t>(c) * lasers + i, i});
      }
  }

  void velodyneSegment(uint64_t seg, bool packet) {
    velodyneFirings(seg, packet);
    const size_t n = firings.size();
    if (n == 0) return;
    firing_points.resize(n);
    firing_valid.assign(n, 0);
    if (cfg.truth_points) firing_truth.resize(n);
    const double period = vlp.revolutionPeriod();
    const double t_first = firings.front().t;
    // Rays, hits and the points themselves on all threads; the noise is
    // keyed by the firing's number, so the result does not depend on them.
    pool->parallelFor(n, 2048, [&](size_t b, size_t e) {
      double cached_t = -1, cos_rotor = 1, sin_rotor = 0;
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      for (size_t i = b; i < e; ++i) {
        const Firing& f = firings[i];
        if (f.t != cached_t) {
          // Once per firing group: the lasers of a group fire together.
          pose = lidarPoseAt(f.t, true);
          const double rotor = 2 * M_PI * std::fmod((f.t - t0) / period, 1.0);
          cos_rotor = std::cos(rotor);
          sin_rotor = std::sin(rotor);
          cached_t = f.t;
        }
        // Azimuth = rotor angle + the laser's offset. The rotor turns
        // clockwise seen from above (like the real sensor and
        // velodyne_pointcloud: x = r cos(a), y = -r sin(a)).
        const double ca = cos_rotor * cos_azoff[f.laser] - sin_rotor * sin_azoff[f.laser];
        const double sa = sin_rotor * cos_azoff[f.laser] + cos_rotor * sin_azoff[f.laser];
        const Eigen::Vector3f d(cos_vert[f.laser] * static_cast<float>(ca),
                                -cos_vert[f.laser] * static_cast<float>(sa), sin_vert[f.laser]);
        Ray r;
        r.origin = pose.translation().cast<float>();
        r.direction = pose.linear().cast<float>() * d;  // unit: d is, the rotation keeps it
        r.t_max = static_cast<float>(vlp.max_range);
        const RayHit h = caster->cast(r);
        if (!h.hit() || h.t < vlp.min_range || h.t > vlp.max_range) continue;
        double range = h.t;
        if (cfg.noise && vlp.range_noise_sigma > 0)
          range += vlp.range_noise_sigma * gaussian(cfg.seed, kStreamVelodyne, f.index);
        if (cfg.noise && vlp.dropout_probability > 0 &&
            uniform01(cfg.seed, kStreamVelodyneDrop, f.index) < vlp.dropout_probability)
          continue;
        const Eigen::Vector3f p = static_cast<float>(range) * d;
        const float cos_inc = std::abs(normals[h.triangle].dot(r.direction));
        VelodynePoint& vp = firing_points[i];
        vp.x = p.x();
        vp.y = p.y();
        vp.z = p.z();
        vp.intensity = std::round(255.f * reflectivity(labels[h.triangle]) * cos_inc);
        vp.ring = vlp.ring[f.laser];
        vp.time = static_cast<float>(f.t - t_first);
        firing_valid[i] = 1;
        if (cfg.truth_points) firing_truth[i] = r.origin + h.t * r.direction;
      }
    });
    VelodyneCloud cloud;
    cloud.index = seg;
    cloud.packet = packet;
    cloud.firings = n;
    cloud.true_time = t_first;
    cloud.stamp = cloud.true_time + mounts.timeOffset("velodyne_points");
    cloud.points.reserve(n);
    if (cfg.truth_points) cloud.truth_world.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      if (!firing_valid[i]) continue;
      cloud.points.push_back(firing_points[i]);
      if (cfg.truth_points) cloud.truth_world.push_back(firing_truth[i]);
    }
    if (out.velodyne) out.velodyne(cloud);
  }

  void velodyneStep() {
    const double now = time();
    for (;;) {
      double last;
      if (cfg.vlp_packets) {
        last = t0 + static_cast<double>(12 * vlp_next + 11) * vlp.cycle + vlp.firingOffset(vlp.lasers() - 1);
      } else {
        last = t0 + static_cast<double>(vlp_next + 1) * vlp.revolutionPeriod();
      }
      if (now < last) return;
      velodyneSegment(vlp_next, cfg.vlp_packets);
      ++vlp_next;
    }
  }

  // ---------------------------------------------------------- Nav LiDAR --
  void navStep() {
    const double period = 1.0 / nav.scan_rate;
    while (time() >= t0 + static_cast<double>(nav_next + 1) * period) {
      const int n = nav.samples_per_revolution;
      const double ts = t0 + static_cast<double>(nav_next) * period, dti = nav.timeIncrement();
      NavScan scan;
      scan.index = nav_next;
      scan.true_time = ts;
      scan.stamp = ts + mounts.timeOffset("nav_scan");
      scan.angle_min = -M_PI;
      scan.angle_increment = 2 * M_PI / n;
      scan.time_increment = dti;
      scan.scan_time = period;
      scan.range_min = nav.min_range;
      scan.range_max = nav.max_range;
      scan.ranges.assign(n, std::numeric_limits<float>::infinity());
      scan.intensities.assign(n, 0.f);
      rays.resize(n);
      hits.resize(n);
      pool->parallelFor(static_cast<size_t>(n), 800, [&](size_t b, size_t e) {
        for (size_t i = b; i < e; ++i) {
          const Eigen::Isometry3d pose = lidarPoseAt(ts + static_cast<double>(i) * dti, false);
          const double a = scan.angle_min + static_cast<double>(i) * scan.angle_increment;
          Ray& r = rays[i];
          r.origin = pose.translation().cast<float>();
          r.direction = (pose.linear() * Eigen::Vector3d(std::cos(a), std::sin(a), 0)).cast<float>().normalized();
          r.t_max = static_cast<float>(nav.max_range);
          hits[i] = caster->cast(r);
        }
      });
      for (int i = 0; i < n; ++i) {
        const RayHit& h = hits[i];
        if (!h.hit()) continue;
        double range = h.t;
        if (cfg.noise && nav.range_noise_sigma > 0)
          range += nav.range_noise_sigma * gaussian(cfg.seed, kStreamNav, nav_next * n + i);
        if (cfg.noise && nav.dropout_probability > 0 &&
            uniform01(cfg.seed, kStreamNavDrop, nav_next * n + i) < nav.dropout_probability)
          continue;
        if (range < nav.min_range || range > nav.max_range) continue;
        scan.ranges[i] = static_cast<float>(range);
        scan.intensities[i] = std::round(255.f * reflectivity(caster->label(h.triangle)) *
                                         std::abs(caster->normal(h.triangle).dot(rays[i].direction)));
      }
      if (out.nav_scan) out.nav_scan(scan);
      ++nav_next;
    }
  }
};

Simulator::Simulator(const SimConfig& config) : impl_(new Impl) {
  Impl& m = *impl_;
  m.cfg = config;
  if (m.cfg.world.empty() || m.cfg.urdf.empty() || m.cfg.robot_yaml.empty() || m.cfg.vlp32c_yaml.empty() ||
      m.cfg.nav_lidar_yaml.empty() || m.cfg.imu_yaml.empty())
    throw std::runtime_error("simulator: a file name is empty (call SimConfig::setDefaults)");
  if (!(m.cfg.physics_rate >= 200)) throw std::runtime_error("simulator: physics_rate must be >= 200 Hz");
  m.dt = 1.0 / m.cfg.physics_rate;
  m.t0 = m.cfg.start_time;
  m.world = loadWorld(m.cfg.world);
  m.nominal = RobotModel::fromStrings(readFile(m.cfg.urdf, "URDF"), readFile(m.cfg.robot_yaml, "robot config"),
                                      m.cfg.urdf + " + " + m.cfg.robot_yaml);
  m.truth = m.nominal;
  if (!m.cfg.true_mounts.empty()) m.mounts = CalibrationFile::load(m.cfg.true_mounts, &m.nominal);
  m.mounts.applyTo(&m.truth);
  for (const auto* link : {&m.cfg.velodyne_link, &m.cfg.nav_link, &m.cfg.imu_link})
    if (!m.truth.hasLink(*link)) throw std::runtime_error("simulator: the URDF has no link '" + *link + "'");
  m.vlp = Vlp32Config::load(m.cfg.vlp32c_yaml, m.cfg.vlp_timing, m.cfg.vlp_rpm);
  m.nav = NavLidarConfig::load(m.cfg.nav_lidar_yaml);
  if (m.cfg.nav_dropout >= 0) m.nav.dropout_probability = m.cfg.nav_dropout;
  if (m.cfg.vlp_dropout >= 0) m.vlp.dropout_probability = m.cfg.vlp_dropout;
  if (m.nav.dropout_probability >= 1 || m.vlp.dropout_probability >= 1)
    throw std::runtime_error("simulator: a LiDAR dropout probability must be < 1");
  m.imu = ImuConfig::load(m.cfg.imu_yaml);
  for (int i = 0; i < m.vlp.lasers(); ++i) {
    m.cos_vert.push_back(static_cast<float>(std::cos(m.vlp.vertical_angles[i])));
    m.sin_vert.push_back(static_cast<float>(std::sin(m.vlp.vertical_angles[i])));
    m.cos_azoff.push_back(std::cos(m.vlp.azimuth_offsets[i]));
    m.sin_azoff.push_back(std::sin(m.vlp.azimuth_offsets[i]));
  }

  // Geometry of the true robot.
  const GimbalParams& g = m.truth.gimbal();
  if (!m.truth.isOnGimbal(m.cfg.velodyne_link))
    throw std::runtime_error("simulator: link '" + m.cfg.velodyne_link + "' is not on the gimbal joint");
  m.vlp_a = m.truth.linkPose(g.child_link, 0.0);
  m.vlp_b = m.vlp_a.inverse() * m.truth.linkPose(m.cfg.velodyne_link, 0.0);
  m.gimbal_axis = g.axis;
  m.base_T_nav = m.truth.linkPose(m.cfg.nav_link);
  m.base_T_imu = m.truth.linkPose(m.cfg.imu_link);

  m.caster.reset(new RayCaster(m.world.mesh));
  for (size_t i = 0; i < m.world.mesh.size(); ++i) m.normals.push_back(m.world.mesh.normal(i));
  m.labels = m.world.mesh.labels;
  m.pool.reset(new WorkerPool(std::max(1, m.cfg.threads)));
  m.chassis.reset(new ChassisModel(m.nominal.chassis(), m.world.start));
  m.collider.reset(new ChassisCollider(m.world.mesh, chassisCollisionShapes(m.truth)));
  if (m.collider->collides(m.world.start))
    throw std::runtime_error(m.world.where(m.world.start_line) +
                             ": start: the robot's body at the start pose intersects the world "
                             "(move the start away from walls and obstacles)");
  if (m.cfg.gimbal_model == "firmware") {
    FirmwareGimbalParams fp = firmwareGimbalParamsFromRobot(m.truth, m.cfg.velodyne_link);
    fp.encoder_zero_offset = m.mounts.gimbal_zero_offset.value_or(0.0);
    fp.lidar_rpm = m.cfg.velodyne ? m.vlp.rpm : 0.0;
    if (!m.cfg.gimbal_yaml.empty())
      applyGimbalDriverConfig(fp, readFile(m.cfg.gimbal_yaml, "gimbal driver config"), m.cfg.gimbal_yaml);
    for (const auto& kv : m.cfg.gimbal_overrides) setFirmwareGimbalParam(fp, kv.first, kv.second);
    m.gimbal.reset(new FirmwareGimbalAxis(fp, 0.0));
  } else if (m.cfg.gimbal_model == "simple") {
    GimbalAxisParams gp = gimbalAxisParamsFromRobot(m.truth);
    gp.zero_offset = m.mounts.gimbal_zero_offset.value_or(0.0);
    m.applyGimbalOverrides(gp);
    m.gimbal.reset(new GimbalAxisModel(gp, 0.0));
  } else {
    throw std::runtime_error("simulator: gimbal_model '" + m.cfg.gimbal_model +
                             "' is not one of firmware, simple");
  }
  WheelErrors we = wheelErrorsFrom(m.mounts);
  we.slip_sigma = m.cfg.noise ? m.cfg.slip_sigma : 0.0;
  we.slip_correlation_time = m.cfg.slip_correlation_time;
  m.encoders.reset(new WheelEncoders(m.nominal.chassis(), we, splitmix64(m.cfg.seed ^ kStreamWheel)));
  m.odom.reset(new WheelOdometry(m.nominal.chassis()));
  m.imu_rng.seed(splitmix64(m.cfg.seed ^ kStreamImu));

  m.imu_every = m.every(m.imu.rate, "imu");
  m.odom_every = m.every(m.cfg.wheel_odom_rate, "wheel_odom");
  m.gt_every = m.every(m.cfg.ground_truth_rate, "ground_truth");
  m.js_every = m.every(m.cfg.joint_state_rate, "joint_state");
  m.status_every = m.every(m.cfg.gimbal_status_rate, "gimbal_status");

  const double longest = std::max(m.vlp.revolutionPeriod(), 1.0 / m.nav.scan_rate);
  m.history.resize(static_cast<size_t>(std::ceil(longest / m.dt)) + 64);
  m.record();
  if (m.cfg.gimbal_initial_command) {
    // The initial command is the axis' state at t0, so it was armed for it
    // (the firmware axis starts disarmed and would refuse it otherwise).
    GimbalCommandData initial = m.cfg.gimbal_initial;
    if (initial.mode != GimbalCommandData::DISABLED) initial.arm = true;
    const std::string err = m.gimbal->command(initial, m.time());
    if (!err.empty()) throw std::runtime_error("simulator: initial gimbal command: " + err);
  }
}

Simulator::~Simulator() = default;

void Simulator::setOutputs(const SimOutputs& outputs) { impl_->out = outputs; }

std::string Simulator::commandVelocity(double v, double omega) {
  return impl_->chassis->setCommand(v, omega, impl_->time());
}

std::string Simulator::commandGimbal(const GimbalCommandData& cmd) {
  return impl_->gimbal->command(cmd, impl_->time());
}

void Simulator::step() {
  Impl& m = *impl_;
  const double t = m.time();
  const ChassisState before = m.chassis->state();
  ChassisState next = m.chassis->predict(t, m.dt);
  const bool moves = next.step_arc != 0.0;
  if (moves && m.collider->collides(next.pose)) {
    // Move as far as the body can without penetrating, then stop. Pressing
    // on after a stop needs no search: the robot stays where it is.
    double lo = 0, hi = 1;
    for (int i = 0; i < (m.blocked ? 0 : 10); ++i) {
      const double mid = 0.5 * (lo + hi);
      if (m.collider->collides(ChassisModel::partialPose(before, next, mid))) hi = mid;
      else lo = mid;
    }
    m.chassis->stopAt(ChassisModel::partialPose(before, next, lo), m.dt);
    m.contact_pose = m.chassis->state().pose;
    m.blocked = true;
    if (!m.in_contact) {
      m.in_contact = true;
      ++m.collisions;
      if (m.out.collision) m.out.collision(m.collisions, t + m.dt);
    }
  } else {
    m.chassis->commit(next);
    m.blocked = false;
    // One collision per contact: pressing on (or creeping after the stop)
    // is the same collision; a new one needs the robot to have backed off.
    if (m.in_contact) {
      const Pose2D& p = next.pose;
      const double moved = std::hypot(p.x - m.contact_pose.x, p.y - m.contact_pose.y) +
                           m.collider->boundingRadius() * std::abs(std::remainder(p.yaw - m.contact_pose.yaw, 2 * M_PI));
      if (moved > kContactRelease) m.in_contact = false;
    }
  }
  const ChassisState& now = m.chassis->state();
  const double ds = now.step_arc;
  const double dyaw = std::remainder(now.pose.yaw - before.pose.yaw, 2 * M_PI);
  m.distance += std::hypot(now.pose.x - before.pose.x, now.pose.y - before.pose.y);
  m.encoders->advance(ds, dyaw, m.dt, m.cfg.noise);
  m.gimbal->setBaseYawRate(now.yaw_rate);
  m.gimbal->step(t, m.dt);
  ++m.k;
  m.record();
  const double t1 = m.time();

  if (m.cfg.imu && m.k % m.imu_every == 0) m.imuSample(t1);
  if (m.k % m.odom_every == 0) {
    m.odom->update(m.encoders->leftTicks(), m.encoders->rightTicks(), m.odom_every * m.dt);
    if (m.out.wheel_odom) {
      WheelOdomSample s;
      s.true_time = t1;
      s.stamp = t1 + m.mounts.timeOffset("wheel_odom");
      s.pose = m.odom->pose();
      s.v = m.odom->v();
      s.omega = m.odom->omega();
      s.left_ticks = m.encoders->leftTicks();
      s.right_ticks = m.encoders->rightTicks();
      s.distance = m.odom->distance();
      m.out.wheel_odom(s);
    }
  }
  if (m.k % m.gt_every == 0 && m.out.ground_truth) {
    GroundTruthSample s;
    s.time = t1;
    s.pose = now.pose;
    s.v = now.v;
    s.omega = now.yaw_rate;
    s.steering = now.steering;
    m.out.ground_truth(s);
  }
  const bool js = m.k % m.js_every == 0, st = m.k % m.status_every == 0;
  if ((js && m.out.joint_state) || (st && m.out.gimbal_status)) {
    GimbalSample s;
    s.true_time = t1;
    s.stamp = t1 + m.mounts.timeOffset("gimbal");
    s.state = m.gimbal->state();
    if (js && m.out.joint_state) m.out.joint_state(s);
    if (st && m.out.gimbal_status) m.out.gimbal_status(s);
  }
  if (m.cfg.velodyne) m.velodyneStep();
  if (m.cfg.nav_lidar) m.navStep();
}

void Simulator::runUntil(double t) {
  while (impl_->time() < t - 1e-12) step();
}

double Simulator::time() const { return impl_->time(); }
double Simulator::stepSize() const { return impl_->dt; }
uint64_t Simulator::steps() const { return impl_->k; }
const SimConfig& Simulator::config() const { return impl_->cfg; }
const World& Simulator::world() const { return impl_->world; }
const RobotModel& Simulator::nominalModel() const { return impl_->nominal; }
const RobotModel& Simulator::trueModel() const { return impl_->truth; }
const CalibrationFile& Simulator::trueMounts() const { return impl_->mounts; }
const Vlp32Config& Simulator::vlp32c() const { return impl_->vlp; }
const NavLidarConfig& Simulator::navLidar() const { return impl_->nav; }
const ImuConfig& Simulator::imuConfig() const { return impl_->imu; }
const ChassisModel& Simulator::chassis() const { return *impl_->chassis; }
const GimbalAxis& Simulator::gimbal() const { return *impl_->gimbal; }
const WheelOdometry& Simulator::wheelOdometry() const { return *impl_->odom; }
const RayCaster& Simulator::rayCaster() const { return *impl_->caster; }
uint64_t Simulator::collisions() const { return impl_->collisions; }
bool Simulator::inCollision() const { return impl_->in_contact; }
double Simulator::distanceDriven() const { return impl_->distance; }

Eigen::Isometry3d Simulator::trueLinkPose(const std::string& link) const {
  const Pose2D& p = impl_->chassis->state().pose;
  return planar(p.x, p.y, p.yaw) * impl_->truth.linkPose(link, impl_->gimbal->state().angle);
}

void Simulator::setGimbalAxis(std::unique_ptr<GimbalAxis> axis) {
  if (!axis) throw std::runtime_error("simulator: null gimbal axis");
  impl_->gimbal = std::move(axis);
}

}  // namespace sim
}  // namespace robobim
