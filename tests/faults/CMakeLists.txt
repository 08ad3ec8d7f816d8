# The command line under hostile input, huge requests and faults: each ends in its exit code
# within 10 s and 500 MB (run under ulimit -v and timeout), and stdout write errors exit 4.
add_executable(hostile_cli_test hostile_cli_test.cc)
target_link_libraries(hostile_cli_test PRIVATE GTest::gtest_main recoil_flags)
target_compile_definitions(hostile_cli_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>")
target_include_directories(hostile_cli_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/app)
add_dependencies(hostile_cli_test recoil)
gtest_discover_tests(hostile_cli_test PROPERTIES LABELS "faults" TIMEOUT 120)

# Byte-identical outputs across runs and thread counts (SOURCE_DATE_EPOCH fixes the dates).
add_executable(determinism_test determinism_test.cc)
target_link_libraries(determinism_test PRIVATE GTest::gtest_main recoil_flags)
target_compile_definitions(determinism_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>")
target_include_directories(determinism_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/app)
add_dependencies(determinism_test recoil)
gtest_discover_tests(determinism_test PROPERTIES LABELS "faults" TIMEOUT 300)

# Full disk and read-only output directory, on a tmpfs in a private mount namespace.
add_executable(output_faults_test output_faults_test.cc)
target_link_libraries(output_faults_test PRIVATE GTest::gtest_main recoil_flags)
target_compile_definitions(output_faults_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>")
add_dependencies(output_faults_test recoil)
gtest_discover_tests(output_faults_test PROPERTIES LABELS "faults" TIMEOUT 300)

# Chaos: runs stopped at fault points (kill -9, SIGINT, SIGTERM, SIGHUP), other PID namespaces.
add_executable(chaos_test chaos_test.cc)
target_link_libraries(chaos_test PRIVATE GTest::gtest_main recoil_flags)
target_compile_definitions(chaos_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>")
target_include_directories(chaos_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/app)
add_dependencies(chaos_test recoil)
gtest_discover_tests(chaos_test PROPERTIES LABELS "faults" TIMEOUT 600)

# Memory bounded before work starts: each finding of issue 23 ends in exit 2 under ulimit -v,
# and the memory model of docs/limits.md holds against the binary's measured peak RSS.
add_executable(memory_test memory_test.cc)
target_link_libraries(memory_test PRIVATE GTest::gtest_main recoil_flags)
target_compile_definitions(memory_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>")
target_include_directories(memory_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/app ${PROJECT_SOURCE_DIR}/src)
add_dependencies(memory_test recoil)
gtest_discover_tests(memory_test PROPERTIES LABELS "faults" TIMEOUT 300 RUN_SERIAL ON)
