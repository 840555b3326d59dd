# The engine as an embeddable package: `cmake --install` puts the libraries, their public headers, an exported
# teleopbenchConfig.cmake (find_package(teleopbench CONFIG)) and pkg-config files beside the teleopbench binary.
# Included from the top CMakeLists.txt once every library target exists; the libraries' own CMakeLists.txt stay
# about building.
#
# The libraries stay static (the default: BUILD_SHARED_LIBS is not set). The binary then keeps depending on no
# library of ours (no rpath, no soname to keep stable at 0.x), and an embedder links only the archives it uses. The
# price is that a static archive does not carry its own dependencies: a PRIVATE one (yaml-cpp, urdfdom, MuJoCo,
# libav, ...) is still needed at the embedder's final link, so the config finds all of them (find_dependency) and
# the .pc files list them in Requires/Libs, not in the .private fields. The objects are built as the executables'
# (PIE on Debian); to link them into a shared library (a Python module, a plugin), configure with
# -DCMAKE_POSITION_INDEPENDENT_CODE=ON.
include(CMakePackageConfigHelpers)

# The libraries an embedder links, as <target>:<exported name>. The exported targets are teleopbench::<name>; the
# same names are aliases inside this build, so code moved between an in-tree target and an installed consumer keeps
# its target_link_libraries line. tb_cli (the command implementations) is not exported: it is the binary's.
set(tb_exported_libraries
  tb_core:core tb_kinematics:kinematics tb_retarget:retarget tb_pipeline:pipeline
  tb_devices:devices tb_mcap:mcap tb_replay:replay tb_feetech:feetech
  tb_sim:sim tb_scoring:scoring tb_render:render tb_loop:loop)

set(tb_config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/teleopbench)
set(tb_pkgconfig_dir ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
# Headers go one level down, under include/teleopbench/, so that retarget/, devices/ and sim/ do not land directly
# in /usr/include; the include directory is include/teleopbench, so user code writes the same
# #include "retarget/graph/graph.h" as the project's own code.
set(tb_header_dir ${CMAKE_INSTALL_INCLUDEDIR}/teleopbench)

set(tb_install_targets "")
foreach(entry IN LISTS tb_exported_libraries)
  string(REPLACE ":" ";" entry "${entry}")
  list(GET entry 0 target)
  list(GET entry 1 name)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  add_library(teleopbench::${name} ALIAS ${target})
  list(APPEND tb_install_targets ${target})
endforeach()
# Every library links tb_sanitizers PUBLIC (tb_configure_target): an ASan build's archives need -fsanitize at the
# embedder's link too, so it travels with them (empty in a normal build).
set_target_properties(tb_sanitizers PROPERTIES EXPORT_NAME sanitizers)
list(APPEND tb_install_targets tb_sanitizers)

install(TARGETS ${tb_install_targets}
        EXPORT teleopbenchTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT Development
        INCLUDES DESTINATION ${tb_header_dir})

# Public headers, keeping their repository paths. Left out: sim/cli (not exported) and the two headers that include
# a PRIVATE dependency and are only included by .cc files (yaml-cpp's, MuJoCo's).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/retarget ${PROJECT_SOURCE_DIR}/devices ${PROJECT_SOURCE_DIR}/sim
        DESTINATION ${tb_header_dir}
        COMPONENT Development
        FILES_MATCHING PATTERN "*.h"
        PATTERN "cli" EXCLUDE
        PATTERN "yaml_support.h" EXCLUDE
        PATTERN "position_actuator.h" EXCLUDE)

install(EXPORT teleopbenchTargets
        NAMESPACE teleopbench::
        DESTINATION ${tb_config_dir}
        COMPONENT Development)

# The config finds the optional MCAP compressors only if this build linked them.
get_target_property(tb_mcap_links tb_mcap LINK_LIBRARIES)
set(TB_CONFIG_WITH_ZSTD OFF)
set(TB_CONFIG_WITH_LZ4 OFF)
if(PkgConfig::TB_ZSTD IN_LIST tb_mcap_links)
  set(TB_CONFIG_WITH_ZSTD ON)
endif()
if(PkgConfig::TB_LZ4 IN_LIST tb_mcap_links)
  set(TB_CONFIG_WITH_LZ4 ON)
endif()

configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/teleopbenchConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/teleopbenchConfig.cmake
                              INSTALL_DESTINATION ${tb_config_dir})
# 0.x: a minor release may break the API, so only the same minor version is compatible.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/teleopbenchConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/teleopbenchConfig.cmake ${PROJECT_BINARY_DIR}/teleopbenchConfigVersion.cmake
        DESTINATION ${tb_config_dir}
        COMPONENT Development)

# pkg-config: one teleopbench-<name>.pc per exported library, Requires mirroring its target_link_libraries (our
# libraries first, so pkg-config orders the archives for a static link), and teleopbench.pc requiring all of them.
# The prefix is computed from the .pc file's own folder, so the same file is right under any --prefix and in the .deb.
file(RELATIVE_PATH tb_pc_to_prefix "/${tb_pkgconfig_dir}" "/")
set(TB_PC_PREFIX "\${pcfiledir}/${tb_pc_to_prefix}")
string(REGEX REPLACE "/$" "" TB_PC_PREFIX "${TB_PC_PREFIX}")
set(TB_PC_INCLUDEDIR "\${prefix}/${tb_header_dir}")
set(TB_PC_LIBDIR "\${prefix}/${CMAKE_INSTALL_LIBDIR}")
set(tb_sanitizer_flags "")
if(TB_SANITIZE)
  set(tb_sanitizer_flags " -fsanitize=address,undefined")
endif()
find_package(mujoco REQUIRED CONFIG)  # its target is sim/'s, not visible here; MuJoCo installs no .pc file
get_target_property(tb_mujoco_library mujoco::mujoco LOCATION)
get_filename_component(tb_mujoco_dir "${tb_mujoco_library}" DIRECTORY)
set(tb_mujoco_libs "-L${tb_mujoco_dir} -lmujoco")
set(tb_dl_libs "")
if(CMAKE_DL_LIBS)
  set(tb_dl_libs "-l${CMAKE_DL_LIBS}")
endif()

# tb_pkg_config(NAME <name> DESCRIPTION <text> [LIBRARY <archive>] [REQUIRES ...] [LIBS ...] [CFLAGS ...])
function(tb_pkg_config)
  cmake_parse_arguments(ARG "" "NAME;DESCRIPTION;LIBRARY" "REQUIRES;LIBS;CFLAGS" ${ARGN})
  set(TB_PC_NAME ${ARG_NAME})
  set(TB_PC_DESCRIPTION ${ARG_DESCRIPTION})
  list(JOIN ARG_REQUIRES " " TB_PC_REQUIRES)
  set(TB_PC_LIBS "")
  if(ARG_LIBRARY)
    set(TB_PC_LIBS "-L\${libdir} -l${ARG_LIBRARY}")
  endif()
  list(JOIN ARG_LIBS " " extra_libs)
  string(STRIP "${TB_PC_LIBS} ${extra_libs}" TB_PC_LIBS)
  list(JOIN ARG_CFLAGS " " TB_PC_CFLAGS)
  configure_file(${CMAKE_CURRENT_FUNCTION_LIST_DIR}/teleopbench.pc.in ${PROJECT_BINARY_DIR}/pkgconfig/${ARG_NAME}.pc
                 @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/pkgconfig/${ARG_NAME}.pc DESTINATION ${tb_pkgconfig_dir}
          COMPONENT Development)
endfunction()

set(tb_mcap_requires teleopbench-devices flatbuffers)
if(TB_CONFIG_WITH_ZSTD)
  list(APPEND tb_mcap_requires libzstd)
endif()
if(TB_CONFIG_WITH_LZ4)
  list(APPEND tb_mcap_requires liblz4)
endif()

tb_pkg_config(NAME teleopbench-core LIBRARY tb_core DESCRIPTION "teleopbench: errors and the device joint-state frame"
              CFLAGS "-I\${includedir}${tb_sanitizer_flags}" LIBS "${tb_sanitizer_flags}")
tb_pkg_config(NAME teleopbench-kinematics LIBRARY tb_kinematics DESCRIPTION "teleopbench: URDF kinematics"
              REQUIRES teleopbench-core eigen3 urdfdom tinyxml)  # urdf_loader.cc uses TinyXML directly
tb_pkg_config(NAME teleopbench-retarget LIBRARY tb_retarget
              DESCRIPTION "teleopbench: the retargeting graph and its built-in nodes"
              REQUIRES teleopbench-core teleopbench-kinematics eigen3)
tb_pkg_config(NAME teleopbench-pipeline LIBRARY tb_pipeline
              DESCRIPTION "teleopbench: pipeline files (YAML/JSON) and frame lines"
              REQUIRES teleopbench-retarget yaml-cpp)
tb_pkg_config(NAME teleopbench-devices LIBRARY tb_devices DESCRIPTION "teleopbench: the leader-device layer"
              REQUIRES teleopbench-core)
tb_pkg_config(NAME teleopbench-mcap LIBRARY tb_mcap DESCRIPTION "teleopbench: MCAP recording and reading"
              REQUIRES ${tb_mcap_requires})
tb_pkg_config(NAME teleopbench-replay LIBRARY tb_replay DESCRIPTION "teleopbench: joint and XR trace replay"
              REQUIRES teleopbench-devices teleopbench-mcap)
tb_pkg_config(NAME teleopbench-feetech LIBRARY tb_feetech DESCRIPTION "teleopbench: the Feetech bus and SO-101 leader"
              REQUIRES teleopbench-devices LIBS -pthread)
tb_pkg_config(NAME teleopbench-sim LIBRARY tb_sim DESCRIPTION "teleopbench: the MuJoCo follower"
              REQUIRES teleopbench-core LIBS "${tb_mujoco_libs}")
tb_pkg_config(NAME teleopbench-scoring LIBRARY tb_scoring DESCRIPTION "teleopbench: tracking-error metrics"
              REQUIRES teleopbench-core eigen3)
tb_pkg_config(NAME teleopbench-render LIBRARY tb_render DESCRIPTION "teleopbench: offscreen rendering, PNG and MP4"
              REQUIRES teleopbench-sim stb libavcodec libavformat libavutil libswscale
              LIBS "${tb_mujoco_libs}" -pthread ${tb_dl_libs})
tb_pkg_config(NAME teleopbench-loop LIBRARY tb_loop DESCRIPTION "teleopbench: the closed loop"
              REQUIRES teleopbench-core teleopbench-devices teleopbench-retarget teleopbench-sim teleopbench-scoring
                       teleopbench-render)
tb_pkg_config(NAME teleopbench DESCRIPTION "teleopbench: every library of the engine"
              REQUIRES teleopbench-loop teleopbench-pipeline teleopbench-replay teleopbench-feetech)
