#include "robobim/chassis/codec.h"

#include <cmath>
#include <cstdio>

namespace robobim {
namespace chassis {

const char* toString(DecodeResult r) {
  switch (r) {
    case DecodeResult::Ok: return "ok";
    case DecodeResult::Unknown: return "unknown identifier";
    case DecodeResult::Malformed: return "malformed";
    case DecodeResult::OutOfRange: return "out of range";
  }
  return "?";
}

void DecodeCounters::count(DecodeResult r) {
  switch (r) {
    case DecodeResult::Ok: ++ok; break;
    case DecodeResult::Unknown: ++unknown; break;
    case DecodeResult::Malformed: ++malformed; break;
    case DecodeResult::OutOfRange: ++out_of_range; break;
  }
}

double DecodedFrame::get(Signal s, double fallback) const {
  for (const auto& v : values)
    if (v.field->signal == s) return v.value;
  return fallback;
}

bool DecodedFrame::has(Signal s) const {
  for (const auto& v : values)
    if (v.field->signal == s) return true;
  return false;
}

ProtocolCodec::ProtocolCodec(ProtocolProfile profile) : profile_(std::move(profile)) {}

DecodeResult ProtocolCodec::decode(const CanFrame& frame, DecodedFrame* out, std::string* why, bool commands) const {
  const FrameSpec* spec = profile_.statusFrame(frame.id, frame.extended);
  bool is_command = false;
  if (!spec && commands) {
    spec = profile_.commandFrame(frame.id, frame.extended);
    is_command = spec != nullptr;
  }
  if (!spec) {
    // The same number in the other identifier format is a known frame sent wrongly.
    if (profile_.statusFrame(frame.id, !frame.extended) ||
        (commands && profile_.commandFrame(frame.id, !frame.extended))) {
      if (why) *why = frame.str() + ": identifier format (standard/extended) does not match the profile";
      return DecodeResult::Malformed;
    }
    if (why) *why = frame.str() + ": identifier not in profile " + profile_.name;
    return DecodeResult::Unknown;
  }
  if (frame.rtr) {
    if (why) *why = frame.str() + ": remote frame for data frame " + spec->name;
    return DecodeResult::Malformed;
  }
  if (spec->length >= 0 ? frame.dlc != spec->length : frame.dlc < spec->minLength()) {
    if (why) {
      *why = frame.str() + ": " + spec->name + " with " + std::to_string(frame.dlc) + " data bytes (expected " +
             (spec->length >= 0 ? std::to_string(spec->length) : "at least " + std::to_string(spec->minLength())) +
             ")";
    }
    return DecodeResult::Malformed;
  }
  out->spec = spec;
  out->is_command = is_command;
  out->values.clear();
  out->values.reserve(spec->fields.size());
  for (const auto& f : spec->fields) {
    DecodedValue v;
    v.field = &f;
    v.raw = f.extract(frame.data.data());
    v.value = f.toSi(v.raw);
    if (!f.validSi(v.value)) {
      if (why) {
        char b[160];
        std::snprintf(b, sizeof(b), ": %s.%s = %g %s outside [%g, %g]", spec->name.c_str(), f.name.c_str(),
                      v.value / f.to_si, f.unit.c_str(), f.valid_min, f.valid_max);
        *why = frame.str() + b;
      }
      return DecodeResult::OutOfRange;
    }
    out->values.push_back(v);
  }
  return DecodeResult::Ok;
}

CanFrame ProtocolCodec::encode(const FrameSpec& spec, const std::vector<std::pair<Signal, double>>& values,
                               int* saturated) const {
  CanFrame f;
  f.id = spec.id;
  f.extended = spec.extended;
  f.dlc = static_cast<uint8_t>(spec.sendLength());
  for (const auto& field : spec.fields) {
    double v = 0;
    bool given = false;
    for (const auto& kv : values)
      if (kv.first == field.signal) {
        v = kv.second;
        given = true;
      }
    bool sat = false;
    if (given && field.has_valid && !field.is_flag) {
      const double lo = field.valid_min * field.to_si, hi = field.valid_max * field.to_si;
      if (v < lo || v > hi) {
        v = v < lo ? lo : hi;
        if (saturated) ++*saturated;
      }
    }
    // An absent signal is raw 0 (not "SI 0", which an offset would move).
    const int64_t raw = given ? field.fromSi(v, &sat) : 0;
    if (sat && saturated) ++*saturated;
    field.insert(raw, f.data.data());
  }
  return f;
}

CanFrame ProtocolCodec::encodeMotion(double velocity, double yaw_rate, int* saturated) const {
  return encode(profile_.motion(), {{Signal::Velocity, velocity}, {Signal::YawRate, yaw_rate}}, saturated);
}

std::vector<CanFrame> ProtocolCodec::encodeAction(const std::string& action) const {
  std::vector<CanFrame> frames;
  auto it = profile_.actions.find(action);
  if (it == profile_.actions.end()) return frames;
  for (const auto& step : it->second) {
    const FrameSpec* spec = profile_.command(step.frame);
    if (!spec) continue;  // checked at load
    std::vector<std::pair<Signal, double>> values(step.values.begin(), step.values.end());
    // Configuration values are raw numbers: write them as given.
    CanFrame f = encode(*spec, {}, nullptr);
    for (const auto& kv : values) {
      const FieldSpec* field = spec->field(kv.first);
      const bool raw = field->unit == "count" && field->scale == 1 && field->offset == 0;
      field->insert(raw ? static_cast<int64_t>(kv.second) : field->fromSi(kv.second, nullptr), f.data.data());
    }
    frames.push_back(f);
  }
  return frames;
}

void ChassisReport::apply(const DecodedFrame& f) {
  for (const auto& v : f.values) {
    const size_t i = static_cast<size_t>(v.field->signal);
    value[i] = v.value;
    raw[i] = v.raw;
    valid[i] = true;
  }
  if (f.spec && f.spec->cycle_end) ++cycles;
}

}  // namespace chassis
}  // namespace robobim
