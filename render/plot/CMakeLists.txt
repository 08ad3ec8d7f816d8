# Plot specs (pure data) drawn with Cairo and Pango; PNG, SVG and PDF writers. This static
# library is the drawing itself: the program reaches it only through the plot module
# (src/report/plot_module.h, built from it and the report's PDF composer), so it never maps
# Cairo or Pango at start-up; tests and tools that draw directly link it.
add_library(recoil_plot
  ticks.cc palette.cc text.cc draw.cc xy_panel.cc heat_map.cc bar_panel.cc writers.cc)
target_link_libraries(recoil_plot PUBLIC recoil_common PkgConfig::CAIRO PkgConfig::PANGOCAIRO)

# A sample of every panel kind, for looking at: plot_demo <output directory>.
add_executable(plot_demo demo.cc)
target_link_libraries(plot_demo PRIVATE recoil_plot)
