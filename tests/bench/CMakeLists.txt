find_package(benchmark REQUIRED)

# teleopbench_bench: Google Benchmark figures quoted in the README (never timed tests).
find_package(mujoco REQUIRED CONFIG)  # kinematics_bench.cc times mj_kinematics beside our FK
add_executable(teleopbench_bench retarget_bench.cc xr_bench.cc dex_bench.cc kinematics_bench.cc feetech_bench.cc loop_bench.cc render_bench.cc)
target_link_libraries(teleopbench_bench PRIVATE tb::pipeline tb::kinematics tb::feetech tb::loop tb::render mujoco::mujoco
                                                benchmark::benchmark
                                                NLopt::nlopt  # dex_bench.cc's finite-difference SLSQP
                                                tb_allocation_counter tb_warnings)
target_compile_definitions(teleopbench_bench PRIVATE TB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
