# A program that embeds teleopbench, built only against an installed tree: tests/install/embed_test.sh configures
# it with CMAKE_PREFIX_PATH=<install prefix>, and deb_package_test.sh with nothing (the .deb's /usr). It is the
# README's "Install and embed" example. C++20 comes from the imported targets (cxx_std_20), not from this file.
cmake_minimum_required(VERSION 3.20)
project(teleopbench_consumer LANGUAGES CXX)

find_package(teleopbench 0.1 CONFIG REQUIRED)

# The retargeting engine alone: no MuJoCo, no GL on its compile line.
add_executable(so101_joint_frame so101_joint_frame.cc)
target_link_libraries(so101_joint_frame PRIVATE teleopbench::retarget)

# The engine driving the MuJoCo follower.
add_executable(so101_follower_step so101_follower_step.cc)
target_link_libraries(so101_follower_step PRIVATE teleopbench::retarget teleopbench::sim)
