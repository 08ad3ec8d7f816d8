# Calibration, parametric sweeps, synth's truth forms, the sim-to-real diagnosis and Monte Carlo:
# calls sim, touches no files (docs/architecture.md). Eigen's unsupported LevenbergMarquardt is used in least_squares.cc only.
add_library(
  recoil_analysis causes.cc parallel.cc observe.cc sensor_chain.cc truth_sensors.cc least_squares.cc calibrate.cc sweep.cc synth_truth.cc synth.cc
  diagnose_model.cc diagnose_recalibrate.cc diagnose_localise.cc diagnose_refit.cc diagnose_second.cc
  diagnose_verdict.cc diagnose.cc montecarlo.cc)
target_link_libraries(recoil_analysis PUBLIC recoil_results recoil_config Threads::Threads)
# calibrate.cc's pieces: the fit's problem, its staged start and valley profile, its summaries.
target_sources(recoil_analysis PRIVATE calibration_fit.cc calibration_staged.cc calibration_summary.cc)
