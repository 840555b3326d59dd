# MCAP recording, joint traces and replay (tb::mcap, tb::replay), and the recording subcommands.
tb_add_test(mcap_tests
  SOURCES
    mcap_roundtrip_test.cc
    joint_trace_test.cc
    joint_units_test.cc
  LIBS tb::mcap tb::replay
  LABELS devices)

# The recording subcommands, from the tb::cli library teleopbench itself links.
tb_add_test(recording_command_tests
  SOURCES inspect_test.cc
  LIBS tb::cli
  LABELS devices cli)

# Its own executable: it links the allocation counter, which replaces operator new.
tb_add_test(replay_allocation_tests
  SOURCES replay_allocation_test.cc
  LIBS tb::replay tb_allocation_counter
  LABELS devices)

# XR tracker records (head, hands, controllers, pedals) in Isaac Teleop's layouts. Its own executable: it links the
# allocation counter (SampleAt and the codecs must not allocate).
tb_add_test(xr_mcap_tests
  SOURCES xr_mcap_test.cc
  LIBS tb::mcap tb::replay tb_allocation_counter
  LABELS devices)

# Interop with the reference TypeScript implementation (@mcap/core from npm; `npm ci` into the build tree).
add_test(NAME mcap_interop
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/interop/interop_test.sh $<TARGET_FILE:teleopbench> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR}/mcap_interop)
set_tests_properties(mcap_interop PROPERTIES LABELS "interop" SKIP_RETURN_CODE 77 TIMEOUT 300)
