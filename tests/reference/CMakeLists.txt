# recoil's sensor readings against an independent SciPy reference of docs/model.md and
# docs/measurement-files.md (bench/scipy_sensors.py on bench/scipy_model.py): every accelerometer
# sample, also those next to the model's events, within 0.1 noise sigma; and a calibration on a
# reference record started at the truth at the noise level in every phase. Label reference.
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy, scipy" RESULT_VARIABLE scipy_missing OUTPUT_QUIET
                ERROR_QUIET)
foreach(name accelerometer_samples_match_the_scipy_reference calibration_on_a_reference_record_is_at_the_noise_level)
  if(scipy_missing)
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -E echo "skipped: numpy and scipy not found (Debian: python3-scipy)")
    set_tests_properties(${name} PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:" LABELS reference)
  endif()
endforeach()
if(scipy_missing)
  return()
endif()
add_test(NAME accelerometer_samples_match_the_scipy_reference
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/sensor_reference_test.py samples --recoil
                 $<TARGET_FILE:recoil> --work ${CMAKE_CURRENT_BINARY_DIR}/samples)
add_test(NAME calibration_on_a_reference_record_is_at_the_noise_level
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/sensor_reference_test.py calibrate --recoil
                 $<TARGET_FILE:recoil> --work ${CMAKE_CURRENT_BINARY_DIR}/calibrate)
set_tests_properties(accelerometer_samples_match_the_scipy_reference calibration_on_a_reference_record_is_at_the_noise_level
                     PROPERTIES LABELS reference TIMEOUT 900)
