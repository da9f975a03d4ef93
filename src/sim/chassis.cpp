#include "robobim/sim/chassis.h"

#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>

#include "bullet_mesh_world.h"
#include "robobim/sim/rasterise.h"

namespace robobim {
namespace sim {

Pose2D integrateArc(const Pose2D& p, double s, double k) {
  Pose2D q = p;
  const double dyaw = s * k;
  if (std::abs(dyaw) < 1e-9) {
    // Straight (second-order accurate in the tiny heading change).
    const double mid = p.yaw + 0.5 * dyaw;
    q.x += s * std::cos(mid);
    q.y += s * std::sin(mid);
  } else {
    const double r = 1.0 / k;
    q.x += r * (std::sin(p.yaw + dyaw) - std::sin(p.yaw));
    q.y -= r * (std::cos(p.yaw + dyaw) - std::cos(p.yaw));
  }
  q.yaw = std::remainder(p.yaw + dyaw, 2 * M_PI);
  return q;
}

// ------------------------------------------------------------ ChassisModel --

ChassisModel::ChassisModel(const ChassisParams& params, const Pose2D& start) : params_(params) {
  if (!(params_.wheelbase > 0) || !(params_.max_steering_angle > 0) || !(params_.max_acceleration > 0) ||
      !(params_.max_deceleration > 0) || !(params_.max_steering_rate > 0))
    throw std::runtime_error("ChassisModel: wheelbase, max_steering_angle, max_steering_rate, "
                             "max_acceleration and max_deceleration must be > 0");
  state_.pose = start;
}

std::string ChassisModel::setCommand(double v, double omega, double t) {
  if (!std::isfinite(v) || !std::isfinite(omega))
    return "cmd_vel has a non-finite value (linear.x " + std::to_string(v) + ", angular.z " +
           std::to_string(omega) + ")";
  const double v_lim = std::max(-params_.max_reverse_speed, std::min(params_.max_speed, v));
  if (v_lim != v) ++speed_clamps_;
  cmd_v_ = v_lim;
  if (std::abs(v) > 1e-3) {
    // tan(steer) = wheelbase * omega / v (the sign of v handles reversing).
    requested_steering_ = std::atan(params_.wheelbase * omega / v);
    const double lim = params_.max_steering_angle;
    cmd_steering_ = std::max(-lim, std::min(lim, requested_steering_));
    if (cmd_steering_ != requested_steering_) ++steering_clamps_;
  }
  cmd_time_ = t;
  have_command_ = true;
  return "";
}

bool ChassisModel::commandTimedOut(double t) const {
  return !have_command_ || t - cmd_time_ > params_.cmd_vel_timeout;
}

ChassisState ChassisModel::predict(double t, double dt) const {
  ChassisState s = state_;
  const double target = commandTimedOut(t) ? 0.0 : cmd_v_;
  const double v0 = state_.v;
  double dv = target - v0;
  // Speeding up (same sign, growing) uses max_acceleration, anything that
  // lowers |v| uses max_deceleration.
  const bool speeding_up = (v0 == 0) ? true : (v0 > 0 ? dv > 0 && target > 0 : dv < 0 && target < 0);
  const double lim = (speeding_up ? params_.max_acceleration : params_.max_deceleration) * dt;
  double v1 = v0 + std::max(-lim, std::min(lim, dv));
  if (v0 * v1 < 0) v1 = 0;  // stop before reversing
  const double d0 = state_.steering;
  const double dmax = params_.max_steering_rate * dt;
  const double d1 = d0 + std::max(-dmax, std::min(dmax, cmd_steering_ - d0));
  s.v = v1;
  s.steering = d1;
  s.step_arc = 0.5 * (v0 + v1) * dt;
  s.step_curvature = std::tan(0.5 * (d0 + d1)) / params_.wheelbase;
  s.pose = integrateArc(state_.pose, s.step_arc, s.step_curvature);
  s.yaw_rate = v1 * std::tan(d1) / params_.wheelbase;
  s.accel = (v1 - v0) / dt;
  s.yaw_accel = (s.yaw_rate - state_.yaw_rate) / dt;
  return s;
}

Pose2D ChassisModel::partialPose(const ChassisState& from, const ChassisState& to, double f) {
  return integrateArc(from.pose, f * to.step_arc, to.step_curvature);
}

void ChassisModel::stopAt(const Pose2D& pose, double dt) {
  const double v0 = state_.v, w0 = state_.yaw_rate;
  const Pose2D p0 = state_.pose;
  state_.pose = pose;
  state_.v = 0;
  state_.yaw_rate = 0;
  state_.accel = -v0 / dt;
  state_.yaw_accel = -w0 / dt;
  state_.step_arc = std::hypot(pose.x - p0.x, pose.y - p0.y) * (v0 < 0 ? -1 : 1);
  // The partial arc keeps the step's curvature.
}

// ----------------------------------------------------------- WheelEncoders --

WheelErrors wheelErrorsFrom(const CalibrationFile& file) {
  WheelErrors e;
  e.left_radius_scale = file.left_radius_scale;
  e.right_radius_scale = file.right_radius_scale;
  e.track_scale = file.track_scale;
  return e;
}

WheelEncoders::WheelEncoders(const ChassisParams& nominal, const WheelErrors& errors, uint64_t seed)
    : nominal_(nominal), e_(errors), rng_(seed) {
  if (!(e_.left_radius_scale > 0) || !(e_.right_radius_scale > 0) || !(e_.track_scale > 0))
    throw std::runtime_error("wheel errors: radius and track scales must be > 0");
}

void WheelEncoders::advance(double ds, double dyaw, double dt, bool noise) {
  const double track = nominal_.track * e_.track_scale;
  const double r_nom = 0.5 * nominal_.wheel_diameter;
  double left = ds - 0.5 * dyaw * track, right = ds + 0.5 * dyaw * track;
  if (noise && e_.slip_sigma > 0 && e_.slip_correlation_time > 0) {
    // First-order Gauss-Markov slip: correlated like real wheel slip, so it
    // does not average away within a step.
    const double a = std::exp(-dt / e_.slip_correlation_time);
    const double b = e_.slip_sigma * std::sqrt(1 - a * a);
    std::normal_distribution<double> n(0.0, 1.0);
    slip_left_ = a * slip_left_ + b * n(rng_);
    slip_right_ = a * slip_right_ + b * n(rng_);
    left *= 1 + slip_left_;
    right *= 1 + slip_right_;
  }
  left_angle_ += left / (r_nom * e_.left_radius_scale);
  right_angle_ += right / (r_nom * e_.right_radius_scale);
}

int64_t WheelEncoders::leftTicks() const {
  return static_cast<int64_t>(std::floor(left_angle_ / (2 * M_PI) * nominal_.encoder_ticks_per_rev));
}
int64_t WheelEncoders::rightTicks() const {
  return static_cast<int64_t>(std::floor(right_angle_ / (2 * M_PI) * nominal_.encoder_ticks_per_rev));
}

// ----------------------------------------------------------- WheelOdometry --

WheelOdometry::WheelOdometry(const ChassisParams& nominal) : p_(nominal) {
  if (p_.encoder_ticks_per_rev <= 0) throw std::runtime_error("WheelOdometry: encoder_ticks_per_rev must be > 0");
}

void WheelOdometry::update(int64_t left, int64_t right, double dt) {
  if (first_) {
    last_left_ = left;
    last_right_ = right;
    first_ = false;
  }
  const double per_tick = M_PI * p_.wheel_diameter / p_.encoder_ticks_per_rev;
  const double dl = (left - last_left_) * per_tick, dr = (right - last_right_) * per_tick;
  last_left_ = left;
  last_right_ = right;
  const double ds = 0.5 * (dl + dr), dyaw = (dr - dl) / p_.track;
  if (std::abs(ds) > 1e-12) {
    pose_ = integrateArc(pose_, ds, dyaw / ds);
  } else {
    pose_.yaw = std::remainder(pose_.yaw + dyaw, 2 * M_PI);
  }
  distance_ += std::abs(ds);
  v_ = dt > 0 ? ds / dt : 0;
  omega_ = dt > 0 ? dyaw / dt : 0;
}

// --------------------------------------------------------- ChassisCollider --

namespace {
struct PenetrationCallback : public btCollisionWorld::ContactResultCallback {
  explicit PenetrationCallback(double tol) : tolerance(tol) { m_closestDistanceThreshold = 0; }
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper*, int, int,
                           const btCollisionObjectWrapper*, int, int) override {
    if (cp.getDistance() < -tolerance) hit = true;
    return 0;
  }
  double tolerance;
  bool hit = false;
};
}  // namespace

struct ChassisCollider::Impl {
  explicit Impl(const TriangleMesh& mesh) : bullet(mesh, /*add_mesh=*/false) {}
  BulletMeshWorld bullet;
  std::vector<std::unique_ptr<btCollisionShape>> parts;
  std::unique_ptr<btCompoundShape> body;
  std::unique_ptr<btCollisionObject> body_object;
  double radius = 0;
  std::vector<std::pair<Eigen::Vector2d, double>> circles;  // per shape: centre in base_link, radius
  // Clearance map: distance [m] from each cell to the nearest cell with
  // geometry in the body's height band, for a cheap "far from everything" test.
  OccupancyGrid2D grid;
  std::vector<float> clearance;
};

ChassisCollider::ChassisCollider(const TriangleMesh& mesh, const std::vector<BodyShape>& shapes)
    : impl_() {
  if (shapes.empty()) throw std::runtime_error("ChassisCollider: the robot has no body collision shapes");
  mesh.validate("ChassisCollider");
  impl_.reset(new Impl(mesh));
  Impl& m = *impl_;
  m.body.reset(new btCompoundShape);
  double z_lo = 1e9, z_hi = -1e9;
  for (const auto& b : shapes) {
    const CollisionShape& s = b.shape;
    btCollisionShape* part = nullptr;
    switch (s.type) {
      case CollisionShape::Type::Box:
        part = new btBoxShape(btVector3(0.5 * s.size.x(), 0.5 * s.size.y(), 0.5 * s.size.z()));
        break;
      case CollisionShape::Type::Cylinder:
        part = new btCylinderShapeZ(btVector3(s.radius, s.radius, 0.5 * s.length));
        break;
      case CollisionShape::Type::Sphere:
        part = new btSphereShape(s.radius);
        break;
    }
    // Small margins: Bullet keeps boxes' outer size but rounds their edges by it.
    part->setMargin(0.001);
    m.parts.emplace_back(part);
    const Eigen::Quaterniond q(b.base_T_shape.linear());
    const Eigen::Vector3d t = b.base_T_shape.translation();
    m.body->addChildShape(btTransform(btQuaternion(q.x(), q.y(), q.z(), q.w()), btVector3(t.x(), t.y(), t.z())),
                          part);
    z_lo = std::min(z_lo, shapeMinZ(s, b.base_T_shape));
    z_hi = std::max(z_hi, shapeMaxZ(s, b.base_T_shape));
    // Plan-view bounding circles: of the whole body around base_link, and
    // of each shape around its own centre.
    const Eigen::Vector3d h = s.type == CollisionShape::Type::Box ? Eigen::Vector3d(0.5 * s.size)
                                                                  : Eigen::Vector3d::Constant(s.radius);
    const Eigen::Vector2d centre = b.base_T_shape.translation().head<2>();
    double own = 0;
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d c((i & 1 ? 1 : -1) * h.x(), (i & 2 ? 1 : -1) * h.y(), (i & 4 ? 1 : -1) * h.z());
      const Eigen::Vector2d corner = (b.base_T_shape * c).head<2>();
      m.radius = std::max(m.radius, corner.norm());
      own = std::max(own, (corner - centre).norm());
    }
    m.circles.push_back({centre, own});
  }
  m.body_object.reset(new btCollisionObject);
  m.body_object->setCollisionShape(m.body.get());

  // Clearance map over the body's height band (two-pass 8-neighbour chamfer,
  // which underestimates no distance by more than ~8%; the test below is
  // conservative for that).
  RasterOptions opt;
  opt.resolution = 0.05;
  opt.z_min = z_lo;
  opt.z_max = z_hi;
  opt.margin = 2.0;
  m.grid = rasterise(mesh, Eigen::Isometry3d::Identity(), opt);
  const int w = m.grid.width, hgt = m.grid.height;
  const float inf = std::numeric_limits<float>::infinity();
  m.clearance.assign(static_cast<size_t>(w) * hgt, inf);
  for (int iy = 0; iy < hgt; ++iy)
    for (int ix = 0; ix < w; ++ix)
      if (m.grid.at(ix, iy) == OccupancyGrid2D::kOccupied) m.clearance[static_cast<size_t>(iy) * w + ix] = 0;
  const float r = static_cast<float>(opt.resolution), rd = r * std::sqrt(2.f);
  auto relax = [&](int ix, int iy, int dx, int dy, float c) {
    const int jx = ix + dx, jy = iy + dy;
    if (jx < 0 || jy < 0 || jx >= w || jy >= hgt) return;
    float& here = m.clearance[static_cast<size_t>(iy) * w + ix];
    here = std::min(here, m.clearance[static_cast<size_t>(jy) * w + jx] + c);
  };
  for (int iy = 0; iy < hgt; ++iy)
    for (int ix = 0; ix < w; ++ix) {
      relax(ix, iy, -1, 0, r);
      relax(ix, iy, 0, -1, r);
      relax(ix, iy, -1, -1, rd);
      relax(ix, iy, 1, -1, rd);
    }
  for (int iy = hgt - 1; iy >= 0; --iy)
    for (int ix = w - 1; ix >= 0; --ix) {
      relax(ix, iy, 1, 0, r);
      relax(ix, iy, 0, 1, r);
      relax(ix, iy, 1, 1, rd);
      relax(ix, iy, -1, 1, rd);
    }
}

ChassisCollider::~ChassisCollider() = default;

double ChassisCollider::boundingRadius() const { return impl_->radius; }

bool ChassisCollider::collides(const Pose2D& pose, double tolerance) const {
  Impl& m = *impl_;
  // Cheap test first: every shape's plan-view circle is clear of anything
  // in the body's height band. Cell distances are reduced by two cells for
  // the sampling and by 10 % for the chamfer metric, so this never misses.
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  bool clear = true;
  for (const auto& circle : m.circles) {
    const Eigen::Vector2d w(pose.x + c * circle.first.x() - s * circle.first.y(),
                            pose.y + s * circle.first.x() + c * circle.first.y());
    int ix, iy;
    if (!m.grid.cellOf(w, &ix, &iy) ||
        0.9 * m.clearance[static_cast<size_t>(iy) * m.grid.width + ix] - 2 * m.grid.resolution <= circle.second) {
      clear = false;
      break;
    }
  }
  if (clear) return false;
  btTransform t;
  t.setIdentity();
  t.setOrigin(btVector3(pose.x, pose.y, 0));
  t.setRotation(btQuaternion(btVector3(0, 0, 1), pose.yaw));
  m.body_object->setWorldTransform(t);
  PenetrationCallback cb(tolerance);
  m.bullet.world->contactPairTest(m.body_object.get(), m.bullet.mesh_object.get(), cb);
  return cb.hit;
}

}  // namespace sim
}  // namespace robobim
