tb_add_test(loop_tests
  SOURCES closed_loop_test.cc faults_test.cc profile_leader_test.cc
  LIBS tb::loop tb::devices tb::pipeline)
