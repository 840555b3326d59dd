# sim/ holds the MuJoCo follower, the closed loop and the command-line front end (tb::cli + teleopbench); the CLI is
# the only place besides the tests that catches exceptions.
add_subdirectory(mujoco)
add_subdirectory(scoring)
add_subdirectory(render)
add_subdirectory(loop)

# tb::cli -- the commands, as a library (MuJoCo's libsimulate pattern): tests link the code that ships, and
# teleopbench's main.cc only adds them to one CLI11 app and turns exceptions into one-line errors.
add_library(tb_cli
  cli/data_files.cc
  cli/device_commands.cc
  cli/live_parameters.cc
  cli/progress_line.cc
  cli/recording_commands.cc
  cli/render_command.cc
  cli/retarget_command.cc
  cli/run_command.cc
  cli/xr_frames.cc
  cli/scenario.cc
  cli/self_process.cc
  cli/stream_spec.cc
  cli/test_command.cc
  cli/tune_command.cc
  cli/usage.cc
)
add_library(tb::cli ALIAS tb_cli)
target_link_libraries(tb_cli PUBLIC tb::pipeline tb::loop tb::render tb::mcap tb::replay tb::feetech CLI11::CLI11
                             PRIVATE nlohmann_json::nlohmann_json NLopt::nlopt)
# Where the bundled data is (cli/data_files.h): the install's share/teleopbench relative to the installed binary,
# and this source tree for a binary run from the build tree.
file(RELATIVE_PATH tb_data_dir_from_bin "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_DATADIR}/teleopbench")
target_compile_definitions(tb_cli PRIVATE TB_DATA_DIR_FROM_BIN="${tb_data_dir_from_bin}"
                                          TB_BUILD_DATA_DIR="${PROJECT_SOURCE_DIR}")
tb_configure_target(tb_cli)

add_executable(teleopbench cli/main.cc)
target_link_libraries(teleopbench PRIVATE tb::cli)
target_compile_definitions(teleopbench PRIVATE TB_VERSION="${PROJECT_VERSION}")
tb_configure_target(teleopbench)
install(TARGETS teleopbench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The bundled data, found by the installed binary relative to itself (cli/data_files.h).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenes ${PROJECT_SOURCE_DIR}/recordings ${PROJECT_SOURCE_DIR}/scenarios
        DESTINATION ${CMAKE_INSTALL_DATADIR}/teleopbench)
