add_library(recoil_common units.cc files.cc staged_dir.cc text.cc metric_info.cc limits.cc progress.cc)
target_link_libraries(recoil_common PUBLIC recoil_flags)
