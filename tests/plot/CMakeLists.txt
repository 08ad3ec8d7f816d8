add_executable(plot_test ticks_test.cc draw_test.cc writers_test.cc layout_test.cc)
target_link_libraries(plot_test PRIVATE recoil_plot GTest::gtest_main)
gtest_discover_tests(plot_test)
# The no-font test runs plot_demo in a process of its own (fontconfig state is global).
add_dependencies(plot_test plot_demo)
target_compile_definitions(plot_test PRIVATE PLOT_DEMO="$<TARGET_FILE:plot_demo>")

# The plots under ASan+UBSan (.ci/run's sanitizer stage; fontconfig's caches in cmake/lsan.supp).
recoil_sanitizer_test(plot plot_test LABEL sanitize FILTER "*")
