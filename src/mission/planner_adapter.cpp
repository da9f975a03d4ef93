#include "robobim/mission/planner_adapter.h"

#include "robobim/planning/planner.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace robobim {
namespace mission {

PathPlannerAdapter::PathPlannerAdapter(std::shared_ptr<planning::PathPlanner> planner, double budget,
                                       bool allow_reverse)
    : planner_(std::move(planner)), budget_(budget), allow_reverse_(allow_reverse) {
  if (!planner_) throw std::invalid_argument("PathPlannerAdapter: no planner");
  if (!(budget > 0)) throw std::invalid_argument("PathPlannerAdapter: budget must be > 0");
}

void PathPlannerAdapter::setMap(const OccupancyGrid2D& grid) { planner_->setMap(grid); }

bool PathPlannerAdapter::isFree(const Pose2& pose) const {
  const auto checker = planner_->checker();
  return checker && checker->isFree(pose);
}

PlanAttempt PathPlannerAdapter::plan(const Pose2& start, const Pose2& goal) {
  planning::PlanRequest req;
  req.start = start;
  req.goal = goal;
  req.budget = budget_;
  req.allow_reverse = allow_reverse_;
  auto r = std::make_shared<planning::PlanResult>(planner_->plan(req));
  PlanAttempt a;
  a.ok = r->status == planning::PlanStatus::Success;
  a.status = planning::toString(r->status);
  a.message = r->message;
  a.length = r->length;
  a.cusps = r->cusps;
  a.path.reserve(r->path.size());
  for (const auto& p : r->path) a.path.push_back(p.pose);
  a.native = r;
  return a;
}

double robotRadiusFromFootprint(const std::vector<Eigen::Vector2d>& polygon, double margin) {
  if (polygon.empty()) throw std::invalid_argument("robotRadiusFromFootprint: empty footprint");
  double ymax = 0;
  for (const auto& p : polygon) ymax = std::max(ymax, std::abs(p.y()));
  return ymax + margin;
}

}  // namespace mission
}  // namespace robobim
