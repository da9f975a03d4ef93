#include "robobim/planning/planner.h"

#include <ompl/base/ProblemDefinition.h>
#include <ompl/util/Console.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <sstream>

#include "robobim/common/robot_model.h"
#include "robobim/planning/guide.h"
#include "ompl_planner.h"

namespace robobim {
namespace planning {

namespace ob = ompl::base;
using Clock = std::chrono::steady_clock;

const char* toString(PlanStatus s) {
  switch (s) {
    case PlanStatus::Success: return "ok";
    case PlanStatus::InvalidRequest: return "invalid_request";
    case PlanStatus::NoFreeSpace: return "no_free_space";
    case PlanStatus::StartInCollision: return "start_in_collision";
    case PlanStatus::GoalInCollision: return "goal_in_collision";
    case PlanStatus::Unreachable: return "unreachable";
    case PlanStatus::NoPathFound: return "no_path_found";
  }
  return "unknown";
}

namespace {

struct OptionRef {
  const char* name;
  enum Kind { Double, Bool, Int, Unsigned, Size } kind;
  size_t offset;  // into PlannerOptions
};

#define ROBOBIM_OPT(name, kind, member) {name, OptionRef::kind, offsetof(PlannerOptions, member)}
const OptionRef kOptions[] = {
    ROBOBIM_OPT("turning_radius_margin", Double, turning_radius_margin),
    ROBOBIM_OPT("allow_reverse", Bool, allow_reverse),
    ROBOBIM_OPT("collision.unknown_is_obstacle", Bool, collision.unknown_is_obstacle),
    ROBOBIM_OPT("collision.occupied_threshold", Int, collision.occupied_threshold),
    ROBOBIM_OPT("collision.margin", Double, collision.margin),
    ROBOBIM_OPT("rrt.goal_bias", Double, rrt.goal_bias),
    ROBOBIM_OPT("rrt.guide_bias", Double, rrt.guide_bias),
    ROBOBIM_OPT("rrt.guide_sigma", Double, rrt.guide_sigma),
    ROBOBIM_OPT("rrt.guide_yaw_sigma", Double, rrt.guide_yaw_sigma),
    ROBOBIM_OPT("rrt.max_extension", Double, rrt.max_extension),
    ROBOBIM_OPT("rrt.min_near_radius", Double, rrt.min_near_radius),
    ROBOBIM_OPT("rrt.max_near_radius", Double, rrt.max_near_radius),
    ROBOBIM_OPT("rrt.max_near", Int, rrt.max_near),
    ROBOBIM_OPT("rrt.goal_connect_radius", Double, rrt.goal_connect_radius),
    ROBOBIM_OPT("rrt.informed", Bool, rrt.informed),
    ROBOBIM_OPT("rrt.refine_factor", Double, rrt.refine_factor),
    ROBOBIM_OPT("rrt.min_refine_time", Double, rrt.min_refine_time),
    ROBOBIM_OPT("rrt.anytime", Bool, rrt.anytime),
    ROBOBIM_OPT("rrt.use_lattice", Bool, rrt.use_lattice),
    ROBOBIM_OPT("rrt.smooth", Bool, rrt.smooth),
    ROBOBIM_OPT("rrt.guide_fallback_fraction", Double, rrt.guide_fallback_fraction),
    ROBOBIM_OPT("rrt.lattice_time_fraction", Double, rrt.lattice_time_fraction),
    ROBOBIM_OPT("rrt.seed", Unsigned, rrt.seed),
    ROBOBIM_OPT("lattice.straight_short", Double, lattice.straight_short),
    ROBOBIM_OPT("lattice.straight_long", Double, lattice.straight_long),
    ROBOBIM_OPT("lattice.reverse_penalty", Double, lattice_search.reverse_penalty),
    ROBOBIM_OPT("lattice.cusp_penalty", Double, lattice_search.cusp_penalty),
    ROBOBIM_OPT("lattice.turn_penalty", Double, lattice_search.turn_penalty),
    ROBOBIM_OPT("lattice.heuristic_weight", Double, lattice_search.heuristic_weight),
    ROBOBIM_OPT("lattice.corridor_radius", Double, lattice_search.corridor_radius),
    ROBOBIM_OPT("lattice.analytic_radius", Double, lattice_search.analytic_radius),
    ROBOBIM_OPT("lattice.analytic_every", Int, lattice_search.analytic_every),
    ROBOBIM_OPT("lattice.steering_heuristic_radius", Double, lattice_search.steering_heuristic_radius),
    ROBOBIM_OPT("lattice.accept_tolerance", Double, lattice_search.accept_tolerance),
    ROBOBIM_OPT("lattice.max_expansions", Size, lattice_search.max_expansions),
    ROBOBIM_OPT("limits.max_lateral_acceleration", Double, limits.max_lateral_acceleration),
    ROBOBIM_OPT("limits.steering_transition", Double, limits.steering_transition),
    ROBOBIM_OPT("limits.speed_scale", Double, limits.speed_scale),
};
#undef ROBOBIM_OPT

}  // namespace

void setPlannerOption(PlannerOptions& options, const std::string& name, const std::string& value) {
  for (const auto& o : kOptions) {
    if (name != o.name) continue;
    char* base = reinterpret_cast<char*>(&options) + o.offset;
    char* end = nullptr;
    errno = 0;
    switch (o.kind) {
      case OptionRef::Bool:
        if (value == "true" || value == "1") *reinterpret_cast<bool*>(base) = true;
        else if (value == "false" || value == "0") *reinterpret_cast<bool*>(base) = false;
        else throw std::invalid_argument("planner option '" + name + "' needs true or false");
        return;
      case OptionRef::Double: {
        const double v = std::strtod(value.c_str(), &end);
        if (value.empty() || *end || !std::isfinite(v))
          throw std::invalid_argument("planner option '" + name + "' needs a number");
        *reinterpret_cast<double*>(base) = v;
        return;
      }
      default: {
        const long long v = std::strtoll(value.c_str(), &end, 10);
        if (value.empty() || *end || errno || v < 0)
          throw std::invalid_argument("planner option '" + name + "' needs an integer >= 0");
        if (o.kind == OptionRef::Int) *reinterpret_cast<int*>(base) = static_cast<int>(v);
        else if (o.kind == OptionRef::Unsigned) *reinterpret_cast<unsigned*>(base) = static_cast<unsigned>(v);
        else *reinterpret_cast<size_t*>(base) = static_cast<size_t>(v);
        return;
      }
    }
  }
  throw std::invalid_argument("unknown planner option '" + name + "'");
}

namespace {

void setOptionsUnder(PlannerOptions& options, const YAML::Node& node, const std::string& prefix,
                     std::vector<std::string>* problems) {
  if (node.IsMap()) {
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      setOptionsUnder(options, kv.second, prefix.empty() ? key : prefix + "." + key, problems);
    }
  } else if (node.IsScalar()) {
    try {
      setPlannerOption(options, prefix, node.Scalar());
    } catch (const std::invalid_argument& e) {
      problems->push_back(e.what());
    }
  } else {
    problems->push_back("planner option '" + prefix + "': unsupported value type");
  }
}

}  // namespace

std::vector<std::string> setPlannerOptions(PlannerOptions& options, const YAML::Node& tree) {
  std::vector<std::string> problems;
  if (tree.IsDefined() && !tree.IsNull()) setOptionsUnder(options, tree, "", &problems);
  return problems;
}

std::vector<std::string> plannerOptionNames() {
  std::vector<std::string> out;
  for (const auto& o : kOptions) out.push_back(o.name);
  return out;
}

// Everything derived from one map; replaced as a whole by setMap() so that
// plans running in other threads keep a consistent view.
struct MapContext {
  std::shared_ptr<CollisionChecker> checker;
  std::shared_ptr<FreeSpaceIndex> free_space;
  std::shared_ptr<StateLattice> lattice;
  double lattice_resolution = 0;
  ob::SpaceInformationPtr si_reverse, si_forward;
};

struct PathPlanner::Impl {
  Footprint footprint;
  ChassisParams chassis;
  PlannerOptions options;
  double r_min = 1, r_plan = 1;
  mutable std::mutex mutex;  // guards ctx and options.limits
  std::shared_ptr<const MapContext> ctx;
  std::shared_ptr<const MapContext> context() const {
    std::lock_guard<std::mutex> lock(mutex);
    return ctx;
  }

  void init(const Footprint& fp, const ChassisParams& c, const PlannerOptions& o) {
    footprint = fp;
    chassis = c;
    options = o;
    if (!(c.wheelbase > 0) || !(c.max_steering_angle > 0))
      throw std::invalid_argument("chassis wheelbase and max_steering_angle must be > 0");
    if (!(o.turning_radius_margin >= 0))
      throw std::invalid_argument("turning_radius_margin must be >= 0");
    r_min = c.minTurningRadius();
    r_plan = r_min * (1.0 + o.turning_radius_margin);
    TrajectoryLimits l = TrajectoryLimits::fromChassis(c);
    l.max_lateral_acceleration = o.limits.max_lateral_acceleration;
    l.steering_transition = o.limits.steering_transition;
    l.speed_scale = o.limits.speed_scale;
    options.limits = l;
    // OMPL logs its informational messages to stdout; keep it for warnings.
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  }
};

PathPlanner::PathPlanner(const RobotModel& model, const PlannerOptions& options) : impl_(new Impl) {
  impl_->init(Footprint::fromRobotModel(model), model.chassis(), options);
}

PathPlanner::PathPlanner(const Footprint& footprint, const ChassisParams& chassis,
                         const PlannerOptions& options)
    : impl_(new Impl) {
  impl_->init(footprint, chassis, options);
}

PathPlanner::~PathPlanner() = default;

void PathPlanner::setMap(const OccupancyGrid2D& grid) {
  Impl& m = *impl_;
  const auto old = m.context();
  auto ctx = std::make_shared<MapContext>();
  ctx->checker = std::make_shared<CollisionChecker>(grid, m.footprint, m.options.collision);
  ctx->free_space = std::make_shared<FreeSpaceIndex>(ctx->checker);
  if (old && old->lattice && std::abs(old->lattice_resolution - grid.resolution) < 1e-12) {
    ctx->lattice = old->lattice;
  } else {
    // Primitives follow the map's resolution and the robot's turning radius,
    // so they can never mismatch the map.
    LatticeOptions lo = m.options.lattice;
    lo.resolution = grid.resolution;
    lo.turning_radius = m.r_plan;
    lo.allow_reverse = true;
    auto lattice = std::make_shared<StateLattice>(lo);
    lattice->bindFootprint(*ctx->checker);
    ctx->lattice = lattice;
  }
  ctx->lattice_resolution = grid.resolution;
  ctx->si_reverse = makeSpaceInformation(ctx->checker, m.r_plan, true);
  ctx->si_forward = makeSpaceInformation(ctx->checker, m.r_plan, false);
  std::lock_guard<std::mutex> lock(m.mutex);
  m.ctx = ctx;
}

bool PathPlanner::hasMap() const { return impl_->context() != nullptr; }

PlanResult PathPlanner::plan(const PlanRequest& req) const {
  const auto t0 = Clock::now();
  const Impl& m = *impl_;
  const auto ctx = m.context();
  PlanResult out;
  auto done = [&](PlanStatus s, const std::string& msg) {
    out.status = s;
    out.message = msg;
    out.planning_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return out;
  };
  auto finite = [](const Pose2& p) {
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw);
  };
  if (!ctx) return done(PlanStatus::InvalidRequest, "no map received yet");
  if (!finite(req.start) || !finite(req.goal))
    return done(PlanStatus::InvalidRequest, "start or goal is not finite");
  if (!(req.budget > 0) || !std::isfinite(req.budget))
    return done(PlanStatus::InvalidRequest, "time budget must be > 0 s");
  const CollisionChecker& cc = *ctx->checker;
  if (!cc.hasFreeSpace())
    return done(PlanStatus::NoFreeSpace, "the footprint fits nowhere in the map");
  auto describe = [&](const Pose2& p, const char* what) {
    std::ostringstream os;
    const Eigen::Vector2i cell = cc.cellOf(p);
    os << what << " (" << p.x << ", " << p.y << ", " << p.yaw << ")";
    if (!cc.grid().inside(cell.x(), cell.y())) os << " is outside the map";
    else if (cc.isFreeExact(p, false))
      os << " is within the " << cc.options().margin << " m safety margin of an obstacle";
    else os << ": the footprint overlaps an obstacle";
    return os.str();
  };
  if (!cc.isFree(req.start)) return done(PlanStatus::StartInCollision, describe(req.start, "start"));
  if (!cc.isFree(req.goal)) return done(PlanStatus::GoalInCollision, describe(req.goal, "goal"));

  const bool reverse = m.options.allow_reverse && req.allow_reverse;
  const ob::SpaceInformationPtr& si = reverse ? ctx->si_reverse : ctx->si_forward;
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::State* s = si->allocState();
  ob::State* g = si->allocState();
  setPose(s, req.start);
  setPose(g, req.goal);
  pdef->setStartAndGoalStates(s, g);
  si->freeState(s);
  si->freeState(g);
  RrtStarOptions ro = m.options.rrt;
  ro.record_tree = ro.record_tree || req.record_debug;
  auto planner = std::make_shared<RrtStarLattice>(si, ctx->checker, ctx->free_space, ctx->lattice,
                                                  m.r_plan, reverse, ro, m.options.lattice_search);
  planner->setProblemDefinition(pdef);
  planner->setup();
  const auto deadline =
      t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(req.budget));
  planner->setDeadline(deadline);
  const ob::PlannerStatus st =
      planner->solve(ob::PlannerTerminationCondition([deadline] { return Clock::now() >= deadline; }));
  out.details = planner->outcome();
  if (st != ob::PlannerStatus::EXACT_SOLUTION || !out.details.solved) {
    if (out.details.disconnected)
      return done(PlanStatus::Unreachable, "goal unreachable: " + out.details.failure);
    return done(PlanStatus::NoPathFound,
                out.details.failure.empty() ? std::string("no path found") : out.details.failure);
  }
  out.path = out.details.path;
  out.length = pathLength(out.path);
  out.cusps = countCusps(out.path);
  double kmax = 0;
  for (const auto& p : out.path) kmax = std::max(kmax, std::abs(p.curvature));
  out.min_turning_radius = kmax > 0 ? 1.0 / kmax : std::numeric_limits<double>::infinity();
  out.trajectory = parametrize(out.path);
  std::ostringstream os;
  os << "path of " << out.length << " m with " << out.cusps << " cusps from "
     << out.details.source;
  return done(PlanStatus::Success, os.str());
}

Trajectory PathPlanner::parametrize(const Path& path) const {
  TrajectoryLimits limits;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    limits = impl_->options.limits;
  }
  return timeParametrize(path, limits);
}

long PathPlanner::firstBlocked(const Path& path, size_t from) const {
  const auto ctx = impl_->context();
  if (!ctx) return -1;
  for (size_t k = from; k < path.size(); ++k)
    if (!ctx->checker->isFreeExact(path[k].pose, false)) return static_cast<long>(k);
  return -1;
}

const PlannerOptions& PathPlanner::options() const { return impl_->options; }
TrajectoryLimits PathPlanner::trajectoryLimits() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->options.limits;
}
void PathPlanner::setTrajectoryLimits(const TrajectoryLimits& l) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->options.limits = l;
}
double PathPlanner::turningRadius() const { return impl_->r_plan; }
double PathPlanner::minTurningRadius() const { return impl_->r_min; }
const Footprint& PathPlanner::footprint() const { return impl_->footprint; }
std::shared_ptr<const CollisionChecker> PathPlanner::checker() const {
  const auto ctx = impl_->context();
  return ctx ? ctx->checker : nullptr;
}

}  // namespace planning
}  // namespace robobim
