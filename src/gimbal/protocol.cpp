#include "robobim/gimbal/protocol.h"

#include "gimbal_control.h"

namespace robobim {
namespace gimbal {

std::string encode(const gp_msg& msg) {
  char buf[GP_MAX_LINE];
  const size_t n = gp_encode(&msg, buf, sizeof(buf));
  return std::string(buf, n);
}

gp_result decode(const std::string& line, gp_msg* msg) {
  size_t n = line.size();
  if (n > 0 && line[n - 1] == '\n') --n;
  return gp_decode_line(line.data(), n, msg);
}

static gp_msg plain(gp_msg_type type) {
  gp_msg m;
  gp_msg_init(&m, type, 0);
  return m;
}

gp_msg makeHello() { return plain(GP_MSG_HELLO); }
gp_msg makeKeepalive() { return plain(GP_MSG_KA); }
gp_msg makeArm() { return plain(GP_MSG_ARM); }
gp_msg makeDisarm() { return plain(GP_MSG_DISARM); }
gp_msg makeGet() { return plain(GP_MSG_GET); }

gp_msg makeMode(uint8_t mode, float angle, float velocity, float lo, float hi, float rate,
                bool arm) {
  gp_msg m = plain(GP_MSG_MODE);
  m.mode = mode;
  GP_SET(&m, GP_F_M);
  if (arm && mode != GP_MODE_DISABLED) {
    m.arm = 1;
    GP_SET(&m, GP_F_ARM);
  }
  switch (mode) {
    case GP_MODE_ANGLE:
      m.angle = angle;
      GP_SET(&m, GP_F_A);
      if (velocity > 0) {
        m.velocity = velocity;
        GP_SET(&m, GP_F_W);
      }
      break;
    case GP_MODE_VELOCITY:
      m.velocity = velocity;
      GP_SET(&m, GP_F_W);
      break;
    case GP_MODE_SWEEP:
      m.sweep_lo = lo;
      m.sweep_hi = hi;
      m.sweep_rate = rate;
      GP_SET(&m, GP_F_LO);
      GP_SET(&m, GP_F_HI);
      GP_SET(&m, GP_F_R);
      break;
    default:
      break;
  }
  return m;
}

std::string faultNames(uint32_t f) {
  struct Name {
    uint32_t mask;
    const char* name;
  };
#define ROBOBIM_FAULT_NAME(mask, name) {mask, name},
  static const Name names[] = {GC_FAULT_LIST(ROBOBIM_FAULT_NAME){kFaultLinkDown, "link_down"},
                               {kFaultVersionMismatch, "version_mismatch"}};
#undef ROBOBIM_FAULT_NAME
  std::string out;
  for (unsigned i = 0; i < 32; ++i) {
    const uint32_t bit = 1u << i;
    if (!(f & bit)) continue;
    if (!out.empty()) out += ",";
    const char* name = nullptr;
    for (const Name& n : names)
      if (n.mask == bit) name = n.name;
    out += name ? std::string(name) : "bit" + std::to_string(i);
  }
  return out;
}

}  // namespace gimbal
}  // namespace robobim
