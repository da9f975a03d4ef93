#include "robobim/mission/mission_store.h"

#include "robobim/common/file_io.h"
#include "robobim/common/yaml_reader.h"

#include <yaml-cpp/yaml.h>

#include <stdexcept>

namespace robobim {
namespace mission {

std::string toYaml(const MissionSnapshot& s) {
  YAML::Emitter e;
  e.SetDoublePrecision(10);
  e << YAML::BeginMap;
  e << YAML::Key << "version" << YAML::Value << s.version;
  e << YAML::Key << "state" << YAML::Value << toString(s.state);
  e << YAML::Key << "resume_state" << YAML::Value << toString(s.resume_state);
  e << YAML::Key << "estop" << YAML::Value << s.estop;
  e << YAML::Key << "reason" << YAML::Value << s.reason;
  e << YAML::Key << "mission_time" << YAML::Value << s.mission_time;
  e << YAML::Key << "distance" << YAML::Value << s.distance;
  if (s.has_start_pose)
    e << YAML::Key << "start_pose" << YAML::Value << YAML::Flow << YAML::BeginSeq << s.start_pose.x << s.start_pose.y
      << s.start_pose.yaw << YAML::EndSeq;
  e << YAML::Key << "explore_phase" << YAML::Value << s.explore_phase;
  e << YAML::Key << "explore_summary" << YAML::Value << s.explore_summary;
  e << YAML::Key << "blacklist" << YAML::Value << YAML::BeginSeq;
  for (const BlacklistEntry& b : s.blacklist)
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "centroid" << YAML::Value << YAML::Flow << YAML::BeginSeq
      << b.centroid.x() << b.centroid.y() << YAML::EndSeq << YAML::Key << "size" << YAML::Value << b.size
      << YAML::Key << "reason" << YAML::Value << b.reason << YAML::Key << "stamp" << YAML::Value << b.stamp
      << YAML::EndMap;
  e << YAML::EndSeq;
  e << YAML::Key << "map_yaml" << YAML::Value << s.map_yaml;
  e << YAML::Key << "scan_plan" << YAML::Value << s.scan_plan;
  e << YAML::Key << "waypoint_index" << YAML::Value << s.waypoint_index;
  e << YAML::Key << "waypoints_total" << YAML::Value << s.waypoints_total;
  e << YAML::Key << "rescan_index" << YAML::Value << s.rescan_index;
  e << YAML::Key << "rescans_total" << YAML::Value << s.rescans_total;
  e << YAML::Key << "phases" << YAML::Value << YAML::BeginSeq;
  for (const PhaseRecord& p : s.phases)
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << p.name << YAML::Key << "start"
      << YAML::Value << p.start << YAML::Key << "end" << YAML::Value << p.end << YAML::Key << "distance"
      << YAML::Value << p.distance << YAML::Key << "outcome" << YAML::Value << p.outcome << YAML::EndMap;
  e << YAML::EndSeq;
  e << YAML::EndMap;
  return std::string("# RoboBIM mission state (written after each phase and waypoint)\n") + e.c_str() + "\n";
}

MissionSnapshot snapshotFromYaml(const std::string& text, const std::string& source) {
  const YamlReader r = YamlReader::parse(text, source);
  const YAML::Node& n = r.root();
  r.checkKeys(n, "", {"version", "state", "resume_state", "estop", "reason", "mission_time", "distance", "start_pose",
                      "explore_phase", "explore_summary", "blacklist", "map_yaml", "scan_plan", "waypoint_index",
                      "waypoints_total", "rescan_index", "rescans_total", "phases"});
  MissionSnapshot s;
  auto state = [&](const char* key, MissionState* out, bool required) {
    if (!n[key]) {
      if (required) r.fail(n, key, "missing");
      return;
    }
    const std::string v = r.string(n[key], key);
    if (!parseMissionState(v, out)) r.fail(n[key], key, "unknown state '" + v + "'");
  };
  if (!n["version"]) r.fail(n, "version", "missing");
  s.version = r.integer(n["version"], "version");
  if (s.version != 1) r.fail(n["version"], "version", "unsupported version " + std::to_string(s.version));
  state("state", &s.state, true);
  state("resume_state", &s.resume_state, false);
  if (n["estop"]) s.estop = r.boolean(n["estop"], "estop");
  if (n["reason"]) s.reason = n["reason"].IsNull() ? "" : r.string(n["reason"], "reason");
  if (n["mission_time"]) s.mission_time = r.number(n["mission_time"], "mission_time");
  if (n["distance"]) s.distance = r.number(n["distance"], "distance");
  if (n["start_pose"]) {
    const Eigen::VectorXd v = r.vector(n["start_pose"], "start_pose", 3);
    s.start_pose = Pose2(v[0], v[1], v[2]);
    s.has_start_pose = true;
  }
  auto str = [&](const char* key, std::string* out) {
    if (n[key] && !n[key].IsNull()) *out = r.string(n[key], key);
  };
  str("explore_phase", &s.explore_phase);
  str("explore_summary", &s.explore_summary);
  str("map_yaml", &s.map_yaml);
  str("scan_plan", &s.scan_plan);
  if (n["blacklist"]) {
    if (!n["blacklist"].IsSequence()) r.fail(n["blacklist"], "blacklist", "expected a list");
    for (size_t k = 0; k < n["blacklist"].size(); ++k) {
      const YAML::Node b = n["blacklist"][k];
      const std::string entry = "blacklist[" + std::to_string(k) + "]";
      r.checkKeys(b, entry, {"centroid", "size", "reason", "stamp"});
      BlacklistEntry e;
      if (!b["centroid"]) r.fail(b, entry, "missing 'centroid'");
      const Eigen::VectorXd c = r.vector(b["centroid"], entry + ".centroid", 2);
      e.centroid = Eigen::Vector2d(c[0], c[1]);
      if (b["size"]) e.size = r.number(b["size"], entry + ".size");
      if (b["reason"]) e.reason = r.string(b["reason"], entry + ".reason");
      if (b["stamp"]) e.stamp = r.number(b["stamp"], entry + ".stamp");
      s.blacklist.push_back(e);
    }
  }
  auto integer = [&](const char* key, int* out) {
    if (!n[key]) return;
    *out = r.integer(n[key], key);
    if (*out < 0) r.fail(n[key], key, "must be >= 0");
  };
  integer("waypoint_index", &s.waypoint_index);
  integer("waypoints_total", &s.waypoints_total);
  integer("rescan_index", &s.rescan_index);
  integer("rescans_total", &s.rescans_total);
  if (s.waypoint_index > s.waypoints_total)
    r.fail(n["waypoint_index"], "waypoint_index", "is beyond waypoints_total " + std::to_string(s.waypoints_total));
  if (n["phases"]) {
    if (!n["phases"].IsSequence()) r.fail(n["phases"], "phases", "expected a list");
    for (size_t k = 0; k < n["phases"].size(); ++k) {
      const YAML::Node p = n["phases"][k];
      const std::string entry = "phases[" + std::to_string(k) + "]";
      r.checkKeys(p, entry, {"name", "start", "end", "distance", "outcome"});
      PhaseRecord ph;
      if (!p["name"]) r.fail(p, entry, "missing 'name'");
      ph.name = r.string(p["name"], entry + ".name");
      if (p["start"]) ph.start = r.number(p["start"], entry + ".start");
      if (p["end"]) ph.end = r.number(p["end"], entry + ".end");
      if (p["distance"]) ph.distance = r.number(p["distance"], entry + ".distance");
      if (p["outcome"] && !p["outcome"].IsNull()) ph.outcome = r.string(p["outcome"], entry + ".outcome");
      s.phases.push_back(ph);
    }
  }
  return s;
}

void saveSnapshot(const std::string& path, const MissionSnapshot& s) { writeFileAtomic(path, toYaml(s)); }

MissionSnapshot loadSnapshot(const std::string& path) {
  return snapshotFromYaml(readFile(path, "mission state file"), path);
}

}  // namespace mission
}  // namespace robobim
