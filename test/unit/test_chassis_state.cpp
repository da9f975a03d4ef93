// Every transition of the chassis driver's state machine (state_machine.h).
#include "robobim/chassis/state_machine.h"

#include <gtest/gtest.h>

using namespace robobim::chassis;

namespace {
StateMachine inMode(Mode m) {
  StateMachine s;
  switch (m) {
    case Mode::Disconnected: break;
    case Mode::Disabled: s.onLinkUp(); break;
    case Mode::Enabled: s.onLinkUp(); s.requestEnable(); break;
    case Mode::Estop: s.onLinkUp(); s.estop("test"); break;
    case Mode::Fault: s.onLinkUp(); s.requestEnable(); s.onLinkLost(kFaultStatusTimeout, "silence"); s.onLinkUp(); break;
  }
  EXPECT_EQ(s.mode(), m);
  return s;
}
}  // namespace

TEST(ChassisStateMachine, StartsDisconnected) {
  StateMachine s;
  EXPECT_EQ(s.mode(), Mode::Disconnected);
  EXPECT_FALSE(s.linkHealthy());
  EXPECT_FALSE(s.driving());
  EXPECT_STREQ(toString(Mode::Disconnected), "DISCONNECTED");
  EXPECT_STREQ(toString(Mode::Fault), "FAULT");
}

TEST(ChassisStateMachine, FromDisconnected) {
  StateMachine s = inMode(Mode::Disconnected);
  EXPECT_NE(s.requestEnable(), "");  // no link: refused
  EXPECT_EQ(s.mode(), Mode::Disconnected);
  EXPECT_EQ(s.requestDisable(), "");
  EXPECT_EQ(s.requestReset(false), "");
  s.onLinkLost(kFaultTransport, "gone");
  EXPECT_EQ(s.mode(), Mode::Disconnected);
  s.onChassisFault(kFaultChassis, "x");
  EXPECT_EQ(s.mode(), Mode::Disconnected);
  s.onLinkUp();
  EXPECT_EQ(s.mode(), Mode::Disabled);
  StateMachine e = inMode(Mode::Disconnected);
  e.estop("button");
  EXPECT_EQ(e.mode(), Mode::Estop);
}

TEST(ChassisStateMachine, FromDisabled) {
  StateMachine s = inMode(Mode::Disabled);
  EXPECT_EQ(s.requestDisable(), "");
  EXPECT_EQ(s.mode(), Mode::Disabled);
  EXPECT_EQ(s.requestReset(false), "");
  EXPECT_EQ(s.mode(), Mode::Disabled);
  s.onChassisFault(kFaultChassis, "motors off");  // not driving: no fault
  EXPECT_EQ(s.mode(), Mode::Disabled);
  EXPECT_EQ(s.requestEnable(), "");
  EXPECT_EQ(s.mode(), Mode::Enabled);
  EXPECT_TRUE(s.driving());
  s = inMode(Mode::Disabled);
  s.onLinkLost(kFaultStatusTimeout, "no status for 120 ms");
  EXPECT_EQ(s.mode(), Mode::Fault);
  EXPECT_EQ(s.faults(), kFaultStatusTimeout);
  s = inMode(Mode::Disabled);
  s.estop("topic");
  EXPECT_EQ(s.mode(), Mode::Estop);
}

TEST(ChassisStateMachine, FromEnabled) {
  StateMachine s = inMode(Mode::Enabled);
  EXPECT_EQ(s.requestEnable(), "");
  EXPECT_EQ(s.mode(), Mode::Enabled);
  EXPECT_EQ(s.requestDisable(), "");
  EXPECT_EQ(s.mode(), Mode::Disabled);
  s = inMode(Mode::Enabled);
  s.onLinkLost(kFaultTransport, "port gone");
  EXPECT_EQ(s.mode(), Mode::Fault);
  EXPECT_NE(s.reason().find("while enabled"), std::string::npos);
  EXPECT_EQ(s.faults(), kFaultTransport);
  s = inMode(Mode::Enabled);
  s.onChassisFault(kFaultChassis, "motors off");
  EXPECT_EQ(s.mode(), Mode::Fault);
  EXPECT_EQ(s.faults(), kFaultChassis);
  s = inMode(Mode::Enabled);
  s.onLinkLost(kFaultBusOff, "bus-off");
  EXPECT_EQ(s.faults(), kFaultBusOff);
  s = inMode(Mode::Enabled);
  s.estop("service");
  EXPECT_EQ(s.mode(), Mode::Estop);
  EXPECT_NE(s.reason().find("service"), std::string::npos);
  s = inMode(Mode::Enabled);
  s.onLinkUp();
  EXPECT_EQ(s.mode(), Mode::Enabled);
}

TEST(ChassisStateMachine, EstopLatchesUntilReset) {
  StateMachine s = inMode(Mode::Estop);
  EXPECT_NE(s.requestEnable(), "");
  EXPECT_EQ(s.requestDisable(), "");
  s.onLinkLost(kFaultTransport, "gone");
  s.onLinkUp();
  s.onChassisFault(kFaultChassis, "x");
  s.estop("second source");
  EXPECT_EQ(s.mode(), Mode::Estop);
  EXPECT_NE(s.reason().find("test"), std::string::npos);  // the first source stays the reason
  // an asserted e-stop input refuses the reset
  EXPECT_NE(s.requestReset(true), "");
  EXPECT_EQ(s.mode(), Mode::Estop);
  EXPECT_EQ(s.requestReset(false), "");
  EXPECT_EQ(s.mode(), Mode::Disabled);  // never straight back to ENABLED
  // reset without a link: DISCONNECTED, then DISABLED when status comes
  s = inMode(Mode::Estop);
  s.onLinkLost(kFaultTransport, "gone");
  EXPECT_EQ(s.requestReset(false), "");
  EXPECT_EQ(s.mode(), Mode::Disconnected);
  s.onLinkUp();
  EXPECT_EQ(s.mode(), Mode::Disabled);
}

TEST(ChassisStateMachine, FaultLatchesUntilReset) {
  StateMachine s = inMode(Mode::Fault);
  EXPECT_TRUE(s.linkHealthy());  // status came back: still FAULT
  EXPECT_NE(s.requestEnable(), "");
  EXPECT_EQ(s.mode(), Mode::Fault);
  EXPECT_EQ(s.requestDisable(), "");
  s.onChassisFault(kFaultChassis, "x");
  s.onLinkLost(kFaultBusOff, "bus-off");
  EXPECT_EQ(s.mode(), Mode::Fault);
  EXPECT_EQ(s.faults(), kFaultStatusTimeout | kFaultBusOff);
  EXPECT_EQ(faultNames(s.faults()), "status_timeout,bus_off");
  s.onLinkUp();
  EXPECT_NE(s.requestReset(true), "");
  EXPECT_EQ(s.requestReset(false), "");
  EXPECT_EQ(s.mode(), Mode::Disabled);
  EXPECT_EQ(s.faults(), 0u);
  s = inMode(Mode::Fault);
  s.estop("button");
  EXPECT_EQ(s.mode(), Mode::Estop);
  s = inMode(Mode::Fault);
  s.onLinkLost(kFaultTransport, "gone");
  EXPECT_EQ(s.requestReset(false), "");
  EXPECT_EQ(s.mode(), Mode::Disconnected);
}
