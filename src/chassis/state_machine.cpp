#include "robobim/chassis/state_machine.h"

namespace robobim {
namespace chassis {

const char* toString(Mode m) {
  switch (m) {
    case Mode::Disconnected: return "DISCONNECTED";
    case Mode::Disabled: return "DISABLED";
    case Mode::Enabled: return "ENABLED";
    case Mode::Estop: return "ESTOP";
    case Mode::Fault: return "FAULT";
  }
  return "?";
}

std::string faultNames(uint32_t f) {
  static const char* const names[] = {"status_timeout", "transport", "bus_off", "chassis", "enable_timeout"};
  std::string s;
  for (int i = 0; i < 5; ++i)
    if (f & (1u << i)) s += (s.empty() ? "" : ",") + std::string(names[i]);
  return s;
}

void StateMachine::go(Mode m, const std::string& why) {
  if (m != mode_) ++transitions_;
  mode_ = m;
  reason_ = why;
}

void StateMachine::onLinkUp() {
  link_ = true;
  if (mode_ == Mode::Disconnected) go(Mode::Disabled, "status from the chassis");
}

void StateMachine::onLinkLost(uint32_t fault, const std::string& why) {
  link_ = false;
  if (mode_ == Mode::Disabled || mode_ == Mode::Enabled) {
    faults_ |= fault;
    go(Mode::Fault, why + (mode_ == Mode::Enabled ? " while enabled" : ""));
  } else if (mode_ == Mode::Fault) {
    faults_ |= fault;  // DISCONNECTED stays; ESTOP and FAULT stay latched
  }
}

void StateMachine::onChassisFault(uint32_t fault, const std::string& why) {
  if (mode_ != Mode::Enabled) return;
  faults_ |= fault;
  go(Mode::Fault, why);
}

std::string StateMachine::requestEnable() {
  switch (mode_) {
    case Mode::Enabled: return "";
    case Mode::Disabled: go(Mode::Enabled, "enabled on request"); return "";
    case Mode::Disconnected: return "no status from the chassis (" + reason_ + ")";
    case Mode::Estop: return "e-stop latched (" + reason_ + "): reset first";
    case Mode::Fault: return "fault latched (" + reason_ + "): reset first";
  }
  return "?";
}

std::string StateMachine::requestDisable() {
  if (mode_ == Mode::Enabled) go(Mode::Disabled, "disabled on request");
  return "";
}

void StateMachine::estop(const std::string& source) {
  if (mode_ == Mode::Estop) return;  // the first source stays the reason
  go(Mode::Estop, "e-stop: " + source);
}

std::string StateMachine::requestReset(bool estop_input_asserted) {
  if (mode_ != Mode::Estop && mode_ != Mode::Fault) return "";
  if (estop_input_asserted) return "an e-stop input is still asserted: release it first";
  faults_ = 0;
  if (link_)
    go(Mode::Disabled, "reset");
  else
    go(Mode::Disconnected, "reset; no status from the chassis");
  return "";
}

}  // namespace chassis
}  // namespace robobim
