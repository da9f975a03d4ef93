#include "robobim/calibration/calibration_io.h"

#include "robobim/calibration/geometry.h"
#include "robobim/common/file_io.h"

#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <iomanip>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace robobim {
namespace calibration {
namespace {

const char* kAxes[6] = {"x", "y", "z", "roll", "pitch", "yaw"};

// Rounds for readability without losing what the sigmas resolve.
double tidy(double v) {
  if (!std::isfinite(v)) return v;
  const double r = std::round(v * 1e9) / 1e9;
  return r == 0 ? 0.0 : r;  // no "-0"
}

void emitMount(YAML::Emitter& y, const char* key, const CalibrationResult& r, int first) {
  const Eigen::VectorXd v = r.params.toVector();
  y << YAML::Key << key << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "xyz" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i) y << tidy(v[first + i]);
  y << YAML::EndSeq;
  y << YAML::Key << "rpy" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 3; i < 6; ++i) y << tidy(v[first + i]);
  y << YAML::EndSeq;
  y << YAML::Key << "sigma" << YAML::Value << YAML::Flow << YAML::BeginMap;
  for (int i = 0; i < 6; ++i) y << YAML::Key << kAxes[i] << YAML::Value << tidy(r.estimates[first + i].sigma);
  y << YAML::EndMap;
  y << YAML::Key << "observable" << YAML::Value << YAML::Flow << YAML::BeginMap;
  for (int i = 0; i < 6; ++i) y << YAML::Key << kAxes[i] << YAML::Value << r.estimates[first + i].observable;
  y << YAML::EndMap;
  y << YAML::EndMap;
}

void emitScalar(YAML::Emitter& y, const char* key, const ParameterEstimate& e) {
  y << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
  y << YAML::Key << "value" << YAML::Value << tidy(e.value);
  y << YAML::Key << "sigma" << YAML::Value << tidy(e.sigma);
  y << YAML::Key << "observable" << YAML::Value << e.observable;
  y << YAML::EndMap;
}

void emitPrior(YAML::Emitter& y, const char* key, const Eigen::Isometry3d& T) {
  const Eigen::Vector3d rpy = rpyFromRotation(T.linear());
  y << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
  y << YAML::Key << "xyz" << YAML::Value << YAML::Flow << YAML::BeginSeq << tidy(T.translation().x())
    << tidy(T.translation().y()) << tidy(T.translation().z()) << YAML::EndSeq;
  y << YAML::Key << "rpy" << YAML::Value << YAML::Flow << YAML::BeginSeq << tidy(rpy.x()) << tidy(rpy.y())
    << tidy(rpy.z()) << YAML::EndSeq;
  y << YAML::EndMap;
}

urdf::Pose toUrdf(const Eigen::Isometry3d& T) {
  urdf::Pose p;
  p.position = urdf::Vector3(T.translation().x(), T.translation().y(), T.translation().z());
  const Eigen::Quaterniond q(T.linear());
  p.rotation.setFromQuaternion(q.x(), q.y(), q.z(), q.w());
  return p;
}

std::string num(double v) {
  if (v == 0) v = 0;  // no "-0"
  std::ostringstream s;
  s << std::setprecision(15) << v;
  return s.str();
}

void setPose(TiXmlElement* origin, const urdf::Pose& p) {
  double r, pi, y;
  p.rotation.getRPY(r, pi, y);
  origin->SetAttribute("xyz", num(p.position.x) + " " + num(p.position.y) + " " + num(p.position.z));
  origin->SetAttribute("rpy", num(r) + " " + num(pi) + " " + num(y));
}

// urdfdom's exporter prints 6 significant digits (1.5707963 -> 1.5708). Put
// the full-precision values of the model back into the origins and limits.
void restorePrecision(TiXmlElement* robot, const urdf::ModelInterface& model) {
  for (TiXmlElement* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    const char* name = j->Attribute("name");
    const auto it = name ? model.joints_.find(name) : model.joints_.end();
    if (it == model.joints_.end()) continue;
    if (TiXmlElement* o = j->FirstChildElement("origin")) setPose(o, it->second->parent_to_joint_origin_transform);
    if (TiXmlElement* l = j->FirstChildElement("limit"); l && it->second->limits) {
      l->SetAttribute("lower", num(it->second->limits->lower));
      l->SetAttribute("upper", num(it->second->limits->upper));
      l->SetAttribute("effort", num(it->second->limits->effort));
      l->SetAttribute("velocity", num(it->second->limits->velocity));
    }
  }
  for (TiXmlElement* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
    const char* name = l->Attribute("name");
    const auto it = name ? model.links_.find(name) : model.links_.end();
    if (it == model.links_.end()) continue;
    const urdf::Link& link = *it->second;
    size_t vi = 0, ci = 0;
    for (TiXmlElement* e = l->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string tag = e->Value();
      TiXmlElement* o = e->FirstChildElement("origin");
      if (!o) continue;
      if (tag == "inertial" && link.inertial) setPose(o, link.inertial->origin);
      else if (tag == "visual" && vi < link.visual_array.size()) setPose(o, link.visual_array[vi++]->origin);
      else if (tag == "collision" && ci < link.collision_array.size()) setPose(o, link.collision_array[ci++]->origin);
    }
  }
}

}  // namespace

std::string calibrationYaml(const CalibrationResult& r, const CalibrationParameters& prior,
                            const CalibrationFileInfo& info) {
  YAML::Emitter y;
  y.SetDoublePrecision(9);
  y << YAML::BeginMap;
  emitMount(y, "nav_laser", r, kNavX);
  emitMount(y, "gimbal_base", r, kGimbalX);
  emitScalar(y, "gimbal_zero_offset", r.estimates[kGimbalZeroOffset]);
  y << YAML::Key << "time_offsets" << YAML::Value << YAML::BeginMap;
  emitScalar(y, "nav_scan", r.estimates[kTimeOffsetNavScan]);
  emitScalar(y, "velodyne_points", r.estimates[kTimeOffsetLidar]);
  emitScalar(y, "gimbal", r.estimates[kTimeOffsetGimbal]);
  y << YAML::EndMap;
  y << YAML::Key << "wheel" << YAML::Value << YAML::BeginMap;
  emitScalar(y, "left_radius_scale", r.estimates[kLeftRadiusScale]);
  emitScalar(y, "right_radius_scale", r.estimates[kRightRadiusScale]);
  emitScalar(y, "track_scale", r.estimates[kTrackScale]);
  y << YAML::EndMap;

  y << YAML::Key << "prior" << YAML::Value << YAML::BeginMap;
  emitPrior(y, "nav_laser", prior.nav_laser);
  emitPrior(y, "gimbal_base", prior.gimbal_base);
  if (!info.urdf.empty()) y << YAML::Key << "urdf" << YAML::Value << info.urdf;
  y << YAML::EndMap;

  const DriveSummary& d = r.drive;
  y << YAML::Key << "data" << YAML::Value << YAML::BeginMap;
  if (!info.source.empty()) y << YAML::Key << "source" << YAML::Value << info.source;
  y << YAML::Key << "duration_s" << YAML::Value << tidy(std::round(d.duration * 1000) / 1000);
  y << YAML::Key << "distance_m" << YAML::Value << tidy(std::round(d.distance * 1000) / 1000);
  y << YAML::Key << "turned_left_deg" << YAML::Value << std::round(d.turned_left * 180 / M_PI);
  y << YAML::Key << "turned_right_deg" << YAML::Value << std::round(d.turned_right * 180 / M_PI);
  y << YAML::Key << "speed_stddev_mps" << YAML::Value << tidy(std::round(d.speed_stddev * 1000) / 1000);
  y << YAML::Key << "gimbal_holds_deg" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double h : d.gimbal_holds) y << std::round(h * 1800 / M_PI) / 10;
  y << YAML::EndSeq;
  y << YAML::Key << "gimbal_travel_deg" << YAML::Value << std::round(d.gimbal_travel * 180 / M_PI);
  y << YAML::Key << "wheel_nav_intervals" << YAML::Value << d.nav_intervals;
  y << YAML::Key << "wheel_lidar_intervals" << YAML::Value << d.lidar_intervals;
  y << YAML::Key << "loop_intervals" << YAML::Value << d.loop_intervals;
  y << YAML::Key << "ground_planes" << YAML::Value << d.ground_planes;
  y << YAML::EndMap;

  y << YAML::Key << "observability" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "spectrum" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < r.information_spectrum.size(); ++i) {
    std::ostringstream s;
    s << std::setprecision(3) << r.information_spectrum[i];
    y << s.str();
  }
  y << YAML::EndSeq;
  y << YAML::Key << "weak_directions" << YAML::Value << YAML::BeginSeq;
  for (const auto& w : r.unobservable_directions) y << w;
  y << YAML::EndSeq;
  y << YAML::EndMap;

  y << YAML::Key << "verdict" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "drive_ok" << YAML::Value << r.drive_ok;
  y << YAML::Key << "fix" << YAML::Value << YAML::BeginSeq;
  for (const auto& v : r.verdict) y << v;
  y << YAML::EndSeq;
  y << YAML::Key << "notes" << YAML::Value << YAML::BeginSeq;
  for (const auto& v : r.notes) y << v;
  y << YAML::EndSeq;
  y << YAML::EndMap;

  y << YAML::Key << "solver" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "iterations" << YAML::Value << r.iterations;
  y << YAML::Key << "initial_cost" << YAML::Value << r.initial_cost;
  y << YAML::Key << "final_cost" << YAML::Value << r.final_cost;
  y << YAML::Key << "termination" << YAML::Value << r.termination;
  y << YAML::Key << "runtime_s" << YAML::Value << tidy(std::round(r.runtime * 1000) / 1000);
  y << YAML::EndMap;
  y << YAML::EndMap;

  std::ostringstream out;
  out << "# RoboBIM extrinsic calibration (robobim calibrate).\n"
         "# Keys and meanings as the simulator's true_mounts (docs/interfaces.md):\n"
         "#   mounts = pose of the link in base_link (URDF rpy) [m, rad]\n"
         "#   gimbal_zero_offset = encoder reading - true angle [rad]\n"
         "#   time_offsets.<stream> = stamp - true time, relative to /wheel_odom [s]\n"
         "#   wheel: true radius = nominal * scale, true track = nominal * track_scale\n"
         "# sigma is 1 sigma (ceres::Covariance). observable: false means the data do not\n"
         "# constrain that coordinate: it is the prior (URDF) value and its sigma the prior's.\n";
  if (!info.command.empty()) out << "# command: " << info.command << "\n";
  out << y.c_str() << "\n";
  return out.str();
}

void writeCalibrationYaml(const std::string& path, const CalibrationResult& r,
                          const CalibrationParameters& prior, const CalibrationFileInfo& info) {
  writeFileAtomic(path, calibrationYaml(r, prior, info));
}

CalibrationParameters fromCalibrationFile(const CalibrationFile& f, const CalibrationParameters& defaults,
                                          double* wheel_offset) {
  CalibrationParameters p = defaults;
  p.nav_laser = f.mountOr("nav_laser", p.nav_laser);
  p.gimbal_base = f.mountOr("gimbal_base", p.gimbal_base);
  if (f.gimbal_zero_offset) p.gimbal_zero_offset = *f.gimbal_zero_offset;
  p.time_offset_nav_scan = f.timeOffset("nav_scan", p.time_offset_nav_scan);
  p.time_offset_lidar = f.timeOffset("velodyne_points", p.time_offset_lidar);
  p.time_offset_gimbal = f.timeOffset("gimbal", p.time_offset_gimbal);
  if (wheel_offset) *wheel_offset = f.timeOffset("wheel_odom", 0.0);
  // A scale absent from the file is 1 there, which means "not given": keep the default.
  if (f.left_radius_scale != 1) p.left_radius_scale = f.left_radius_scale;
  if (f.right_radius_scale != 1) p.right_radius_scale = f.right_radius_scale;
  if (f.track_scale != 1) p.track_scale = f.track_scale;
  return p;
}

CalibrationParameters parseCalibrationParameters(const std::string& text, const CalibrationParameters& defaults,
                                                 const std::string& src, double* wheel_offset) {
  return fromCalibrationFile(CalibrationFile::parse(text, src), defaults, wheel_offset);
}

CalibrationParameters readCalibrationParameters(const std::string& path, const CalibrationParameters& defaults,
                                                double* wheel_offset) {
  return fromCalibrationFile(CalibrationFile::load(path), defaults, wheel_offset);
}

std::string calibratedUrdf(const std::string& urdf_xml, const CalibrationParameters& p,
                           const std::string& nav_link, const std::string& gimbal_link,
                           bool bake_zero_offset) {
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml);
  if (!model) throw std::runtime_error("calibratedUrdf: the URDF does not parse");
  urdf::JointSharedPtr nav_joint, gimbal_base_joint, gimbal_joint;
  for (auto& [name, j] : model->joints_) {
    if (j->child_link_name == nav_link) nav_joint = j;
    if (j->child_link_name == gimbal_link) gimbal_base_joint = j;
    if (j->parent_link_name == gimbal_link &&
        (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS))
      gimbal_joint = j;
  }
  if (!nav_joint) throw std::runtime_error("calibratedUrdf: no joint with child link '" + nav_link + "'");
  if (!gimbal_base_joint)
    throw std::runtime_error("calibratedUrdf: no joint with child link '" + gimbal_link + "'");
  nav_joint->parent_to_joint_origin_transform = toUrdf(p.nav_laser);
  gimbal_base_joint->parent_to_joint_origin_transform = toUrdf(p.gimbal_base);
  std::ostringstream note;
  note << std::setprecision(9)
       << " Calibrated by robobim calibrate: joints '" << nav_joint->name << "' and '"
       << gimbal_base_joint->name << "' carry the estimated mounts";
  if (gimbal_joint && bake_zero_offset && p.gimbal_zero_offset != 0) {
    // origin * Rot(axis, reading) must equal origin0 * Rot(axis, reading - zero).
    Eigen::Isometry3d O = poseFromUrdf(gimbal_joint->parent_to_joint_origin_transform);
    const Eigen::Vector3d axis(gimbal_joint->axis.x, gimbal_joint->axis.y, gimbal_joint->axis.z);
    O.rotate(Eigen::AngleAxisd(-p.gimbal_zero_offset, axis.normalized()));
    gimbal_joint->parent_to_joint_origin_transform = toUrdf(O);
    note << "; the gimbal zero offset " << p.gimbal_zero_offset << " rad is folded into joint '"
         << gimbal_joint->name << "' (feed it raw encoder readings)";
  }
  note << ". Time offsets and wheel intrinsics are in calibration.yaml. ";
  std::unique_ptr<TiXmlDocument> doc(urdf::exportURDF(*model));
  if (!doc || !doc->RootElement()) throw std::runtime_error("calibratedUrdf: urdf::exportURDF failed");
  restorePrecision(doc->RootElement(), *model);
  TiXmlComment comment(note.str().c_str());
  doc->InsertBeforeChild(doc->RootElement(), comment);
  doc->InsertBeforeChild(doc->FirstChild(), TiXmlDeclaration("1.0", "utf-8", ""));
  TiXmlPrinter printer;
  printer.SetIndent("  ");
  doc->Accept(&printer);
  return printer.Str();
}

}  // namespace calibration
}  // namespace robobim
