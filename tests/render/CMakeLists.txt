add_executable(render_test scene_test.cc image_test.cc gl_test.cc)
target_link_libraries(render_test PRIVATE recoil_gl recoil_scene recoil_image recoil_common GTest::gtest_main)
gtest_discover_tests(render_test DISCOVERY_MODE PRE_TEST)

# The renderer module seen from the program (dlopen on first use, exit 4 when missing).
add_executable(renderer_module_test renderer_module_test.cc)
target_link_libraries(renderer_module_test PRIVATE GTest::gtest_main recoil_flags)
target_compile_definitions(renderer_module_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>")
add_dependencies(renderer_module_test recoil)
gtest_discover_tests(renderer_module_test)
