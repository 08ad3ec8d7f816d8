# The only stage that knows every other one.
add_library(recoil_app commands.cc pipeline.cc analysis_json.cc report_run.cc diagnose_run.cc cmd_simulate.cc cmd_ballistics.cc cmd_report.cc
            cmd_calibrate.cc cmd_sweep.cc cmd_synth.cc cmd_diagnose.cc cmd_compare.cc
            cmd_doc.cc cmd_help.cc limit_gate.cc)
# recoil montecarlo / merge; MPI (Open MPI) when the build finds it, else one process.
target_sources(recoil_app PRIVATE cmd_montecarlo.cc cmd_merge.cc montecarlo_files.cc mpi_world.cc)
target_link_libraries(recoil_app PUBLIC recoil_report_montecarlo)
if(MPI_CXX_FOUND)
  # Open MPI only in the MPI module (mpi_module.h), loaded by MpiWorld under mpirun.
  add_library(recoil_mpi_module MODULE mpi_module.cc)
  target_link_libraries(recoil_mpi_module PRIVATE recoil_flags MPI::MPI_CXX)
  # The C API only: without the C++ bindings' header, --as-needed drops libmpi_cxx.
  target_compile_definitions(recoil_mpi_module PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
  target_link_options(recoil_mpi_module PRIVATE -Wl,--as-needed)
  target_compile_definitions(recoil_app PRIVATE RECOIL_HAVE_MPI)
  recoil_run_time_module(recoil_mpi_module FRONT recoil_app PREFIX RECOIL_MPI_MODULE)
endif()
target_link_libraries(recoil_app PUBLIC recoil_results recoil_config recoil_report recoil_report_diagnosis recoil_report_sweep recoil_gl recoil_analysis CLI11::CLI11)
add_executable(recoil main.cc)
target_link_libraries(recoil PRIVATE recoil_app CLI11::CLI11)
set_target_properties(recoil PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
