add_executable(analysis_test measurement_test.cc calibrate_test.cc sweep_test.cc diagnose_test.cc rig_test.cc recalibration_test.cc parallel_test.cc observe_test.cc)
target_link_libraries(analysis_test PRIVATE recoil_analysis GTest::gtest_main)
gtest_discover_tests(analysis_test DISCOVERY_TIMEOUT 60)
