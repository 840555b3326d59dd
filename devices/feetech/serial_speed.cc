#include "devices/feetech/serial_speed.h"

// Only the kernel's terminal definitions here (see serial_speed.h): no <termios.h>.
#include <asm/termbits.h>
#include <sys/ioctl.h>

#include <cerrno>
#include <cstring>

namespace tb::feetech::internal {

std::string SetBaudRateTermios2(int fd, int baud_rate) {
  termios2 tio{};
  if (::ioctl(fd, TCGETS2, &tio) != 0) return std::string("TCGETS2 failed: ") + std::strerror(errno);
  // BOTHER in the speed bits says "the speed is in c_ispeed / c_ospeed" (the kernel's tty_termios_baud_rate()).
  tio.c_cflag &= ~static_cast<tcflag_t>(CBAUD | (CBAUD << IBSHIFT));
  tio.c_cflag |= BOTHER | (BOTHER << IBSHIFT);  // output and input
  tio.c_ispeed = static_cast<speed_t>(baud_rate);
  tio.c_ospeed = static_cast<speed_t>(baud_rate);
  if (::ioctl(fd, TCSETS2, &tio) != 0) return std::string("TCSETS2 failed: ") + std::strerror(errno);
  return {};
}

int ReadBaudRateTermios2(int fd) {
  termios2 tio{};
  if (::ioctl(fd, TCGETS2, &tio) != 0) return -1;
  return static_cast<int>(tio.c_ospeed);
}

}  // namespace tb::feetech::internal
