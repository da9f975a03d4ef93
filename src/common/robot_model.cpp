#include "robobim/common/robot_model.h"

#include "robobim/common/file_io.h"
#include "robobim/common/geometry.h"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace robobim {

double ChassisParams::minTurningRadius() const {
  return wheelbase / std::tan(max_steering_angle);
}

namespace {

double required(const YAML::Node& node, const char* key, const std::string& where) {
  if (!node[key]) throw std::runtime_error(where + ": missing key '" + key + "'");
  try {
    return node[key].as<double>();
  } catch (const YAML::Exception&) {
    throw std::runtime_error(where + ": key '" + key + "' is not a number");
  }
}

std::vector<std::string> stringList(const YAML::Node& node, const char* key,
                                    const std::string& where) {
  if (!node[key] || !node[key].IsSequence())
    throw std::runtime_error(where + ": missing list '" + key + "'");
  std::vector<std::string> out;
  for (const auto& item : node[key]) out.push_back(item.as<std::string>());
  return out;
}

}  // namespace

struct RobotModel::Impl {
  struct LinkInfo {
    std::string parent;                 // parent link, "" for root
    std::string joint;                  // joint from parent
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
    bool movable = false;               // only the gimbal joint
    std::vector<CollisionShape> shapes;
    bool has_inertial = false;
    LinkInertial inertial;
  };
  std::string name, root;
  std::map<std::string, LinkInfo> links;
  ChassisParams chassis;
  GimbalParams gimbal;
  std::vector<std::string> footprint_links, self_filter_links;
};

RobotModel::RobotModel() : impl_(new Impl) {}
RobotModel::~RobotModel() = default;
RobotModel::RobotModel(const RobotModel& o) : impl_(new Impl(*o.impl_)) {}
RobotModel& RobotModel::operator=(const RobotModel& o) {
  if (this != &o) impl_.reset(new Impl(*o.impl_));
  return *this;
}
RobotModel::RobotModel(RobotModel&&) noexcept = default;
RobotModel& RobotModel::operator=(RobotModel&&) noexcept = default;

RobotModel RobotModel::load(const std::string& urdf_path, const std::string& robot_yaml_path) {
  return fromStrings(readFile(urdf_path, "URDF"), readFile(robot_yaml_path, "robot config"),
                     urdf_path + " + " + robot_yaml_path);
}

RobotModel RobotModel::loadDefault(const std::string& package_dir) {
  return load(package_dir + "/urdf/robobim.urdf", package_dir + "/config/robot.yaml");
}

RobotModel RobotModel::fromStrings(const std::string& urdf_xml, const std::string& robot_yaml,
                                   const std::string& source_name) {
  RobotModel model;
  Impl& m = *model.impl_;
  urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(urdf_xml);
  if (!urdf) throw std::runtime_error(source_name + ": URDF does not parse");
  m.name = urdf->getName();
  m.root = urdf->getRoot()->name;

  YAML::Node yaml;
  try {
    yaml = YAML::Load(robot_yaml);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(source_name + ": robot.yaml: " + e.what());
  }
  const YAML::Node chassis = yaml["chassis"];
  const YAML::Node gimbal = yaml["gimbal"];
  if (!chassis) throw std::runtime_error(source_name + ": robot.yaml has no 'chassis' section");
  if (!gimbal) throw std::runtime_error(source_name + ": robot.yaml has no 'gimbal' section");
  const std::string cw = source_name + ": chassis";
  ChassisParams& c = m.chassis;
  c.wheelbase = required(chassis, "wheelbase", cw);
  c.track = required(chassis, "track", cw);
  c.wheel_diameter = required(chassis, "wheel_diameter", cw);
  c.max_steering_angle = required(chassis, "max_steering_angle", cw);
  c.max_steering_rate = required(chassis, "max_steering_rate", cw);
  c.max_speed = required(chassis, "max_speed", cw);
  c.max_reverse_speed = required(chassis, "max_reverse_speed", cw);
  c.max_acceleration = required(chassis, "max_acceleration", cw);
  c.max_deceleration = required(chassis, "max_deceleration", cw);
  c.cmd_vel_timeout = required(chassis, "cmd_vel_timeout", cw);
  c.encoder_ticks_per_rev = static_cast<int>(required(chassis, "encoder_ticks_per_rev", cw));
  if (c.wheelbase <= 0 || c.track <= 0 || c.wheel_diameter <= 0)
    throw std::runtime_error(cw + ": wheelbase, track and wheel_diameter must be > 0");
  if (c.max_steering_angle <= 0 || c.max_steering_angle >= M_PI / 2)
    throw std::runtime_error(cw + ": max_steering_angle must be in (0, pi/2)");
  m.footprint_links = stringList(chassis, "footprint_links", cw);
  m.self_filter_links = stringList(chassis, "self_filter_links", cw);

  // Link tree.
  std::vector<urdf::LinkSharedPtr> all;
  urdf->getLinks(all);
  std::string movable_joint;
  for (const auto& link : all) {
    Impl::LinkInfo info;
    if (link->parent_joint) {
      const auto& j = link->parent_joint;
      info.parent = j->parent_link_name;
      info.joint = j->name;
      info.origin = poseFromUrdf(j->parent_to_joint_origin_transform);
      if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS ||
          j->type == urdf::Joint::PRISMATIC || j->type == urdf::Joint::FLOATING ||
          j->type == urdf::Joint::PLANAR) {
        if (j->type != urdf::Joint::REVOLUTE)
          throw std::runtime_error(source_name + ": joint '" + j->name +
                                   "': only the revolute gimbal joint may move");
        if (!movable_joint.empty())
          throw std::runtime_error(source_name + ": more than one movable joint ('" +
                                   movable_joint + "', '" + j->name + "')");
        movable_joint = j->name;
        info.movable = true;
        GimbalParams& g = m.gimbal;
        g.joint = j->name;
        g.parent_link = j->parent_link_name;
        g.child_link = j->child_link_name;
        g.origin = info.origin;
        g.axis = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z).normalized();
        if (!j->limits) throw std::runtime_error(source_name + ": gimbal joint has no <limit>");
        g.lower = j->limits->lower;
        g.upper = j->limits->upper;
        g.velocity_limit = j->limits->velocity;
        g.effort_limit = j->limits->effort;
        if (j->dynamics) {
          g.damping = j->dynamics->damping;
          g.friction = j->dynamics->friction;
        }
      }
    }
    if (link->inertial) {
      const auto& in = *link->inertial;
      info.has_inertial = true;
      info.inertial.mass = in.mass;
      info.inertial.origin = poseFromUrdf(in.origin);
      info.inertial.inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    }
    for (const auto& col : link->collision_array) {
      if (!col || !col->geometry) continue;
      CollisionShape s;
      s.link = link->name;
      s.origin = poseFromUrdf(col->origin);
      switch (col->geometry->type) {
        case urdf::Geometry::BOX: {
          auto b = std::static_pointer_cast<urdf::Box>(col->geometry);
          s.type = CollisionShape::Type::Box;
          s.size = Eigen::Vector3d(b->dim.x, b->dim.y, b->dim.z);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          auto cy = std::static_pointer_cast<urdf::Cylinder>(col->geometry);
          s.type = CollisionShape::Type::Cylinder;
          s.radius = cy->radius;
          s.length = cy->length;
          break;
        }
        case urdf::Geometry::SPHERE: {
          auto sp = std::static_pointer_cast<urdf::Sphere>(col->geometry);
          s.type = CollisionShape::Type::Sphere;
          s.radius = sp->radius;
          break;
        }
        default:
          throw std::runtime_error(source_name + ": link '" + link->name +
                                   "': only box, cylinder and sphere collisions are supported");
      }
      info.shapes.push_back(s);
    }
    m.links[link->name] = info;
  }
  if (movable_joint.empty())
    throw std::runtime_error(source_name + ": URDF has no revolute gimbal joint");
  const std::string gw = source_name + ": gimbal";
  GimbalParams& g = m.gimbal;
  if (gimbal["joint"] && gimbal["joint"].as<std::string>() != g.joint)
    throw std::runtime_error(gw + ": joint '" + gimbal["joint"].as<std::string>() +
                             "' is not the URDF's movable joint '" + g.joint + "'");
  g.soft_limit = required(gimbal, "soft_limit", gw);
  g.hard_limit = required(gimbal, "hard_limit", gw);
  g.max_velocity = required(gimbal, "max_velocity", gw);
  if (g.hard_limit < g.soft_limit)
    throw std::runtime_error(gw + ": hard_limit must be >= soft_limit");
  for (const auto* list : {&m.footprint_links, &m.self_filter_links})
    for (const auto& l : *list)
      if (!m.links.count(l)) throw std::runtime_error(cw + ": unknown link '" + l + "'");
  return model;
}

const std::string& RobotModel::name() const { return impl_->name; }
const std::string& RobotModel::rootLink() const { return impl_->root; }
const ChassisParams& RobotModel::chassis() const { return impl_->chassis; }
const GimbalParams& RobotModel::gimbal() const { return impl_->gimbal; }

std::vector<std::string> RobotModel::links() const {
  std::vector<std::string> out;
  for (const auto& kv : impl_->links) out.push_back(kv.first);
  return out;
}

bool RobotModel::hasLink(const std::string& link) const { return impl_->links.count(link) > 0; }

const LinkInertial* RobotModel::inertial(const std::string& link) const {
  auto it = impl_->links.find(link);
  if (it == impl_->links.end()) throw std::runtime_error("unknown link '" + link + "'");
  return it->second.has_inertial ? &it->second.inertial : nullptr;
}

std::string RobotModel::parentLink(const std::string& link) const {
  auto it = impl_->links.find(link);
  if (it == impl_->links.end()) throw std::runtime_error("unknown link '" + link + "'");
  return it->second.parent;
}

bool RobotModel::isOnGimbal(const std::string& link) const {
  std::string cur = link;
  while (!cur.empty()) {
    auto it = impl_->links.find(cur);
    if (it == impl_->links.end()) throw std::runtime_error("unknown link '" + link + "'");
    if (it->second.movable) return true;
    cur = it->second.parent;
  }
  return false;
}

Eigen::Isometry3d RobotModel::linkPose(const std::string& link, double gimbal_angle) const {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  std::string cur = link;
  while (!cur.empty()) {
    auto it = impl_->links.find(cur);
    if (it == impl_->links.end()) throw std::runtime_error("unknown link '" + link + "'");
    const auto& info = it->second;
    if (info.parent.empty()) break;
    Eigen::Isometry3d step = info.origin;
    if (info.movable) step.rotate(Eigen::AngleAxisd(gimbal_angle, impl_->gimbal.axis));
    pose = step * pose;
    cur = info.parent;
  }
  return pose;
}

Eigen::Isometry3d RobotModel::jointOrigin(const std::string& child_link) const {
  auto it = impl_->links.find(child_link);
  if (it == impl_->links.end()) throw std::runtime_error("unknown link '" + child_link + "'");
  return it->second.origin;
}

void RobotModel::setJointOrigin(const std::string& child_link,
                                const Eigen::Isometry3d& parent_T_child) {
  auto it = impl_->links.find(child_link);
  if (it == impl_->links.end()) throw std::runtime_error("unknown link '" + child_link + "'");
  if (it->second.parent.empty()) throw std::runtime_error("'" + child_link + "' is the root");
  it->second.origin = parent_T_child;
  if (it->second.movable) impl_->gimbal.origin = parent_T_child;
}

std::vector<CollisionShape> RobotModel::collisionShapes(const std::string& link) const {
  auto it = impl_->links.find(link);
  if (it == impl_->links.end()) throw std::runtime_error("unknown link '" + link + "'");
  return it->second.shapes;
}

const std::vector<std::string>& RobotModel::footprintLinks() const {
  return impl_->footprint_links;
}
const std::vector<std::string>& RobotModel::selfFilterLinks() const {
  return impl_->self_filter_links;
}

std::vector<FootprintBox> RobotModel::footprintBoxes() const {
  std::vector<FootprintBox> out;
  for (const auto& link : impl_->footprint_links) {
    const Eigen::Isometry3d link_pose = linkPose(link);
    for (const auto& s : collisionShapes(link)) {
      if (s.type != CollisionShape::Type::Box) continue;
      const Eigen::Isometry3d p = link_pose * s.origin;
      // Ground projection of a box whose z stays vertical (roll/pitch ignored).
      FootprintBox b;
      b.center = p.translation().head<2>();
      const Eigen::Vector3d x_axis = p.linear().col(0);
      b.yaw = std::atan2(x_axis.y(), x_axis.x());
      b.half_extent = 0.5 * s.size.head<2>();
      out.push_back(b);
    }
  }
  return out;
}

std::vector<Eigen::Vector2d> RobotModel::footprintPolygon() const {
  std::vector<Eigen::Vector2d> corners;
  for (const auto& b : footprintBoxes()) {
    const Eigen::Rotation2Dd r(b.yaw);
    for (int sx : {-1, 1})
      for (int sy : {-1, 1})
        corners.push_back(b.center +
                          r * Eigen::Vector2d(sx * b.half_extent.x(), sy * b.half_extent.y()));
  }
  return convexHull(corners);
}

std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> pts) {
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  pts.erase(std::unique(pts.begin(), pts.end(),
                        [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
                          return (a - b).norm() < 1e-12;
                        }),
            pts.end());
  if (pts.size() < 3) return pts;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> hull(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], pts[i - 1]) <= 0) --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

}  // namespace robobim
