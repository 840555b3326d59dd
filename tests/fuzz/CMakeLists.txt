# libFuzzer targets (clang only: -fsanitize=fuzzer,address). Added from tests/CMakeLists.txt when the compiler is
# clang; with GCC, scripts/fuzz.sh makes its own clang build directory (build-fuzz) and runs them.
#   short run (CI):  scripts/fuzz.sh            # a few seconds per target
#   longer run:      scripts/fuzz.sh 600        # seconds per target; corpus kept in build-fuzz/corpus/<target>
# The parser sources are compiled into the fuzzer directly, so that only they carry the fuzzer instrumentation.
add_executable(feetech_parser_fuzz
  feetech_parser_fuzz.cc
  ${PROJECT_SOURCE_DIR}/devices/feetech/protocol.cc
  ${PROJECT_SOURCE_DIR}/retarget/core/error.cc
)
target_include_directories(feetech_parser_fuzz PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_features(feetech_parser_fuzz PRIVATE cxx_std_20)
target_compile_options(feetech_parser_fuzz PRIVATE -fsanitize=fuzzer,address,undefined -g -O1)
target_link_options(feetech_parser_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(feetech_parser_fuzz PRIVATE tb_warnings)

# The MCAP reader (with zstd and lz4 chunks when the libraries are there).
add_executable(mcap_reader_fuzz
  mcap_reader_fuzz.cc
  ${PROJECT_SOURCE_DIR}/devices/mcap/crc32.cc
  ${PROJECT_SOURCE_DIR}/devices/mcap/mcap_format.cc
  ${PROJECT_SOURCE_DIR}/devices/mcap/mcap_reader.cc
  ${PROJECT_SOURCE_DIR}/retarget/core/error.cc
)
target_include_directories(mcap_reader_fuzz PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_features(mcap_reader_fuzz PRIVATE cxx_std_20)
target_compile_options(mcap_reader_fuzz PRIVATE -fsanitize=fuzzer,address,undefined -g -O1)
target_link_options(mcap_reader_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(mcap_reader_fuzz PRIVATE tb_warnings)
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
