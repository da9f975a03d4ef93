// Planner benchmark: RoboBIM's RRT* + lattice against OMPL's geometric RRT*
// on the Reeds-Shepp space and OMPL's control-based SST and KPIECE1 with a
// bicycle model, on the same maps, queries, collision checker and time
// budget. Writes one JSON object per (query, planner) to --out; bench/planner
// aggregates them. See docs/planning.md.
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/goals/GoalRegion.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/control/PathControl.h>
#include <ompl/control/SpaceInformation.h>
#include <ompl/control/planners/kpiece/KPIECE1.h>
#include <ompl/control/planners/sst/SST.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>
#include <yaml-cpp/yaml.h>

#include <time.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "robobim/common/robot_model.h"
#include "robobim/planning/guide.h"
#include "ompl_planner.h"
#include "robobim/planning/planner.h"

namespace ob = ompl::base;
namespace oc = ompl::control;
namespace og = ompl::geometric;
using namespace robobim;
using namespace robobim::planning;
using Clock = std::chrono::steady_clock;

namespace {

const char* kUsage =
    "Usage: bench_planner --map NAME=MAP.yaml[:QUERIES.yaml] ... [--planners ours,rrtstar,sst,kpiece]\n"
    "                     [--budget S] [--count N] [--only NAME:INDEX,...] [--anytime] [--seed N]\n"
    "                     [--set NAME=VALUE ...] --out FILE.jsonl\n"
    "Queries come from QUERIES.yaml (regions, seed, count, min_distance; see\n"
    "bench/maps/generate_maps.py) or, without one, from the whole map.\n";

// Deterministic uniform numbers (the same queries on every machine).
struct SplitMix {
  uint64_t s;
  uint64_t next() {
    uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform(double a, double b) { return a + (b - a) * ((next() >> 11) * (1.0 / 9007199254740992.0)); }
};

struct Region {
  double x0, y0, x1, y1, yaw0, yaw1;
};

struct Query {
  std::string map;
  int index;
  Pose2 start, goal;
};

double threadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

std::vector<Query> makeQueries(const std::string& name, const std::string& queries_yaml,
                               const CollisionChecker& cc, const FreeSpaceIndex& fs, int count_override) {
  std::vector<Region> starts, goals;
  uint64_t seed = 1;
  int count = 50;
  double min_distance = 3.0;
  const OccupancyGrid2D& g = cc.grid();
  if (!queries_yaml.empty()) {
    const YAML::Node q = YAML::LoadFile(queries_yaml);
    seed = q["seed"].as<uint64_t>();
    count = q["count"].as<int>();
    min_distance = q["min_distance"].as<double>();
    for (const char* key : {"start", "goal"})
      for (const auto& r : q[key]) {
        const auto rect = r["rect"].as<std::vector<double>>();
        const auto yaw = r["yaw"].as<std::vector<double>>();
        (std::string(key) == "start" ? starts : goals)
            .push_back({rect[0], rect[1], rect[2], rect[3], yaw[0], yaw[1]});
      }
  } else {
    double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
    for (double gx : {0.0, g.width * g.resolution})
      for (double gy : {0.0, g.height * g.resolution}) {
        const Pose2 m = cc.toMap(Pose2(gx, gy, 0));
        xmin = std::min(xmin, m.x);
        xmax = std::max(xmax, m.x);
        ymin = std::min(ymin, m.y);
        ymax = std::max(ymax, m.y);
      }
    starts = goals = {{xmin, ymin, xmax, ymax, -M_PI, M_PI}};
    seed = 0;
    for (char c : name) seed = seed * 131 + static_cast<unsigned char>(c);
  }
  if (count_override > 0) count = count_override;
  SplitMix rng{seed};
  auto sample = [&](const std::vector<Region>& regions) {
    for (int attempt = 0; attempt < 200000; ++attempt) {
      const Region& r = regions[rng.next() % regions.size()];
      const Pose2 p(rng.uniform(r.x0, r.x1), rng.uniform(r.y0, r.y1), wrapAngle(rng.uniform(r.yaw0, r.yaw1)));
      if (cc.isFree(p)) return p;
    }
    throw std::runtime_error(name + ": cannot sample a free pose in the query regions");
  };
  std::vector<Query> out;
  for (int attempt = 0; static_cast<int>(out.size()) < count && attempt < 100000; ++attempt) {
    const Pose2 s = sample(starts), t = sample(goals);
    if (std::hypot(t.x - s.x, t.y - s.y) < min_distance) continue;
    if (!fs.guide(s, t).connected) continue;  // plainly impossible: not a benchmark query
    out.push_back({name, static_cast<int>(out.size()), s, t});
  }
  return out;
}

// Goal region of the control planners: position and heading tolerance.
class PoseGoal : public ob::GoalRegion {
 public:
  PoseGoal(const ob::SpaceInformationPtr& si, const Pose2& goal, double pos_tol, double yaw_tol)
      : ob::GoalRegion(si), goal_(goal), pos_tol_(pos_tol), yaw_tol_(yaw_tol) {
    threshold_ = pos_tol;
  }
  // Progress measure for the planners (SE(2)-like: metres + half a metre per radian).
  double distanceGoal(const ob::State* st) const override {
    const Pose2 p = poseOf(st);
    return std::hypot(p.x - goal_.x, p.y - goal_.y) + 0.5 * std::abs(wrapAngle(p.yaw - goal_.yaw));
  }
  bool isSatisfied(const ob::State* st) const override {
    const Pose2 p = poseOf(st);
    return std::hypot(p.x - goal_.x, p.y - goal_.y) <= pos_tol_ &&
           std::abs(wrapAngle(p.yaw - goal_.yaw)) <= yaw_tol_;
  }
  bool isSatisfied(const ob::State* st, double* distance) const override {
    if (distance) *distance = distanceGoal(st);
    return isSatisfied(st);
  }

 private:
  Pose2 goal_;
  double pos_tol_, yaw_tol_;
};

// Exact integration of the bicycle model (thesis Eq. 4.2) for a constant
// speed and steering angle.
Pose2 bicycle(const Pose2& p, double v, double steer, double wheelbase, double t) {
  const double k = std::tan(steer) / wheelbase;
  const double d = v * t;
  if (std::abs(k) < 1e-9)
    return {p.x + d * std::cos(p.yaw), p.y + d * std::sin(p.yaw), p.yaw};
  const double yaw = p.yaw + k * d;
  return {p.x + (std::sin(yaw) - std::sin(p.yaw)) / k, p.y - (std::cos(yaw) - std::cos(p.yaw)) / k,
          wrapAngle(yaw)};
}

struct Outcome {
  std::string planner;
  bool success = false;
  double ms = 0, cpu_ms = 0, first_ms = -1;
  double length = 0;
  int cusps = 0;
  double max_curvature = 0;      // [1/m]
  bool curvature_violation = false;
  bool collision = false;
  bool trajectory_collision = false;
  double min_clearance = std::numeric_limits<double>::infinity();
  std::string status;
  std::string source;
};

// Dense check of a sequence of poses with direction flags: every pair is
// joined by the exact motion (given as a pose function over [0, len]).
struct DenseChecker {
  const CollisionChecker& cc;
  double kmax_limit;
  Outcome& o;
  int last_dir = 0;
  void motion(const std::function<Pose2(double)>& at, double len, int dir, double curvature_hint) {
    if (len <= 0) return;
    if (last_dir != 0 && dir != last_dir) ++o.cusps;
    last_dir = dir;
    o.length += len;
    const int n = std::max(1, static_cast<int>(std::ceil(len / 0.01)));
    Pose2 prev = at(0);
    for (int k = 1; k <= n; ++k) {
      const double s = len * k / n;
      const Pose2 p = at(s);
      const double k_num = std::abs(wrapAngle(p.yaw - prev.yaw)) / (len / n);
      o.max_curvature = std::max(o.max_curvature, std::max(k_num, std::abs(curvature_hint)));
      if (!cc.isFreeExact(p, false)) o.collision = true;
      if ((k & 3) == 0) o.min_clearance = std::min(o.min_clearance, cc.clearance(p));
      prev = p;
    }
    if (o.max_curvature > kmax_limit * (1 + 1e-6)) o.curvature_violation = true;
  }
};

// Every segment of the curves, sampled every centimetre.
void evaluateCurves(const std::vector<SteeringPath>& curves, const CollisionChecker& cc,
                    double kmax_limit, Outcome& o) {
  DenseChecker dc{cc, kmax_limit, o};
  if (!curves.empty()) o.min_clearance = cc.clearance(curves.front().start);
  for (const SteeringPath& c : curves) {
    double off = 0;
    for (const auto& seg : c.segments) {
      SteeringPath one;
      one.start = c.at(off);
      one.radius = c.radius;
      one.segments = {seg};
      const double len = std::abs(seg.length);
      dc.motion([&one](double s) { return one.at(s); }, len, seg.length > 0 ? 1 : -1,
                c.curvatureAt(off + 0.5 * len));
      off += len;
    }
  }
}

// A geometric OMPL path: its states joined by the space's steering curves
// (what the planner's motion validator checked).
void evaluateGeometric(const std::vector<Pose2>& states, const SteeringFunction& steer,
                       const CollisionChecker& cc, double kmax_limit, Outcome& o) {
  std::vector<SteeringPath> curves;
  for (size_t k = 1; k < states.size(); ++k) curves.push_back(steer.connect(states[k - 1], states[k]));
  evaluateCurves(curves, cc, kmax_limit, o);
}

std::string json(const Query& q, const Outcome& o, double budget) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "{\"map\": \"%s\", \"query\": %d, \"start\": [%.4f, %.4f, %.4f], \"goal\": [%.4f, "
                "%.4f, %.4f], \"planner\": \"%s\", \"budget\": %.2f, \"success\": %s, \"status\": "
                "\"%s\", \"source\": \"%s\", \"ms\": %.3f, \"cpu_ms\": %.3f, \"first_ms\": %.3f, "
                "\"length_m\": %.4f, \"cusps\": %d, \"max_curvature\": %.5f, "
                "\"curvature_violation\": %s, \"collision\": %s, \"trajectory_collision\": %s, "
                "\"min_clearance_m\": %.4f}",
                q.map.c_str(), q.index, q.start.x, q.start.y, q.start.yaw, q.goal.x, q.goal.y,
                q.goal.yaw, o.planner.c_str(), budget, o.success ? "true" : "false",
                o.status.c_str(), o.source.c_str(), o.ms, o.cpu_ms, o.first_ms, o.success ? o.length : 0.0,
                o.cusps, o.max_curvature, o.curvature_violation ? "true" : "false",
                o.collision ? "true" : "false", o.trajectory_collision ? "true" : "false",
                std::isfinite(o.min_clearance) && o.success ? o.min_clearance : 0.0);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::pair<std::string, std::string>> maps;  // name, "yaml[:queries]"
  std::vector<std::string> planners = {"ours", "rrtstar_reedsshepp", "sst", "kpiece"};
  std::vector<std::pair<std::string, std::string>> settings;
  std::vector<std::pair<std::string, int>> only;
  double budget = 1.0;
  int count = 0;
  bool anytime = false;
  unsigned seed = 1;
  std::string out_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << kUsage;
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--map") {
      const std::string v = value();
      const size_t eq = v.find('=');
      if (eq == std::string::npos) {
        std::cerr << "--map needs NAME=FILE\n";
        return 2;
      }
      maps.emplace_back(v.substr(0, eq), v.substr(eq + 1));
    } else if (a == "--planners") {
      planners.clear();
      std::stringstream ss(value());
      std::string p;
      while (std::getline(ss, p, ',')) planners.push_back(p == "rrtstar" ? "rrtstar_reedsshepp" : p);
    } else if (a == "--budget") {
      budget = std::stod(value());
    } else if (a == "--count") {
      count = std::stoi(value());
    } else if (a == "--only") {
      std::stringstream ss(value());
      std::string item;
      while (std::getline(ss, item, ',')) {
        const size_t c = item.rfind(':');
        only.emplace_back(item.substr(0, c), std::stoi(item.substr(c + 1)));
      }
    } else if (a == "--anytime") {
      anytime = true;
    } else if (a == "--seed") {
      seed = static_cast<unsigned>(std::stoul(value()));
    } else if (a == "--set") {
      const std::string kv = value();
      settings.emplace_back(kv.substr(0, kv.find('=')), kv.substr(kv.find('=') + 1));
    } else if (a == "--out") {
      out_path = value();
    } else {
      std::cerr << kUsage;
      return 2;
    }
  }
  if (maps.empty() || out_path.empty()) {
    std::cerr << kUsage;
    return 2;
  }
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  ompl::RNG::setSeed(seed);
  std::ofstream out(out_path, std::ios::app);

  const robobim::RobotModel model = robobim::RobotModel::loadDefault(ROBOBIM_SOURCE_DIR);
  PlannerOptions opt;
  opt.rrt.seed = seed;
  opt.rrt.anytime = anytime;
  for (const auto& kv : settings) setPlannerOption(opt, kv.first, kv.second);
  PathPlanner ours(model, opt);
  const double r_plan = ours.turningRadius();
  const double kmax_limit = 1.0 / ours.minTurningRadius();
  const double wheelbase = model.chassis().wheelbase;
  const double max_steer = std::atan(wheelbase / r_plan);

  for (const auto& m : maps) {
    const std::string spec = m.second;
    const size_t colon = spec.find(':');
    const std::string yaml = spec.substr(0, colon);
    const std::string queries_yaml = colon == std::string::npos ? "" : spec.substr(colon + 1);
    const OccupancyGrid2D grid = loadMapServerMap(yaml);
    ours.setMap(grid);
    auto cc = std::const_pointer_cast<CollisionChecker>(ours.checker());
    auto fs = std::make_shared<FreeSpaceIndex>(cc);
    std::vector<Query> queries = makeQueries(m.first, queries_yaml, *cc, *fs, count);
    std::fprintf(stderr, "%s: %zu queries\n", m.first.c_str(), queries.size());
    auto si_rs = makeSpaceInformation(cc, r_plan, true);

    // Control space for SST / KPIECE1: SE(2) with the bicycle model.
    auto se2 = std::make_shared<ob::SE2StateSpace>();
    se2->setBounds(si_rs->getStateSpace()->as<ob::SE2StateSpace>()->getBounds());
    auto cspace = std::make_shared<oc::RealVectorControlSpace>(se2, 2);
    ob::RealVectorBounds cb(2);
    cb.setLow(0, -model.chassis().max_reverse_speed);
    cb.setHigh(0, model.chassis().max_speed);
    cb.setLow(1, -max_steer);
    cb.setHigh(1, max_steer);
    cspace->setBounds(cb);
    auto si_c = std::make_shared<oc::SpaceInformation>(se2, cspace);
    si_c->setStateValidityChecker(std::make_shared<FootprintValidityChecker>(si_c, cc));
    si_c->setStatePropagator([wheelbase](const ob::State* s, const oc::Control* c, double t, ob::State* r) {
      const double* u = c->as<oc::RealVectorControlSpace::ControlType>()->values;
      setPose(r, bicycle(poseOf(s), u[0], u[1], wheelbase, t));
    });
    si_c->setPropagationStepSize(0.05);
    si_c->setMinMaxControlDuration(1, 20);
    si_c->setup();

    for (const Query& q : queries) {
      if (!only.empty() && std::find(only.begin(), only.end(), std::make_pair(q.map, q.index)) == only.end())
        continue;
      for (const std::string& name : planners) {
        Outcome o;
        o.planner = name;
        const auto t0 = Clock::now();
        const double c0 = threadCpuSeconds();
        auto stopClock = [&] {
          o.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
          o.cpu_ms = 1000.0 * (threadCpuSeconds() - c0);
        };
        if (name == "ours") {
          PlanRequest req;
          req.start = q.start;
          req.goal = q.goal;
          req.budget = budget;
          const PlanResult r = ours.plan(req);
          stopClock();
          o.status = toString(r.status);
          o.success = r.status == PlanStatus::Success;
          o.first_ms = 1000.0 * r.details.time_to_first;
          o.source = r.details.source;
          if (o.success) {
            // The exact curves of the result, then the time-parametrised
            // trajectory sampled every 5 ms.
            evaluateCurves(r.details.edges, *cc, kmax_limit, o);
            const Trajectory& tr = r.trajectory;
            for (double t = 0; t <= tr.duration(); t += 0.005)
              if (!cc->isFreeExact(tr.at(t).pose, false)) o.trajectory_collision = true;
            for (const auto& p : tr.points)
              if (std::abs(p.curvature) > kmax_limit * (1 + 1e-6)) o.curvature_violation = true;
          }
        } else if (name == "rrtstar_reedsshepp") {
          auto pdef = std::make_shared<ob::ProblemDefinition>(si_rs);
          ob::ScopedState<> s(si_rs), g(si_rs);
          setPose(s.get(), q.start);
          setPose(g.get(), q.goal);
          pdef->setStartAndGoalStates(s, g);
          pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si_rs));
          double first = -1;
          pdef->setIntermediateSolutionCallback(
              [&](const ob::Planner*, const std::vector<const ob::State*>&, const ob::Cost) {
                if (first < 0) first = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
              });
          auto planner = std::make_shared<og::RRTstar>(si_rs);
          planner->setProblemDefinition(pdef);
          planner->setup();
          planner->solve(ob::timedPlannerTerminationCondition(budget));
          stopClock();
          o.success = pdef->hasExactSolution();
          o.status = o.success ? "ok" : "no_path_found";
          o.first_ms = first;
          if (o.success) {
            auto path = pdef->getSolutionPath()->as<og::PathGeometric>();
            std::vector<Pose2> states;
            for (auto* st : path->getStates()) states.push_back(poseOf(st));
            evaluateGeometric(states, SteeringFunction(r_plan, true), *cc, kmax_limit, o);
          }
        } else if (name == "sst" || name == "kpiece") {
          auto pdef = std::make_shared<ob::ProblemDefinition>(si_c);
          ob::ScopedState<> s(si_c);
          setPose(s.get(), q.start);
          pdef->addStartState(s);
          pdef->setGoal(std::make_shared<PoseGoal>(si_c, q.goal, 0.1, 0.1));
          ob::PlannerPtr planner;
          if (name == "sst") planner = std::make_shared<oc::SST>(si_c);
          else planner = std::make_shared<oc::KPIECE1>(si_c);
          planner->setProblemDefinition(pdef);
          planner->setup();
          planner->solve(ob::timedPlannerTerminationCondition(budget));
          stopClock();
          o.success = pdef->hasExactSolution();
          o.status = o.success ? "ok" : (pdef->hasApproximateSolution() ? "approximate" : "no_path_found");
          if (o.success) {
            auto* path = pdef->getSolutionPath()->as<oc::PathControl>();
            DenseChecker dc{*cc, kmax_limit, o};
            o.min_clearance = cc->clearance(poseOf(path->getState(0)));
            for (size_t k = 0; k < path->getControlCount(); ++k) {
              const double* u = path->getControl(k)->as<oc::RealVectorControlSpace::ControlType>()->values;
              const double dur = path->getControlDuration(k);
              const Pose2 from = poseOf(path->getState(k));
              const double speed = std::abs(u[0]);
              if (speed < 1e-9) continue;
              dc.motion([&](double s) { return bicycle(from, u[0], u[1], wheelbase, s / speed); },
                        speed * dur, u[0] > 0 ? 1 : -1, std::tan(u[1]) / wheelbase);
            }
          }
        } else {
          std::cerr << "unknown planner '" << name << "'\n";
          return 2;
        }
        out << json(q, o, budget) << "\n";
        out.flush();
      }
    }
  }
  return 0;
}
