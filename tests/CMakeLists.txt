# Tests mirror src/ and render/: one folder per area, each with its own CMakeLists.txt.
# RECOIL_TEST_AREAS (optional, e.g. "model;sim") limits the build to some areas.

# recoil_add_gtests(target [SHARED_SUITES s1 s2 ...] [TIMEOUT sec]): every test of a GoogleTest
# binary as its own ctest test, except the suites whose SetUpTestSuite makes one expensive result
# (a whole report, a diagnosis) for all their tests: each of those runs as ONE ctest test
# "<suite>.*", so the result is made once, not once per test process.
function(recoil_add_gtests target)
  cmake_parse_arguments(A "" "TIMEOUT" "SHARED_SUITES" ${ARGN})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 1500)
  endif()
  set(filter "")
  foreach(suite ${A_SHARED_SUITES})
    add_test(NAME "${suite}.*" COMMAND ${target} --gtest_filter=${suite}.*)
    set_tests_properties("${suite}.*" PROPERTIES TIMEOUT ${A_TIMEOUT})
    list(APPEND filter "${suite}.*")
  endforeach()
  if(filter)
    list(JOIN filter ":" joined)
    gtest_discover_tests(${target} TEST_FILTER "-${joined}" PROPERTIES TIMEOUT ${A_TIMEOUT})
  else()
    gtest_discover_tests(${target} PROPERTIES TIMEOUT ${A_TIMEOUT})
  endif()
endfunction()

# recoil_sanitizer_test(name target LABEL sanitize|tsan FILTER pattern [TIMEOUT sec]): in the build
# of that sanitizer (RECOIL_SANITIZE: label sanitize, the ASan+UBSan tree build-debug/; RECOIL_TSAN:
# label tsan, build-tsan/) one ctest test "<label>.<name>" running the GoogleTest cases `pattern`
# of `target`: the subset each sanitizer stage of .ci/run runs (docs/testing.md). Nothing in
# other builds, where the same cases run as their own ctest tests.
function(recoil_sanitizer_test name target)
  cmake_parse_arguments(A "" "LABEL;FILTER;TIMEOUT" "" ${ARGN})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 600)
  endif()
  if((A_LABEL STREQUAL "sanitize" AND RECOIL_SANITIZE) OR (A_LABEL STREQUAL "tsan" AND RECOIL_TSAN))
    add_test(NAME ${A_LABEL}.${name} COMMAND ${target} --gtest_filter=${A_FILTER})
    set_tests_properties(${A_LABEL}.${name} PROPERTIES LABELS ${A_LABEL} TIMEOUT ${A_TIMEOUT}
                         ENVIRONMENT "RECOIL_BUDGET_CLOCK=evaluations:0")
  endif()
endfunction()

file(GLOB test_areas LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT test_areas)
foreach(area ${test_areas})
  get_filename_component(area_name ${area} NAME)
  if(DEFINED RECOIL_TEST_AREAS AND NOT area_name IN_LIST RECOIL_TEST_AREAS)
    continue()
  endif()
  if(IS_DIRECTORY ${area} AND EXISTS ${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
