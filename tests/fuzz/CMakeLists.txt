# The mutation fuzzer of the input readers (fuzz_inputs.cc): a fixed seed, a corpus of valid
# files under corpus/, every input that once failed kept under regressions/.
add_executable(fuzz_test fuzz_inputs.cc)
target_link_libraries(fuzz_test PRIVATE recoil_config GTest::gtest_main)
target_compile_definitions(fuzz_test PRIVATE RECOIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(fuzz_test PROPERTIES LABELS "fuzz;sanitize" TIMEOUT 600)

# The same mutations driving `recoil merge` on real shard directories (the binary).
add_executable(fuzz_merge_test fuzz_merge.cc)
target_link_libraries(fuzz_merge_test PRIVATE GTest::gtest_main recoil_flags)
target_compile_definitions(fuzz_merge_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>")
add_dependencies(fuzz_merge_test recoil)
gtest_discover_tests(fuzz_merge_test PROPERTIES LABELS "fuzz" TIMEOUT 600)
