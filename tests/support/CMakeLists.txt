# The allocation counter shared by the allocation tests and teleopbench_bench: it replaces operator new and wraps
# malloc (see counting_allocator.h), so whatever links it gets -Wl,--wrap=malloc too.
add_library(tb_allocation_counter STATIC counting_allocator.cc)
target_include_directories(tb_allocation_counter PUBLIC ${PROJECT_SOURCE_DIR})
target_link_options(tb_allocation_counter INTERFACE -Wl,--wrap=malloc)
tb_configure_target(tb_allocation_counter)
