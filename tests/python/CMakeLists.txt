# The Python module against the CLI on the same inputs (pytest), and the example script.
if(NOT TARGET recoil_python)
  # Without the module (no pybind11 or Python headers) the test says so instead of vanishing.
  add_test(NAME python_module_agrees_with_the_cli
           COMMAND ${CMAKE_COMMAND} -E echo "skipped: the Python module was not built (Debian: pybind11-dev python3-dev)")
  set_tests_properties(python_module_agrees_with_the_cli PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
  return()
endif()
add_test(NAME python_module_agrees_with_the_cli
         COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python_module_agrees_with_the_cli PROPERTIES
  ENVIRONMENT "PYTHONPATH=${RECOIL_PYTHON_DIR};RECOIL=$<TARGET_FILE:recoil>;RECOIL_SOURCE=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg;RECOIL_BUDGET_CLOCK=evaluations:0"
  TIMEOUT 600)
