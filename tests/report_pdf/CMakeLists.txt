# The PDF writer of the report, checked with poppler-utils (pdfinfo, pdftotext, pdffonts).
add_executable(report_pdf_test pdf_test.cc)
target_link_libraries(report_pdf_test PRIVATE recoil_report_pdf GTest::gtest_main)
gtest_discover_tests(report_pdf_test)

# The PDF writer under ASan+UBSan (.ci/run's sanitizer stage).
recoil_sanitizer_test(report_pdf report_pdf_test LABEL sanitize FILTER "*")
