add_executable(sim_test sim_test.cc)
target_link_libraries(sim_test PRIVATE recoil_results GTest::gtest_main)
gtest_discover_tests(sim_test PROPERTIES LABELS sanitize)
