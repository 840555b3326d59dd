# tb::loop -- the closed loop's pieces that need no MuJoCo: fault and latency injection.
add_library(tb_loop
  faults.cc
)
add_library(tb::loop ALIAS tb_loop)
target_link_libraries(tb_loop PUBLIC tb::core)
tb_configure_target(tb_loop)
