# End-to-end: the CLI as users and CI drive it (docs/interface.md).
add_executable(cli_test cli_test.cc)
target_link_libraries(cli_test PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json recoil_flags)
target_compile_definitions(cli_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>" RECOIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(cli_test recoil)
gtest_discover_tests(cli_test PROPERTIES TIMEOUT 300)

# The progress reporter of the long commands (common/progress).
add_executable(progress_test progress_test.cc)
target_link_libraries(progress_test PRIVATE GTest::gtest_main recoil_common)
gtest_discover_tests(progress_test)

# `recoil diagnose`: usage and input errors, and one whole diagnosis of synth records.
add_executable(diagnose_cli_test diagnose_cli_test.cc)
target_link_libraries(diagnose_cli_test PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json recoil_flags)
target_compile_definitions(diagnose_cli_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>")
add_dependencies(diagnose_cli_test recoil)
recoil_add_gtests(diagnose_cli_test SHARED_SUITES DiagnoseRun TIMEOUT 300)

# Output paths: `name` and `-o` never remove or replace what recoil did not write.
add_executable(output_paths_test output_paths_test.cc)
target_link_libraries(output_paths_test PRIVATE GTest::gtest_main recoil_flags)
target_compile_definitions(output_paths_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>")
add_dependencies(output_paths_test recoil)
gtest_discover_tests(output_paths_test PROPERTIES TIMEOUT 120)

# The sanitizer stage of .ci/run: the commands end to end through the ASan+UBSan binary
# (simulate, sweep, the exit codes 2, 3 and 4; synth + diagnose on a small record to a whole
# diagnosis directory, its budget spent after one evaluation); the reports with frames are left
# to report_test's one run, the long diagnosis (DiagnoseRun) to the default build.
recoil_sanitizer_test(cli cli_test LABEL sanitize FILTER
  "*-Cli.CompareDeltasAreTheDifferencesOfTheTwoSummaries:Cli.ADesignWhoseSlideDoesNotReturnGetsItsReportAndExits3:Cli.ReportWithStderrInAFileShowsProgressLinesAndQuietSilencesThem:Cli.AFailedLimitIsInSummaryJsonAndTheJUnitFileAndGatesWithExit5:Cli.AConfigurationWithoutLimitsHasStatusNoLimits:Cli.AFailedLimitWithoutFailOnLimitExits0")
recoil_sanitizer_test(diagnose_cli diagnose_cli_test LABEL sanitize FILTER "DiagnoseCli.*")

# Issue 29: options and CONFIG in any order, "did you mean", '-' and /dev/stdout as stdout, the
# run-limit options in one help section; studies that record their failures and gate on limits.
add_executable(forgiving_cli_test forgiving_cli_test.cc)
target_link_libraries(forgiving_cli_test PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json recoil_flags)
target_compile_definitions(forgiving_cli_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>"
                                                      RECOIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(forgiving_cli_test recoil)
gtest_discover_tests(forgiving_cli_test PROPERTIES TIMEOUT 300)
