# tb::mcap -- MCAP recording (writer, reader, CRC-32, chunk compression), the FlatBuffers joint-state codec in
# Isaac Teleop's core.JointStateOutputRecord layout and the XR tracker codecs (head, hands, controllers, pedals).
# zstd and lz4 are optional; FlatBuffers (flatc and headers) is required.

find_package(FlatBuffers REQUIRED CONFIG)  # flatbuffers-compiler-dev / libflatbuffers-dev
find_program(TB_FLATC flatc REQUIRED)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(TB_ZSTD QUIET IMPORTED_TARGET libzstd)
  pkg_check_modules(TB_LZ4 QUIET IMPORTED_TARGET liblz4)
endif()

# flatc generates the C++ accessors, the binary schema (.bfbs) and a header embedding it, all in the build tree.
set(tb_mcap_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(tb_mcap_gen_out ${tb_mcap_gen_dir}/devices/mcap)
add_custom_command(
  OUTPUT ${tb_mcap_gen_out}/joint_state_generated.h ${tb_mcap_gen_out}/joint_state_bfbs_generated.h
         ${tb_mcap_gen_out}/joint_state.bfbs
  COMMAND ${CMAKE_COMMAND} -E make_directory ${tb_mcap_gen_out}
  COMMAND ${TB_FLATC} --cpp --binary --schema --bfbs-gen-embed -o ${tb_mcap_gen_out}
          ${CMAKE_CURRENT_SOURCE_DIR}/joint_state.fbs
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/joint_state.fbs
  COMMENT "flatc: joint_state.fbs"
  VERBATIM)

# The XR tracker records (Isaac Teleop's head, hand, controller and pedal layouts): one .fbs per record type, so each
# bfbs has upstream's root type, all including xr_common.fbs (Point, Quaternion, Pose, DeviceDataTimestamp).
add_custom_command(
  OUTPUT ${tb_mcap_gen_out}/xr_common_generated.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${tb_mcap_gen_out}
  COMMAND ${TB_FLATC} --cpp -o ${tb_mcap_gen_out} ${CMAKE_CURRENT_SOURCE_DIR}/xr_common.fbs
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/xr_common.fbs
  COMMENT "flatc: xr_common.fbs"
  VERBATIM)
set(tb_mcap_xr_gen ${tb_mcap_gen_out}/xr_common_generated.h)
foreach(tb_xr_schema IN ITEMS xr_head xr_hand xr_controller xr_pedals)
  add_custom_command(
    OUTPUT ${tb_mcap_gen_out}/${tb_xr_schema}_generated.h ${tb_mcap_gen_out}/${tb_xr_schema}_bfbs_generated.h
           ${tb_mcap_gen_out}/${tb_xr_schema}.bfbs
    COMMAND ${CMAKE_COMMAND} -E make_directory ${tb_mcap_gen_out}
    COMMAND ${TB_FLATC} --cpp --binary --schema --bfbs-gen-embed -I ${CMAKE_CURRENT_SOURCE_DIR} -o ${tb_mcap_gen_out}
            ${CMAKE_CURRENT_SOURCE_DIR}/${tb_xr_schema}.fbs
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${tb_xr_schema}.fbs ${CMAKE_CURRENT_SOURCE_DIR}/xr_common.fbs
    COMMENT "flatc: ${tb_xr_schema}.fbs"
    VERBATIM)
  list(APPEND tb_mcap_xr_gen ${tb_mcap_gen_out}/${tb_xr_schema}_generated.h
       ${tb_mcap_gen_out}/${tb_xr_schema}_bfbs_generated.h)
endforeach()

add_library(tb_mcap
  crc32.cc
  joint_state_codec.cc
  joint_state_recorder.cc
  mcap_format.cc
  mcap_reader.cc
  mcap_writer.cc
  xr_codec.cc
  xr_recorder.cc
  ${tb_mcap_gen_out}/joint_state_generated.h
  ${tb_mcap_gen_out}/joint_state_bfbs_generated.h
  ${tb_mcap_xr_gen}
)
add_library(tb::mcap ALIAS tb_mcap)
target_link_libraries(tb_mcap PUBLIC tb::devices)
# Generated code is not ours: include it as a system directory so our warning flags do not apply to it.
target_include_directories(tb_mcap SYSTEM PRIVATE ${tb_mcap_gen_dir})
target_link_libraries(tb_mcap PRIVATE flatbuffers::flatbuffers)
if(TB_ZSTD_FOUND)
  target_link_libraries(tb_mcap PRIVATE PkgConfig::TB_ZSTD)
  target_compile_definitions(tb_mcap PRIVATE TB_MCAP_WITH_ZSTD=1)
else()
  target_compile_definitions(tb_mcap PRIVATE TB_MCAP_WITH_ZSTD=0)
  message(STATUS "tb_mcap: libzstd not found, zstd chunks disabled (apt-get install libzstd-dev)")
endif()
if(TB_LZ4_FOUND)
  target_link_libraries(tb_mcap PRIVATE PkgConfig::TB_LZ4)
  target_compile_definitions(tb_mcap PRIVATE TB_MCAP_WITH_LZ4=1)
else()
  target_compile_definitions(tb_mcap PRIVATE TB_MCAP_WITH_LZ4=0)
  message(STATUS "tb_mcap: liblz4 not found, lz4 chunks disabled (apt-get install liblz4-dev)")
endif()
tb_configure_target(tb_mcap)
