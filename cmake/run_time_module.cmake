# Run-time modules (src/common/module_loader.h): shared objects built by this tree that the
# program loads with dlopen on first use (the GL renderer, the plot module, the MPI module).
#
# recoil_run_time_module(<module> FRONT <library> PREFIX <NAME>)
#   <module>: a MODULE library. Built beside the program (the build tree's first place to look),
#     installed into <prefix>/lib/recoil, compiled with hidden visibility and linked with
#     -Wl,--no-undefined (a missing symbol is a link error, not a dlopen error) and
#     -Wl,--exclude-libs,ALL (the static libraries linked into it export nothing, so the
#     program's forwarders of the same names can never interpose on the real functions):
#     only the entry marked visibility("default") is exported.
#   FRONT <library>: the program-side library that loads it; it gets the compile definitions
#     <NAME>_FILE (file name), <NAME>_INSTALL_DIR (below the prefix) and <NAME>_BUILD_PATH
#     (absolute path in the build tree) for its modules::ModuleSpec, and depends on the module,
#     so whatever links the front gets the module built too.
include(GNUInstallDirs)

function(recoil_run_time_module module)
  cmake_parse_arguments(arg "" "FRONT;PREFIX" "" ${ARGN})
  if(NOT arg_FRONT OR NOT arg_PREFIX)
    message(FATAL_ERROR "recoil_run_time_module(${module}): FRONT and PREFIX are required")
  endif()
  set(install_dir ${CMAKE_INSTALL_LIBDIR}/recoil)  # a cache variable: the same in every directory
  set_target_properties(${module} PROPERTIES
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  target_link_options(${module} PRIVATE -Wl,--no-undefined -Wl,--exclude-libs,ALL)
  install(TARGETS ${module} LIBRARY DESTINATION ${install_dir})
  target_compile_definitions(${arg_FRONT} PRIVATE
    ${arg_PREFIX}_FILE="$<TARGET_FILE_NAME:${module}>"
    ${arg_PREFIX}_INSTALL_DIR="${install_dir}"
    ${arg_PREFIX}_BUILD_PATH="$<TARGET_FILE:${module}>")
  add_dependencies(${arg_FRONT} ${module})
endfunction()
