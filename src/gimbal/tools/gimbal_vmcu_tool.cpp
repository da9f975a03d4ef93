// robobim gimbal-vmcu: the gimbal firmware (app, controller, protocol) on
// the plant model behind a pty, for driver bring-up without hardware.
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <unistd.h>

#include "robobim/gimbal/virtual_mcu.h"

static volatile std::sig_atomic_t stop_requested = 0;
static void on_signal(int) { stop_requested = 1; }

int main(int argc, char** argv) {
  std::string link;
  robobim::gimbal::VirtualMcu::Options opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf(
          "Usage: robobim gimbal-vmcu [--link PATH] [--rate HZ] [--angle RAD]\n\n"
          "Runs the gimbal firmware's portable code (protocol, app, controller) on the\n"
          "plant model in real time behind a pseudo-terminal and prints its path.\n"
          "  --link PATH  also create a symlink PATH -> the pty (a stable port name)\n"
          "  --rate HZ    initial telemetry rate (default 500)\n"
          "  --angle RAD  initial axis angle (default 0)\n"
          "Then e.g.: roslaunch robobim gimbal.launch port:=PATH\n");
      return 0;
    } else if (a == "--link" && i + 1 < argc) {
      link = argv[++i];
    } else if (a == "--rate" && i + 1 < argc) {
      opt.telemetry_hz = static_cast<uint32_t>(std::atoi(argv[++i]));
    } else if (a == "--angle" && i + 1 < argc) {
      opt.initial_angle = static_cast<float>(std::atof(argv[++i]));
    } else {
      std::fprintf(stderr, "gimbal-vmcu: unknown argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  robobim::gimbal::VirtualMcu mcu(opt);
  std::string err;
  if (!mcu.start(&err)) {
    std::fprintf(stderr, "gimbal-vmcu: %s\n", err.c_str());
    return 1;
  }
  if (!link.empty()) {
    ::unlink(link.c_str());
    if (::symlink(mcu.path().c_str(), link.c_str()) != 0) {
      std::fprintf(stderr, "gimbal-vmcu: cannot create %s: %s\n", link.c_str(), std::strerror(errno));
      return 1;
    }
  }
  std::printf("%s\n", link.empty() ? mcu.path().c_str() : link.c_str());
  std::fflush(stdout);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  while (!stop_requested) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  mcu.stop();
  if (!link.empty()) ::unlink(link.c_str());
  return 0;
}
