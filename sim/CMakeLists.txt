# sim/ holds the MuJoCo follower (issue 4) and the command-line front end, the only place that catches exceptions.
add_subdirectory(mujoco)
add_subdirectory(scoring)
add_subdirectory(loop)

add_executable(teleopbench
  cli/main.cc
  cli/retarget_command.cc
  cli/run_command.cc
  cli/recording_commands.cc
  cli/device_commands.cc
)
target_link_libraries(teleopbench PRIVATE tb::pipeline tb::loop CLI11::CLI11 tb::mcap tb::replay)
if(TARGET tb::feetech)  # `record --device so101:PORT`
  target_link_libraries(teleopbench PRIVATE tb::feetech)
  target_compile_definitions(teleopbench PRIVATE TB_RECORD_WITH_FEETECH=1)
endif()
target_compile_definitions(teleopbench PRIVATE TB_VERSION="${PROJECT_VERSION}")
tb_configure_target(teleopbench)
install(TARGETS teleopbench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
