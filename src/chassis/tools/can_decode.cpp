// robobim can-decode: decodes a `candump -l` log with a chassis protocol
// profile (docs/chassis.md): one line per frame with the profile's frame
// name and signal values in the profile's units, then a summary.
#include "robobim/chassis/codec.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <string>

using namespace robobim::chassis;

namespace {

void usage(FILE* f) {
  std::fprintf(f,
               "Usage: robobim can-decode LOG --profile PROFILE [--status-only] [--summary] [--raw]\n"
               "\n"
               "Decodes a candump log (`candump -l can0`, or `candump -L`) with a chassis protocol\n"
               "profile (config/chassis/*.yaml). Each frame prints as\n"
               "  TIME IFACE ID#DATA  FRAME  signal=value unit ...\n"
               "with values in the profile's units (enumerations by name). Frames the profile does\n"
               "not know print as 'unknown'; frames of a known identifier with the wrong length or a\n"
               "value outside its valid range print why. A summary ends the output.\n"
               "  --profile P     the protocol profile (required)\n"
               "  --status-only   do not decode the command frames the driver sends\n"
               "  --summary       print the summary only\n"
               "  --raw           print raw counts next to the values\n");
}

std::string formatValue(const DecodedValue& v, bool raw) {
  const FieldSpec& f = *v.field;
  char b[96];
  const std::string name = f.valueName(v.raw);
  if (!name.empty())
    std::snprintf(b, sizeof(b), "%s=%s", f.name.c_str(), name.c_str());
  else if (f.is_flag)
    std::snprintf(b, sizeof(b), "%s=%s", f.name.c_str(), v.value != 0 ? "yes" : "no");
  else if (f.unit == "count")
    std::snprintf(b, sizeof(b), "%s=%lld", f.name.c_str(), static_cast<long long>(v.raw));
  else
    std::snprintf(b, sizeof(b), "%s=%.5g %s", f.name.c_str(), v.value / f.to_si, f.unit.c_str());
  std::string s = b;
  if (raw) s += "(" + std::to_string(v.raw) + ")";
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string log, profile_path;
  bool commands = true, summary_only = false, raw = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      usage(stdout);
      return 0;
    } else if (a == "--profile" && i + 1 < argc) {
      profile_path = argv[++i];
    } else if (a == "--status-only") {
      commands = false;
    } else if (a == "--summary") {
      summary_only = true;
    } else if (a == "--raw") {
      raw = true;
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "can-decode: unknown option %s\n", a.c_str());
      usage(stderr);
      return 2;
    } else if (log.empty()) {
      log = a;
    } else {
      std::fprintf(stderr, "can-decode: one log file only\n");
      return 2;
    }
  }
  if (log.empty() || profile_path.empty()) {
    usage(stderr);
    return 2;
  }
  ProtocolProfile profile;
  try {
    profile = ProtocolProfile::load(profile_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "can-decode: %s\n", e.what());
    return 1;
  }
  std::ifstream in(log);
  if (!in) {
    std::fprintf(stderr, "can-decode: cannot read %s: %s\n", log.c_str(), std::strerror(errno));
    return 1;
  }
  const ProtocolCodec codec(profile);
  DecodeCounters counters;
  std::map<std::string, uint64_t> per_frame;
  std::map<std::string, uint64_t> unknown_ids;
  uint64_t bad_lines = 0, lines = 0;
  double t_first = NAN, t_last = NAN;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    ++lines;
    CandumpRecord rec;
    const std::string err = parseCandumpLine(line, &rec);
    if (!err.empty()) {
      ++bad_lines;
      std::fprintf(stderr, "%s:%d: %s\n", log.c_str(), lineno, err.c_str());
      continue;
    }
    if (std::isnan(t_first)) t_first = rec.time;
    t_last = rec.time;
    DecodedFrame d;
    std::string why;
    const DecodeResult r = codec.decode(rec.frame, &d, &why, commands);
    counters.count(r);
    if (r == DecodeResult::Ok) ++per_frame[(d.is_command ? "command " : "status ") + d.spec->name];
    if (r == DecodeResult::Unknown) ++unknown_ids[rec.frame.str().substr(0, rec.frame.str().find('#'))];
    if (summary_only) continue;
    std::string out = formatCandumpLine(rec);
    if (r == DecodeResult::Ok) {
      out += "  " + d.spec->name;
      for (const auto& v : d.values) out += " " + formatValue(v, raw);
    } else if (r == DecodeResult::Unknown) {
      out += "  unknown";
    } else {
      out += std::string("  ") + toString(r) + ": " + why;
    }
    std::printf("%s\n", out.c_str());
  }
  std::printf("# %s: %llu frames in %.3f s decoded with profile %s (%s)\n", log.c_str(),
              static_cast<unsigned long long>(lines - bad_lines), std::isnan(t_first) ? 0.0 : t_last - t_first,
              profile.name.c_str(), profile_path.c_str());
  for (const auto& kv : per_frame)
    std::printf("#   %-32s %llu\n", kv.first.c_str(), static_cast<unsigned long long>(kv.second));
  std::printf("#   decoded %llu, unknown %llu, malformed %llu, out of range %llu, unreadable lines %llu\n",
              static_cast<unsigned long long>(counters.ok), static_cast<unsigned long long>(counters.unknown),
              static_cast<unsigned long long>(counters.malformed),
              static_cast<unsigned long long>(counters.out_of_range), static_cast<unsigned long long>(bad_lines));
  if (!unknown_ids.empty()) {
    std::string ids;
    for (const auto& kv : unknown_ids) ids += " " + kv.first + "(" + std::to_string(kv.second) + ")";
    std::printf("#   unknown identifiers:%s\n", ids.c_str());
  }
  return 0;
}
