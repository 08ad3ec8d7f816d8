add_library(recoil_results metrics.cc output.cc phases.cc limits.cc junit.cc ballistics.cc)
target_link_libraries(recoil_results PUBLIC recoil_sim nlohmann_json::nlohmann_json)
