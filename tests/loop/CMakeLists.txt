tb_add_test(loop_tests
  SOURCES faults_test.cc profile_leader_test.cc
  LIBS tb::loop tb::devices)
