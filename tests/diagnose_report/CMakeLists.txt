# The outputs of `recoil diagnose` (diagnosis.json, the report model, the written directory)
# from hand-made diagnoses: no simulation, so they run in a second.
add_executable(diagnose_report_test diagnose_report_test.cc)
target_link_libraries(diagnose_report_test PRIVATE recoil_app GTest::gtest_main)
gtest_discover_tests(diagnose_report_test)
