# GL stage: OSMesa context, scene drawing, HUD text, frames writer. Link only OSMesa for GL
# (libGL ahead of it sends every call to glvnd with no context; DEPENDENCIES.md).
add_library(recoil_gl offscreen_context.cc text_painter.cc frames.cc)
target_link_libraries(recoil_gl
  PUBLIC recoil_flags recoil_scene recoil_image
  PRIVATE recoil_common PkgConfig::OSMESA PkgConfig::PANGOCAIRO PkgConfig::CAIRO Threads::Threads)

add_executable(frames_demo frames_demo.cc)
target_link_libraries(frames_demo PRIVATE recoil_gl recoil_common)
