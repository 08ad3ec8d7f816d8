// Analytic antialiasing on the GPU (renderer module only; needs a current GL >= 3.0 context).
// Every pixel is shaded once; its coverage by a shape comes from the fragment's distance to
// the shape's segments (tessellate.h, CoverageMesh) instead of from four samples a pixel.
//
// The destination alpha is the scratch coverage of the shape being drawn (0 between shapes):
// 1. strokes: each segment's coverage times the shape's alpha, combined with MAX, so a polyline's
//    overlapping segments and joins paint once (union coverage);
//    fills: the even-odd inside test at pixel centres in the stencil (skipped for a convex ring,
//    whose fan covers each pixel once), 0.5 - distance to the nearest edge in a one-pixel fringe
//    around the edges (MAX); an opaque fill's inside pixels are then painted at once with
//    coverage 1 - A (0.5 + distance), a translucent one's turned into alpha - A first;
// 2. the cover pass paints colour * A + destination * (1 - A) and leaves alpha at 0.
#pragma once
#include <cstddef>
#include <cstdint>

#include "render/gl/tessellate.h"

namespace recoil::gl {

class CoveragePainter {
 public:
  /// Compiles the shaders (the context must be current). Throws recoil::OutputError.
  CoveragePainter();
  ~CoveragePainter();
  CoveragePainter(const CoveragePainter&) = delete;
  CoveragePainter& operator=(const CoveragePainter&) = delete;

  /// Draws `mesh` into the bound framebuffer of width x height pixels, which must have a
  /// stencil buffer cleared to 0 and alpha 0 everywhere (both are left so).
  void draw(const CoverageMesh& mesh, int width, int height);

 private:
  void bind_attributes(const CoverageMesh& mesh);
  void draw_shape(const CoverageShape& shape);
  unsigned coverage_program_ = 0, cover_program_ = 0, buffer_ = 0;
  size_t capacity_ = 0;  // bytes of buffer_
  int coverage_colour_ = -1, coverage_size_ = -1, cover_colour_ = -1, cover_size_ = -1;
};

}  // namespace recoil::gl
