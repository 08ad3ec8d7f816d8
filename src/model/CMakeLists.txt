# Pure physics: no files, no GL, no Cairo (docs/architecture.md).
add_library(recoil_model dynamics.cc locked.cc breech.cc ballistics.cc effects.cc effect_library.cc channels.cc)
target_link_libraries(recoil_model PUBLIC recoil_common Eigen3::Eigen Boost::headers)
