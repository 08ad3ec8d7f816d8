# Tests mirror src/ and render/: one folder per area, each with its own CMakeLists.txt.
# RECOIL_TEST_AREAS (optional, e.g. "model;sim") limits the build to some areas.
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
