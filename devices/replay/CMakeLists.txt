# tb::replay -- joint traces (CSV import/export, MCAP import), XR traces (MCAP import) and the trace replay device (the synthetic leader is devices/profile_leader).
add_library(tb_replay
  csv_trace.cc
  joint_trace.cc
  trace_replay.cc
  xr_trace.cc
)
add_library(tb::replay ALIAS tb_replay)
target_link_libraries(tb_replay PUBLIC tb::devices tb::mcap)
tb_configure_target(tb_replay)
