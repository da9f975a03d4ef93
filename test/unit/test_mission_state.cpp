// The mission state machine (every transition, ignored events, pause /
// resume, e-stop latch, localisation loss), the no-progress monitor, the
// saved state (atomic, strict, resume), and the step-3 coverage bookkeeping.
#include <gtest/gtest.h>

#include "mission_test_util.h"
#include "robobim/common/file_io.h"
#include "robobim/mission/coverage.h"
#include "robobim/mission/mission_store.h"
#include "robobim/mission/state_machine.h"

#include <cstdio>
#include <fstream>
#include <random>
#include <unistd.h>

using namespace mission_test;

namespace {
using S = MissionState;
using E = MissionEvent;

MissionStateMachine at(S s) {
  MissionStateMachine m;
  m.restore(s, S::Explore, false, "");
  return m;
}

const S kActive[] = {S::Explore, S::SaveMap, S::PlanScan, S::Scan, S::Rescan, S::Return};
const S kTerminal[] = {S::Done, S::Aborted, S::Fault};
const E kAll[] = {E::Start, E::Pause, E::Resume, E::Abort, E::Reset, E::EStop, E::EStopReleased, E::LoopClosure,
                  E::ExploreDone, E::MapSaved, E::PlanReady, E::ScanDone, E::RescanDone, E::Returned,
                  E::PlanningFailure, E::BlockedPath, E::LocalisationLost, E::LocalisationRecovered, E::Stuck,
                  E::Error};
}  // namespace

TEST(MissionStateMachine, TheHappyPathThroughEveryPhase) {
  MissionStateMachine m;
  EXPECT_EQ(m.state(), S::Init);
  const std::pair<E, S> steps[] = {{E::Start, S::Explore},      {E::LoopClosure, S::Explore},
                                   {E::ExploreDone, S::SaveMap}, {E::MapSaved, S::PlanScan},
                                   {E::PlanReady, S::Scan},      {E::ScanDone, S::Rescan},
                                   {E::RescanDone, S::Return},   {E::Returned, S::Done}};
  for (const auto& [e, s] : steps) {
    const Transition t = m.handle(e);
    EXPECT_TRUE(t.accepted) << toString(e) << ": " << t.message;
    EXPECT_EQ(m.state(), s) << toString(e);
  }
  EXPECT_TRUE(isTerminal(m.state()));
}

// The phase-completion events advance exactly their own phase; in any other
// state they are ignored (with a message) and change nothing.
TEST(MissionStateMachine, PhaseEventsOnlyInTheirPhase) {
  const std::pair<S, E> own[] = {{S::Explore, E::ExploreDone}, {S::SaveMap, E::MapSaved}, {S::PlanScan, E::PlanReady},
                                 {S::Scan, E::ScanDone},       {S::Rescan, E::RescanDone}, {S::Return, E::Returned}};
  const S next[] = {S::SaveMap, S::PlanScan, S::Scan, S::Rescan, S::Return, S::Done};
  for (size_t k = 0; k < 6; ++k)
    for (S s : {S::Init, S::Explore, S::SaveMap, S::PlanScan, S::Scan, S::Rescan, S::Return, S::Done, S::Paused,
                S::Aborted, S::Fault}) {
      MissionStateMachine m = at(s);
      const Transition t = m.handle(own[k].second);
      if (s == own[k].first) {
        EXPECT_TRUE(t.accepted);
        EXPECT_EQ(m.state(), next[k]);
      } else {
        EXPECT_FALSE(t.accepted) << toString(s) << " + " << toString(own[k].second);
        EXPECT_EQ(m.state(), s);
        EXPECT_NE(t.message.find("ignored"), std::string::npos);
      }
    }
}

TEST(MissionStateMachine, PauseResumeFromEveryActiveState) {
  for (S s : kActive) {
    MissionStateMachine m = at(s);
    EXPECT_TRUE(m.handle(E::Pause, "operator").accepted);
    EXPECT_EQ(m.state(), S::Paused);
    EXPECT_EQ(m.resumeState(), s);
    EXPECT_FALSE(m.handle(E::Pause).accepted);           // already paused
    EXPECT_FALSE(m.handle(E::ExploreDone).accepted);     // phases do not run while paused
    EXPECT_TRUE(m.handle(E::Resume).accepted);
    EXPECT_EQ(m.state(), s) << toString(s);
  }
  MissionStateMachine init;
  EXPECT_FALSE(init.handle(E::Pause).accepted);
  EXPECT_FALSE(init.handle(E::Resume).accepted);
}

TEST(MissionStateMachine, EStopLatchesUntilReleasedAndResumed) {
  for (S s : kActive) {
    MissionStateMachine m = at(s);
    m.handle(E::EStop, "button");
    EXPECT_EQ(m.state(), S::Paused);
    EXPECT_TRUE(m.estopLatched());
    EXPECT_FALSE(m.handle(E::Resume).accepted);  // refused while latched
    EXPECT_EQ(m.state(), S::Paused);
    EXPECT_TRUE(m.handle(E::EStopReleased).accepted);
    EXPECT_EQ(m.state(), S::Paused);  // releasing does not restart the robot
    EXPECT_TRUE(m.handle(E::Resume).accepted);
    EXPECT_EQ(m.state(), s);
  }
  // E-stop before the start: the start is refused until released.
  MissionStateMachine m;
  m.handle(E::EStop);
  EXPECT_EQ(m.state(), S::Init);
  EXPECT_FALSE(m.handle(E::Start).accepted);
  m.handle(E::EStopReleased);
  EXPECT_TRUE(m.handle(E::Start).accepted);
  // E-stop while paused keeps the interrupted state.
  MissionStateMachine p = at(S::Scan);
  p.handle(E::Pause);
  p.handle(E::EStop);
  EXPECT_EQ(p.resumeState(), S::Scan);
}

TEST(MissionStateMachine, LocalisationLossPausesAndRecoveryResumes) {
  for (S s : kActive) {
    MissionStateMachine m = at(s);
    m.handle(E::LocalisationLost, "scan match failed");
    EXPECT_EQ(m.state(), S::Paused);
    EXPECT_TRUE(m.pausedByLocalisation());
    EXPECT_NE(m.reason().find("localisation lost"), std::string::npos);
    m.handle(E::LocalisationRecovered);
    EXPECT_EQ(m.state(), s);
  }
  // An operator pause is not undone by a recovery.
  MissionStateMachine m = at(S::Scan);
  m.handle(E::Pause);
  EXPECT_FALSE(m.handle(E::LocalisationRecovered).accepted);
  EXPECT_EQ(m.state(), S::Paused);
}

TEST(MissionStateMachine, AbortFaultAndTerminalStates) {
  for (S s : {S::Init, S::Explore, S::SaveMap, S::PlanScan, S::Scan, S::Rescan, S::Return, S::Paused}) {
    MissionStateMachine a = at(s);
    EXPECT_TRUE(a.handle(E::Abort).accepted);
    EXPECT_EQ(a.state(), S::Aborted);
    MissionStateMachine f = at(s);
    f.handle(E::Error, "saving the map failed: disk full");
    EXPECT_EQ(f.state(), S::Fault);
    EXPECT_NE(f.reason().find("disk full"), std::string::npos);
  }
  for (S s : kActive) {
    MissionStateMachine m = at(s);
    m.handle(E::Stuck, "no progress for 20 s");
    EXPECT_EQ(m.state(), S::Fault);
    EXPECT_NE(m.reason().find("no progress"), std::string::npos);
    // Planning failures and blocked paths are the phase's business: no change.
    MissionStateMachine r = at(s);
    EXPECT_TRUE(r.handle(E::PlanningFailure).accepted);
    EXPECT_TRUE(r.handle(E::BlockedPath).accepted);
    EXPECT_EQ(r.state(), s);
  }
  // Terminal states ignore everything but Reset.
  for (S s : kTerminal) {
    for (E e : kAll) {
      MissionStateMachine m = at(s);
      const Transition t = m.handle(e);
      if (e == E::Reset) {
        EXPECT_TRUE(t.accepted);
        EXPECT_EQ(m.state(), S::Init);
      } else {
        EXPECT_FALSE(t.accepted) << toString(s) << " + " << toString(e);
        EXPECT_EQ(m.state(), s);
      }
    }
  }
}

// Every (state, event) pair yields a defined outcome: the machine never
// lands outside the state set and an ignored event never changes it.
TEST(MissionStateMachine, EveryPairIsDefined) {
  for (int si = 0; si <= static_cast<int>(S::Fault); ++si)
    for (E e : kAll) {
      MissionStateMachine m = at(static_cast<S>(si));
      const S before = m.state();
      const Transition t = m.handle(e);
      EXPECT_EQ(t.from, before);
      EXPECT_EQ(t.to, m.state());
      if (!t.accepted) EXPECT_EQ(m.state(), before);
      EXPECT_FALSE(t.message.empty());
      EXPECT_LE(static_cast<int>(m.state()), static_cast<int>(S::Fault));
    }
}

TEST(MissionProgress, BacksOffThenFaultsWithTheReason) {
  ProgressConfig c;
  c.window = 10;
  c.max_failures = 2;
  ProgressMonitor m(c);
  Pose2 p(1, 1, 0);
  m.start(0, p, 5.0);
  double t = 0;
  // Progress: fine.
  for (; t < 20; t += 1) {
    p.x += 0.1;
    EXPECT_EQ(m.update(t, p, 5.0 - (p.x - 1)), ProgressMonitor::Verdict::Ok);
  }
  // Stuck: after the window, back off + replan, twice; the third time FAULT.
  int backoffs = 0;
  ProgressMonitor::Verdict v = ProgressMonitor::Verdict::Ok;
  for (; t < 100 && v != ProgressMonitor::Verdict::Fault; t += 1) {
    v = m.update(t, p, 3.0);
    if (v == ProgressMonitor::Verdict::BackOffAndReplan) ++backoffs;
  }
  EXPECT_EQ(backoffs, 2);
  EXPECT_EQ(v, ProgressMonitor::Verdict::Fault);
  EXPECT_NE(m.reason().find("no progress for"), std::string::npos);
  EXPECT_NE(m.reason().find("after 2 back-offs"), std::string::npos);
  const Pose2 b = m.backoffPose(Pose2(1, 1, 0));
  EXPECT_NEAR(b.x, 1 - c.backoff_distance, 1e-12);
  m.succeeded();
  EXPECT_EQ(m.failures(), 0);
}

// --- the saved state ---------------------------------------------------------

namespace {
std::string tempDir() {
  char tmpl[] = "/tmp/mission_state_XXXXXX";
  return mkdtemp(tmpl);
}
MissionSnapshot sample() {
  MissionSnapshot s;
  s.state = S::Paused;
  s.resume_state = S::Scan;
  s.estop = true;
  s.reason = "e-stop: \"big red\" button: pressed";
  s.mission_time = 1234.5;
  s.distance = 321.25;
  s.start_pose = Pose2(1, 2, 0.5);
  s.has_start_pose = true;
  s.explore_phase = "done";
  s.explore_summary = "explored: no reachable frontier left";
  BlacklistEntry b;
  b.centroid = Eigen::Vector2d(3.5, -1.25);
  b.size = 0.45;
  b.reason = "no approach reachable from the robot";
  b.stamp = 77;
  s.blacklist.push_back(b);
  s.map_yaml = "/tmp/run/map2d.yaml";
  s.scan_plan = "/tmp/run/scan_plan.yaml";
  s.waypoint_index = 17;
  s.waypoints_total = 40;
  s.phases.push_back({"EXPLORE", 0, 600, 250, "explored"});
  s.phases.push_back({"SCAN", 700, -1, 71.25, ""});
  return s;
}
}  // namespace

TEST(MissionStore, RoundTripAndResume) {
  const std::string dir = tempDir();
  const std::string path = dir + "/mission_state.yaml";
  saveSnapshot(path, sample());
  const MissionSnapshot s = loadSnapshot(path);
  EXPECT_EQ(s.state, S::Paused);
  EXPECT_EQ(s.resume_state, S::Scan);
  EXPECT_TRUE(s.estop);
  EXPECT_EQ(s.reason, sample().reason);
  EXPECT_DOUBLE_EQ(s.mission_time, 1234.5);
  EXPECT_TRUE(s.has_start_pose);
  EXPECT_DOUBLE_EQ(s.start_pose.yaw, 0.5);
  ASSERT_EQ(s.blacklist.size(), 1u);
  EXPECT_DOUBLE_EQ(s.blacklist[0].centroid.y(), -1.25);
  EXPECT_EQ(s.blacklist[0].reason, sample().blacklist[0].reason);
  EXPECT_EQ(s.waypoint_index, 17);
  ASSERT_EQ(s.phases.size(), 2u);
  EXPECT_EQ(s.phases[1].end, -1);
  // Resume: the machine continues where it stopped.
  MissionStateMachine m;
  m.restore(s.state, s.resume_state, s.estop, s.reason);
  EXPECT_FALSE(m.handle(E::Resume).accepted);  // the e-stop is still latched after the restart
  m.handle(E::EStopReleased);
  m.handle(E::Resume);
  EXPECT_EQ(m.state(), S::Scan);
  // The explorer resumes with its blacklist.
  Explorer ex{ExplorerConfig()};
  ex.blacklist().restore(s.blacklist);
  EXPECT_EQ(ex.blacklist().entries().size(), 1u);
  // Overwriting is atomic: no temporary file left.
  MissionSnapshot s2 = s;
  s2.waypoint_index = 18;
  saveSnapshot(path, s2);
  EXPECT_EQ(loadSnapshot(path).waypoint_index, 18);
  EXPECT_EQ(std::system(("test $(ls -A " + dir + " | wc -l) -eq 1").c_str()), 0);
  std::system(("rm -rf " + dir).c_str());
}

TEST(MissionStore, MalformedFilesNameTheProblem) {
  auto expectError = [](const std::string& yaml, const std::string& what) {
    try {
      snapshotFromYaml(yaml, "state.yaml");
      ADD_FAILURE() << "accepted: " << yaml;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("state.yaml:"), std::string::npos) << e.what();
    }
  };
  expectError("version: 1\nstate: SCANNING\n", "unknown state 'SCANNING'");
  expectError("version: 1\n", "state: missing");
  expectError("version: 2\nstate: SCAN\n", "unsupported version");
  expectError("version: 1\nstate: SCAN\ncolour: red\n", "unknown key 'colour'");
  expectError("version: 1\nstate: SCAN\nwaypoint_index: 5\nwaypoints_total: 3\n", "beyond waypoints_total");
  expectError("version: 1\nstate: SCAN\nblacklist: [{size: 1}]\n", "missing 'centroid'");
  EXPECT_THROW(loadSnapshot("/nonexistent/mission_state.yaml"), std::runtime_error);
}

// --- coverage bookkeeping ------------------------------------------------------

TEST(MissionCoverage, CountsPointsOnTheWallsAndFindsHolesAndRescanGoals) {
  OccupancyGrid2D g = makeGrid(9, 7);
  room(g, 0.5, 0.5, 8.5, 6.5);
  GridAnalysis a(g, kRobotRadius);
  ScanPlanConfig pc;
  pc.robot_radius = kRobotRadius;
  const auto segs = extractWallSegments(a, Pose2(2, 2, 0), pc);
  ASSERT_GE(segs.size(), 4u);
  CoverageConfig cc;
  cc.wall_height = 2.5;
  SurfaceCoverage cov(segs, cc);
  EXPECT_EQ(cov.coveredCells(), 0u);
  // Dense points on every wall except a 0.6 x 0.5 m patch of the south wall
  // (x 4..4.6, z 1..1.5), plus points in the air that count for nothing.
  std::vector<Eigen::Vector3f> pts;
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0, 0.01f);
  for (const auto& s : segs) {
    const Eigen::Vector2d u = (s.b - s.a) / s.length;
    for (double al = 0.01; al < s.length; al += 0.02)
      for (double z = 0.01; z < 2.5; z += 0.02) {
        const Eigen::Vector2d p = s.a + al * u;
        if (std::abs(p.y() - 0.5) < 0.05 && p.x() > 4.0 && p.x() < 4.6 && z > 1.0 && z < 1.5) continue;
        pts.emplace_back(p.x() + noise(rng), p.y() + noise(rng), z);
      }
  }
  std::vector<Eigen::Vector3f> air(1000, Eigen::Vector3f(4.0f, 3.0f, 1.0f));
  air.emplace_back(2.0f, 0.5f, 2.7f);  // on the south wall's line but above its height
  air.emplace_back(2.0f, 0.58f, 1.0f);  // 8 cm off the face
  EXPECT_EQ(cov.addPoints(air), 0u);
  const size_t hits = cov.addPoints(pts);
  EXPECT_GT(hits, 0.99 * pts.size());  // all but a few noisy points beyond a segment's end
  const double hole_share = 0.6 * 0.5 / (2 * (8.0 + 6.0) * 2.5);
  EXPECT_NEAR(cov.coverage(), 1.0 - hole_share, 0.01);
  const auto holes = cov.holes();
  ASSERT_EQ(holes.size(), 1u);
  EXPECT_NEAR(holes[0].area, 0.3, 0.08);
  EXPECT_NEAR(holes[0].center.x(), 4.3, 0.06);
  EXPECT_NEAR(holes[0].center.z(), 1.25, 0.06);
  const auto goals = cov.rescanGoals(a, Pose2(2, 2, 0));
  ASSERT_EQ(goals.size(), 1u);
  EXPECT_NEAR(goals[0].pose.x, 4.3, 0.06);
  EXPECT_NEAR(goals[0].pose.y, 0.5 + cc.rescan_distance, 0.06);
}
