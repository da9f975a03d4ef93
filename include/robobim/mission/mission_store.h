// The mission's saved state (DESIGN.md: "the mission's saved state" in the
// run folder), written atomically (common/file_io.h) after each phase and
// each waypoint, read back strictly (YamlReader) so that a restarted
// mission resumes where it stopped. ROS-free.
#pragma once

#include "robobim/common/geometry.h"
#include "robobim/mission/frontier.h"
#include "robobim/mission/state_machine.h"

#include <string>
#include <vector>

namespace robobim {
namespace mission {

struct PhaseRecord {
  std::string name;        // "EXPLORE", ...
  double start = 0;        // [s] mission time
  double end = -1;         // [s] -1: running
  double distance = 0;     // [m] driven in the phase
  std::string outcome;     // "explored", "budget_time", "ok", "fault: ..."
};

struct MissionSnapshot {
  int version = 1;
  MissionState state = MissionState::Init;
  MissionState resume_state = MissionState::Init;  // when PAUSED
  bool estop = false;
  std::string reason;
  double mission_time = 0;     // [s] since start
  double distance = 0;         // [m] driven
  Pose2 start_pose;            // map frame, where the mission began (RETURN goes here)
  bool has_start_pose = false;
  std::string explore_phase;   // Explorer phase name
  std::string explore_summary;
  std::vector<BlacklistEntry> blacklist;
  std::string map_yaml;        // saved map (map_server YAML), set after SAVE_MAP
  std::string scan_plan;       // saved scan plan (YAML), set after PLAN_SCAN
  int waypoint_index = 0;      // next waypoint of the scan tour (SCAN)
  int waypoints_total = 0;
  int rescan_index = 0;        // next re-scan goal (RESCAN)
  int rescans_total = 0;
  std::vector<PhaseRecord> phases;
};

// YAML text / file. save() writes to a temporary name and renames; throws
// std::runtime_error naming the path on failure (the old file stays).
std::string toYaml(const MissionSnapshot& s);
MissionSnapshot snapshotFromYaml(const std::string& text, const std::string& source = "<string>");
void saveSnapshot(const std::string& path, const MissionSnapshot& s);
// Throws std::runtime_error "PATH:LINE: entry: what" for a malformed file.
MissionSnapshot loadSnapshot(const std::string& path);

}  // namespace mission
}  // namespace robobim
