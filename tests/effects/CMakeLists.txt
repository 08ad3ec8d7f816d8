add_executable(effects_test library_test.cc config_test.cc synth_test.cc)
target_link_libraries(effects_test PRIVATE recoil_app recoil_analysis GTest::gtest_main)
gtest_discover_tests(effects_test DISCOVERY_TIMEOUT 60)
