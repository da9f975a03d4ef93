// Helpers of the deskew unit tests: analytic sweeps through the real robot
// model (urdf/robobim.urdf) and the real VLP-32C table.
#pragma once

#include "robobim/common/robot_model.h"
#include "robobim/deskew/deskewer.h"
#include "robobim/deskew/motion_model.h"
#include "robobim/deskew/synthetic_sweep.h"

#include <Eigen/Geometry>

#include <cmath>
#include <cstring>
#include <functional>
#include <vector>

namespace robobim {
namespace deskew {
namespace test_support {

inline const RobotModel& robotModel() {
  static const RobotModel model = RobotModel::loadDefault(ROBOBIM_SOURCE_DIR);
  return model;
}

inline LidarTiming vlp32c() {
  return LidarTiming::fromYaml(std::string(ROBOBIM_SOURCE_DIR) + "/config/sensors/vlp32c.yaml");
}

inline SensorChain velodyneChain() { return SensorChain::fromRobotModel(robotModel(), "velodyne"); }

// True motion of the robot: base pose in the world and the true gimbal angle.
struct TrueMotion {
  std::function<Eigen::Isometry3d(double)> base;
  std::function<double(double)> beta;
  Eigen::Isometry3d sensor(const SensorChain& chain, double t) const {
    return base(t) * chain.baseTSensor(beta(t));
  }
};

inline Eigen::Isometry3d planarPose(double x, double y, double yaw) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = Eigen::Vector3d(x, y, 0);
  p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return p;
}

// Unicycle: speed v [m/s], yaw rate w [rad/s], from (x0, y0, yaw0) at t = 0.
inline std::function<Eigen::Isometry3d(double)> unicycle(double v, double w, double x0 = 0,
                                                         double y0 = 0, double yaw0 = 0) {
  return [=](double t) {
    const double yaw = yaw0 + w * t;
    if (std::abs(w) < 1e-12)
      return planarPose(x0 + v * t * std::cos(yaw0), y0 + v * t * std::sin(yaw0), yaw0);
    return planarPose(x0 + v / w * (std::sin(yaw) - std::sin(yaw0)),
                      y0 - v / w * (std::cos(yaw) - std::cos(yaw0)), yaw);
  };
}

// Triangle sweep between -amp and +amp at `rate` [rad/s], phase at t = 0.
inline std::function<double(double)> triangleSweep(double amp, double rate, double beta0) {
  return [=](double t) {
    const double period = 4 * amp / rate;
    double u = std::fmod((beta0 + amp) / rate + t, period);
    if (u < 0) u += period;
    const double half = period / 2;
    return u < half ? -amp + rate * u : amp - rate * (u - half);
  };
}

// Feeds the motion model with samples of the true motion on [t0, t1].
inline void feed(MotionModel* m, const TrueMotion& truth, double t0, double t1, double pose_hz,
                 double gimbal_hz, double imu_hz = 0, double gimbal_latency = 0,
                 double zero_offset = 0) {
  for (double t = t0; t <= t1 + 1e-12; t += 1.0 / pose_hz) m->addPose(t, truth.base(t));
  for (double t = t0; t <= t1 + 1e-12; t += 1.0 / gimbal_hz)
    m->addGimbalReading(t + gimbal_latency, truth.beta(t) + zero_offset);
  if (imu_hz > 0) {
    const double h = 1e-5;
    for (double t = t0; t <= t1 + 1e-12; t += 1.0 / imu_hz) {
      // Body angular velocity of base_link: log(R(t)^T R(t+h)) / h (central).
      const Eigen::Matrix3d ra = truth.base(t - h).linear(), rb = truth.base(t + h).linear();
      const Eigen::AngleAxisd aa(ra.transpose() * rb);
      m->addAngularVelocity(t, aa.angle() * aa.axis() / (2 * h));
    }
  }
}

// The gyro alone: body angular velocity of the true motion.
inline void feedImu(MotionModel* m, const TrueMotion& truth, double t0, double t1, double hz) {
  const double h = 1e-5;
  for (double t = t0; t <= t1 + 1e-12; t += 1.0 / hz) {
    const Eigen::Matrix3d ra = truth.base(t - h).linear(), rb = truth.base(t + h).linear();
    const Eigen::AngleAxisd aa(ra.transpose() * rb);
    m->addAngularVelocity(t, aa.angle() * aa.axis() / (2 * h));
  }
}

inline CloudLayout velodyneLayout(size_t n) {
  CloudLayout l;
  l.width = static_cast<std::uint32_t>(n);
  l.height = 1;
  l.point_step = sizeof(VelodynePoint);
  l.row_step = l.width * l.point_step;
  l.x_offset = 0;
  l.y_offset = 4;
  l.z_offset = 8;
  l.time_offset = kVelodyneTimeOffset;
  l.time_type = kFloat32;
  l.ring_offset = kVelodyneRingOffset;
  l.ring_type = kUInt16;
  return l;
}

inline const std::uint8_t* bytes(const std::vector<VelodynePoint>& p) {
  return reinterpret_cast<const std::uint8_t*>(p.data());
}

struct DeskewRun {
  bool ok = false;
  DeskewResult result;
  std::vector<VelodynePoint> target, base;
};

inline DeskewRun deskew(const DeskewConfig& cfg, MotionModel& motion,
                  const std::vector<VelodynePoint>& in, double stamp, bool with_base = false) {
  DeskewRun run;
  Deskewer d(cfg);
  const CloudLayout l = velodyneLayout(in.size());
  const size_t nbytes = in.size() * sizeof(VelodynePoint);
  run.ok = d.prepare(l, bytes(in), nbytes, stamp, &run.result);
  if (!run.ok) return run;
  run.target.resize(in.size());
  if (with_base) run.base.resize(in.size());
  run.ok = d.finish(motion, reinterpret_cast<std::uint8_t*>(run.target.data()),
                    with_base ? reinterpret_cast<std::uint8_t*>(run.base.data()) : nullptr,
                    &run.result);
  run.target.resize(run.result.out_width * run.result.out_height);
  if (with_base) run.base.resize(run.target.size());
  return run;
}

inline Eigen::Vector3d xyz(const VelodynePoint& p) { return Eigen::Vector3d(p.x, p.y, p.z); }

struct ErrorStats {
  double rms = 0, max = 0;
  size_t n = 0;
};

inline ErrorStats compare(const std::vector<VelodynePoint>& out,
                          const std::vector<Eigen::Vector3d>& truth) {
  ErrorStats e;
  double sum = 0;
  for (size_t i = 0; i < out.size() && i < truth.size(); ++i) {
    if (!xyz(out[i]).allFinite()) continue;
    const double d = (xyz(out[i]) - truth[i]).norm();
    sum += d * d;
    e.max = std::max(e.max, d);
    ++e.n;
  }
  e.rms = e.n ? std::sqrt(sum / e.n) : 0;
  return e;
}

// "No deskew": every point moved with the sensor pose at the stamp.
inline ErrorStats rawError(const SyntheticSweep& s, const Eigen::Isometry3d& world_T_sensor_t0) {
  std::vector<VelodynePoint> raw = s.points;
  for (auto& p : raw) {
    const Eigen::Vector3d q = world_T_sensor_t0 * xyz(p);
    p.x = q.x(), p.y = q.y(), p.z = q.z();
  }
  return compare(raw, s.truth);
}

}  // namespace test_support
}  // namespace deskew
}  // namespace robobim
