# Benchmarks and the work-precision table (bench/README.md). Not timed tests: nothing here
# runs under ctest. Both executables land in ${PROJECT_BINARY_DIR}/bench (build/bench/).

# Work-precision table of the integrator (accuracy and cost against the tolerance).
add_executable(recoil_work_precision work_precision.cc)
target_link_libraries(recoil_work_precision PRIVATE recoil_sim recoil_flags)
target_compile_definitions(recoil_work_precision PRIVATE RECOIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(recoil_work_precision PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

# Google Benchmark timings of the simulation core (BM_OneShot, BM_FourShotSeries, ...).
if(TARGET benchmark::benchmark)
  add_executable(recoil_bench sim_bench.cc)
  target_link_libraries(recoil_bench PRIVATE recoil_analysis recoil_flags benchmark::benchmark)
  set_target_properties(recoil_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  # Monte Carlo throughput (samples/s on 1 and 2 threads) and the statistics passes.
  add_executable(recoil_montecarlo_bench montecarlo_bench.cc)
  target_link_libraries(recoil_montecarlo_bench PRIVATE recoil_analysis recoil_flags benchmark::benchmark)
  set_target_properties(recoil_montecarlo_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  # The sweep overlay at 10, 100 and 1000 points: draw time and PNG/PDF size.
  add_executable(recoil_plot_bench plot_bench.cc)
  target_link_libraries(recoil_plot_bench PRIVATE recoil_report_sweep recoil_plot recoil_flags benchmark::benchmark)
  set_target_properties(recoil_plot_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  # The animation frames: 120 at 1280x720, one frame drawn by antialiasing, one encoded.
  add_executable(recoil_frames_bench frames_bench.cc)
  target_link_libraries(recoil_frames_bench PRIVATE recoil_gl recoil_flags benchmark::benchmark)
  set_target_properties(recoil_frames_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
else()
  message(STATUS "Google Benchmark not found (libbenchmark-dev): recoil_bench not built")
endif()
