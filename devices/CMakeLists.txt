# tb::devices -- the leader-device layer. It depends on tb::core only (JointStateFrame), never on the graph or
# MuJoCo (scripts/check_layering.sh enforces it).
add_library(tb_devices
  leader_device.cc
  profile_leader.cc
)
add_library(tb::devices ALIAS tb_devices)
target_link_libraries(tb_devices PUBLIC tb::core)
tb_configure_target(tb_devices)

add_subdirectory(mcap)
add_subdirectory(replay)
add_subdirectory(feetech)
