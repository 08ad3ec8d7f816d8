add_executable(render_test scene_test.cc image_test.cc gl_test.cc)
target_link_libraries(render_test PRIVATE recoil_gl recoil_scene recoil_image recoil_common GTest::gtest_main)
gtest_discover_tests(render_test DISCOVERY_MODE PRE_TEST)
