// A pseudo-terminal for the simulated serial devices (the chassis' SLCAN
// adapter, the gimbal's virtual MCU) and their tests: the slave side in raw
// mode (no echo, no line discipline, as a USB serial port), the master side
// non-blocking. The one place this is set up (issue 12). Header-only; the
// user links libutil (openpty). ROS-free.
#pragma once

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace robobim {

struct RawPty {
  int master = -1;         // non-blocking
  int slave = -1;          // raw; the caller closes it or keeps it open
  std::string slave_path;  // e.g. /dev/pts/7, what the driver opens
};

// Opens a pty; false with *error = "openpty: <why>" when the system has none.
inline bool openRawPty(RawPty* pty, std::string* error = nullptr) {
  char name[256];
  if (openpty(&pty->master, &pty->slave, name, nullptr, nullptr) != 0) {
    if (error) *error = std::string("openpty: ") + std::strerror(errno);
    return false;
  }
  termios tio;
  tcgetattr(pty->slave, &tio);
  cfmakeraw(&tio);
  tcsetattr(pty->slave, TCSANOW, &tio);
  fcntl(pty->master, F_SETFL, fcntl(pty->master, F_GETFL) | O_NONBLOCK);
  pty->slave_path = name;
  return true;
}

}  // namespace robobim
