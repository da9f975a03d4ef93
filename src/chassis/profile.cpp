#include "robobim/chassis/profile.h"

#include "robobim/common/yaml_reader.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

namespace robobim {
namespace chassis {

namespace {

struct SignalInfo {
  Signal signal;
  const char* name;
  bool command;  // may appear in a command frame
  bool status;   // may appear in a status frame
  const char* si_unit;  // expected SI unit family ("" = dimensionless)
};

const SignalInfo kSignals[] = {
    {Signal::Velocity, "velocity", true, false, "m/s"},
    {Signal::YawRate, "yaw_rate", true, true, "rad/s"},
    {Signal::ConfigCommand, "config_command", true, false, ""},
    {Signal::ConfigValue, "config_value", true, false, ""},
    {Signal::LeftWheelSpeed, "left_wheel_speed", false, true, "m/s"},
    {Signal::RightWheelSpeed, "right_wheel_speed", false, true, "m/s"},
    {Signal::LeftWheelDisplacement, "left_wheel_displacement", false, true, "m"},
    {Signal::RightWheelDisplacement, "right_wheel_displacement", false, true, "m"},
    {Signal::ForwardDisplacement, "forward_displacement", false, true, "m"},
    {Signal::YawDisplacement, "yaw_displacement", false, true, "rad"},
    {Signal::Pitch, "pitch", false, true, "rad"},
    {Signal::PitchRate, "pitch_rate", false, true, "rad/s"},
    {Signal::Roll, "roll", false, true, "rad"},
    {Signal::RollRate, "roll_rate", false, true, "rad/s"},
    {Signal::LeftMotorTorque, "left_motor_torque", false, true, "N m"},
    {Signal::RightMotorTorque, "right_motor_torque", false, true, "N m"},
    {Signal::UiBatteryVoltage, "ui_battery_voltage", false, true, "V"},
    {Signal::BaseBatteryVoltage, "base_battery_voltage", false, true, "V"},
    {Signal::OperationalMode, "operational_mode", false, true, ""},
    {Signal::GainSchedule, "gain_schedule", false, true, ""},
    {Signal::FrameCounter, "frame_counter", false, true, "s"},
    {Signal::CommandedVelocity, "commanded_velocity", false, true, "m/s"},
    {Signal::CommandedYawRate, "commanded_yaw_rate", false, true, "rad/s"},
    {Signal::MotorsEnabled, "motors_enabled", false, true, ""},
};
static_assert(sizeof(kSignals) / sizeof(kSignals[0]) == static_cast<size_t>(Signal::kCount),
              "every signal has a name");

const SignalInfo& info(Signal s) { return kSignals[static_cast<size_t>(s)]; }

struct UnitInfo {
  const char* name;
  const char* si;
  double to_si;
};
const UnitInfo kUnits[] = {
    {"m", "m", 1.0},           {"m/s", "m/s", 1.0},       {"rad", "rad", 1.0},
    {"rad/s", "rad/s", 1.0},   {"deg", "rad", M_PI / 180}, {"deg/s", "rad/s", M_PI / 180},
    {"rev", "rad", 2 * M_PI},  {"V", "V", 1.0},           {"N m", "N m", 1.0},
    {"s", "s", 1.0},           {"count", "", 1.0},
};

std::string hexId(uint32_t id) {
  char b[16];
  std::snprintf(b, sizeof(b), "0x%03X", id);
  return b;
}

// Identifiers are written in hex (0x0413); yaml-cpp reads 0x.. as integers.
uint32_t readUnsigned(const YamlReader& r, const YAML::Node& n, const std::string& entry, uint64_t max) {
  if (!n.IsScalar()) r.fail(n, entry, "expected an integer");
  const std::string s = n.Scalar();
  uint64_t v = 0;
  try {
    size_t used = 0;
    const long long x = std::stoll(s, &used, 0);
    if (used != s.size() || x < 0) throw std::invalid_argument(s);
    v = static_cast<uint64_t>(x);
  } catch (const std::exception&) {
    r.fail(n, entry, "expected a non-negative integer (decimal or 0x hex), got '" + s + "'");
  }
  if (v > max) r.fail(n, entry, "value " + s + " is larger than " + std::to_string(max));
  return static_cast<uint32_t>(v);
}

FieldType typeFromName(const YamlReader& r, const YAML::Node& n, const std::string& entry) {
  const std::string t = r.string(n, entry);
  if (t == "uint8") return FieldType::U8;
  if (t == "int8") return FieldType::I8;
  if (t == "uint16") return FieldType::U16;
  if (t == "int16") return FieldType::I16;
  if (t == "uint32") return FieldType::U32;
  if (t == "int32") return FieldType::I32;
  r.fail(n, entry, "unknown type '" + t + "' (uint8, int8, uint16, int16, uint32, int32)");
}

FieldSpec parseField(const YamlReader& r, const std::string& key, const YAML::Node& keynode, const YAML::Node& n,
                     const std::string& entry, const std::string& byte_order, bool in_command) {
  FieldSpec f;
  f.name = key;
  f.line = keynode.Mark().line + 1;
  if (!signalFromName(key, &f.signal)) {
    std::string list;
    for (const auto& s : kSignals)
      if ((in_command && s.command) || (!in_command && s.status)) list += (list.empty() ? "" : ", ") + std::string(s.name);
    r.fail(keynode, entry, "unknown signal '" + key + "' (known in " + (in_command ? "command" : "status") +
                               " frames: " + list + ")");
  }
  const SignalInfo& si = info(f.signal);
  if (in_command && !si.command) r.fail(keynode, entry, "signal '" + key + "' is a status signal, not a command");
  if (!in_command && !si.status) r.fail(keynode, entry, "signal '" + key + "' is a command signal, not a status");
  r.checkKeys(n, entry, {"at", "bytes", "type", "scale", "offset", "unit", "valid", "equals", "mask", "values"});
  if (!n["type"]) r.fail(n, entry, "missing 'type'");
  f.type = typeFromName(r, n["type"], entry + ".type");
  const int w = f.width();
  if (n["at"] && n["bytes"]) r.fail(n, entry, "give either 'at' or 'bytes', not both");
  if (n["at"]) {
    const int at = r.integer(n["at"], entry + ".at");
    if (at < 0 || at + w > 8) r.fail(n["at"], entry + ".at", "bytes " + std::to_string(at) + ".." +
                                                              std::to_string(at + w - 1) + " lie outside 0..7");
    for (int i = 0; i < w; ++i) f.bytes.push_back(byte_order == "big" ? at + i : at + w - 1 - i);
  } else if (n["bytes"]) {
    const YAML::Node& b = n["bytes"];
    if (!b.IsSequence() || static_cast<int>(b.size()) != w)
      r.fail(b, entry + ".bytes", "expected a list of " + std::to_string(w) + " byte indices (most significant first)");
    std::set<int> seen;
    for (const auto& x : b) {
      const int i = r.integer(x, entry + ".bytes");
      if (i < 0 || i > 7) r.fail(x, entry + ".bytes", "byte index " + std::to_string(i) + " outside 0..7");
      if (!seen.insert(i).second) r.fail(x, entry + ".bytes", "byte " + std::to_string(i) + " listed twice");
      f.bytes.push_back(i);
    }
  } else {
    r.fail(n, entry, "missing 'at' (first byte) or 'bytes' (byte indices)");
  }
  if (n["scale"]) {
    f.scale = r.number(n["scale"], entry + ".scale");
    if (f.scale == 0) r.fail(n["scale"], entry + ".scale", "must not be 0");
  }
  if (n["offset"]) f.offset = r.number(n["offset"], entry + ".offset");
  if (n["unit"]) {
    f.unit = r.string(n["unit"], entry + ".unit");
    bool ok = false;
    for (const auto& u : kUnits)
      if (f.unit == u.name) {
        ok = true;
        f.to_si = u.to_si;
        if (std::string(u.si) != si.si_unit)
          r.fail(n["unit"], entry + ".unit", "unit '" + f.unit + "' does not fit signal '" + key + "' (" +
                                                 (si.si_unit[0] ? std::string("SI unit ") + si.si_unit
                                                                : std::string("dimensionless")) + ")");
      }
    if (!ok) r.fail(n["unit"], entry + ".unit", "unknown unit '" + f.unit + "' (m, m/s, rad, rad/s, deg, deg/s, rev, V, N m, s, count)");
  } else if (si.si_unit[0]) {
    r.fail(n, entry, std::string("missing 'unit' (signal '") + key + "' is in " + si.si_unit + ")");
  }
  if (n["valid"]) {
    const Eigen::VectorXd v = r.vector(n["valid"], entry + ".valid", 2);
    if (!(v[0] < v[1])) r.fail(n["valid"], entry + ".valid", "expected [min, max] with min < max");
    f.has_valid = true;
    f.valid_min = v[0];
    f.valid_max = v[1];
  }
  if (n["mask"] && !n["equals"]) r.fail(n["mask"], entry + ".mask", "'mask' needs 'equals'");
  if (n["equals"]) {
    f.is_flag = true;
    f.equals = readUnsigned(r, n["equals"], entry + ".equals", 0xFFFFFFFFu);
    if (n["mask"]) f.mask = readUnsigned(r, n["mask"], entry + ".mask", 0xFFFFFFFFu);
    if (si.si_unit[0]) r.fail(n["equals"], entry + ".equals", "a flag must be a dimensionless signal");
  }
  if (n["values"]) {
    const YAML::Node& v = n["values"];
    r.checkMapping(v, entry + ".values");
    for (auto it = v.begin(); it != v.end(); ++it) {
      int64_t raw;
      try {
        raw = std::stoll(it->first.Scalar(), nullptr, 0);
      } catch (const std::exception&) {
        r.fail(it->first, entry + ".values", "keys must be integers, got '" + it->first.Scalar() + "'");
      }
      if (raw < f.rawMin() || raw > f.rawMax())
        r.fail(it->first, entry + ".values", "value " + it->first.Scalar() + " does not fit the field's type");
      f.values[raw] = r.string(it->second, entry + ".values." + it->first.Scalar());
    }
  }
  return f;
}

FrameSpec parseFrame(const YamlReader& r, const YAML::Node& n, const std::string& entry, const std::string& name,
                     const std::string& byte_order, bool in_command) {
  FrameSpec f;
  f.line = n.Mark().line + 1;
  r.checkKeys(n, entry, {"name", "id", "extended", "length", "cycle_end", "fields"});
  if (!n["id"]) r.fail(n, entry, "missing 'id'");
  f.extended = n["extended"] ? r.boolean(n["extended"], entry + ".extended") : false;
  f.id = readUnsigned(r, n["id"], entry + ".id", f.extended ? 0x1FFFFFFFu : 0x7FFu);
  f.name = n["name"] ? r.string(n["name"], entry + ".name") : (name.empty() ? hexId(f.id) : name);
  if (in_command && n["name"]) r.fail(n["name"], entry + ".name", "a command frame is named by its key");
  if (n["length"]) {
    f.length = r.integer(n["length"], entry + ".length");
    if (f.length < 0 || f.length > 8) r.fail(n["length"], entry + ".length", "must be 0..8");
  }
  if (n["cycle_end"]) {
    if (in_command) r.fail(n["cycle_end"], entry + ".cycle_end", "only status frames end a cycle");
    f.cycle_end = r.boolean(n["cycle_end"], entry + ".cycle_end");
  }
  if (n["fields"]) {
    const YAML::Node& fields = n["fields"];
    r.checkMapping(fields, entry + ".fields");
    std::map<int, std::string> owner;  // byte -> field
    for (auto it = fields.begin(); it != fields.end(); ++it) {
      const std::string key = it->first.Scalar();
      FieldSpec fs = parseField(r, key, it->first, it->second, entry + ".fields." + key, byte_order, in_command);
      for (int b : fs.bytes) {
        auto o = owner.find(b);
        if (o != owner.end())
          r.fail(it->first, entry + ".fields." + key,
                 "byte " + std::to_string(b) + " is also used by field '" + o->second + "' (overlapping bytes)");
        owner[b] = key;
        if (f.length >= 0 && b >= f.length)
          r.fail(it->first, entry + ".fields." + key,
                 "byte " + std::to_string(b) + " lies beyond the frame's length " + std::to_string(f.length));
      }
      for (const auto& other : f.fields)
        if (other.signal == fs.signal) r.fail(it->first, entry + ".fields." + key, "signal given twice");
      f.fields.push_back(fs);
    }
  }
  return f;
}

}  // namespace

const char* signalName(Signal s) { return s < Signal::kCount ? info(s).name : "?"; }

bool signalFromName(const std::string& name, Signal* s) {
  for (const auto& i : kSignals)
    if (name == i.name) {
      *s = i.signal;
      return true;
    }
  return false;
}

// --------------------------------------------------------------- FieldSpec --

int FieldSpec::width() const {
  switch (type) {
    case FieldType::U8: case FieldType::I8: return 1;
    case FieldType::U16: case FieldType::I16: return 2;
    default: return 4;
  }
}

int64_t FieldSpec::rawMin() const {
  if (!isSigned()) return 0;
  return -(int64_t(1) << (8 * width() - 1));
}
int64_t FieldSpec::rawMax() const {
  return isSigned() ? (int64_t(1) << (8 * width() - 1)) - 1 : (int64_t(1) << (8 * width())) - 1;
}

int64_t FieldSpec::extract(const uint8_t* data) const {
  uint64_t u = 0;
  for (int b : bytes) u = (u << 8) | data[b];
  const int bits = 8 * width();
  if (isSigned() && (u >> (bits - 1)) & 1u) return static_cast<int64_t>(u) - (int64_t(1) << bits);
  return static_cast<int64_t>(u);
}

void FieldSpec::insert(int64_t raw, uint8_t* data) const {
  uint64_t u = static_cast<uint64_t>(raw);
  for (int i = static_cast<int>(bytes.size()) - 1; i >= 0; --i) {
    data[bytes[i]] = static_cast<uint8_t>(u & 0xFF);
    u >>= 8;
  }
}

double FieldSpec::toSi(int64_t raw) const {
  if (is_flag) return (static_cast<uint32_t>(raw) & mask) == equals ? 1.0 : 0.0;
  return (static_cast<double>(raw) / scale + offset) * to_si;
}

int64_t FieldSpec::fromSi(double si, bool* saturated) const {
  double raw_d;
  if (is_flag) {
    // A set flag writes `equals`; a cleared one writes its complement under the mask.
    raw_d = si != 0 ? equals : static_cast<double>((~equals) & mask & static_cast<uint32_t>(rawMax()));
  } else {
    raw_d = std::round((si / to_si - offset) * scale);
  }
  bool sat = false;
  if (!std::isfinite(raw_d)) {
    raw_d = 0;
    sat = true;
  }
  int64_t raw;
  if (raw_d < static_cast<double>(rawMin())) {
    raw = rawMin();
    sat = true;
  } else if (raw_d > static_cast<double>(rawMax())) {
    raw = rawMax();
    sat = true;
  } else {
    raw = static_cast<int64_t>(raw_d);
  }
  if (saturated) *saturated = sat;
  return raw;
}

bool FieldSpec::validSi(double si) const {
  if (!has_valid) return std::isfinite(si);
  const double u = si / to_si;
  return u >= valid_min && u <= valid_max;
}

std::string FieldSpec::valueName(int64_t raw) const {
  auto it = values.find(raw);
  return it == values.end() ? "" : it->second;
}

// --------------------------------------------------------------- FrameSpec --

int FrameSpec::minLength() const {
  int n = 0;
  for (const auto& f : fields)
    for (int b : f.bytes) n = std::max(n, b + 1);
  return n;
}

const FieldSpec* FrameSpec::field(Signal s) const {
  for (const auto& f : fields)
    if (f.signal == s) return &f;
  return nullptr;
}

// --------------------------------------------------------- ProtocolProfile --

namespace {

ProtocolProfile fromReader(const YamlReader& r) {
  const YAML::Node& root = r.root();
  ProtocolProfile p;
  p.source = r.source();
  r.checkKeys(root, "", {"name", "description", "bitrate", "byte_order", "drive_modes", "commands", "status",
                         "actions"});
  if (!root["name"]) r.fail(root, "", "missing 'name'");
  p.name = r.string(root["name"], "name");
  if (root["description"]) p.description = r.string(root["description"], "description");
  if (root["bitrate"]) {
    p.bitrate = r.integer(root["bitrate"], "bitrate");
    static const int kRates[] = {10000, 20000, 50000, 100000, 125000, 250000, 500000, 800000, 1000000};
    if (std::find(std::begin(kRates), std::end(kRates), p.bitrate) == std::end(kRates))
      r.fail(root["bitrate"], "bitrate", "not a standard CAN bit rate (10k, 20k, 50k, 100k, 125k, 250k, 500k, "
                                         "800k, 1M)");
  }
  std::string order = "big";
  if (root["byte_order"]) {
    order = r.string(root["byte_order"], "byte_order");
    if (order != "big" && order != "little") r.fail(root["byte_order"], "byte_order", "must be big or little");
  }
  // commands: motion first
  if (!root["commands"]) r.fail(root, "", "missing 'commands' (at least 'motion')");
  const YAML::Node& cmds = root["commands"];
  r.checkMapping(cmds, "commands");
  if (!cmds["motion"]) r.fail(cmds, "commands", "missing 'motion' (the frame sent every keep-alive period)");
  p.commands.push_back(parseFrame(r, cmds["motion"], "commands.motion", "motion", order, true));
  for (auto it = cmds.begin(); it != cmds.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (key == "motion") continue;
    p.commands.push_back(parseFrame(r, it->second, "commands." + key, key, order, true));
  }
  const FrameSpec& motion = p.commands.front();
  if (!motion.field(Signal::Velocity) || !motion.field(Signal::YawRate))
    r.fail(cmds["motion"], "commands.motion", "needs the fields 'velocity' and 'yaw_rate'");
  if (!root["status"]) r.fail(root, "", "missing 'status' (the frames the chassis sends)");
  const YAML::Node& st = root["status"];
  if (!st.IsSequence() || st.size() == 0) r.fail(st, "status", "expected a non-empty list of frames");
  for (size_t i = 0; i < st.size(); ++i)
    p.status.push_back(parseFrame(r, st[i], "status[" + std::to_string(i) + "]", "", order, false));
  // identifiers unique across the profile
  std::set<std::pair<uint32_t, bool>> ids;
  std::set<std::string> names;
  auto check_unique = [&](const FrameSpec& f, const YAML::Node& where) {
    if (!ids.insert({f.id, f.extended}).second)
      r.fail(where, f.name, "identifier " + hexId(f.id) + " is used by two frames");
    if (!names.insert(f.name).second) r.fail(where, f.name, "frame name '" + f.name + "' is used twice");
  };
  for (auto it = cmds.begin(); it != cmds.end(); ++it) {
    const std::string key = it->first.Scalar();
    for (const auto& c : p.commands)
      if (c.name == key) check_unique(c, it->second);
  }
  for (size_t i = 0; i < st.size(); ++i) check_unique(p.status[i], st[i]);
  bool odometry = (p.hasStatus(Signal::LeftWheelDisplacement) && p.hasStatus(Signal::RightWheelDisplacement)) ||
                  (p.hasStatus(Signal::LeftWheelSpeed) && p.hasStatus(Signal::RightWheelSpeed));
  if (!odometry)
    r.fail(st, "status", "needs left/right_wheel_displacement or left/right_wheel_speed (the odometry source)");
  // drive modes: names from operational_mode's values
  if (root["drive_modes"]) {
    const YAML::Node& dm = root["drive_modes"];
    if (!dm.IsSequence()) r.fail(dm, "drive_modes", "expected a list of operational_mode value names");
    const FrameSpec* mf = p.statusWith(Signal::OperationalMode);
    if (!mf) r.fail(dm, "drive_modes", "no status field 'operational_mode' to compare with");
    const FieldSpec* f = mf->field(Signal::OperationalMode);
    for (const auto& m : dm) {
      const std::string name = r.string(m, "drive_modes");
      bool found = false;
      for (const auto& kv : f->values) found = found || kv.second == name;
      if (!found) r.fail(m, "drive_modes", "'" + name + "' is not a value name of operational_mode");
      p.drive_modes.push_back(name);
    }
  }
  if (root["actions"]) {
    const YAML::Node& acts = root["actions"];
    r.checkKeys(acts, "actions", {"enable", "disable", "estop", "reset_integrators"});
    for (auto it = acts.begin(); it != acts.end(); ++it) {
      const std::string key = it->first.Scalar();
      const std::string entry = "actions." + key;
      if (!it->second.IsSequence()) r.fail(it->second, entry, "expected a list of frames");
      std::vector<ActionStep> steps;
      for (const auto& s : it->second) {
        r.checkMapping(s, entry);
        if (!s["frame"]) r.fail(s, entry, "missing 'frame' (a command frame's name)");
        ActionStep step;
        step.frame = r.string(s["frame"], entry + ".frame");
        const FrameSpec* fs = p.command(step.frame);
        if (!fs) r.fail(s["frame"], entry + ".frame", "no command frame '" + step.frame + "'");
        for (auto kv = s.begin(); kv != s.end(); ++kv) {
          const std::string k = kv->first.Scalar();
          if (k == "frame") continue;
          Signal sig;
          if (!signalFromName(k, &sig) || !fs->field(sig))
            r.fail(kv->first, entry, "frame '" + step.frame + "' has no field '" + k + "'");
          const FieldSpec* fld = fs->field(sig);
          double v = 0;
          const std::string text = kv->second.IsScalar() ? kv->second.Scalar() : "";
          bool named = false;
          for (const auto& e : fld->values)
            if (e.second == text) {
              v = static_cast<double>(e.first);
              named = true;
            }
          if (!named) {
            if (fld->to_si != 1 || fld->scale != 1 || fld->offset != 0 || fld->unit != "count") {
              v = r.number(kv->second, entry + "." + k);  // in the field's unit
              v = v * fld->to_si;
            } else {
              v = static_cast<double>(readUnsigned(r, kv->second, entry + "." + k, uint64_t(fld->rawMax())));
            }
          }
          step.values[sig] = v;
        }
        steps.push_back(step);
      }
      p.actions[key] = steps;
    }
  }
  return p;
}

}  // namespace

ProtocolProfile ProtocolProfile::load(const std::string& path) {
  return fromReader(YamlReader::load(path, "chassis protocol profile"));
}

ProtocolProfile ProtocolProfile::parse(const std::string& yaml, const std::string& source) {
  return fromReader(YamlReader::parse(yaml, source));
}

const FrameSpec* ProtocolProfile::command(const std::string& name) const {
  for (const auto& c : commands)
    if (c.name == name) return &c;
  return nullptr;
}

const FrameSpec* ProtocolProfile::statusFrame(uint32_t id, bool extended) const {
  for (const auto& s : status)
    if (s.id == id && s.extended == extended) return &s;
  return nullptr;
}

const FrameSpec* ProtocolProfile::commandFrame(uint32_t id, bool extended) const {
  for (const auto& s : commands)
    if (s.id == id && s.extended == extended) return &s;
  return nullptr;
}

const FrameSpec* ProtocolProfile::statusWith(Signal sig) const {
  for (const auto& s : status)
    if (s.field(sig)) return &s;
  return nullptr;
}

bool ProtocolProfile::isDriveMode(int64_t raw) const {
  const FrameSpec* f = statusWith(Signal::OperationalMode);
  if (!f || drive_modes.empty()) return true;
  const std::string name = f->field(Signal::OperationalMode)->valueName(raw);
  return std::find(drive_modes.begin(), drive_modes.end(), name) != drive_modes.end();
}

std::vector<uint32_t> ProtocolProfile::statusIds() const {
  std::vector<uint32_t> ids;
  for (const auto& s : status) ids.push_back(s.id);
  return ids;
}

}  // namespace chassis
}  // namespace robobim
