#define GL_GLEXT_PROTOTYPES 1
#include "render/gl/renderer_module.h"

#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <vector>

#include "common/error.h"
#include "render/gl/text_painter.h"

namespace recoil::gl {
namespace {

// Antialiasing by 2x2 supersampling and a box filter on the CPU. On llvmpipe this costs about
// half the CPU time of a 4x MSAA framebuffer, whose resolve (glBlitFramebuffer) alone takes
// ~10 ms per 1280x720 frame.
constexpr int kSupersample = 2;
constexpr long long kMaxPixels = 1LL << 25;  // 32 Mpx per frame: 0.6 GB of supersampled buffers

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

// Triangles in world coordinates with their bounding box, and optionally a colour per vertex.
struct Mesh {
  std::vector<float> xy;
  std::vector<uint8_t> rgba;  // filled by paint(), for batches of directly painted shapes
  float x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  void clear() {
    xy.clear();
    rgba.clear();
    x_min = y_min = 1e30f;
    x_max = y_max = -1e30f;
  }
  // Gives every vertex added since `from` (a vertex index) the colour c.
  void paint(size_t from, scene::Rgba c) {
    const uint8_t px[4] = {to_byte(c.r), to_byte(c.g), to_byte(c.b), to_byte(c.a)};
    for (size_t v = from; v < xy.size() / 2; ++v) rgba.insert(rgba.end(), px, px + 4);
  }
  static uint8_t to_byte(float v) { return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }
  void add(double x, double y) {
    const float fx = static_cast<float>(x), fy = static_cast<float>(y);
    xy.push_back(fx);
    xy.push_back(fy);
    x_min = std::min(x_min, fx), x_max = std::max(x_max, fx);
    y_min = std::min(y_min, fy), y_max = std::max(y_max, fy);
  }
  void triangle(scene::Vec2 a, scene::Vec2 b, scene::Vec2 c) { add(a.x, a.y), add(b.x, b.y), add(c.x, c.y); }
};

// Fill: a triangle fan per ring; drawn into the stencil with GL_INVERT it gives the even-odd
// rule for any simple or nested rings.
void tessellate_fill(const scene::Shape& shape, Mesh& m) {
  for (const auto& ring : shape.paths)
    for (size_t i = 1; i + 1 < ring.size(); ++i) m.triangle(ring[0], ring[i], ring[i + 1]);
}

// Stroke: a quad per segment, extended by half the width (square joins for thin lines) and a
// round disc at every vertex for lines wide enough to show their joins.
void tessellate_stroke(const scene::Shape& shape, double px, Mesh& m) {
  const double h = 0.5 * shape.width;
  const bool round = shape.width >= 2.5 * px;
  const int disc_n = std::clamp(static_cast<int>(h / px * 3.0), 8, 24);
  for (const auto& path : shape.paths) {
    const size_t n = path.size();
    if (n < 2) continue;
    const size_t segments = shape.closed ? n : n - 1;
    for (size_t i = 0; i < segments; ++i) {
      const scene::Vec2 a = path[i], b = path[(i + 1) % n];
      const double dx = b.x - a.x, dy = b.y - a.y, len = std::hypot(dx, dy);
      if (len <= 0.0) continue;
      const double ux = dx / len * (round ? 0.0 : h), uy = dy / len * (round ? 0.0 : h);
      const double nx = -dy / len * h, ny = dx / len * h;
      const scene::Vec2 p0{a.x - ux + nx, a.y - uy + ny}, p1{a.x - ux - nx, a.y - uy - ny};
      const scene::Vec2 p2{b.x + ux - nx, b.y + uy - ny}, p3{b.x + ux + nx, b.y + uy + ny};
      m.triangle(p0, p1, p2);
      m.triangle(p0, p2, p3);
    }
    if (!round) continue;
    for (const scene::Vec2& v : path)
      for (int k = 0; k < disc_n; ++k) {
        const double a0 = 2 * std::numbers::pi * k / disc_n, a1 = 2 * std::numbers::pi * (k + 1) / disc_n;
        m.triangle(v, {v.x + h * std::cos(a0), v.y + h * std::sin(a0)},
                   {v.x + h * std::cos(a1), v.y + h * std::sin(a1)});
      }
  }
}

// A ring whose turns all go the same way: its triangle fan covers it exactly once.
bool is_convex(const std::vector<scene::Vec2>& ring) {
  const size_t n = ring.size();
  int sign = 0;
  for (size_t i = 0; i < n; ++i) {
    const scene::Vec2 &a = ring[i], &b = ring[(i + 1) % n], &c = ring[(i + 2) % n];
    const double cross = (b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x);
    const int s = (cross > 0) - (cross < 0);
    if (s != 0 && sign != 0 && s != sign) return false;
    if (s != 0) sign = s;
  }
  return true;
}

// Opaque strokes and opaque convex fills paint each pixel once without the stencil.
bool paints_directly(const scene::Shape& shape) {
  if (shape.color.a < 1.0f) return false;
  if (shape.kind == scene::Shape::Kind::Stroke) return true;
  return shape.paths.size() == 1 && is_convex(shape.paths[0]);
}

// Render target of one frame size: colour + stencil at kSupersample times the frame size.
struct Targets {
  int width = 0, height = 0, max_size = 0;
  GLuint fbo = 0, color = 0, stencil = 0;
  Mesh mesh;                      // one stencilled shape
  Mesh batch;                     // consecutive directly painted shapes
  std::vector<uint8_t> hires;     // glReadPixels result (RGBA, bottom-up, supersampled)
  std::vector<uint8_t> top_down;  // box-filtered pixels top-down, the Cairo surface for text

  void release() {
    const GLuint rbs[] = {color, stencil};
    if (fbo) glDeleteFramebuffers(1, &fbo);
    if (color || stencil) glDeleteRenderbuffers(2, rbs);
    fbo = color = stencil = 0;
    width = height = 0;
  }
};

// The module's side of an OffscreenContext: one GL context, its targets and the text painter.
class OsmesaRenderer final : public Renderer {
 public:
  explicit OsmesaRenderer(std::unique_ptr<GlBackend> backend);
  ~OsmesaRenderer() override;
  void render(const scene::Scene& scene, int width, int height, image::Image& out) override;
  std::string renderer() const override;
  int samples() const override;

 private:
  void ensure_targets(int width, int height);
  void draw_shapes(const scene::Scene& scene, int width, int height);

  std::unique_ptr<GlBackend> backend_;
  std::unique_ptr<Targets> targets_;
  std::unique_ptr<TextPainter> text_;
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
  targets_->max_size = std::min({max_rb, max_vp[0], max_vp[1]}) / kSupersample;
  if (targets_->max_size <= 0) throw OutputError(backend_->name() + ": the context reports no usable framebuffer size");
  text_ = std::make_unique<TextPainter>("DejaVu Sans");
}

OsmesaRenderer::~OsmesaRenderer() {
  try {
    backend_->make_current();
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

int OsmesaRenderer::samples() const { return kSupersample * kSupersample; }

void OsmesaRenderer::ensure_targets(int width, int height) {
  Targets& t = *targets_;
  if (t.width == width && t.height == height) return;
  t.release();
  while (glGetError() != GL_NO_ERROR) {
  }

  const int w = kSupersample * width, h = kSupersample * height;
  glGenFramebuffers(1, &t.fbo);
  glGenRenderbuffers(1, &t.color);
  glGenRenderbuffers(1, &t.stencil);
  glBindRenderbuffer(GL_RENDERBUFFER, t.color);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
  glBindRenderbuffer(GL_RENDERBUFFER, t.stencil);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_STENCIL_INDEX8, w, h);
  glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, t.color);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_STENCIL_ATTACHMENT, GL_RENDERBUFFER, t.stencil);
  check_gl(("allocating the " + size_text(w, h) + " framebuffer").c_str());
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw OutputError("OpenGL: the " + size_text(w, h) + " RGBA8 + STENCIL8 framebuffer is incomplete");

  t.hires.resize(4 * static_cast<size_t>(w) * static_cast<size_t>(h));
  t.top_down.resize(4 * static_cast<size_t>(width) * static_cast<size_t>(height));
  t.width = width;
  t.height = height;
}

void OsmesaRenderer::draw_shapes(const scene::Scene& sc, int width, int height) {
  Mesh& batch = targets_->batch;
  Mesh& m = targets_->mesh;
  const double px = sc.view.height() / height;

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
  check_gl("drawing the scene");
}

void OsmesaRenderer::render(const scene::Scene& sc, int width, int height, image::Image& out) {
  Targets& t = *targets_;
  if (width < 1 || height < 1)
    throw OutputError("render: cannot make a " + size_text(width, height) +
                      " image: width and height must be at least 1 pixel");
  if (width > t.max_size || height > t.max_size || static_cast<long long>(width) * height > kMaxPixels)
    throw OutputError("render: cannot make a " + size_text(width, height) + " image: " + backend_->name() +
                      " renders at most " + std::to_string(t.max_size) + " px per side and " +
                      std::to_string(kMaxPixels >> 20) + " Mpx per image");
  if (!(sc.view.width() > 0.0 && sc.view.height() > 0.0)) throw OutputError("render: the scene's view box is empty");

  backend_->make_current();
  ensure_targets(width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
  draw_shapes(sc, kSupersample * width, kSupersample * height);

  // Wait for llvmpipe, read back (rows come bottom-up).
  glFinish();
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  // GL_RGBA matches the renderbuffer: llvmpipe copies it without a staging texture.
  glReadPixels(0, 0, kSupersample * width, kSupersample * height, GL_RGBA, GL_UNSIGNED_BYTE, t.hires.data());
  check_gl("reading the frame");
  glBindFramebuffer(GL_FRAMEBUFFER, 0);

  // Box filter 2x2 -> 1, RGBA -> BGRA and flip to top-down rows explicitly; these pixels
  // double as the Cairo surface for the text.
  static_assert(kSupersample == 2, "the box filter below averages 2x2 samples");
  const size_t stride = 4 * static_cast<size_t>(width);
  for (int y = 0; y < height; ++y) {
    const auto* r0 = reinterpret_cast<const uint32_t*>(t.hires.data() + 2 * stride * (2 * (height - 1 - y) + 1));
    const auto* r1 = reinterpret_cast<const uint32_t*>(t.hires.data() + 2 * stride * (2 * (height - 1 - y)));
    auto* dst_row = reinterpret_cast<uint32_t*>(t.top_down.data() + stride * y);
    for (int x = 0; x < width; ++x) {
      const uint32_t p[4] = {r0[2 * x], r0[2 * x + 1], r1[2 * x], r1[2 * x + 1]};
      // Two 8-bit channels per 32-bit lane pair: sums of four fit in 16 bits.
      uint32_t even = 0x00020002u, odd = 0x00020002u;
      for (const uint32_t v : p) {
        even += v & 0x00ff00ffu;
        odd += (v >> 8) & 0x00ff00ffu;
      }
      even = (even >> 2) & 0x00ff00ffu;  // R and B averaged; swap them for Cairo's BGRA
      dst_row[x] = ((even << 16) | (even >> 16)) | (((odd >> 2) & 0x00ff00ffu) << 8);
    }
  }
  text_->draw(sc, t.top_down.data(), width, height, static_cast<int>(stride));

  // BGRA (opaque, so premultiplication is moot) -> RGBA.
  out.width = width;
  out.height = height;
  out.rgba.resize(t.top_down.size());
  const uint8_t* src = t.top_down.data();
  uint8_t* dst = out.rgba.data();
  for (size_t i = 0; i < out.rgba.size(); i += 4) {
    dst[i] = src[i + 2];
    dst[i + 1] = src[i + 1];
    dst[i + 2] = src[i];
    dst[i + 3] = src[i + 3];
  }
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
