add_library(recoil_common units.cc files.cc staged_dir.cc output_plan.cc cleanup.cc text.cc metric_info.cc limits.cc progress.cc budget_clock.cc)
target_link_libraries(recoil_common PUBLIC recoil_flags)
# The loader of the run-time modules (renderer, plot, MPI; module_loader.h) and the CMake
# function that builds one (recoil_run_time_module, used by render/gl, src/report, src/app).
include(${PROJECT_SOURCE_DIR}/cmake/run_time_module.cmake)
target_sources(recoil_common PRIVATE module_loader.cc)
target_link_libraries(recoil_common PRIVATE ${CMAKE_DL_LIBS})
