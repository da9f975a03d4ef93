// The driver's mode (docs/chassis.md, "Safety"):
//
//   DISCONNECTED  no status from the chassis (port closed, nothing received)
//   DISABLED      status arrives; the base is held (zero commands)
//   ENABLED       explicitly enabled: cmd_vel is forwarded (limited)
//   ESTOP         latched e-stop; only an explicit reset clears it
//   FAULT         latched: the link was lost (status timeout, port gone,
//                 bus-off) or the chassis failed while ENABLED; only an
//                 explicit reset clears it
//
// Only DISABLED -> ENABLED enables (never by itself, never after a
// reconnect). E-stop wins from every mode. A reset clears ESTOP or FAULT to
// DISABLED (link healthy) or DISCONNECTED, and is refused while an e-stop
// input is still asserted. Pure logic, no clock, no I/O. ROS-free.
#pragma once

#include <cstdint>
#include <string>

namespace robobim {
namespace chassis {

enum class Mode : uint8_t { Disconnected = 0, Disabled = 1, Enabled = 2, Estop = 3, Fault = 4 };
const char* toString(Mode m);

// Fault bits (robobim/ChassisStatus FAULT_*).
enum FaultBits : uint32_t {
  kFaultStatusTimeout = 1u << 0,  // status frames missing > status_timeout
  kFaultTransport = 1u << 1,      // port or socket lost
  kFaultBusOff = 1u << 2,         // CAN controller bus-off
  kFaultChassis = 1u << 3,        // the chassis left its drive mode / motors off
  kFaultEnableTimeout = 1u << 4,  // the chassis did not confirm the enable in time
};
std::string faultNames(uint32_t faults);

class StateMachine {
 public:
  Mode mode() const { return mode_; }
  bool linkHealthy() const { return link_; }
  bool driving() const { return mode_ == Mode::Enabled; }
  // Why the machine is in its mode (fault text, e-stop source, refusal).
  const std::string& reason() const { return reason_; }
  uint32_t faults() const { return faults_; }  // latched bits (cleared by reset)
  uint64_t transitions() const { return transitions_; }

  // Status frames arrive (again).
  void onLinkUp();
  // Transport closed, status timeout or bus-off (`fault` = the bit).
  void onLinkLost(uint32_t fault, const std::string& why);
  // The chassis reports a failure while driving (motors off, mode left,
  // enable not confirmed).
  void onChassisFault(uint32_t fault, const std::string& why);
  // Each returns "" when accepted (or already in that mode), else why not.
  std::string requestEnable();
  std::string requestDisable();
  void estop(const std::string& source);
  std::string requestReset(bool estop_input_asserted);

 private:
  void go(Mode m, const std::string& why);
  Mode mode_ = Mode::Disconnected;
  bool link_ = false;
  std::string reason_ = "no status from the chassis yet";
  uint32_t faults_ = 0;
  uint64_t transitions_ = 0;
};

}  // namespace chassis
}  // namespace robobim
