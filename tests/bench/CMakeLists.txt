find_package(benchmark REQUIRED)

# teleopbench_bench: Google Benchmark figures quoted in the README (never timed tests).
add_executable(teleopbench_bench retarget_bench.cc ../support/counting_allocator.cc)
target_link_libraries(teleopbench_bench PRIVATE tb::pipeline benchmark::benchmark tb_warnings)
target_compile_definitions(teleopbench_bench PRIVATE TB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
