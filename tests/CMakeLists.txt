find_package(GTest REQUIRED)
include(GoogleTest)

# tb_add_test(NAME SOURCES ... LIBS ... [LABELS ...]): one GoogleTest executable, each test registered with CTest.
# A test target links only the modules it tests, so the test dependencies show the layering too.
function(tb_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gmock_main tb_warnings)
  target_compile_definitions(${name} PRIVATE TB_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
                                             TB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

tb_add_test(retarget_tests
  SOURCES
    retarget/atomic_file_test.cc
    retarget/dex_config_test.cc
    retarget/dex_hand_retargeter_test.cc
    retarget/dex_kinematics_test.cc
    retarget/dex_optimizer_test.cc
    retarget/graph_test.cc
    retarget/joint_state_ee_pose_test.cc
    retarget/joint_state_retargeter_test.cc
    retarget/joint_state_source_test.cc
    retarget/parameter_state_test.cc
    retarget/joint_lead_compensator_test.cc
    retarget/rate_limiter_test.cc
    retarget/standard_groups_test.cc
    retarget/tensor_reorderer_test.cc
    retarget/tensor_types_test.cc
    retarget/value_input_test.cc
    retarget/xr_command_retargeters_test.cc
    retarget/xr_pose_retargeters_test.cc
    retarget/xr_sources_test.cc
  LIBS tb::retarget)

# Its own executable: it links the allocation counter, which replaces operator new.
tb_add_test(allocation_tests
  SOURCES retarget/allocation_test.cc retarget/dex_allocation_test.cc
  LIBS tb::retarget tb_allocation_counter)

tb_add_test(pipeline_tests
  SOURCES
    pipeline/dex_hand_kinds_test.cc
    pipeline/frames_jsonl_test.cc
    pipeline/node_config_test.cc
    pipeline/parameter_file_test.cc
    pipeline/pipeline_file_test.cc
    pipeline/xr_command_kinds_test.cc
    pipeline/xr_pose_kinds_test.cc
  LIBS tb::pipeline
  LABELS pipeline)

# The command library teleopbench is built from (tb::cli).
tb_add_test(cli_tests
  SOURCES cli/stream_spec_test.cc cli/usage_test.cc
  LIBS tb::cli
  LABELS cli)

# The environment a python3 that imports the sanitized module needs (TB_SANITIZE; empty otherwise). python3 is not
# built with -fsanitize, so the module's ASan and UBSan runtimes are not loaded first, and ASan refuses to start
# ("ASan runtime does not come first in initial library list"): they are preloaded. LeakSanitizer is off for these
# processes only: CPython does not free everything it allocated at exit (interned objects, module state), which
# LeakSanitizer would report as leaks of python3's, not of ours. Every other report still aborts the process.
# tb_python_testable: whether the module can be tested here (not in a sanitized build by another compiler than GCC,
# whose runtimes to preload are not known here).
set(tb_python_sanitizer_env "")
set(tb_python_testable ${TB_PYTHON_MODULE})
if(TB_PYTHON_MODULE AND TB_SANITIZE AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  message(WARNING "TB_SANITIZE with ${CMAKE_CXX_COMPILER_ID}: the Python module is built but not tested (the Python "
                  "tests preload GCC's libasan.so and libubsan.so)")
  set(tb_python_testable OFF)
elseif(TB_PYTHON_MODULE AND TB_SANITIZE)
  set(tb_sanitizer_runtimes "")
  foreach(runtime libasan.so libubsan.so)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${runtime}
                    OUTPUT_VARIABLE runtime_path OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(NOT IS_ABSOLUTE "${runtime_path}" OR NOT EXISTS "${runtime_path}")
      message(FATAL_ERROR "${CMAKE_CXX_COMPILER} -print-file-name=${runtime} gave '${runtime_path}', not a file: "
                          "the Python tests of a sanitized build preload it")
    endif()
    list(APPEND tb_sanitizer_runtimes ${runtime_path})
  endforeach()
  list(JOIN tb_sanitizer_runtimes ":" tb_sanitizer_preload)
  set(tb_python_sanitizer_env "LD_PRELOAD=${tb_sanitizer_preload}"
                              "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:halt_on_error=1"
                              "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
endif()

# Shell smoke tests of the installed-style executable (MuJoCo's testspeed_test.sh idea).
add_test(NAME cli_smoke
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_smoke_test.sh $<TARGET_FILE:teleopbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_smoke PROPERTIES LABELS cli)
add_test(NAME scenario
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/scenario_test.sh $<TARGET_FILE:teleopbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(scenario PROPERTIES LABELS cli)
add_test(NAME install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/install_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(install PROPERTIES LABELS cli)
# The install as an embeddable package: the installed headers stay free of MuJoCo/GL outside sim/, and
# tests/install/consumer builds and runs against the installed tree through find_package and through pkg-config.
# With the Python module, both also import the installed module and compute a frame (tests/install/python_frame.py).
set(tb_install_python - -)
if(tb_python_testable)
  set(tb_install_python ${TB_PYTHON_EXECUTABLE} ${TB_PYTHON_INSTALL_DIR})
endif()
add_test(NAME install_embed
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/embed_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CXX_COMPILER} ${tb_install_python} ${tb_python_sanitizer_env})
set_tests_properties(install_embed PROPERTIES LABELS install TIMEOUT 300)
# The .deb packages (cpack -G DEB), installed, run and removed; skipped in a sanitized build (they are Release's).
add_test(NAME package_deb
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/deb_package_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CXX_COMPILER} ${PROJECT_VERSION} $<BOOL:${TB_SANITIZE}> ${tb_install_python})
set_tests_properties(package_deb PROPERTIES LABELS "install;package" SKIP_RETURN_CODE 77 TIMEOUT 300)
# The repository's scenario suite (tests/scenarios) through `teleopbench test --junit`, as CI runs it.
add_test(NAME scenario_suite
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_command_test.sh $<TARGET_FILE:teleopbench>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(scenario_suite PROPERTIES LABELS "cli;scenarios")
# Label release_only: a test that scripts/test.sh leaves out of the sanitized pass (ctest -LE release_only): it
# feeds no outside input to our code, almost all the code it runs is run sanitized by other tests, and it costs
# minutes there. Every test that feeds outside input to our code (files, flags, recordings, a bus) stays in both.
# teleopbench tune against sim (label tune: about 40 s; about 4 min under the sanitizers). release_only: each of its
# evaluations is a `teleopbench run` of a scenario (run_smoke, scenario_suite, ClosedLoopTest run those sanitized);
# what is tune's own (the optimiser loop around NLopt, its two workers, writing tune.json and history.csv) is left
# to the Release pass. Its flags and scenario reading are tune_flags, which runs in both passes.
add_test(NAME tune COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/tune_test.sh $<TARGET_FILE:teleopbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(tune PROPERTIES LABELS "cli;tune;release_only")
add_test(NAME tune_flags
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/tune_flags_test.sh $<TARGET_FILE:teleopbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(tune_flags PROPERTIES LABELS "cli;tune")
# run --realtime on the emulated SO-101 bus with live parameter changes (about 5 s of wall clock).
add_test(NAME realtime COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/realtime_test.sh $<TARGET_FILE:teleopbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(realtime PROPERTIES LABELS "cli;devices")
# The XR kinds through `retarget`, and XR runs of the loop (synthetic, frames file, MCAP recording).
add_test(NAME xr_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/xr_cli_test.sh $<TARGET_FILE:teleopbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(xr_cli PROPERTIES LABELS cli)
# DexHandRetargeter through `retarget`: the bundled LEAP Hand pipeline on an OpenXR hand, with upstream's numbers.
add_test(NAME dex_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/dex_cli_test.sh $<TARGET_FILE:teleopbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(dex_cli PROPERTIES LABELS cli)
add_test(NAME gripper_units
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gripper_units_test.sh $<TARGET_FILE:teleopbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(gripper_units PROPERTIES LABELS cli)
add_test(NAME run_smoke
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_smoke_test.sh $<TARGET_FILE:teleopbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(run_smoke PROPERTIES LABELS cli)
# Bad input never loses data: outputs that are inputs, interrupted runs, hostile flags and files.
add_test(NAME hostile_input
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/hostile_input_test.sh $<TARGET_FILE:teleopbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(hostile_input PROPERTIES LABELS cli TIMEOUT 120)

# Layering: retarget/ and devices/ never include MuJoCo or GL; see scripts/check_layering.sh for every rule.
add_test(NAME layering COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_layering.sh ${PROJECT_SOURCE_DIR})
# The check checks itself: known-good and known-bad trees, so a rule that stopped matching cannot pass silently.
add_test(NAME layering_self_test COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_layering.sh --self-test)
# release_only (see tune above): a shell script over the source tree; no compiled code runs, so the sanitized pass
# would repeat the Release pass's result exactly.
set_tests_properties(layering layering_self_test PROPERTIES LABELS release_only)

add_subdirectory(kinematics)
add_subdirectory(loop)
add_subdirectory(devices)
# libFuzzer targets need clang; scripts/fuzz.sh makes a clang build directory for them.
if(CMAKE_CXX_COMPILER_ID MATCHES Clang)
  add_subdirectory(fuzz)
endif()
add_subdirectory(sim)
add_subdirectory(render)
add_subdirectory(scoring)
add_subdirectory(devices_mcap)

# The Python module's tests: every tests/python/*_test.py is the test python_<name without _test> (label python),
# run with Debian's python3 unittest (the interpreter the module was built for), only when the module is built. A new
# test file needs no edit here: CONFIGURE_DEPENDS makes the build re-run the glob. In a sanitized build they run with
# tb_python_sanitizer_env (above): the module is sanitized, python3 is not.
if(tb_python_testable)
  file(GLOB tb_python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/*_test.py)
  # TB_CLI: the teleopbench binary, whose `run` run_test.py compares teleopbench.run() with.
  set(tb_python_test_environment "PYTHONPATH=$<TARGET_FILE_DIR:teleopbench_python>"
                                 "TB_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "TB_CLI=$<TARGET_FILE:teleopbench>")
  list(APPEND tb_python_test_environment ${tb_python_sanitizer_env})
  foreach(test_file IN LISTS tb_python_tests)
    get_filename_component(test_module ${test_file} NAME_WE)
    string(REGEX REPLACE "_test$" "" test_name ${test_module})
    add_test(NAME python_${test_name}
             COMMAND ${TB_PYTHON_EXECUTABLE} -m unittest -v ${test_module}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(python_${test_name} PROPERTIES
                         ENVIRONMENT "${tb_python_test_environment}"
                         LABELS python)
  endforeach()
endif()
