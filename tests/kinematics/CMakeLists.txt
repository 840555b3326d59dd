# Kinematics tests. Fixtures are read from tests/data (tb_add_test defines TB_TEST_DATA_DIR as
# ${PROJECT_SOURCE_DIR}/tests/data, and TB_SOURCE_DIR as the repository root).
tb_add_test(kinematics_tests
  SOURCES kinematics_test.cc
  LIBS tb::kinematics)

# The cross-check against MuJoCo's own kinematics: MuJoCo is allowed in tests, never in retarget/.
find_package(mujoco REQUIRED CONFIG)
tb_add_test(kinematics_mujoco_tests
  SOURCES mujoco_crosscheck_test.cc
  LIBS tb::kinematics mujoco::mujoco
  LABELS mujoco)

# Its own executable: it links the allocation counter (operator new and malloc, which Eigen calls directly).
tb_add_test(kinematics_allocation_tests
  SOURCES kinematics_allocation_test.cc
  LIBS tb::kinematics tb_allocation_counter)
