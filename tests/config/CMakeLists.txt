add_executable(config_test schema_test.cc loader_test.cc toml_writer_test.cc limits_test.cc)
target_link_libraries(config_test PRIVATE recoil_config GTest::gtest_main)
target_compile_definitions(config_test PRIVATE RECOIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(config_test PROPERTIES LABELS sanitize)

# The roles of the schema at the command line (calibrate, sweep, montecarlo refuse settings).
add_executable(roles_cli_test roles_cli_test.cc)
target_link_libraries(roles_cli_test PRIVATE GTest::gtest_main recoil_flags)
target_compile_definitions(roles_cli_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>"
                                                  RECOIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(roles_cli_test recoil)
gtest_discover_tests(roles_cli_test PROPERTIES TIMEOUT 300)
