# The only stage that knows every other one.
add_library(recoil_app pipeline.cc analysis_json.cc report_run.cc diagnose_run.cc cmd_simulate.cc cmd_report.cc
            cmd_calibrate.cc cmd_sweep.cc cmd_synth.cc cmd_diagnose.cc cmd_compare.cc)
target_link_libraries(recoil_app PUBLIC recoil_results recoil_config recoil_report recoil_report_diagnosis recoil_report_sweep recoil_gl recoil_analysis recoil_plot CLI11::CLI11)
add_executable(recoil main.cc)
target_link_libraries(recoil PRIVATE recoil_app CLI11::CLI11)
set_target_properties(recoil PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
