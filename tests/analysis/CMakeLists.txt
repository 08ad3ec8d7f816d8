add_executable(analysis_test measurement_test.cc calibrate_test.cc sweep_test.cc diagnose_test.cc rig_test.cc recalibration_test.cc parallel_test.cc observe_test.cc truth_sensors_test.cc)
target_compile_definitions(analysis_test PRIVATE RECOIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(analysis_test PRIVATE recoil_analysis GTest::gtest_main)
gtest_discover_tests(analysis_test DISCOVERY_TIMEOUT 60)

# The sanitizer stages of .ci/run (docs/testing.md). ASan+UBSan: a fit and a diagnosis on small
# records, the measurement reader, sweeps, observation, the parallel helpers; the long diagnoses
# stay in the default build. ThreadSanitizer: the threaded code (parallel_for, a fit's files and
# Jacobian columns on two threads, sweeps, a diagnosis' fits side by side).
recoil_sanitizer_test(analysis analysis_test LABEL sanitize FILTER
  "Measurement.*:Calibrate.Recovers*:Calibrate.FitsTwoLoadsJointly:Calibrate.Refuses*:Calibrate.Rejects*:Calibrate.AnImpossibleFit*:Calibrate.OwnAndEigenSolversAgree:Diagnose.NoEffectGivesNoGap:Diagnose.ABudgetSpent*:Diagnose.ASpentTimeBudget*:Diagnose.GapOf*:DiagnoseVerdict.*:Sweep.*:Sensitivity.*:Parallel.*:Observe.*:RigSensors.*:RigChannels.*:RigFiles.*:TruthSensors.*:Offsets/TruthSensorsVsChain.*")
recoil_sanitizer_test(analysis analysis_test LABEL tsan FILTER
  "Parallel.*:Sweep.ParallelEqualsSerial:Sweep.RecordsAFailedPointAndGoesOn:Calibrate.FitsTwoLoadsJointly:Calibrate.RecoversPerturbedCoefficientsFromNoisyData:Diagnose.NoEffectGivesNoGap")
