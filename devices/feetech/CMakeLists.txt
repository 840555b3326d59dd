# tb::feetech -- the Feetech STS/SMS bus: the pure protocol codec, a POSIX serial port, bus transactions, the SO-101
# leader (a tb::devices::LeaderDevice), LeRobot calibration files and the flow that makes them, and an emulated
# bus on a pseudo-terminal for tests. Raw servo ticks never leave this target.
add_library(tb_feetech
  protocol.cc
  serial_port.cc
  serial_speed.cc
  bus.cc
  calibration.cc
  angle_convention.cc
  so101_leader.cc
  emulated_bus.cc
  emulated_leader.cc
)
add_library(tb::feetech ALIAS tb_feetech)
find_package(Threads REQUIRED)
target_link_libraries(tb_feetech
  PUBLIC tb::devices Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json)  # calibration JSON only; the headers do not expose it
# The emulator uses posix_openpt/grantpt/unlockpt (glibc itself), so libutil (openpty) is not needed.
tb_configure_target(tb_feetech)
