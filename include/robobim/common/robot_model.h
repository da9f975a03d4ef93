// Robot description for the ROS-free cores: the URDF (parsed with urdfdom)
// plus the chassis limits of config/robot.yaml. Nothing in RoboBIM hard-codes
// a mount or the gimbal axis; it asks this class.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace robobim {

struct ChassisParams {
  double wheelbase = 0;           // [m] front-to-rear axle
  double track = 0;               // [m] left-to-right wheel centres
  double wheel_diameter = 0;      // [m]
  double max_steering_angle = 0;  // [rad]
  double max_steering_rate = 0;   // [rad/s]
  double max_speed = 0;           // [m/s] forward
  double max_reverse_speed = 0;   // [m/s] (positive number)
  double max_acceleration = 0;    // [m/s^2]
  double max_deceleration = 0;    // [m/s^2] (positive number)
  double cmd_vel_timeout = 0;     // [s]
  int encoder_ticks_per_rev = 0;
  // Minimum turning radius of base_link (rear-axle midpoint).
  double minTurningRadius() const;
};

struct GimbalParams {
  std::string joint;               // URDF joint name
  std::string parent_link;         // e.g. gimbal_base
  std::string child_link;          // e.g. gimbal_link
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // parent -> joint frame at angle 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();           // unit, in the joint frame
  double lower = 0, upper = 0;     // [rad] URDF limits
  double velocity_limit = 0;       // [rad/s] URDF
  double effort_limit = 0;         // [N m] URDF
  double damping = 0;              // [N m s/rad] URDF <dynamics> (viscous)
  double friction = 0;             // [N m] URDF <dynamics> (Coulomb)
  double soft_limit = 0;           // [rad] config: setpoints clamped to +/- this
  double hard_limit = 0;           // [rad] config: trip beyond +/- this
  double max_velocity = 0;         // [rad/s] config
};

struct CollisionShape {
  enum class Type { Box, Cylinder, Sphere };
  std::string link;
  Type type = Type::Box;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // in the link frame
  Eigen::Vector3d size = Eigen::Vector3d::Zero();            // box edges [m]
  double radius = 0;                                         // cylinder / sphere [m]
  double length = 0;                                         // cylinder, along its z [m]
};

// A link's <inertial>: mass [kg] and the inertia tensor [kg m^2] about the
// centre of mass, in the frame `origin` (pose in the link frame).
struct LinkInertial {
  double mass = 0;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
};

// A rectangle on the ground plane, in base_link: centre, heading, half sizes.
struct FootprintBox {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double yaw = 0;
  Eigen::Vector2d half_extent = Eigen::Vector2d::Zero();
};

class RobotModel {
 public:
  // Parses the URDF and robot.yaml; throws std::runtime_error naming the file
  // and the missing/invalid entry.
  static RobotModel load(const std::string& urdf_path, const std::string& robot_yaml_path);
  static RobotModel fromStrings(const std::string& urdf_xml, const std::string& robot_yaml,
                                const std::string& source_name = "<string>");
  // Default files of the source tree (urdf/robobim.urdf, config/robot.yaml).
  static RobotModel loadDefault(const std::string& package_dir);

  RobotModel();
  ~RobotModel();
  RobotModel(const RobotModel&);
  RobotModel& operator=(const RobotModel&);
  RobotModel(RobotModel&&) noexcept;
  RobotModel& operator=(RobotModel&&) noexcept;

  const std::string& name() const;
  const std::string& rootLink() const;  // base_link
  const ChassisParams& chassis() const;
  const GimbalParams& gimbal() const;

  std::vector<std::string> links() const;
  bool hasLink(const std::string& link) const;
  std::string parentLink(const std::string& link) const;  // "" for the root
  // True when the gimbal joint lies between the root and this link.
  bool isOnGimbal(const std::string& link) const;

  // Pose of `link` in base_link with the gimbal joint at `gimbal_angle` [rad].
  Eigen::Isometry3d linkPose(const std::string& link, double gimbal_angle = 0.0) const;
  // Pose of `child` in `parent` for fixed joints only (the URDF origin).
  Eigen::Isometry3d jointOrigin(const std::string& child_link) const;
  // Replace the origin of the joint whose child is `child_link` (calibration
  // output or the simulator's true mounts). Throws if the link is unknown.
  void setJointOrigin(const std::string& child_link, const Eigen::Isometry3d& parent_T_child);

  std::vector<CollisionShape> collisionShapes(const std::string& link) const;
  // The link's <inertial>, nullptr when the URDF gives none. Throws for an unknown link.
  const LinkInertial* inertial(const std::string& link) const;
  const std::vector<std::string>& footprintLinks() const;
  const std::vector<std::string>& selfFilterLinks() const;
  // Ground-plane rectangles of the footprint links' collision boxes, in base_link.
  std::vector<FootprintBox> footprintBoxes() const;
  // Convex hull of footprintBoxes(), counter-clockwise, in base_link.
  std::vector<Eigen::Vector2d> footprintPolygon() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Convex hull (Andrew's monotone chain), counter-clockwise, no repeated point.
std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> points);

}  // namespace robobim
