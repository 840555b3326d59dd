cmake_minimum_required(VERSION 3.20)
project(teleopbench VERSION 0.1.0 LANGUAGES CXX)

# Options. Nothing here sets global compile flags; every target opts in (through tb_configure_target).
option(TB_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TB_BUILD_BENCHMARKS "Build teleopbench_bench (Google Benchmark)" ON)
option(TB_WARNINGS_AS_ERRORS "Treat compiler warnings as errors (CI turns this on)" OFF)
option(TB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# The Python module (python/, issue 13): AUTO, the default, builds it when Python 3 with NumPy and pybind11 are found
# (Debian: pybind11-dev, python3-dev, python3-numpy; scripts/setup.sh installs them), ON requires them, and OFF looks
# for none of them. cmake/python.cmake does the looking.
set(TB_BUILD_PYTHON AUTO CACHE STRING
    "Build the teleopbench Python module: AUTO (when pybind11-dev, python3-dev and python3-numpy are found), ON, OFF")
set_property(CACHE TB_BUILD_PYTHON PROPERTY STRINGS AUTO ON OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED CONFIG)
find_package(NLopt 2.7 REQUIRED)

# Warnings live on an INTERFACE target that our own targets link PRIVATE (ruckig style).
add_library(tb_warnings INTERFACE)
target_compile_options(tb_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                             -Wno-sign-conversion -Wnon-virtual-dtor
                                             -Wno-missing-field-initializers)  # designated initializers may omit defaulted fields
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 at -O3 reports -Wrestrict inside libstdc++'s std::string concatenation (GCC bug 105329), not in our code.
  target_compile_options(tb_warnings INTERFACE -Wno-restrict)
endif()
if(TB_WARNINGS_AS_ERRORS)
  target_compile_options(tb_warnings INTERFACE -Werror)
endif()

add_library(tb_sanitizers INTERFACE)
if(TB_SANITIZE)
  target_compile_options(tb_sanitizers INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                 -fno-sanitize-recover=all)
  target_link_options(tb_sanitizers INTERFACE -fsanitize=address,undefined)
endif()

# Every tb target: C++20, our warnings, optional sanitizers, includes rooted at the repository.
function(tb_configure_target target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_link_libraries(${target} PRIVATE $<BUILD_INTERFACE:tb_warnings>)  # our flags, never an embedder's
  target_link_libraries(${target} PUBLIC tb_sanitizers)
endfunction()

# An install() without COMPONENT (the binary and its data) is the Runtime component; the libraries and headers for
# embedding are Development (cmake/install_libraries.cmake). Both are installed by `cmake --install`.
set(CMAKE_INSTALL_DEFAULT_COMPONENT_NAME Runtime)

include(cmake/python.cmake)  # sets TB_PYTHON_MODULE
if(TB_PYTHON_MODULE)
  # The module is a shared object that links the static engine libraries, so they must be position-independent.
  # Only then: a build without the module keeps the executables' objects as they were (PIE, not PIC).
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

add_subdirectory(retarget)
add_subdirectory(devices)
add_subdirectory(sim)

if(TB_PYTHON_MODULE)
  add_subdirectory(python)
endif()

include(cmake/install_libraries.cmake)  # find_package(teleopbench), pkg-config
include(cmake/packaging.cmake)          # cpack -G DEB

if(TB_BUILD_TESTS OR TB_BUILD_BENCHMARKS)
  add_subdirectory(tests/support)
endif()
if(TB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TB_BUILD_BENCHMARKS)
  add_subdirectory(tests/bench)
endif()
