# End-to-end: `recoil report` and the report directory it promises.
add_executable(report_test report_test.cc)
target_link_libraries(report_test PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json recoil_report)
target_include_directories(report_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/app)
target_compile_definitions(report_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>" RECOIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(report_test recoil)
recoil_add_gtests(report_test SHARED_SUITES Report TIMEOUT 300)

# Limits, status and the JUnit file (results/limits, results/junit).
add_executable(limits_test limits_test.cc)
target_link_libraries(limits_test PRIVATE GTest::gtest_main recoil_results)
gtest_discover_tests(limits_test)

# The figures of `recoil sweep` (report/sweep_figures).
add_executable(sweep_figures_test sweep_figures_test.cc)
target_link_libraries(sweep_figures_test PRIVATE GTest::gtest_main recoil_report_sweep recoil_plot)
gtest_discover_tests(sweep_figures_test)

# The HTML writer: numbers kept whole in cells, print CSS of tables.
add_executable(html_test html_test.cc)
target_link_libraries(html_test PRIVATE GTest::gtest_main recoil_report)
gtest_discover_tests(html_test)

# The report's building blocks (report/build): channel panels and series.
add_executable(build_test build_test.cc)
target_link_libraries(build_test PRIVATE GTest::gtest_main recoil_report)
gtest_discover_tests(build_test)

# The sanitizer stage of .ci/run: a whole `recoil report` (summary, plots, PDF, frames) by the
# ASan+UBSan binary, and the report's building blocks.
recoil_sanitizer_test(report report_test LABEL sanitize FILTER "Report.*:ReportCommand.*")
recoil_sanitizer_test(report_blocks build_test LABEL sanitize FILTER "*")
