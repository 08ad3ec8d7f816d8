# The only stage that knows every other one.
add_library(recoil_app pipeline.cc cmd_simulate.cc)
target_link_libraries(recoil_app PUBLIC recoil_results recoil_config CLI11::CLI11)
add_executable(recoil main.cc)
target_link_libraries(recoil PRIVATE recoil_app CLI11::CLI11)
set_target_properties(recoil PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
