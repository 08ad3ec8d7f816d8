add_executable(render_test scene_test.cc barrel_scene_test.cc image_test.cc gl_test.cc quality_test.cc)
target_link_libraries(render_test PRIVATE recoil_gl recoil_scene recoil_image recoil_common GTest::gtest_main)
gtest_discover_tests(render_test DISCOVERY_MODE PRE_TEST)

# The frames' poses of a simulated locked-breech shot (report/animation.h: the barrel from the
# simulation), no OpenGL.
add_executable(barrel_frames_test barrel_frames_test.cc)
target_link_libraries(barrel_frames_test PRIVATE recoil_report GTest::gtest_main)
gtest_discover_tests(barrel_frames_test)

# The renderer module seen from the program (dlopen on first use, exit 4 when missing).
add_executable(renderer_module_test renderer_module_test.cc)
target_link_libraries(renderer_module_test PRIVATE GTest::gtest_main recoil_flags)
target_compile_definitions(renderer_module_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>")
add_dependencies(renderer_module_test recoil)
gtest_discover_tests(renderer_module_test)

# The plot and MPI modules seen from the program (module_loading_test) and the plot module's
# front in one process (plot_front_test: loaded once, from several threads at once).
add_library(stale_plot_module MODULE stale_plot_module.cc)
target_link_libraries(stale_plot_module PRIVATE recoil_flags)
add_executable(module_loading_test module_loading_test.cc)
target_link_libraries(module_loading_test PRIVATE GTest::gtest_main recoil_flags)
target_compile_definitions(module_loading_test PRIVATE
  RECOIL_BINARY="$<TARGET_FILE:recoil>" RECOIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RECOIL_RENDERER_MODULE_PATH="$<TARGET_FILE:recoil_renderer>"
  STALE_PLOT_MODULE_PATH="$<TARGET_FILE:stale_plot_module>")
if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
  target_compile_definitions(module_loading_test PRIVATE RECOIL_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
add_dependencies(module_loading_test recoil stale_plot_module)
gtest_discover_tests(module_loading_test PROPERTIES TIMEOUT 120)

add_executable(plot_front_test plot_front_test.cc)
target_link_libraries(plot_front_test PRIVATE GTest::gtest_main recoil_plot_front recoil_common)
gtest_discover_tests(plot_front_test)

# The sanitizer stages of .ci/run: the scene, images and OSMesa frames under ASan+UBSan (the
# leaks of OSMesa/llvmpipe suppressed by cmake/lsan.supp); the frames writer (frames drawn on
# several threads) and the plot module's front loaded from several threads under ThreadSanitizer.
# The quality test's 4x4-supersampled 1280x720 references are left to the default tree there.
recoil_sanitizer_test(render render_test LABEL sanitize FILTER "*-Quality.WrittenFramesMatchA4x4SupersampledReference:Quality.WrittenShortRecoilFramesMatchA4x4SupersampledReference")
recoil_sanitizer_test(render render_test LABEL tsan FILTER "Render.TheFramesWriter*")
recoil_sanitizer_test(plot_front plot_front_test LABEL tsan FILTER "*")
