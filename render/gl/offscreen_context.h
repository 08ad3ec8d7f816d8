// Offscreen OpenGL drawing of a scene::Scene into an image::Image: one sample per pixel into a
// framebuffer object, antialiased by analytic coverage (each pixel's share of a shape computed
// in the fragment shader from its distance to the shape's edges: coverage_painter.h), read
// back and flipped to top-down rows, then the text (labels, HUD) drawn with Pango/Cairo on the
// final pixels. The scene's backdrop shapes (grid, ghost) are drawn once and kept while they
// stay the same; each frame starts from a copy. Supersampled drawing (n x n aliased samples,
// box-filtered on the CPU) remains as the reference of the quality test (tests/render).
//
// The drawing lives in the renderer module (librecoil_renderer.so, renderer_module.h), loaded
// with dlopen by the first OffscreenContext: programs that draw nothing never map OSMesa/LLVM.
//
// Context creation sits behind GlBackend: OSMesa today (Mesa removed it in 25.1; EGL
// surfaceless is the drop-in replacement). All drawing goes to our own framebuffer objects,
// so a backend only has to make some compatibility-profile context current.
#pragma once
#include <memory>
#include <string>

#include "render/image/image.h"
#include "render/scene/scene.h"

namespace recoil::gl {

/// Makes a GL (>= 3.0 compatibility profile) context current. Throws recoil::OutputError.
class GlBackend {
 public:
  virtual ~GlBackend() = default;
  /// Makes this backend's context current on the calling thread.
  virtual void make_current() = 0;
  /// "OSMesa", ... (for messages).
  virtual std::string name() const = 0;
};

/// The OSMesa backend (llvmpipe), from the renderer module. Throws recoil::OutputError when the
/// module cannot be loaded or no context can be created.
std::unique_ptr<GlBackend> make_osmesa_backend();

class Renderer;

/// How a frame's edges are smoothed.
enum class Antialias {
  Coverage,      ///< one sample a pixel, analytic coverage (the frames; the default)
  Off,           ///< one aliased sample a pixel (tests: what the quality test must catch)
  Supersample2,  ///< 2x2 aliased samples box-filtered (the frames before issue 30)
  Supersample4,  ///< 4x4 aliased samples box-filtered: the reference of tests/render
};

/// An offscreen GL context with its render targets; one per thread, reused for many frames.
class OffscreenContext {
 public:
  /// Loads the renderer module (first time only), creates an OSMesa context and checks that
  /// the HUD font is installed. Throws recoil::OutputError with the reason.
  OffscreenContext();
  /// Same with another backend.
  explicit OffscreenContext(std::unique_ptr<GlBackend> backend);
  ~OffscreenContext();
  OffscreenContext(const OffscreenContext&) = delete;
  OffscreenContext& operator=(const OffscreenContext&) = delete;

  /// Draws `scene` into a width x height RGBA image (top-down rows). The view box is mapped
  /// onto the whole image. Throws recoil::OutputError for an impossible size (< 1 px or above
  /// the renderer's limit) or any GL / Cairo failure.
  image::Image render(const scene::Scene& scene, int width, int height);

  /// Same, drawing into `out` and reusing its memory (no allocation per frame), smoothed as
  /// `antialias` says.
  void render(const scene::Scene& scene, int width, int height, image::Image& out,
              Antialias antialias = Antialias::Coverage);

  /// GL_RENDERER and GL_VERSION, e.g. "llvmpipe (LLVM 15.0.6, 256 bits), 4.5 (Compatibility
  /// Profile) Mesa 22.3.6".
  std::string renderer() const;

  /// Samples per pixel of the default antialiasing (1: analytic coverage).
  int samples() const;

 private:
  std::unique_ptr<Renderer> impl_;
};

}  // namespace recoil::gl
