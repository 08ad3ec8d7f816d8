# GL stage, in two parts (renderer_module.h):
# - recoil_gl, linked into programs: the gl:: API (OffscreenContext, frames, contact sheet) and
#   the loader of the renderer module; it links no OSMesa, so commands that draw nothing never
#   map OSMesa or LLVM.
# - recoil_renderer, the module loaded with dlopen on the first OffscreenContext: the OSMesa
#   context, scene drawing and HUD text. Link only OSMesa for GL (libGL ahead of it sends every
#   call to glvnd with no context; docs/dependencies.md). Only its entry point is exported.
include(GNUInstallDirs)
set(RECOIL_RENDERER_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/recoil)

add_library(recoil_renderer MODULE osmesa_renderer.cc text_painter.cc)
target_link_libraries(recoil_renderer PRIVATE recoil_flags PkgConfig::OSMESA PkgConfig::PANGOCAIRO PkgConfig::CAIRO)
set_target_properties(recoil_renderer PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_options(recoil_renderer PRIVATE -Wl,--no-undefined)
install(TARGETS recoil_renderer LIBRARY DESTINATION ${RECOIL_RENDERER_INSTALL_DIR})

add_library(recoil_gl offscreen_context.cc frames.cc)
target_link_libraries(recoil_gl
  PUBLIC recoil_flags recoil_scene recoil_image
  PRIVATE recoil_common Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(recoil_gl PRIVATE
  RECOIL_RENDERER_FILE="$<TARGET_FILE_NAME:recoil_renderer>"
  RECOIL_RENDERER_INSTALL_DIR="${RECOIL_RENDERER_INSTALL_DIR}"
  RECOIL_RENDERER_BUILD_PATH="$<TARGET_FILE:recoil_renderer>")
# Whatever links recoil_gl gets the module built too.
add_dependencies(recoil_gl recoil_renderer)

add_executable(frames_demo frames_demo.cc)
target_link_libraries(frames_demo PRIVATE recoil_gl recoil_common)
