# The Python module: `import recoil` with build/python on the path (python/recoil/ + _recoil).
# pybind11 and the Python headers are Debian packages (pybind11-dev, python3-dev; the Makefile
# installs them). -DRECOIL_PYTHON=OFF builds without the module.
option(RECOIL_PYTHON "Build the Python module (pybind11)" ON)
if(NOT RECOIL_PYTHON)
  return()
endif()
# The Debian interpreter: it is the one with the Debian packages (python3-numpy, python3-pytest),
# also when another python3 (pyenv, a virtualenv) comes first on PATH.
if(NOT DEFINED CACHE{Python3_EXECUTABLE} AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python interpreter of the module and its tests")
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "pybind11 not found: apt-get install pybind11-dev python3-dev (or configure with -DRECOIL_PYTHON=OFF)")
endif()

set(RECOIL_PYTHON_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "where `import recoil` is found in the build tree")
# NO_EXTRAS: no link-time optimisation (it links the whole app library again, serially, and
# its lto-wrapper note is the one line a -Werror build would otherwise print).
pybind11_add_module(recoil_python NO_EXTRAS module.cc)
target_link_libraries(recoil_python PRIVATE recoil_app recoil_flags)
set_target_properties(recoil_python PROPERTIES OUTPUT_NAME _recoil LIBRARY_OUTPUT_DIRECTORY ${RECOIL_PYTHON_DIR}/recoil)

# The pure-Python part beside the extension.
foreach(file __init__.py _errors.py)
  configure_file(recoil/${file} ${RECOIL_PYTHON_DIR}/recoil/${file} COPYONLY)
endforeach()
