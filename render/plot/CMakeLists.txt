# Plot specs (pure data) drawn with Cairo and Pango; PNG, SVG and PDF writers.
add_library(recoil_plot
  ticks.cc palette.cc text.cc draw.cc xy_panel.cc heat_map.cc bar_panel.cc writers.cc)
target_link_libraries(recoil_plot PUBLIC recoil_common PkgConfig::CAIRO PkgConfig::PANGOCAIRO)

# A sample of every panel kind, for looking at: plot_demo <output directory>.
add_executable(plot_demo demo.cc)
target_link_libraries(plot_demo PRIVATE recoil_plot)
