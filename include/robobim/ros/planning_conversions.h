// Planning core <-> messages: paths, trajectories, plan_path responses,
// the planner's status and rviz markers of a plan (library
// robobim_ros_planning: robobim_ros + robobim_planning).
#pragma once

#include "robobim/PlanPath.h"
#include "robobim/PlannerStatus.h"
#include "robobim/Trajectory.h"
#include "robobim/planning/navigator.h"
#include "robobim/planning/planner.h"

#include <diagnostic_updater/DiagnosticStatusWrapper.h>
#include <nav_msgs/Path.h>
#include <ros/time.h>
#include <visualization_msgs/MarkerArray.h>

#include <Eigen/Core>
#include <string>
#include <vector>

namespace robobim {
namespace ros_adapter {

nav_msgs::Path toPathMsg(const planning::Path& path, const std::string& frame, const ros::Time& stamp);
robobim::Trajectory toMsg(const planning::Trajectory& trajectory, const std::string& frame, const ros::Time& stamp);
// The whole plan_path response of a result (status, figures, path, trajectory).
void toResponse(const planning::PlanResult& result, const std::string& frame, const ros::Time& stamp,
                robobim::PlanPath::Response* response);
robobim::PlannerStatus toMsg(const planning::NavigatorStatus& status, const std::string& frame,
                             const ros::Time& stamp);
// Diagnostics of the navigator: the summary (waiting for a map, tracking or
// the last plan failed, else the tracker's state) and its counters.
void toDiagnostics(const planning::NavigatorStatus& status, bool has_map,
                   diagnostic_updater::DiagnosticStatusWrapper* stat);

// The RRT* tree (grey), its path (blue), the lattice expansions (orange),
// the final path (green forward, red reverse) and the footprint polygon
// (base_link) at the goal (magenta); empty ones as DELETE.
visualization_msgs::MarkerArray planMarkers(const planning::PlanResult& result,
                                            const std::vector<Eigen::Vector2d>& footprint,
                                            const std::string& frame, const ros::Time& stamp);

}  // namespace ros_adapter
}  // namespace robobim
