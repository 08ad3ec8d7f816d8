add_executable(model_test model_test.cc cos_sin_test.cc ballistics_model_test.cc locked_model_test.cc)
target_link_libraries(model_test PRIVATE recoil_model GTest::gtest_main)
gtest_discover_tests(model_test PROPERTIES LABELS sanitize)
