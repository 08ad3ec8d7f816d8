# odeint + Eigen: the template-heavy translation unit; keep it to one (docs/dependencies.md).
add_library(recoil_sim simulator.cc short_recoil.cc ballistics.cc)
target_link_libraries(recoil_sim PUBLIC recoil_model)
