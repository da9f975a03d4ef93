#include "robobim/ros/planning_conversions.h"

#include "robobim/ros/conversions.h"

#include <cmath>

namespace robobim {
namespace ros_adapter {

namespace {

std_msgs::ColorRGBA rgba(float r, float g, float b, float a = 1.f) {
  std_msgs::ColorRGBA c;
  c.r = r;
  c.g = g;
  c.b = b;
  c.a = a;
  return c;
}

geometry_msgs::Point point(double x, double y, double z) {
  geometry_msgs::Point p;
  p.x = x;
  p.y = y;
  p.z = z;
  return p;
}

}  // namespace

nav_msgs::Path toPathMsg(const planning::Path& path, const std::string& frame, const ros::Time& stamp) {
  nav_msgs::Path m;
  m.header.frame_id = frame;
  m.header.stamp = stamp;
  m.poses.reserve(path.size());
  for (const auto& p : path) {
    geometry_msgs::PoseStamped ps;
    ps.header = m.header;
    ps.pose = toPoseMsg(p.pose);
    m.poses.push_back(ps);
  }
  return m;
}

robobim::Trajectory toMsg(const planning::Trajectory& t, const std::string& frame, const ros::Time& stamp) {
  robobim::Trajectory m;
  m.header.frame_id = frame;
  m.header.stamp = stamp;
  m.points.reserve(t.points.size());
  for (const auto& p : t.points) {
    robobim::TrajectoryPoint q;
    q.time_from_start = p.t;
    q.s = p.s;
    q.x = p.pose.x;
    q.y = p.pose.y;
    q.yaw = p.pose.yaw;
    q.velocity = p.v;
    q.acceleration = p.a;
    q.curvature = p.curvature;
    m.points.push_back(q);
  }
  return m;
}

void toResponse(const planning::PlanResult& r, const std::string& frame, const ros::Time& stamp,
                robobim::PlanPath::Response* res) {
  res->status = static_cast<uint8_t>(r.status);
  res->status_name = planning::toString(r.status);
  res->message = r.message;
  res->planning_time = r.planning_seconds;
  res->length = r.length;
  res->cusps = r.cusps;
  res->min_turning_radius = std::isfinite(r.min_turning_radius) ? r.min_turning_radius : 0.0;
  res->source = r.details.source;
  res->path = toPathMsg(r.path, frame, stamp);
  res->trajectory = toMsg(r.trajectory, frame, stamp);
}

robobim::PlannerStatus toMsg(const planning::NavigatorStatus& s, const std::string& frame, const ros::Time& stamp) {
  robobim::PlannerStatus m;
  m.header.stamp = stamp;
  m.header.frame_id = frame;
  m.state = s.state;
  m.message = s.message;
  m.have_goal = s.have_goal;
  m.goal_x = s.goal.x;
  m.goal_y = s.goal.y;
  m.goal_yaw = s.goal.yaw;
  m.cross_track_error = s.last_command.cross_track_error;
  m.heading_error = s.last_command.heading_error;
  m.remaining = s.last_command.remaining;
  m.goals_reached = s.goals_reached;
  m.plans = s.plans;
  m.plan_failures = s.plan_failures;
  m.tracking_failures = s.tracking_failures;
  m.replans = s.replans;
  return m;
}

void toDiagnostics(const planning::NavigatorStatus& s, bool has_map, diagnostic_updater::DiagnosticStatusWrapper* stat) {
  using diagnostic_msgs::DiagnosticStatus;
  if (!has_map)
    stat->summary(DiagnosticStatus::WARN, "waiting for a map");
  else if (s.last_command.state == planning::TrackerState::Failed)
    stat->summary(DiagnosticStatus::WARN, "tracking failed: " + s.last_command.message);
  else if (s.last_plan_status != "ok" && s.last_plan_status != "none")
    stat->summary(DiagnosticStatus::WARN, "last plan: " + s.last_plan_status);
  else
    stat->summary(DiagnosticStatus::OK, planning::toString(s.tracker));
  stat->add("plans", s.plans);
  stat->add("plan failures", s.plan_failures);
  stat->add("last plan", s.last_plan_status + ": " + s.last_plan_message);
  stat->add("last plan [ms]", s.last_plan_ms);
  stat->add("tracker", planning::toString(s.tracker));
  stat->add("cross-track error [m]", s.last_command.cross_track_error);
  stat->add("heading error [rad]", s.last_command.heading_error);
  stat->add("remaining [m]", s.last_command.remaining);
  stat->add("replans for this goal", s.replans);
  stat->add("goals reached", s.goals_reached);
  stat->add("tracking failures", s.tracking_failures);
}

visualization_msgs::MarkerArray planMarkers(const planning::PlanResult& r, const std::vector<Eigen::Vector2d>& poly,
                                            const std::string& frame, const ros::Time& stamp) {
  using visualization_msgs::Marker;
  auto base = [&](const std::string& ns, int type, double scale) {
    Marker m;
    m.header.frame_id = frame;
    m.header.stamp = stamp;
    m.ns = ns;
    m.id = 0;
    m.type = type;
    m.action = Marker::ADD;
    m.pose.orientation.w = 1;
    m.scale.x = m.scale.y = m.scale.z = scale;
    m.color = rgba(1, 1, 1);
    return m;
  };
  auto tree = base("rrt_tree", Marker::LINE_LIST, 0.01);
  tree.color = rgba(0.6f, 0.6f, 0.6f, 0.7f);
  for (const auto& edge : r.details.tree_edges)
    for (size_t k = 1; k < edge.size() && tree.points.size() < 200000; ++k) {
      tree.points.push_back(point(edge[k - 1].x, edge[k - 1].y, 0.01));
      tree.points.push_back(point(edge[k].x, edge[k].y, 0.01));
    }
  auto rrt = base("rrt_path", Marker::LINE_STRIP, 0.03);
  rrt.color = rgba(0.1f, 0.4f, 1.0f, 0.8f);
  for (const auto& p : r.details.rrt_path) rrt.points.push_back(point(p.x, p.y, 0.03));
  auto lattice = base("lattice_search", Marker::POINTS, 0.03);
  lattice.color = rgba(1.0f, 0.6f, 0.0f, 0.6f);
  for (size_t k = 0; k < r.details.lattice_expanded.size() && k < 50000; ++k)
    lattice.points.push_back(point(r.details.lattice_expanded[k].x, r.details.lattice_expanded[k].y, 0.015));
  auto path = base("path", Marker::LINE_STRIP, 0.05);
  for (const auto& p : r.path) {
    path.points.push_back(point(p.pose.x, p.pose.y, 0.05));
    path.colors.push_back(p.direction > 0 ? rgba(0.1f, 0.8f, 0.1f) : rgba(0.9f, 0.1f, 0.1f));
  }
  auto fp = base("goal_footprint", Marker::LINE_STRIP, 0.02);
  fp.color = rgba(0.9f, 0.1f, 0.9f);
  if (!r.path.empty() && !poly.empty()) {
    const Pose2 g = r.path.back().pose;
    const double c = std::cos(g.yaw), s = std::sin(g.yaw);
    for (size_t k = 0; k <= poly.size(); ++k) {
      const auto& v = poly[k % poly.size()];
      fp.points.push_back(point(g.x + c * v.x() - s * v.y(), g.y + s * v.x() + c * v.y(), 0.05));
    }
  }
  visualization_msgs::MarkerArray out;
  for (auto* m : {&tree, &rrt, &lattice, &path, &fp}) {
    if (m->points.size() < 2 && m->type != Marker::POINTS) m->action = Marker::DELETE;
    out.markers.push_back(*m);
  }
  return out;
}

}  // namespace ros_adapter
}  // namespace robobim
