# Feetech / SO-101 tests: the codec against the reference byte vectors, and the real serial driver against the
# emulated bus on a pseudo-terminal (no hardware). Each test is short; faults are seeded.
tb_add_test(feetech_tests
  SOURCES
    feetech_protocol_test.cc
    serial_so101_test.cc
    calibrate_test.cc
    calibration_files_test.cc
    angle_convention_test.cc
    leader_lifecycle_test.cc
  LIBS tb::feetech tb::replay
  LABELS devices)

# The CLI end to end: `teleopbench emulate so101` in the background, `teleopbench calibrate` against it, SIGTERM.
add_test(NAME device_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/device_cli_test.sh $<TARGET_FILE:teleopbench>)
set_tests_properties(device_cli PROPERTIES LABELS "devices;cli" TIMEOUT 60)

# The leader calibration flags end to end: --angle-convention, --id in LeRobot's folder, plain-text .calib files.
add_test(NAME calibration_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/calibration_cli_test.sh $<TARGET_FILE:teleopbench>)
set_tests_properties(calibration_cli PROPERTIES LABELS "devices;cli" TIMEOUT 120)

# The device layer's own parts: the synthetic leader.
tb_add_test(device_tests
  SOURCES profile_leader_test.cc
  LIBS tb::devices
  LABELS devices)

# Its own executable: it links the allocation counter, which replaces operator new.
tb_add_test(feetech_allocation_tests
  SOURCES so101_allocation_test.cc
  LIBS tb::feetech tb_allocation_counter
  LABELS devices)
