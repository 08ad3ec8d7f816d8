add_executable(config_test schema_test.cc loader_test.cc toml_writer_test.cc limits_test.cc)
target_link_libraries(config_test PRIVATE recoil_config GTest::gtest_main)
target_compile_definitions(config_test PRIVATE RECOIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(config_test PROPERTIES LABELS sanitize)
