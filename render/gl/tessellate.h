// Scene shapes turned into triangles for the renderer module (no GL here, so the geometry is
// testable without a context). Two forms:
// - Mesh: world-coordinate triangles of the supersampled path (aliased samples, the even-odd
//   rule in the stencil); it is also the 4x4 reference of tests/render.
// - CoverageMesh: pixel-coordinate quads and triangles whose vertices carry the segment they
//   belong to, so that the fragment shader computes each pixel's share of the shape from its
//   distance to the shape's edges (analytic antialiasing, one sample per pixel).
#pragma once
#include <cstdint>
#include <vector>

#include "render/scene/scene.h"

namespace recoil::gl {

/// Triangles in world coordinates with their bounding box, and optionally a colour per vertex.
struct Mesh {
  std::vector<float> xy;
  std::vector<uint8_t> rgba;  ///< filled by paint(), for batches of directly painted shapes
  float x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  void clear();
  /// Gives every vertex added since `from` (a vertex index) the colour c.
  void paint(size_t from, scene::Rgba c);
  void add(double x, double y);
  void triangle(scene::Vec2 a, scene::Vec2 b, scene::Vec2 c) { add(a.x, a.y), add(b.x, b.y), add(c.x, c.y); }
};

/// Fill: a triangle fan per ring (even-odd through the stencil, GL_INVERT).
void tessellate_fill(const scene::Shape& shape, Mesh& m);

/// Stroke: a quad per segment; wide lines (round_stroke()) get a disc at every vertex, thin
/// ones square ends extended by half the width. `px` is one frame pixel in world metres.
void tessellate_stroke(const scene::Shape& shape, double px, Mesh& m);

/// Strokes of at least 1.25 frame pixels have round joins and caps, thinner ones square ends.
bool round_stroke(const scene::Shape& shape, double px);

/// A ring whose turns all go the same way: its triangle fan covers it exactly once.
bool is_convex(const std::vector<scene::Vec2>& ring);

/// Opaque strokes and opaque convex fills paint each pixel once without the stencil.
bool paints_directly(const scene::Shape& shape);

/// Triangulates a simple polygon (either orientation) by ear clipping: appends counter-
/// clockwise triangles that cover it exactly once. Returns false (appending nothing) when the
/// ring is not a simple polygon.
bool ear_clip(const std::vector<scene::Vec2>& ring, std::vector<scene::Vec2>& triangles);

/// One vertex of the coverage mesh: its position and the segment whose distance decides the
/// coverage, all in frame pixels (origin at the bottom-left corner, y up).
struct CoverageVertex {
  float x, y;        ///< position
  float ax, ay;      ///< segment start
  float bx, by;      ///< segment end
  float half_width;  ///< half the stroke width
  float kind;        ///< a CoverageKind
};

/// How a vertex's fragment computes its coverage (the shader's `kind`).
enum class CoverageKind : int {
  SquareStroke = 0,  ///< a rectangle around the segment, its ends extended by the half width
  RoundStroke = 1,   ///< a capsule: round ends, so the union of a polyline's has round joins
  FillEdge = 2,      ///< 0.5 - distance to the edge: the outside fringe and inside shortfall
  Interior = 3,      ///< fully covered (the triangle fan of a fill)
};

/// Where one shape's vertices lie in CoverageMesh::vertices.
struct CoverageShape {
  scene::Rgba colour;
  bool fill = false;
  bool covers_once = false;  ///< fill: its interior triangles cover each pixel once (no stencil)
  uint32_t fan_first = 0;    ///< fill: the interior triangles (Interior)
  uint32_t fan_count = 0;    ///< vertices
  uint32_t edge_first = 0;   ///< fill: the edge bands; stroke: the segment quads
  uint32_t edge_count = 0;   ///< vertices
};

/// The coverage geometry of a whole scene (or a range of its shapes).
struct CoverageMesh {
  std::vector<CoverageVertex> vertices;
  std::vector<CoverageShape> shapes;
  void clear() {
    vertices.clear();
    shapes.clear();
  }
};

/// Appends shapes [first, last) of `scene` drawn at width x height pixels.
void tessellate_coverage(const scene::Scene& scene, size_t first, size_t last, int width, int height, CoverageMesh& m);

}  // namespace recoil::gl
