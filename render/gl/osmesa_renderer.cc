#define GL_GLEXT_PROTOTYPES 1
#include "render/gl/renderer_module.h"

#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "common/error.h"
#include "render/gl/coverage_painter.h"
#include "render/gl/tessellate.h"
#include "render/gl/text_painter.h"

namespace recoil::gl {
namespace {

// Frames are antialiased by analytic coverage, one sample a pixel (coverage_painter.h): on
// llvmpipe a quarter of the fragments of 2x2 supersampling (the frames before issue 30, kept
// with 4x4 as the reference of the tests) and no box filter; 4x MSAA cost about twice 2x2
// supersampling (its resolve alone ~10 ms per 1280x720 frame).
constexpr long long kMaxPixels = 1LL << 25;  // 32 Mpx drawn per frame (0.13 GB a buffer)

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

const char* gl_error_name(GLenum e) {
  switch (e) {
    case GL_INVALID_ENUM:
      return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE:
      return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION:
      return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION:
      return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY:
      return "GL_OUT_OF_MEMORY";
    default:
      return "unknown GL error";
  }
}

// Throws if GL recorded an error since the last check; `what` names the step.
void check_gl(const char* what) {
  const GLenum e = glGetError();
  if (e == GL_NO_ERROR) return;
  while (glGetError() != GL_NO_ERROR) {
  }
  char code[16];
  std::snprintf(code, sizeof code, "0x%04x", e);
  throw OutputError(std::string("OpenGL: ") + what + " failed: " + gl_error_name(e) + " (" + code + ")");
}

class OsmesaBackend final : public GlBackend {
 public:
  OsmesaBackend() {
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_ACCUM_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_COMPAT_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           3,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           0,
                           0};
    context_ = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!context_) throw OutputError("OSMesa: cannot create context (is libosmesa6 installed?)");
    make_current();
  }
  ~OsmesaBackend() override { OSMesaDestroyContext(context_); }

  // The window-system framebuffer is a 1x1 dummy: every frame goes to our own FBOs.
  void make_current() override {
    if (!OSMesaMakeCurrent(context_, pixel_, GL_UNSIGNED_BYTE, 1, 1))
      throw OutputError("OSMesa: cannot make the context current");
  }
  std::string name() const override { return "OSMesa"; }

 private:
  OSMesaContext context_ = nullptr;
  unsigned char pixel_[4] = {0, 0, 0, 0};
};

// A framebuffer object with a colour and optionally a stencil renderbuffer.
struct Target {
  int width = 0, height = 0;
  GLuint fbo = 0, color = 0, stencil = 0;

  void release() {
    if (fbo) glDeleteFramebuffers(1, &fbo);
    if (color) glDeleteRenderbuffers(1, &color);
    if (stencil) glDeleteRenderbuffers(1, &stencil);
    fbo = color = stencil = 0;
    width = height = 0;
  }
  // (Re)allocates at w x h unless it has that size already. Throws OutputError.
  void ensure(int w, int h, bool with_stencil) {
    if (width == w && height == h) return;
    release();
    while (glGetError() != GL_NO_ERROR) {
    }
    glGenFramebuffers(1, &fbo);
    glGenRenderbuffers(1, &color);
    glBindRenderbuffer(GL_RENDERBUFFER, color);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color);
    if (with_stencil) {
      glGenRenderbuffers(1, &stencil);
      glBindRenderbuffer(GL_RENDERBUFFER, stencil);
      glRenderbufferStorage(GL_RENDERBUFFER, GL_STENCIL_INDEX8, w, h);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_STENCIL_ATTACHMENT, GL_RENDERBUFFER, stencil);
    }
    check_gl(("allocating the " + size_text(w, h) + " framebuffer").c_str());
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw OutputError("OpenGL: the " + size_text(w, h) + " RGBA8 framebuffer is incomplete");
    width = w;
    height = h;
  }
};

// The backdrop shapes last drawn into the backdrop target, with what decides their pixels.
struct Backdrop {
  bool valid = false;
  int width = 0, height = 0;
  scene::ViewBox view{0, 0, 0, 0};
  scene::Rgba background{0, 0, 0, 0};
  std::vector<scene::Shape> shapes;

  bool matches(const scene::Scene& sc, size_t n, int w, int h) const {
    return valid && width == w && height == h && view == sc.view && background == sc.background && shapes.size() == n &&
           std::equal(shapes.begin(), shapes.end(), sc.shapes.begin());
  }
};

// Render targets and scratch memory of one context.
struct Targets {
  int max_size = 0;
  Target frame;     // one sample a pixel, with stencil
  Target backdrop;  // the backdrop shapes over the background, alpha 0
  Target hires;     // supersampled drawing (reference, Antialias::Supersample*)
  Backdrop kept;
  Mesh mesh;                    // one stencilled shape (supersampled path)
  Mesh batch;                   // consecutive directly painted shapes (supersampled path)
  CoverageMesh coverage;        // the analytic path
  std::vector<uint8_t> pixels;  // glReadPixels result (RGBA, bottom-up)

  void release() {
    frame.release();
    backdrop.release();
    hires.release();
    kept.valid = false;
  }
};

// The module's side of an OffscreenContext: one GL context, its targets and the painters.
class OsmesaRenderer final : public Renderer {
 public:
  explicit OsmesaRenderer(std::unique_ptr<GlBackend> backend);
  ~OsmesaRenderer() override;
  void render(const scene::Scene& scene, int width, int height, image::Image& out, Antialias antialias) override;
  std::string renderer() const override;
  int samples() const override;

 private:
  void draw_coverage(const scene::Scene& scene, int width, int height, image::Image& out);
  void draw_supersampled(const scene::Scene& scene, int width, int height, int n, image::Image& out);
  void draw_shapes(const scene::Scene& scene, int width, int height, int n);
  void check_size(const scene::Scene& scene, int width, int height, int n) const;

  std::unique_ptr<GlBackend> backend_;
  std::unique_ptr<Targets> targets_;
  std::unique_ptr<CoveragePainter> coverage_;
  std::unique_ptr<TextPainter> text_;
  bool pack_invert_ = false;  // GL_MESA_pack_invert: glReadPixels writes rows top-down
};

OsmesaRenderer::OsmesaRenderer(std::unique_ptr<GlBackend> backend)
    : backend_(std::move(backend)), targets_(std::make_unique<Targets>()) {
  if (!backend_) throw OutputError("render: no GL backend given");
  backend_->make_current();
  // The renderer's limits decide which frame sizes are possible.
  GLint max_rb = 0, max_vp[2] = {0, 0};
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
  glGetIntegerv(GL_MAX_VIEWPORT_DIMS, max_vp);
  check_gl("querying the renderer limits (is the context GL >= 3.0?)");
  targets_->max_size = std::min({max_rb, max_vp[0], max_vp[1]});
  if (targets_->max_size <= 0) throw OutputError(backend_->name() + ": the context reports no usable framebuffer size");
  const auto* extensions = reinterpret_cast<const char*>(glGetString(GL_EXTENSIONS));
  pack_invert_ = extensions && std::strstr(extensions, "GL_MESA_pack_invert");
  coverage_ = std::make_unique<CoveragePainter>();
  check_gl("compiling the coverage shaders");
  text_ = std::make_unique<TextPainter>("DejaVu Sans");
}

OsmesaRenderer::~OsmesaRenderer() {
  try {
    backend_->make_current();
    coverage_.reset();
    targets_->release();
  } catch (...) {
    // Destruction must not throw; the context goes away with its objects anyway.
  }
}

std::string OsmesaRenderer::renderer() const {
  backend_->make_current();
  const auto* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const auto* v = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  return std::string(r ? r : "?") + ", " + (v ? v : "?");
}

int OsmesaRenderer::samples() const { return 1; }

int samples_per_side(Antialias a) {
  switch (a) {
    case Antialias::Supersample2:
      return 2;
    case Antialias::Supersample4:
      return 4;
    default:
      return 1;
  }
}

void OsmesaRenderer::check_size(const scene::Scene& sc, int width, int height, int n) const {
  const Targets& t = *targets_;
  if (width < 1 || height < 1)
    throw OutputError("render: cannot make a " + size_text(width, height) +
                      " image: width and height must be at least 1 pixel");
  const int max_side = t.max_size / n;
  if (width > max_side || height > max_side || static_cast<long long>(width) * height * n * n > kMaxPixels)
    throw OutputError("render: cannot make a " + size_text(width, height) + " image: " + backend_->name() +
                      " renders at most " + std::to_string(max_side) + " px per side and " +
                      std::to_string((kMaxPixels / (n * n)) >> 20) + " Mpx per image");
  if (!(sc.view.width() > 0.0 && sc.view.height() > 0.0)) throw OutputError("render: the scene's view box is empty");
}

// One sample a pixel: the backdrop (kept, or drawn and kept), then the other shapes.
void OsmesaRenderer::draw_coverage(const scene::Scene& sc, int width, int height, image::Image& out) {
  Targets& t = *targets_;
  t.frame.ensure(width, height, true);
  const size_t n_backdrop = std::min(sc.backdrop, sc.shapes.size());
  glBindFramebuffer(GL_FRAMEBUFFER, t.frame.fbo);
  glClearStencil(0);
  glStencilMask(0xff);
  if (n_backdrop > 0 && t.kept.matches(sc, n_backdrop, width, height)) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, t.backdrop.fbo);
    glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, t.frame.fbo);
    glClear(GL_STENCIL_BUFFER_BIT);
  } else {
    // Alpha 0: the coverage scratch of the painter.
    glClearColor(sc.background.r, sc.background.g, sc.background.b, 0.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
    if (n_backdrop > 0) {
      t.coverage.clear();
      tessellate_coverage(sc, 0, n_backdrop, width, height, t.coverage);
      coverage_->draw(t.coverage, width, height);
      t.backdrop.ensure(width, height, false);
      glBindFramebuffer(GL_READ_FRAMEBUFFER, t.frame.fbo);
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, t.backdrop.fbo);
      glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
      glBindFramebuffer(GL_FRAMEBUFFER, t.frame.fbo);
      t.kept = {true, width, height, sc.view, sc.background, {sc.shapes.begin(), sc.shapes.begin() + n_backdrop}};
    }
  }
  t.coverage.clear();
  tessellate_coverage(sc, n_backdrop, sc.shapes.size(), width, height, t.coverage);
  coverage_->draw(t.coverage, width, height);
  check_gl("drawing the scene");

  // Opaque (the scratch alpha is 0 everywhere now), then read back into `out` top-down.
  glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_TRUE);
  glClearColor(0.0f, 0.0f, 0.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glFinish();
  const size_t stride = 4 * static_cast<size_t>(width);
  out.width = width;
  out.height = height;
  out.rgba.resize(stride * static_cast<size_t>(height));
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  if (pack_invert_) {
    glPixelStorei(GL_PACK_INVERT_MESA, GL_TRUE);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, out.rgba.data());
    glPixelStorei(GL_PACK_INVERT_MESA, GL_FALSE);
  } else {
    t.pixels.resize(out.rgba.size());
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, t.pixels.data());
    for (int y = 0; y < height; ++y)
      std::memcpy(out.rgba.data() + stride * static_cast<size_t>(y),
                  t.pixels.data() + stride * static_cast<size_t>(height - 1 - y), stride);
  }
  check_gl("reading the frame");
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

// n x n aliased samples a pixel, box-filtered.
void OsmesaRenderer::draw_supersampled(const scene::Scene& sc, int width, int height, int n, image::Image& out) {
  Targets& t = *targets_;
  const int w = n * width, h = n * height;
  t.hires.ensure(w, h, true);
  glBindFramebuffer(GL_FRAMEBUFFER, t.hires.fbo);
  draw_shapes(sc, w, h, n);
  glFinish();
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  t.pixels.resize(4 * static_cast<size_t>(w) * static_cast<size_t>(h));
  glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, t.pixels.data());
  check_gl("reading the frame");
  glBindFramebuffer(GL_FRAMEBUFFER, 0);

  // Box filter n x n -> 1, flipped to top-down rows.
  const size_t stride = 4 * static_cast<size_t>(width), hi_stride = 4 * static_cast<size_t>(w);
  out.width = width;
  out.height = height;
  out.rgba.resize(stride * static_cast<size_t>(height));
  const int count = n * n;
  for (int y = 0; y < height; ++y) {
    uint8_t* dst = out.rgba.data() + stride * y;
    for (int x = 0; x < width; ++x) {
      int sum[3] = {0, 0, 0};
      for (int j = 0; j < n; ++j) {
        const uint8_t* src = t.pixels.data() + hi_stride * (n * (height - 1 - y) + j) + 4 * static_cast<size_t>(n) * x;
        for (int i = 0; i < n; ++i)
          for (int k = 0; k < 3; ++k) sum[k] += src[4 * i + k];
      }
      for (int k = 0; k < 3; ++k) dst[4 * x + k] = static_cast<uint8_t>((sum[k] + count / 2) / count);
      dst[4 * x + 3] = 255;
    }
  }
}

void OsmesaRenderer::draw_shapes(const scene::Scene& sc, int width, int height, int n) {
  Mesh& batch = targets_->batch;
  Mesh& m = targets_->mesh;
  const double px = sc.view.height() / height * n;  // one frame pixel

  glViewport(0, 0, width, height);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glOrtho(sc.view.x_min, sc.view.x_max, sc.view.y_min, sc.view.y_max, -1.0, 1.0);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glEnable(GL_STENCIL_TEST);
  glEnable(GL_BLEND);
  // Colour "over", destination alpha kept opaque.
  glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  glClearColor(sc.background.r, sc.background.g, sc.background.b, 1.0f);
  glClearStencil(0);
  glStencilMask(0xff);
  glClear(GL_COLOR_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
  glEnableClientState(GL_VERTEX_ARRAY);

  // Opaque strokes and convex fills paint each pixel once by themselves: consecutive ones go
  // to the GPU as one batch with vertex colours (llvmpipe pays per draw call and tile).
  auto flush_batch = [&batch] {
    if (batch.xy.empty()) return;
    // Opaque: no blending and no stencil, llvmpipe's fastest path.
    glDisable(GL_BLEND);
    glDisable(GL_STENCIL_TEST);
    glEnableClientState(GL_COLOR_ARRAY);
    glVertexPointer(2, GL_FLOAT, 0, batch.xy.data());
    glColorPointer(4, GL_UNSIGNED_BYTE, 0, batch.rgba.data());
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(batch.xy.size() / 2));
    glDisableClientState(GL_COLOR_ARRAY);
    glEnable(GL_BLEND);
    glEnable(GL_STENCIL_TEST);
    batch.clear();
  };

  batch.clear();
  for (const scene::Shape& shape : sc.shapes) {
    const bool is_fill = shape.kind == scene::Shape::Kind::Fill;
    if (paints_directly(shape)) {
      const size_t first = batch.xy.size() / 2;
      if (is_fill)
        tessellate_fill(shape, batch);
      else
        tessellate_stroke(shape, px, batch);
      batch.paint(first, shape.color);
      continue;
    }
    // Other fills and translucent strokes: coverage into the stencil (no colour), then one
    // cover quad painted where the stencil is set, which also clears it; so fills obey
    // even-odd and overlapping strokes paint once.
    m.clear();
    if (is_fill)
      tessellate_fill(shape, m);
    else
      tessellate_stroke(shape, px, m);
    if (m.xy.empty()) continue;
    flush_batch();
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glStencilFunc(GL_ALWAYS, 1, 0xff);
    glStencilOp(GL_KEEP, GL_KEEP, is_fill ? GL_INVERT : GL_REPLACE);
    glVertexPointer(2, GL_FLOAT, 0, m.xy.data());
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(m.xy.size() / 2));

    const float quad[] = {m.x_min, m.y_min, m.x_max, m.y_min, m.x_max, m.y_max, m.x_min, m.y_max};
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glStencilFunc(GL_NOTEQUAL, 0, 0xff);
    glStencilOp(GL_ZERO, GL_ZERO, GL_ZERO);
    glColor4f(shape.color.r, shape.color.g, shape.color.b, shape.color.a);
    glVertexPointer(2, GL_FLOAT, 0, quad);
    glDrawArrays(GL_TRIANGLE_FAN, 0, 4);
  }
  flush_batch();
  glDisableClientState(GL_VERTEX_ARRAY);
  glDisable(GL_STENCIL_TEST);
  check_gl("drawing the scene");
}

void OsmesaRenderer::render(const scene::Scene& sc, int width, int height, image::Image& out, Antialias antialias) {
  const int n = samples_per_side(antialias);
  check_size(sc, width, height, n);
  backend_->make_current();
  if (antialias == Antialias::Coverage)
    draw_coverage(sc, width, height, out);
  else
    draw_supersampled(sc, width, height, n, out);
  text_->draw(sc, out.rgba.data(), width, height, 4 * width, TextPainter::Order::Rgba);
}

}  // namespace

const ModuleApi kApi{
    kModuleVersion,
    [] { return std::unique_ptr<GlBackend>(std::make_unique<OsmesaBackend>()); },
    [](std::unique_ptr<GlBackend> backend) {
      return std::unique_ptr<Renderer>(std::make_unique<OsmesaRenderer>(std::move(backend)));
    },
};

}  // namespace recoil::gl

// The module's one exported symbol (everything else is hidden).
extern "C" __attribute__((visibility("default"))) const recoil::gl::ModuleApi* recoil_renderer_module() {
  return &recoil::gl::kApi;
}
