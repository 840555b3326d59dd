#pragma once

// Serial speeds through Linux's termios2 interface (TCGETS2 / TCSETS2 with BOTHER), for the rates that have no
// termios B-constant: Feetech's STS/SMS baud table (LeRobot's STS_SMS_SERIES_BAUDRATE_TABLE) has 128000 and 250000.
// A file of its own because <asm/termbits.h>, which declares struct termios2, redefines struct termios and the B
// constants of <termios.h>: the two headers cannot meet in one translation unit.

#include <string>

namespace tb::feetech::internal {

/// Sets the input and output speed of the terminal `fd` to `baud_rate` baud (BOTHER), leaving every other
/// setting as it is. @return an empty string on success, else what failed ("TCSETS2 failed: <strerror>").
std::string SetBaudRateTermios2(int fd, int baud_rate);

/// The output speed the kernel reports for the terminal `fd` (TCGETS2's c_ospeed), or -1 if it cannot be read.
int ReadBaudRateTermios2(int fd);

}  // namespace tb::feetech::internal
