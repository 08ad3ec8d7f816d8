cmake_minimum_required(VERSION 3.25)
project(recoil VERSION 0.1.0 LANGUAGES CXX)

# ccache when present: a rebuild of unchanged sources costs nothing.
find_program(RECOIL_CCACHE ccache)
if(RECOIL_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${RECOIL_CCACHE})
endif()

# One flags target that every library links (docs/architecture.md, "Build").
add_library(recoil_flags INTERFACE)
target_compile_features(recoil_flags INTERFACE cxx_std_20)
target_compile_options(recoil_flags INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-psabi)
target_include_directories(recoil_flags INTERFACE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
target_compile_definitions(recoil_flags INTERFACE RECOIL_VERSION="${PROJECT_VERSION}")
option(RECOIL_WERROR "Treat every compiler warning as an error (the default preset, and so CI, sets it)" OFF)
if(RECOIL_WERROR)
  target_compile_options(recoil_flags INTERFACE -Werror)
endif()
if(CMAKE_UNITY_BUILD)
  # A unity batch includes each source like a header: GCC then warns on fixtures in anonymous
  # namespaces, which is right for headers and meaningless for a batch.
  target_compile_options(recoil_flags INTERFACE -Wno-subobject-linkage)
endif()
option(RECOIL_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(RECOIL_TSAN "Build with the thread sanitizer" OFF)
if(RECOIL_SANITIZE AND RECOIL_TSAN)
  message(FATAL_ERROR "RECOIL_SANITIZE and RECOIL_TSAN exclude each other: one build tree each (presets debug, tsan)")
endif()
if(RECOIL_SANITIZE)
  # -fno-sanitize-recover: a UBSan finding ends the test with a failure instead of a message.
  target_compile_options(recoil_flags INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=undefined
                                                -fno-omit-frame-pointer)
  target_link_options(recoil_flags INTERFACE -fsanitize=address,undefined)
endif()
if(RECOIL_TSAN)
  # Races and lock-order inversions in our threads (tests labelled tsan; cmake/tsan.supp).
  target_compile_options(recoil_flags INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(recoil_flags INTERFACE -fsanitize=thread)
endif()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark QUIET)
# MPI for recoil montecarlo under mpirun (Debian: libopenmpi-dev, openmpi-bin); optional.
find_package(MPI COMPONENTS CXX QUIET)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(PANGOCAIRO REQUIRED IMPORTED_TARGET pangocairo)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

enable_testing()
include(GoogleTest)

# The Python module (python/) links the same static libraries into a shared object.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# The pipeline, in data-flow order; one library per folder.
foreach(dir src/common src/config src/model src/sim src/results
            render/image render/plot render/scene render/gl
            src/analysis src/report src/app python tests bench)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# cmake --install build --prefix P: the program, man pages, completion, examples, docs.
include(cmake/install.cmake)
