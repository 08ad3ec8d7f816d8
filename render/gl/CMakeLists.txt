# GL stage, in two parts (renderer_module.h):
# - recoil_gl, linked into programs: the gl:: API (OffscreenContext, frames, contact sheet),
#   which loads the renderer module through the shared loader (common/module_loader.h); it
#   links no OSMesa, so commands that draw nothing never map OSMesa or LLVM.
# - recoil_renderer, the module loaded with dlopen on the first OffscreenContext: the OSMesa
#   context, scene drawing and HUD text. Link only OSMesa for GL (libGL ahead of it sends every
#   call to glvnd with no context; docs/dependencies.md). Only its entry point is exported
#   (recoil_run_time_module, cmake/run_time_module.cmake).
add_library(recoil_renderer MODULE osmesa_renderer.cc coverage_painter.cc tessellate.cc text_painter.cc)
target_link_libraries(recoil_renderer PRIVATE recoil_flags PkgConfig::OSMESA PkgConfig::PANGOCAIRO PkgConfig::CAIRO)

add_library(recoil_gl offscreen_context.cc frames.cc)
target_link_libraries(recoil_gl
  PUBLIC recoil_flags recoil_scene recoil_image
  PRIVATE recoil_common Threads::Threads)
recoil_run_time_module(recoil_renderer FRONT recoil_gl PREFIX RECOIL_RENDERER)

add_executable(frames_demo frames_demo.cc)
target_link_libraries(frames_demo PRIVATE recoil_gl recoil_common)
