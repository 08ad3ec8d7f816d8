#define GL_GLEXT_PROTOTYPES 1
#include "render/gl/coverage_painter.h"

#include <GL/gl.h>
#include <GL/glext.h>

#include <cstddef>
#include <string>

#include "common/error.h"

namespace recoil::gl {
namespace {

// Positions in frame pixels (origin bottom-left); the segment and its parameters unchanged
// across the primitive.
constexpr const char* kVertexShader = R"(#version 130
in vec2 pos;
in vec4 seg;
in vec2 prm;
uniform vec2 size;
flat out vec4 v_seg;
flat out vec2 v_prm;
void main() {
  v_seg = seg;
  v_prm = prm;
  gl_Position = vec4(pos * (2.0 / size) - 1.0, 0.0, 1.0);
}
)";

// The pixel's share of the shape, box-filtered across and along the segment: a square-ended
// band (kind 0), a capsule (1), the fringe of a fill edge (2: 0.5 - distance, both sides of
// the edge), or a full pixel (3). Rounded to quarters: the five levels of a 4x4-sampled edge
// (closer to the 4x4 reference than the exact share: tests/render) and a quarter smaller
// PNG files (fewer distinct fringe colours, longer runs).
constexpr const char* kCoverageShader = R"(#version 130
flat in vec4 v_seg;
flat in vec2 v_prm;
uniform vec4 colour;
float overlap(float lo, float hi, float p) { return clamp(min(hi, p + 0.5) - max(lo, p - 0.5), 0.0, 1.0); }
void main() {
  float cov = 1.0;
  if (v_prm.y < 2.5) {
    vec2 a = v_seg.xy;
    vec2 d = v_seg.zw - a;
    float len = length(d);
    vec2 t = len > 0.0 ? d / len : vec2(1.0, 0.0);
    vec2 q = gl_FragCoord.xy - a;
    float u = dot(q, t);
    float v = t.x * q.y - t.y * q.x;
    float h = v_prm.x;
    if (v_prm.y < 0.5) {
      cov = overlap(-h, h, v) * overlap(-h, len + h, u);
    } else {
      float dist = length(vec2(u - clamp(u, 0.0, len), v));
      cov = v_prm.y < 1.5 ? overlap(-h, h, dist) : clamp(0.5 - dist, 0.0, 1.0);
    }
  }
  cov = floor(cov * 4.0 + 0.5) * 0.25;
  gl_FragColor = vec4(colour.rgb, colour.a * cov);
}
)";

constexpr const char* kCoverShader = R"(#version 130
uniform vec4 colour;
void main() { gl_FragColor = colour; }
)";

enum Attribute : GLuint { kPos = 0, kSeg = 1, kPrm = 2 };

// Throws with GL's log when the compile or link `status` of `object` is false (deleting it).
void check_status(GLuint object, GLenum status, void (*get)(GLuint, GLenum, GLint*),
                  void (*info)(GLuint, GLsizei, GLsizei*, GLchar*), void (*destroy)(GLuint), const std::string& what) {
  GLint ok = 0;
  get(object, status, &ok);
  if (ok) return;
  char log[1024] = {0};
  info(object, sizeof log, nullptr, log);
  destroy(object);
  throw OutputError("OpenGL: the " + what + log);
}

GLuint compile(GLenum type, const char* source, const char* what) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &source, nullptr);
  glCompileShader(s);
  check_status(s, GL_COMPILE_STATUS, glGetShaderiv, glGetShaderInfoLog, glDeleteShader,
               std::string(what) + " shader does not compile: ");
  return s;
}

GLuint link(const char* fragment_source, const char* what) {
  const GLuint vs = compile(GL_VERTEX_SHADER, kVertexShader, "vertex");
  const GLuint fs = compile(GL_FRAGMENT_SHADER, fragment_source, what);
  const GLuint p = glCreateProgram();
  glAttachShader(p, vs);
  glAttachShader(p, fs);
  glBindAttribLocation(p, kPos, "pos");
  glBindAttribLocation(p, kSeg, "seg");
  glBindAttribLocation(p, kPrm, "prm");
  glLinkProgram(p);
  glDeleteShader(vs);
  glDeleteShader(fs);
  check_status(p, GL_LINK_STATUS, glGetProgramiv, glGetProgramInfoLog, glDeleteProgram,
               std::string(what) + " program does not link: ");
  return p;
}

// Blend states of the passes (the colour mask says what each writes).
void alpha_max() {
  glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_TRUE);
  glBlendEquationSeparate(GL_FUNC_ADD, GL_MAX);
  glBlendFuncSeparate(GL_ONE, GL_ONE, GL_ONE, GL_ONE);
}
void alpha_from_shape_alpha() {  // alpha' = shape alpha - alpha
  glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_TRUE);
  glBlendEquationSeparate(GL_FUNC_ADD, GL_FUNC_SUBTRACT);
  glBlendFuncSeparate(GL_ZERO, GL_ONE, GL_ONE, GL_ONE);
}
void inside_cover() {  // colour over by 1 - the scratch alpha, which goes back to 0
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFuncSeparate(GL_ONE_MINUS_DST_ALPHA, GL_DST_ALPHA, GL_ZERO, GL_ZERO);
}
void cover() {  // colour over by the scratch alpha, which goes back to 0
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFuncSeparate(GL_DST_ALPHA, GL_ONE_MINUS_DST_ALPHA, GL_ZERO, GL_ZERO);
}

}  // namespace

CoveragePainter::CoveragePainter() {
  coverage_program_ = link(kCoverageShader, "coverage");
  cover_program_ = link(kCoverShader, "cover");
  coverage_colour_ = glGetUniformLocation(coverage_program_, "colour");
  coverage_size_ = glGetUniformLocation(coverage_program_, "size");
  cover_colour_ = glGetUniformLocation(cover_program_, "colour");
  cover_size_ = glGetUniformLocation(cover_program_, "size");
  glGenBuffers(1, &buffer_);
}

CoveragePainter::~CoveragePainter() {
  if (buffer_) glDeleteBuffers(1, &buffer_);
  if (coverage_program_) glDeleteProgram(coverage_program_);
  if (cover_program_) glDeleteProgram(cover_program_);
}

void CoveragePainter::bind_attributes(const CoverageMesh& mesh) {
  glBindBuffer(GL_ARRAY_BUFFER, buffer_);
  // One buffer that only grows: no new storage (malloc, page faults) each frame.
  const size_t bytes = mesh.vertices.size() * sizeof(CoverageVertex);
  if (bytes > capacity_) {
    capacity_ = bytes + bytes / 2;
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(capacity_), nullptr, GL_DYNAMIC_DRAW);
  }
  glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(bytes), mesh.vertices.data());
  const auto stride = static_cast<GLsizei>(sizeof(CoverageVertex));
  glVertexAttribPointer(kPos, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(CoverageVertex, x)));
  glVertexAttribPointer(kSeg, 4, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(CoverageVertex, ax)));
  glVertexAttribPointer(kPrm, 2, GL_FLOAT, GL_FALSE, stride,
                        reinterpret_cast<void*>(offsetof(CoverageVertex, half_width)));
  for (const GLuint a : {kPos, kSeg, kPrm}) glEnableVertexAttribArray(a);
}

void CoveragePainter::draw(const CoverageMesh& mesh, int width, int height) {
  if (mesh.shapes.empty()) return;
  glViewport(0, 0, width, height);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glEnable(GL_BLEND);
  bind_attributes(mesh);
  glUseProgram(coverage_program_);
  glUniform2f(coverage_size_, static_cast<float>(width), static_cast<float>(height));
  glUseProgram(cover_program_);
  glUniform2f(cover_size_, static_cast<float>(width), static_cast<float>(height));
  for (const CoverageShape& s : mesh.shapes) draw_shape(s);
  for (const GLuint a : {kPos, kSeg, kPrm}) glDisableVertexAttribArray(a);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  glUseProgram(0);
  glDisable(GL_STENCIL_TEST);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glBlendEquation(GL_FUNC_ADD);
}

void CoveragePainter::draw_shape(const CoverageShape& s) {
  const auto range = [](uint32_t first, uint32_t count) {
    if (count) glDrawArrays(GL_TRIANGLES, static_cast<GLint>(first), static_cast<GLsizei>(count));
  };
  const scene::Rgba& c = s.colour;
  const bool stencil = s.fill && !s.covers_once;
  if (stencil) {  // even-odd inside test at pixel centres
    glUseProgram(cover_program_);
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glEnable(GL_STENCIL_TEST);
    glStencilFunc(GL_ALWAYS, 1, 0xff);
    glStencilOp(GL_KEEP, GL_KEEP, GL_INVERT);
    range(s.fan_first, s.fan_count);
    glDisable(GL_STENCIL_TEST);
  }
  // Coverage of the segments (strokes) or the fill's fringe into the alpha.
  glUseProgram(coverage_program_);
  glUniform4f(coverage_colour_, c.r, c.g, c.b, c.a);
  alpha_max();
  range(s.edge_first, s.edge_count);
  glUseProgram(cover_program_);
  glUniform4f(cover_colour_, c.r, c.g, c.b, c.a);
  if (s.fill) {
    // Inside pixels, each once (the stencil is cleared as they go).
    if (stencil) {
      glEnable(GL_STENCIL_TEST);
      glStencilFunc(GL_NOTEQUAL, 0, 0xff);
      glStencilOp(GL_ZERO, GL_ZERO, GL_ZERO);
    }
    if (c.a >= 1.0f) {
      // Opaque: painted at once with coverage 1 - fringe alpha (0.5 + distance), alpha to 0.
      inside_cover();
      range(s.fan_first, s.fan_count);
      glDisable(GL_STENCIL_TEST);
      cover();
      range(s.edge_first, s.edge_count);
      return;
    }
    alpha_from_shape_alpha();  // translucent: the coverage first, then the cover pass
    range(s.fan_first, s.fan_count);
    glDisable(GL_STENCIL_TEST);
  }
  cover();
  range(s.fan_first, s.fan_count);
  range(s.edge_first, s.edge_count);
}

}  // namespace recoil::gl
