# sim/ holds the MuJoCo follower (issue 4) and the command-line front end, the only place that catches exceptions.
add_subdirectory(loop)

add_executable(teleopbench
  cli/main.cc
  cli/retarget_command.cc
)
target_link_libraries(teleopbench PRIVATE tb::pipeline CLI11::CLI11)
target_compile_definitions(teleopbench PRIVATE TB_VERSION="${PROJECT_VERSION}")
tb_configure_target(teleopbench)
install(TARGETS teleopbench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
