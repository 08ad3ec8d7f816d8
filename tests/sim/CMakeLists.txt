add_executable(sim_test sim_test.cc)
target_link_libraries(sim_test PRIVATE recoil_results GTest::gtest_main)
gtest_discover_tests(sim_test PROPERTIES LABELS sanitize)

# The independent SciPy implementation (bench/scipy_model.py, docs/model.md written again in
# SciPy) against the program: 4 shots at rtol 1e-10 on the 1e-5 s grid, every channel within
# 3.1e-9 of its range and every event time within 1.3e-12 s, the agreement the README states
# (measured 3.05e-9 and 1.27e-12 s); an event type whose count differs fails it too. A changed
# force (a sign, a term) moves the trajectories by orders of magnitude more. About 10 s.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND)
  add_test(NAME scipy_reference_agrees_with_recoil_to_the_readme_figures
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/compare_scipy.py --agreement-only
                   --build $<TARGET_FILE_DIR:recoil> --shots 4 --fail-rel 3.1e-9 --fail-event 1.3e-12)
  set_tests_properties(scipy_reference_agrees_with_recoil_to_the_readme_figures PROPERTIES LABELS scipy TIMEOUT 300)
else()
  add_test(NAME scipy_reference_agrees_with_recoil_to_the_readme_figures
           COMMAND ${CMAKE_COMMAND} -E echo "skipped: no Python 3 interpreter (Debian: python3-scipy)")
  set_tests_properties(scipy_reference_agrees_with_recoil_to_the_readme_figures PROPERTIES
                       SKIP_REGULAR_EXPRESSION "skipped:")
endif()
add_executable(ballistics_test ballistics_test.cc)
target_link_libraries(ballistics_test PRIVATE recoil_sim GTest::gtest_main)
gtest_discover_tests(ballistics_test PROPERTIES LABELS sanitize)
add_executable(short_recoil_test short_recoil_test.cc)
target_link_libraries(short_recoil_test PRIVATE recoil_sim GTest::gtest_main)
gtest_discover_tests(short_recoil_test PROPERTIES LABELS sanitize)
