#include "ompl_planner.h"

#include <ompl/base/PlannerData.h>
#include <ompl/base/goals/GoalSampleableRegion.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/spaces/DubinsStateSpace.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>
#include <ompl/geometric/PathGeometric.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <unordered_map>

namespace robobim {
namespace planning {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using Clock = std::chrono::steady_clock;

Pose2 poseOf(const ob::State* state) {
  const auto* s = state->as<ob::SE2StateSpace::StateType>();
  return {s->getX(), s->getY(), s->getYaw()};
}

void setPose(ob::State* state, const Pose2& pose) {
  auto* s = state->as<ob::SE2StateSpace::StateType>();
  s->setXY(pose.x, pose.y);
  s->setYaw(pose.yaw);
}

// ------------------------------------------------------------------ checkers

FootprintValidityChecker::FootprintValidityChecker(const ob::SpaceInformationPtr& si,
                                                   std::shared_ptr<const CollisionChecker> checker)
    : ob::StateValidityChecker(si), checker_(std::move(checker)) {
  specs_.clearanceComputationType = ob::StateValidityCheckerSpecs::BOUNDED_APPROXIMATE;
}

bool FootprintValidityChecker::isValid(const ob::State* state) const {
  return checker_->isFree(poseOf(state));
}

double FootprintValidityChecker::clearance(const ob::State* state) const {
  return checker_->clearanceLowerBound(poseOf(state));
}

CurveMotionValidator::CurveMotionValidator(const ob::SpaceInformationPtr& si,
                                           std::shared_ptr<const CollisionChecker> checker,
                                           const SteeringFunction& steering)
    : ob::MotionValidator(si), checker_(std::move(checker)), steering_(steering) {}

bool CurveMotionValidator::checkMotion(const ob::State* s1, const ob::State* s2) const {
  const SteeringPath c = steering_.connect(poseOf(s1), poseOf(s2));
  const bool ok = checker_->isFree(poseOf(s2)) &&
                  checker_->isCurveFree([&c](double s) { return c.at(s); }, c.length(),
                                        1.0 / steering_.turningRadius());
  if (ok) ++valid_;
  else ++invalid_;
  return ok;
}

bool CurveMotionValidator::checkMotion(const ob::State* s1, const ob::State* s2,
                                       std::pair<ob::State*, double>& last_valid) const {
  const SteeringPath c = steering_.connect(poseOf(s1), poseOf(s2));
  const double len = c.length();
  const double free = checker_->freeLength([&c](double s) { return c.at(s); }, len,
                                           1.0 / steering_.turningRadius());
  const bool ok = free >= len && checker_->isFree(poseOf(s2));
  if (!ok) {
    if (last_valid.first) setPose(last_valid.first, c.at(std::min(free, len)));
    last_valid.second = len > 0 ? std::min(free, len) / len : 0.0;
    ++invalid_;
  } else {
    ++valid_;
  }
  return ok;
}

ob::SpaceInformationPtr makeSpaceInformation(std::shared_ptr<const CollisionChecker> checker,
                                             double turning_radius, bool allow_reverse) {
  ob::StateSpacePtr space;
  if (allow_reverse)
    space = std::make_shared<ob::ReedsSheppStateSpace>(turning_radius);
  else
    space = std::make_shared<ob::DubinsStateSpace>(turning_radius, false);
  const OccupancyGrid2D& g = checker->grid();
  double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
  for (double gx : {0.0, g.width * g.resolution})
    for (double gy : {0.0, g.height * g.resolution}) {
      const Pose2 m = checker->toMap(Pose2(gx, gy, 0));
      xmin = std::min(xmin, m.x);
      xmax = std::max(xmax, m.x);
      ymin = std::min(ymin, m.y);
      ymax = std::max(ymax, m.y);
    }
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, xmin);
  bounds.setHigh(0, xmax);
  bounds.setLow(1, ymin);
  bounds.setHigh(1, ymax);
  space->as<ob::SE2StateSpace>()->setBounds(bounds);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker(std::make_shared<FootprintValidityChecker>(si, checker));
  si->setMotionValidator(std::make_shared<CurveMotionValidator>(
      si, checker, SteeringFunction(turning_radius, allow_reverse)));
  si->setup();
  return si;
}

// ---------------------------------------------------------------- the tree

struct RrtStarLattice::Tree {
  struct Node {
    Pose2 pose;
    int parent = -1;
    double cost = 0;
    SteeringPath edge;  // from the parent
    std::vector<int> children;
  };
  explicit Tree(double bucket_size) : bucket(bucket_size) {}
  std::vector<Node> nodes;
  double bucket;
  std::unordered_map<int64_t, std::vector<int>> buckets;
  mutable std::vector<ob::State*> states;  // for getPlannerData

  static int64_t key(int bx, int by) {
    return (static_cast<int64_t>(bx) << 32) ^ static_cast<int64_t>(static_cast<uint32_t>(by));
  }
  int bx(double x) const { return static_cast<int>(std::floor(x / bucket)); }
  int add(const Node& n) {
    nodes.push_back(n);
    const int id = static_cast<int>(nodes.size()) - 1;
    buckets[key(bx(n.pose.x), bx(n.pose.y))].push_back(id);
    if (n.parent >= 0) nodes[n.parent].children.push_back(id);
    return id;
  }
  // Calls f(id) for nodes in buckets overlapping the square of half size r around p.
  template <class F>
  void forEachNear(const Pose2& p, double r, F&& f) const {
    const int x0 = bx(p.x - r), x1 = bx(p.x + r), y0 = bx(p.y - r), y1 = bx(p.y + r);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        auto it = buckets.find(key(x, y));
        if (it == buckets.end()) continue;
        for (int id : it->second) f(id);
      }
  }
  void reparent(int id, int parent, const SteeringPath& edge, double cost) {
    Node& n = nodes[id];
    if (n.parent >= 0) {
      auto& ch = nodes[n.parent].children;
      ch.erase(std::remove(ch.begin(), ch.end(), id), ch.end());
    }
    n.parent = parent;
    n.edge = edge;
    const double delta = cost - n.cost;
    nodes[parent].children.push_back(id);
    std::vector<int> stack = {id};
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      nodes[k].cost += delta;
      for (int c : nodes[k].children) stack.push_back(c);
    }
  }
  void freeStates(const ob::SpaceInformationPtr& si) {
    for (auto* s : states) si->freeState(s);
    states.clear();
  }
};

RrtStarLattice::RrtStarLattice(const ob::SpaceInformationPtr& si,
                               std::shared_ptr<const CollisionChecker> checker,
                               std::shared_ptr<const FreeSpaceIndex> free_space,
                               std::shared_ptr<const StateLattice> lattice, double turning_radius,
                               bool allow_reverse, const RrtStarOptions& options,
                               const LatticeSearchOptions& lattice_options)
    : ob::Planner(si, "RRTstarLattice"),
      checker_(std::move(checker)),
      free_space_(std::move(free_space)),
      lattice_(std::move(lattice)),
      steering_(turning_radius, allow_reverse),
      options_(options),
      lattice_options_(lattice_options) {
  specs_.approximateSolutions = false;
  specs_.optimizingPaths = true;
  specs_.canReportIntermediateSolutions = false;
  lattice_options_.allow_reverse = allow_reverse;
}

RrtStarLattice::~RrtStarLattice() {
  if (tree_) tree_->freeStates(si_);
}

void RrtStarLattice::clear() {
  ob::Planner::clear();
  if (tree_) tree_->freeStates(si_);
  tree_.reset();
  outcome_ = PlannerOutcome();
}

void RrtStarLattice::getPlannerData(ob::PlannerData& data) const {
  ob::Planner::getPlannerData(data);
  if (!tree_) return;
  tree_->freeStates(si_);
  for (const auto& n : tree_->nodes) {
    ob::State* s = si_->allocState();
    setPose(s, n.pose);
    tree_->states.push_back(s);
  }
  for (size_t k = 0; k < tree_->nodes.size(); ++k) {
    const auto& n = tree_->nodes[k];
    if (n.parent < 0)
      data.addStartVertex(ob::PlannerDataVertex(tree_->states[k]));
    else
      data.addEdge(ob::PlannerDataVertex(tree_->states[n.parent]),
                   ob::PlannerDataVertex(tree_->states[k]));
  }
}

namespace {

double edgesCost(const std::vector<SteeringPath>& edges, const LatticeSearchOptions& o) {
  double cost = 0;
  int dir = 0;
  for (const auto& e : edges)
    for (const auto& s : e.segments) {
      if (std::abs(s.length) < 1e-9) continue;
      const int d = s.length > 0 ? 1 : -1;
      if (dir != 0 && d != dir) cost += o.cusp_penalty;
      dir = d;
      cost += std::abs(s.length) * (d < 0 ? o.reverse_penalty : 1.0);
    }
  return cost;
}

}  // namespace

ob::PlannerStatus RrtStarLattice::solve(const ob::PlannerTerminationCondition& ptc) {
  checkValidity();
  const auto t0 = Clock::now();
  const auto deadline =
      has_deadline_ ? deadline_
                    : t0 + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(budget_seconds_));
  const double budget = std::max(1e-3, std::chrono::duration<double>(deadline - t0).count());
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  outcome_ = PlannerOutcome();
  if (tree_) tree_->freeStates(si_);
  tree_.reset(new Tree(1.0));
  Tree& tree = *tree_;

  // Start and goal.
  if (pdef_->getStartStateCount() == 0) {
    outcome_.failure = "no start state";
    return ob::PlannerStatus::INVALID_START;
  }
  const Pose2 start = poseOf(pdef_->getStartState(0));
  Pose2 goal;
  const ob::GoalPtr& g = pdef_->getGoal();
  if (auto* gs = dynamic_cast<ob::GoalState*>(g.get())) {
    goal = poseOf(gs->getState());
  } else if (auto* gr = dynamic_cast<ob::GoalSampleableRegion*>(g.get())) {
    ob::State* s = si_->allocState();
    gr->sampleGoal(s);
    goal = poseOf(s);
    si_->freeState(s);
  } else {
    outcome_.failure = "goal is not a state or a sampleable region";
    return ob::PlannerStatus::UNRECOGNIZED_GOAL_TYPE;
  }
  if (!checker_->isFree(start)) {
    outcome_.failure = "start in collision";
    return ob::PlannerStatus::INVALID_START;
  }
  if (!checker_->isFree(goal)) {
    outcome_.failure = "goal in collision";
    return ob::PlannerStatus::INVALID_GOAL;
  }

  const double kmax = 1.0 / steering_.turningRadius();
  auto curveFree = [&](const SteeringPath& c) {
    return checker_->isCurveFree([&c](double s) { return c.at(s); }, c.length(), kmax);
  };
  CentreGuide guide;
  if (free_space_) {
    guide = free_space_->guide(start, goal);
    if (!guide.connected) {
      outcome_.disconnected = true;
      outcome_.failure = "no collision-free corridor joins start and goal";
      outcome_.total_seconds = elapsed();
      return ob::PlannerStatus::ABORT;
    }
  }

  std::mt19937 rng(options_.seed ? options_.seed : std::random_device{}());
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double res = checker_->grid().resolution;
  const bool reverse = steering_.allowsReverse();
  ob::StateSamplerPtr fallback_sampler = si_->allocStateSampler();
  ob::State* scratch = si_->allocState();

  double best = std::numeric_limits<double>::infinity();
  auto inInformedSet = [&](const Pose2& p) {
    if (!options_.informed || !std::isfinite(best)) return true;
    return std::hypot(p.x - start.x, p.y - start.y) + std::hypot(goal.x - p.x, goal.y - p.y) <= best;
  };
  const double free_area = free_space_ ? free_space_->freeArea() : 1.0;
  auto sampleUniform = [&]() -> Pose2 {
    for (int attempt = 0; attempt < 50; ++attempt) {
      Pose2 p;
      // Inside the informed ellipse when that is smaller than the free space.
      const double c = best, d = std::hypot(goal.x - start.x, goal.y - start.y);
      const bool ellipse = options_.informed && std::isfinite(c) && c > d &&
                           M_PI * 0.25 * c * std::sqrt(c * c - d * d) < free_area;
      if (ellipse) {
        const double a = 0.5 * c, b = 0.5 * std::sqrt(c * c - d * d);
        const double r = std::sqrt(uni(rng)), phi = 2 * M_PI * uni(rng);
        const double ex = a * r * std::cos(phi), ey = b * r * std::sin(phi);
        const double th = std::atan2(goal.y - start.y, goal.x - start.x);
        p.x = 0.5 * (start.x + goal.x) + std::cos(th) * ex - std::sin(th) * ey;
        p.y = 0.5 * (start.y + goal.y) + std::sin(th) * ex + std::cos(th) * ey;
        p.yaw = wrapAngle(2 * M_PI * uni(rng));
        if (free_space_) {
          const Eigen::Vector2d cen = free_space_->centreOf(p);
          const Eigen::Vector2i cell = checker_->cellOf(Pose2(cen.x(), cen.y(), 0));
          if (!free_space_->centreFeasible(cell.x(), cell.y())) continue;
        }
        return p;
      }
      if (free_space_ && !free_space_->cells().empty()) {
        const auto& cells = free_space_->cells();
        const int32_t cell = cells[std::min(cells.size() - 1, size_t(uni(rng) * cells.size()))];
        const int w = checker_->grid().width;
        const Pose2 cm = checker_->toMap(Pose2((cell % w + uni(rng)) * res, (cell / w + uni(rng)) * res, 0));
        p = free_space_->baseFromCentre(Eigen::Vector2d(cm.x, cm.y), wrapAngle(2 * M_PI * uni(rng)));
      } else {
        fallback_sampler->sampleUniform(scratch);
        p = poseOf(scratch);
      }
      if (inInformedSet(p)) return p;
    }
    return goal;
  };
  auto sampleGuided = [&]() -> Pose2 {
    const size_t k = std::min(guide.points.size() - 1, size_t(uni(rng) * guide.points.size()));
    const Eigen::Vector2d c = guide.points[k] + options_.guide_sigma * Eigen::Vector2d(normal(rng), normal(rng));
    double yaw = guide.tangent[k] + options_.guide_yaw_sigma * normal(rng);
    if (reverse && uni(rng) < 0.25) yaw += M_PI;
    return free_space_->baseFromCentre(c, wrapAngle(yaw));
  };

  // Steering distance from a to b (Dubins is not symmetric).
  auto connect = [&](const Pose2& a, const Pose2& b) { return steering_.connect(a, b); };
  auto euclid = [](const Pose2& a, const Pose2& b) { return std::hypot(a.x - b.x, a.y - b.y); };
  // Any steering curve is at least as long as the straight line and as the
  // arc that turns to the new heading. OMPL's Reeds-Shepp takes ~10 us, so
  // most comparisons are settled by this bound.
  const double rho = steering_.turningRadius();
  auto lowerBound = [&](const Pose2& a, const Pose2& b) {
    return std::max(euclid(a, b), rho * std::abs(wrapAngle(b.yaw - a.yaw)));
  };

  // Nearest node by steering distance. Rings of buckets outwards; within a
  // ring the candidates are tried in order of their lower bound, and the
  // search stops when no node can beat the best exact distance. A sample far
  // from the tree (farther than twice the extension step) goes to the node
  // with the smallest lower bound: the step is truncated anyway.
  std::vector<std::pair<double, int>> ring_candidates;
  auto nearest = [&](const Pose2& p) {
    int best_id = 0;
    double best_d = std::numeric_limits<double>::infinity();
    double best_lb = std::numeric_limits<double>::infinity();
    int best_lb_id = 0;
    const int cx = tree.bx(p.x), cy = tree.bx(p.y);
    const double far = 2.0 * options_.max_extension;
    const int max_ring = 2 + static_cast<int>(
        2.0 * std::max(checker_->grid().width, checker_->grid().height) * res / tree.bucket);
    for (int ring = 0; ring <= max_ring; ++ring) {
      const double ring_min = (ring - 1) * tree.bucket;  // closest a node in this ring can be
      if (ring_min > best_d) break;
      if (!std::isfinite(best_d) && std::isfinite(best_lb) && ring_min > best_lb) break;
      ring_candidates.clear();
      for (int y = cy - ring; y <= cy + ring; ++y)
        for (int x = cx - ring; x <= cx + ring; ++x) {
          if (std::max(std::abs(x - cx), std::abs(y - cy)) != ring) continue;
          auto it = tree.buckets.find(Tree::key(x, y));
          if (it == tree.buckets.end()) continue;
          for (int id : it->second) ring_candidates.emplace_back(lowerBound(tree.nodes[id].pose, p), id);
        }
      std::sort(ring_candidates.begin(), ring_candidates.end());
      for (const auto& [lb, id] : ring_candidates) {
        if (lb < best_lb) {
          best_lb = lb;
          best_lb_id = id;
        }
        if (lb >= best_d) break;
        if (lb > far) continue;
        const double d = steering_.distance(tree.nodes[id].pose, p);
        if (d < best_d) {
          best_d = d;
          best_id = id;
        }
      }
    }
    return std::isfinite(best_d) ? best_id : best_lb_id;
  };

  tree.add({start, -1, 0.0, SteeringPath(), {}});
  int goal_id = -1;
  bool guide_fallback_tried = false;
  const double gamma = 2.0 * std::cbrt(4.0 / 3.0) *
                       std::cbrt(free_area * 2.0 * M_PI * steering_.turningRadius() / (4.0 / 3.0 * M_PI));

  auto finishWith = [&](const std::vector<Pose2>& keys, const std::vector<SteeringPath>& edges,
                        const std::string& source) {
    SmoothedPath sm;
    const auto ts = Clock::now();
    if (options_.smooth) {
      sm = shortcutPath(keys, edges, steering_, *checker_, options_.path_step, deadline);
    } else {
      sm.key_poses = keys;
      sm.edges = edges;
      for (size_t k = 0; k < edges.size(); ++k) edges[k].sample(options_.path_step, sm.path, k > 0);
    }
    outcome_.smoothing_seconds = std::chrono::duration<double>(Clock::now() - ts).count();
    outcome_.solved = true;
    outcome_.source = source;
    outcome_.path = sm.path;
    outcome_.key_poses = sm.key_poses;
    outcome_.edges = sm.edges;
    outcome_.cost = edgesCost(sm.edges, lattice_options_);
    auto path = std::make_shared<og::PathGeometric>(si_);
    for (const auto& p : sm.path) {
      setPose(scratch, p.pose);
      path->append(scratch);
    }
    pdef_->addSolutionPath(path, false, 0.0, getName());
  };
  auto tryGuideLattice = [&]() {
    guide_fallback_tried = true;
    if (!lattice_ || guide.points.empty()) return false;
    std::vector<Pose2> g;
    for (size_t k = 0; k < guide.points.size(); k += 4)
      g.push_back(free_space_->baseFromCentre(guide.points[k], guide.tangent[k]));
    LatticePlanner lp(checker_, lattice_, lattice_options_);
    const auto remaining = deadline - Clock::now();
    const auto t_l = Clock::now();
    LatticeResult lr = lp.plan(start, goal, g, Clock::now() + remaining / 2, options_.record_tree);
    outcome_.lattice_seconds += std::chrono::duration<double>(Clock::now() - t_l).count();
    outcome_.lattice_expansions += lr.expansions;
    if (options_.record_tree) outcome_.lattice_expanded = lr.expanded;
    if (!lr.found) {
      outcome_.lattice_failure = lr.failure;
      return false;
    }
    finishWith(lr.key_poses, lr.edges, "lattice_guide");
    return true;
  };

  const double rrt_end = options_.anytime && lattice_ && options_.use_lattice
                             ? (1.0 - options_.lattice_time_fraction) * budget
                             : budget;
  while (!ptc) {
    const double now = elapsed();
    if (now >= rrt_end) break;
    if (goal_id >= 0 && !options_.anytime &&
        now - outcome_.time_to_first >=
            std::max(options_.min_refine_time, options_.refine_factor * outcome_.time_to_first))
      break;
    if (goal_id < 0 && !guide_fallback_tried && !options_.anytime &&
        now >= options_.guide_fallback_fraction * budget) {
      if (tryGuideLattice()) {
        outcome_.tree_size = tree.nodes.size();
        outcome_.rrt_seconds = now;
        outcome_.total_seconds = elapsed();
        si_->freeState(scratch);
        return ob::PlannerStatus::EXACT_SOLUTION;
      }
      continue;
    }
    ++outcome_.iterations;

    // KinematicSample: goal, near the 2D guide path, or uniform (informed).
    Pose2 x_rand;
    const double r = uni(rng);
    if (r < options_.goal_bias && goal_id < 0)
      x_rand = goal;
    else if (r < options_.goal_bias + options_.guide_bias && !guide.points.empty())
      x_rand = sampleGuided();
    else
      x_rand = sampleUniform();
    if (!inInformedSet(x_rand)) continue;

    // Near / Update(Step): steer from the nearest node, at most max_extension.
    const int near_id = nearest(x_rand);
    SteeringPath c = connect(tree.nodes[near_id].pose, x_rand);
    if (c.length() > options_.max_extension) c = c.truncated(options_.max_extension);
    if (c.length() < 0.5 * res) continue;
    const Pose2 x_new = c.end();
    if (!checker_->isFree(x_new) || !curveFree(c)) continue;

    // NearC: neighbours within the shrinking RRT* radius.
    const double n = static_cast<double>(tree.nodes.size());
    const double radius = std::clamp(gamma * std::cbrt(std::log(n + 1) / (n + 1)),
                                     options_.min_near_radius, options_.max_near_radius);
    struct Near {
      int id;
      double lb;            // lower bound of cost(node) + curve length
      bool exact = false;   // to_new computed
      SteeringPath to_new;  // node -> x_new
      double cost = 0;      // cost(node) + length
    };
    std::vector<Near> near;
    tree.forEachNear(x_new, radius, [&](int id) {
      const Pose2& q = tree.nodes[id].pose;
      const double lb = lowerBound(q, x_new);
      if (lb > radius) return;
      near.push_back({id, tree.nodes[id].cost + lb, false, SteeringPath(), 0.0});
    });
    std::sort(near.begin(), near.end(), [](const Near& a, const Near& b) { return a.lb < b.lb; });
    if (static_cast<int>(near.size()) > options_.max_near) near.resize(options_.max_near);

    // FindParentNode: cheapest neighbour with a free curve; curves are only
    // computed while their lower bound can still beat the best so far.
    int parent = near_id;
    SteeringPath parent_edge = c;
    double new_cost = tree.nodes[near_id].cost + c.length();
    {
      std::vector<Near*> exact;
      for (auto& nb : near) {
        if (nb.lb >= new_cost) break;
        if (nb.id == near_id) continue;
        nb.to_new = connect(tree.nodes[nb.id].pose, x_new);
        nb.cost = tree.nodes[nb.id].cost + nb.to_new.length();
        nb.exact = true;
        if (nb.cost < new_cost && nb.to_new.length() <= radius) exact.push_back(&nb);
      }
      std::sort(exact.begin(), exact.end(), [](const Near* a, const Near* b) { return a->cost < b->cost; });
      for (Near* nb : exact) {
        if (nb->cost >= new_cost) break;
        if (curveFree(nb->to_new)) {
          parent = nb->id;
          parent_edge = nb->to_new;
          new_cost = nb->cost;
          break;
        }
      }
    }
    const int new_id = tree.add({x_new, parent, new_cost, parent_edge, {}});

    // reWrite: route neighbours through the new node where that is shorter.
    for (const auto& nb : near) {
      if (nb.id == parent || nb.id == 0) continue;
      const Pose2& q = tree.nodes[nb.id].pose;
      if (new_cost + lowerBound(x_new, q) >= tree.nodes[nb.id].cost - 1e-6) continue;
      SteeringPath e = (reverse && nb.exact) ? nb.to_new.reversed() : connect(x_new, q);
      const double via = new_cost + e.length();
      if (via < tree.nodes[nb.id].cost - 1e-6 && curveFree(e)) tree.reparent(nb.id, new_id, e, via);
    }

    // Join the goal.
    if (euclid(x_new, goal) < options_.goal_connect_radius &&
        (goal_id < 0 || new_cost + lowerBound(x_new, goal) < tree.nodes[goal_id].cost - 1e-6)) {
      const SteeringPath e = connect(x_new, goal);
      const double via = new_cost + e.length();
      if ((goal_id < 0 || via < tree.nodes[goal_id].cost - 1e-6) && curveFree(e)) {
        if (goal_id < 0) {
          goal_id = tree.add({goal, new_id, via, e, {}});
          outcome_.time_to_first = elapsed();
        } else {
          tree.reparent(goal_id, new_id, e, via);
        }
      }
    }
    if (goal_id >= 0) best = tree.nodes[goal_id].cost;
  }
  outcome_.rrt_seconds = elapsed();
  outcome_.tree_size = tree.nodes.size();
  if (options_.record_tree) {
    for (const auto& nd : tree.nodes) {
      if (nd.parent < 0) continue;
      Path pts;
      nd.edge.sample(0.1, pts);
      std::vector<Pose2> line;
      for (const auto& p : pts) line.push_back(p.pose);
      outcome_.tree_edges.push_back(line);
    }
  }

  if (goal_id < 0) {
    const bool ok = !guide_fallback_tried && Clock::now() < deadline && tryGuideLattice();
    outcome_.total_seconds = elapsed();
    si_->freeState(scratch);
    if (ok) return ob::PlannerStatus::EXACT_SOLUTION;
    outcome_.failure = "no path found within the time budget";
    return ob::PlannerStatus::TIMEOUT;
  }

  // The RRT* path.
  std::vector<Pose2> keys;
  std::vector<SteeringPath> edges;
  for (int id = goal_id; id >= 0; id = tree.nodes[id].parent) {
    keys.push_back(tree.nodes[id].pose);
    if (tree.nodes[id].parent >= 0) edges.push_back(tree.nodes[id].edge);
  }
  std::reverse(keys.begin(), keys.end());
  std::reverse(edges.begin(), edges.end());
  outcome_.rrt_cost = tree.nodes[goal_id].cost;
  {
    Path p;
    for (size_t k = 0; k < edges.size(); ++k) edges[k].sample(0.25, p, k > 0);
    for (const auto& s : p) outcome_.rrt_path.push_back(s.pose);
  }

  // Lattice refinement in a corridor around the RRT* path.
  bool refined = false;
  if (lattice_ && options_.use_lattice && Clock::now() < deadline) {
    LatticePlanner lp(checker_, lattice_, lattice_options_);
    const auto remaining = deadline - Clock::now();
    const auto t_l = Clock::now();
    LatticeResult lr =
        lp.plan(start, goal, outcome_.rrt_path,
                Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                   remaining * (options_.anytime ? 1.0 : options_.lattice_time_fraction)),
                options_.record_tree);
    outcome_.lattice_seconds = std::chrono::duration<double>(Clock::now() - t_l).count();
    outcome_.lattice_expansions = lr.expansions;
    if (options_.record_tree) outcome_.lattice_expanded = lr.expanded;
    if (lr.found && edgesCost(lr.edges, lattice_options_) <= edgesCost(edges, lattice_options_)) {
      finishWith(lr.key_poses, lr.edges, "lattice");
      refined = true;
    } else {
      outcome_.lattice_failure = lr.found ? "lattice path costs more than the RRT* path" : lr.failure;
    }
  }
  if (!refined) finishWith(keys, edges, "rrtstar");
  outcome_.total_seconds = elapsed();
  si_->freeState(scratch);
  return ob::PlannerStatus::EXACT_SOLUTION;
}

}  // namespace planning
}  // namespace robobim
