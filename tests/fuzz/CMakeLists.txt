# libFuzzer targets (clang only: -fsanitize=fuzzer,address,undefined). Added from tests/CMakeLists.txt when the
# compiler is clang; with GCC, scripts/fuzz.sh makes its own clang build directory (build-fuzz) and runs them.
#   short run (CI):  scripts/fuzz.sh            # 5 s per target
#   longer run:      scripts/fuzz.sh 600        # seconds per target; corpus kept in build-fuzz/corpus/<target>
#   one target:      build-fuzz/tests/fuzz/csv_trace_fuzz -max_len=4096 build-fuzz/corpus/csv_trace_fuzz
#   a reproducer:    build-fuzz/tests/fuzz/<target> <file>
# scripts/fuzz.sh seeds empty corpora from the repository's own files (seed_corpus.sh, seeds/) and sets each
# target's -max_len. A finding's input is left in build-fuzz/artifacts/; once the bug is fixed, the input goes to
# seeds/<target>/, so that every later run tries it again.
#
# Targets, and the entry point each one feeds with arbitrary bytes:
#   feetech_parser_fuzz  tb::feetech::ParsePacket               devices/feetech/protocol.h
#   mcap_reader_fuzz     tb::mcap::McapReader::FromBytes        devices/mcap/mcap_reader.h
#   frames_reader_fuzz   tb::pipeline::FrameReader::ReadLine    retarget/pipeline/frames_jsonl.h (then Compute)
#   pipeline_file_fuzz   tb::pipeline::ParsePipeline            retarget/pipeline/pipeline_file.h
#   csv_trace_fuzz       tb::devices::ParseCsvTrace             devices/replay/csv_trace.h (LoadCsvTrace's parser)
#   calibration_fuzz     tb::feetech::ParseCalibrationJson      devices/feetech/calibration.h
#
# Instrumentation: the sources under test are compiled again here with the fuzzer's flags, so that only our code
# carries the coverage instrumentation and the sanitizers; system libraries (yaml-cpp, urdfdom, libstdc++) are
# linked as they are. The small readers list their sources, plus tb_core's (error reporting, file reading). The
# two pipeline targets need the whole engine (graph, nodes, kinematics, pipeline files): they share one instrumented
# static library, tb_fuzz_pipeline, made from the source lists of the project's own libraries, so that it follows
# retarget/CMakeLists.txt without repeating it.

set(tb_fuzz_flags -fsanitize=fuzzer,address,undefined)

# tb_add_fuzzer(NAME SOURCES ... [LIBS ...]): one libFuzzer executable; SOURCES are the fuzzer and the code under test.
function(tb_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_features(${name} PRIVATE cxx_std_20)
  target_compile_options(${name} PRIVATE ${tb_fuzz_flags} -g -O1)
  target_link_options(${name} PRIVATE ${tb_fuzz_flags})
  target_link_libraries(${name} PRIVATE tb_warnings ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE TB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")  # to find scenes/
endfunction()

# tb_fuzz_sources_of(OUT TARGET...): the absolute paths of the sources of the project's library targets.
function(tb_fuzz_sources_of out)
  set(result)
  foreach(target IN LISTS ARGN)
    get_target_property(dir ${target} SOURCE_DIR)
    get_target_property(sources ${target} SOURCES)
    foreach(source IN LISTS sources)
      cmake_path(ABSOLUTE_PATH source BASE_DIRECTORY "${dir}")
      list(APPEND result "${source}")
    endforeach()
  endforeach()
  set(${out} ${result} PARENT_SCOPE)
endfunction()

# tb_core's sources (retarget/core: errors, file reading), which every reader uses.
tb_fuzz_sources_of(tb_fuzz_core_sources tb_core)

# ---- binary readers ----

tb_add_fuzzer(feetech_parser_fuzz
  SOURCES
    feetech_parser_fuzz.cc
    ${PROJECT_SOURCE_DIR}/devices/feetech/protocol.cc
    ${tb_fuzz_core_sources})

# The MCAP reader (with zstd and lz4 chunks when the libraries are there).
tb_add_fuzzer(mcap_reader_fuzz
  SOURCES
    mcap_reader_fuzz.cc
    ${PROJECT_SOURCE_DIR}/devices/mcap/crc32.cc
    ${PROJECT_SOURCE_DIR}/devices/mcap/mcap_format.cc
    ${PROJECT_SOURCE_DIR}/devices/mcap/mcap_reader.cc
    ${tb_fuzz_core_sources})
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(TB_FUZZ_ZSTD QUIET IMPORTED_TARGET libzstd)
  pkg_check_modules(TB_FUZZ_LZ4 QUIET IMPORTED_TARGET liblz4)
endif()
if(TB_FUZZ_ZSTD_FOUND AND TB_FUZZ_LZ4_FOUND)
  target_link_libraries(mcap_reader_fuzz PRIVATE PkgConfig::TB_FUZZ_ZSTD PkgConfig::TB_FUZZ_LZ4)
  target_compile_definitions(mcap_reader_fuzz PRIVATE TB_MCAP_WITH_ZSTD=1 TB_MCAP_WITH_LZ4=1)
else()
  target_compile_definitions(mcap_reader_fuzz PRIVATE TB_MCAP_WITH_ZSTD=0 TB_MCAP_WITH_LZ4=0)
endif()

# ---- text readers ----

# CSV joint traces (recordings/*.csv).
tb_add_fuzzer(csv_trace_fuzz
  SOURCES
    csv_trace_fuzz.cc
    ${PROJECT_SOURCE_DIR}/devices/replay/csv_trace.cc
    ${tb_fuzz_core_sources})

# LeRobot calibration JSON. calibration.cc also holds the calibration flow, which talks to the bus: bus, serial port
# and protocol come along (linked, never called).
tb_add_fuzzer(calibration_fuzz
  SOURCES
    calibration_fuzz.cc
    ${PROJECT_SOURCE_DIR}/devices/feetech/calibration.cc
    ${PROJECT_SOURCE_DIR}/devices/feetech/bus.cc
    ${PROJECT_SOURCE_DIR}/devices/feetech/serial_port.cc
    ${PROJECT_SOURCE_DIR}/devices/feetech/protocol.cc
    ${tb_fuzz_core_sources}
  LIBS nlohmann_json::nlohmann_json)

# The engine and the pipeline formats, instrumented once for the two pipeline targets (fuzzer-no-link: coverage
# instrumentation without libFuzzer's main, which the executables bring). urdfdom's imported target is local to
# retarget/kinematics, so it is found again here.
find_package(urdfdom REQUIRED CONFIG)
tb_fuzz_sources_of(tb_fuzz_pipeline_sources tb_core tb_kinematics tb_retarget tb_pipeline)
add_library(tb_fuzz_pipeline STATIC ${tb_fuzz_pipeline_sources})
target_include_directories(tb_fuzz_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_features(tb_fuzz_pipeline PUBLIC cxx_std_20)
target_compile_options(tb_fuzz_pipeline PRIVATE -fsanitize=fuzzer-no-link,address,undefined -g -O1)
target_link_libraries(tb_fuzz_pipeline
  PUBLIC Eigen3::Eigen
  PRIVATE tb_warnings yaml-cpp nlohmann_json::nlohmann_json urdfdom::urdfdom_model)

# A JSON-lines frame stream against one fixed graph (the example SO-101 mirror, an ee_pose branch, every slot kind).
tb_add_fuzzer(frames_reader_fuzz
  SOURCES frames_reader_fuzz.cc
  LIBS tb_fuzz_pipeline nlohmann_json::nlohmann_json)

# A pipeline file; relative urdf_path values resolve against scenes/pipelines/, as for the seeds.
tb_add_fuzzer(pipeline_file_fuzz
  SOURCES pipeline_file_fuzz.cc
  LIBS tb_fuzz_pipeline)
