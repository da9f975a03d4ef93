// The OMPL-facing part of the planning core: RRT* over SE(2) with exact
// steering curves, refined on the state lattice, as an ompl::base::Planner,
// and the SpaceInformation (Reeds-Shepp/Dubins space on the map, footprint
// validity checker, certified curve motion validator) that OMPL's own
// planners share in the benchmark. Private header (OMPL inside, kept out of
// include/): only the planner's sources and the benchmark include it.
// Everything else uses robobim/planning/planner.h.
#pragma once

#include <ompl/base/MotionValidator.h>
#include <ompl/base/Planner.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>

#include <chrono>
#include <memory>

#include "robobim/planning/collision.h"
#include "robobim/planning/guide.h"
#include "robobim/planning/lattice.h"
#include "robobim/planning/rrt_options.h"
#include "robobim/planning/steering.h"

namespace robobim {
namespace planning {

Pose2 poseOf(const ompl::base::State* state);
void setPose(ompl::base::State* state, const Pose2& pose);

// isValid: the inflated footprint is free (CollisionChecker::isFree).
// clearance: the distance-field lower bound of the bare footprint's clearance.
class FootprintValidityChecker : public ompl::base::StateValidityChecker {
 public:
  FootprintValidityChecker(const ompl::base::SpaceInformationPtr& si,
                           std::shared_ptr<const CollisionChecker> checker);
  bool isValid(const ompl::base::State* state) const override;
  double clearance(const ompl::base::State* state) const override;
  const std::shared_ptr<const CollisionChecker>& checker() const { return checker_; }

 private:
  std::shared_ptr<const CollisionChecker> checker_;
};

// Checks the steering curve between two states (Reeds-Shepp or Dubins, the
// space's own interpolation) with CollisionChecker::isCurveFree: certified
// continuous collision checking, not a fixed resolution.
class CurveMotionValidator : public ompl::base::MotionValidator {
 public:
  CurveMotionValidator(const ompl::base::SpaceInformationPtr& si,
                       std::shared_ptr<const CollisionChecker> checker,
                       const SteeringFunction& steering);
  bool checkMotion(const ompl::base::State* s1, const ompl::base::State* s2) const override;
  bool checkMotion(const ompl::base::State* s1, const ompl::base::State* s2,
                   std::pair<ompl::base::State*, double>& last_valid) const override;

 private:
  std::shared_ptr<const CollisionChecker> checker_;
  SteeringFunction steering_;
};

// Reeds-Shepp (allow_reverse) or Dubins space bounded by the map, with the
// two checkers above. Set up and ready for any geometric OMPL planner.
ompl::base::SpaceInformationPtr makeSpaceInformation(
    std::shared_ptr<const CollisionChecker> checker, double turning_radius, bool allow_reverse);

// Kinodynamic RRT* (the thesis' Algorithm 2) whose edges are exact steering
// curves, with goal biasing, sampling guided by the 2D centre path, rewiring
// and informed sampling, followed by the lattice refinement and shortcutting.
// Works on any problem definition over the space of makeSpaceInformation
// with a GoalState (or a sampleable goal region).
class RrtStarLattice : public ompl::base::Planner {
 public:
  RrtStarLattice(const ompl::base::SpaceInformationPtr& si,
                 std::shared_ptr<const CollisionChecker> checker,
                 std::shared_ptr<const FreeSpaceIndex> free_space,
                 std::shared_ptr<const StateLattice> lattice,  // null: no lattice phase
                 double turning_radius, bool allow_reverse,
                 const RrtStarOptions& options = RrtStarOptions(),
                 const LatticeSearchOptions& lattice_options = LatticeSearchOptions());
  ~RrtStarLattice() override;

  ompl::base::PlannerStatus solve(const ompl::base::PlannerTerminationCondition& ptc) override;
  void clear() override;
  void getPlannerData(ompl::base::PlannerData& data) const override;

  // The time budget (the lattice phase and the fallbacks need a clock, OMPL's
  // termination condition is opaque). Without one, budget_seconds from solve()'s start.
  void setDeadline(std::chrono::steady_clock::time_point deadline) { deadline_ = deadline; has_deadline_ = true; }
  void setBudget(double seconds) { budget_seconds_ = seconds; }
  RrtStarOptions& options() { return options_; }
  LatticeSearchOptions& latticeOptions() { return lattice_options_; }
  const PlannerOutcome& outcome() const { return outcome_; }

 private:
  struct Tree;
  std::shared_ptr<const CollisionChecker> checker_;
  std::shared_ptr<const FreeSpaceIndex> free_space_;
  std::shared_ptr<const StateLattice> lattice_;
  SteeringFunction steering_;
  RrtStarOptions options_;
  LatticeSearchOptions lattice_options_;
  std::unique_ptr<Tree> tree_;
  PlannerOutcome outcome_;
  std::chrono::steady_clock::time_point deadline_;
  bool has_deadline_ = false;
  double budget_seconds_ = 1.0;
};

}  // namespace planning
}  // namespace robobim
