// The gimbal's fault bits stand in three places that must agree: the
// firmware (gimbal_control.h GC_FAULT_*, GC_FAULTS_TRIP, GC_FAULT_LIST), the
// message robobim/GimbalStatus (FAULT_*, FAULTS_TRIP) and the host driver's
// names (gimbal::faultNames). A bit renumbered in one of them fails here.
#include "robobim/gimbal/protocol.h"

#include <robobim/GimbalStatus.h>

#include "gimbal_control.h"

#include <gtest/gtest.h>

using robobim::GimbalStatus;

TEST(GimbalFaults, MessageBitsEqualTheFirmwareBits) {
  EXPECT_EQ(GimbalStatus::FAULT_COMMAND_TIMEOUT, GC_FAULT_COMMAND_TIMEOUT);
  EXPECT_EQ(GimbalStatus::FAULT_HARD_LIMIT, GC_FAULT_HARD_LIMIT);
  EXPECT_EQ(GimbalStatus::FAULT_ENCODER_JUMP, GC_FAULT_ENCODER_JUMP);
  EXPECT_EQ(GimbalStatus::FAULT_ENCODER_STALE, GC_FAULT_ENCODER_STALE);
  EXPECT_EQ(GimbalStatus::FAULT_WATCHDOG_RESET, GC_FAULT_WATCHDOG_RESET);
  EXPECT_EQ(GimbalStatus::FAULT_CONTROL_OVERRUN, GC_FAULT_CONTROL_OVERRUN);
  EXPECT_EQ(GimbalStatus::FAULT_CLOCK_FALLBACK, GC_FAULT_CLOCK_FALLBACK);
  EXPECT_EQ(GimbalStatus::FAULT_INTERNAL, GC_FAULT_INTERNAL);
  EXPECT_EQ(GimbalStatus::FAULT_ALIGN, GC_FAULT_ALIGN);
  EXPECT_EQ(GimbalStatus::FAULTS_TRIP, GC_FAULTS_TRIP);
  EXPECT_EQ(GimbalStatus::FAULT_LINK_DOWN, robobim::gimbal::kFaultLinkDown);
  EXPECT_EQ(GimbalStatus::FAULT_VERSION_MISMATCH, robobim::gimbal::kFaultVersionMismatch);
}

TEST(GimbalFaults, EveryBitHasOneNameAndTheListCoversTheFirmware) {
  uint32_t all = 0;
  int count = 0;
#define ROBOBIM_COLLECT(mask, name) \
  all |= (mask);                    \
  ++count;                          \
  EXPECT_EQ(robobim::gimbal::faultNames(mask), name);
  GC_FAULT_LIST(ROBOBIM_COLLECT)
#undef ROBOBIM_COLLECT
  EXPECT_EQ(count, 9);
  EXPECT_EQ(__builtin_popcount(all), count) << "two faults share a bit";
  EXPECT_EQ(GC_FAULTS_TRIP & ~all, 0u) << "a tripping fault is not in GC_FAULT_LIST";
  EXPECT_LT(all, 1u << 16) << "firmware bits are 0-15; 16+ are the host's";
  EXPECT_EQ(robobim::gimbal::faultNames(GimbalStatus::FAULT_LINK_DOWN | GimbalStatus::FAULT_HARD_LIMIT),
            "hard_limit,link_down");
  EXPECT_EQ(robobim::gimbal::faultNames(1u << 20), "bit20");
}
