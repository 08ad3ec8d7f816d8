# Tests mirror src/ and render/: one folder per area, each with its own CMakeLists.txt.
# RECOIL_BINARY is the CLI under test for end-to-end suites.
set(RECOIL_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
file(GLOB test_areas LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT test_areas)
foreach(area ${test_areas})
  if(IS_DIRECTORY ${area} AND EXISTS ${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
