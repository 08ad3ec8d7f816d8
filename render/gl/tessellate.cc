#include "render/gl/tessellate.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace recoil::gl {
namespace {

uint8_t to_byte(float v) { return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }

}  // namespace

void Mesh::clear() {
  xy.clear();
  rgba.clear();
  x_min = y_min = 1e30f;
  x_max = y_max = -1e30f;
}

void Mesh::paint(size_t from, scene::Rgba c) {
  const uint8_t px[4] = {to_byte(c.r), to_byte(c.g), to_byte(c.b), to_byte(c.a)};
  for (size_t v = from; v < xy.size() / 2; ++v) rgba.insert(rgba.end(), px, px + 4);
}

void Mesh::add(double x, double y) {
  const float fx = static_cast<float>(x), fy = static_cast<float>(y);
  xy.push_back(fx);
  xy.push_back(fy);
  x_min = std::min(x_min, fx), x_max = std::max(x_max, fx);
  y_min = std::min(y_min, fy), y_max = std::max(y_max, fy);
}

void tessellate_fill(const scene::Shape& shape, Mesh& m) {
  for (const auto& ring : shape.paths)
    for (size_t i = 1; i + 1 < ring.size(); ++i) m.triangle(ring[0], ring[i], ring[i + 1]);
}

bool round_stroke(const scene::Shape& shape, double px) { return shape.width >= 1.25 * px; }

void tessellate_stroke(const scene::Shape& shape, double px, Mesh& m) {
  const double h = 0.5 * shape.width;
  const bool round = round_stroke(shape, px);
  // Discs of 8-24 sides, finer for wider lines (in pixels of the drawing, px / 2 at 2x2).
  const int disc_n = std::clamp(static_cast<int>(h / px * 6.0), 8, 24);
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

bool paints_directly(const scene::Shape& shape) {
  if (shape.color.a < 1.0f) return false;
  if (shape.kind == scene::Shape::Kind::Stroke) return true;
  return shape.paths.size() == 1 && is_convex(shape.paths[0]);
}

namespace {

// World metres -> frame pixels (origin bottom-left, y up).
struct ToPixels {
  double x0, y0, kx, ky;
  scene::Vec2 operator()(scene::Vec2 w) const { return {(w.x - x0) * kx, (w.y - y0) * ky}; }
};

// A quad around the segment a-b (pixels): `along` beyond both ends, `across` each side; six
// vertices (two triangles) carrying the segment.
void segment_quad(scene::Vec2 a, scene::Vec2 b, double along, double across, float h, CoverageKind kind,
                  std::vector<CoverageVertex>& out) {
  const double dx = b.x - a.x, dy = b.y - a.y, len = std::hypot(dx, dy);
  const double tx = len > 0 ? dx / len : 1.0, ty = len > 0 ? dy / len : 0.0;
  const double ux = tx * along, uy = ty * along, nx = -ty * across, ny = tx * across;
  const scene::Vec2 p[4] = {{a.x - ux + nx, a.y - uy + ny},
                            {a.x - ux - nx, a.y - uy - ny},
                            {b.x + ux - nx, b.y + uy - ny},
                            {b.x + ux + nx, b.y + uy + ny}};
  const float k = static_cast<float>(static_cast<int>(kind));
  for (const int i : {0, 1, 2, 0, 2, 3})
    out.push_back({static_cast<float>(p[i].x), static_cast<float>(p[i].y), static_cast<float>(a.x),
                   static_cast<float>(a.y), static_cast<float>(b.x), static_cast<float>(b.y), h, k});
}

void interior_triangle(scene::Vec2 a, scene::Vec2 b, scene::Vec2 c, std::vector<CoverageVertex>& out) {
  const float k = static_cast<float>(static_cast<int>(CoverageKind::Interior));
  for (const scene::Vec2& p : {a, b, c})
    out.push_back({static_cast<float>(p.x), static_cast<float>(p.y), 0, 0, 0, 0, 0, k});
}

scene::ViewBox geom_bounds(const std::vector<scene::Vec2>& ring) {
  scene::ViewBox b{ring[0].x, ring[0].x, ring[0].y, ring[0].y};
  for (const scene::Vec2& p : ring)
    b = {std::min(b.x_min, p.x), std::max(b.x_max, p.x), std::min(b.y_min, p.y), std::max(b.y_max, p.y)};
  return b;
}

// How far the quads reach beyond a stroke's half width or a fill's edge: the pixel centres
// whose coverage rounds to a quarter or more (the shader rounds to quarters, so less than an
// eighth is none): within 0.375 px of a fill edge, h + 0.375 of a stroke's centre line.
constexpr double kFringe = 0.4;

double cross(scene::Vec2 o, scene::Vec2 a, scene::Vec2 b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

// Whether p lies in the triangle a-b-c (counter-clockwise) or on its boundary.
bool in_triangle(scene::Vec2 p, scene::Vec2 a, scene::Vec2 b, scene::Vec2 c) {
  return cross(a, b, p) >= 0 && cross(b, c, p) >= 0 && cross(c, a, p) >= 0;
}

}  // namespace

bool ear_clip(const std::vector<scene::Vec2>& ring, std::vector<scene::Vec2>& triangles) {
  const size_t n = ring.size();
  if (n < 3) return true;
  double area = 0;
  for (size_t i = 0; i < n; ++i) area += cross({0, 0}, ring[i], ring[(i + 1) % n]);
  if (area == 0) return false;
  // Vertex indices counter-clockwise; reflex vertices are the only ones that can lie in an ear.
  std::vector<size_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = area > 0 ? i : n - 1 - i;
  const size_t start = triangles.size();
  size_t misses = 0;
  for (size_t i = 0; v.size() > 3;) {
    const size_t m = v.size();
    const scene::Vec2 a = ring[v[(i + m - 1) % m]], b = ring[v[i % m]], c = ring[v[(i + 1) % m]];
    bool ear = cross(a, b, c) > 0;
    for (size_t k = 0; ear && k < m; ++k) {
      const scene::Vec2 p = ring[v[k]];
      if (k == (i + m - 1) % m || k == i % m || k == (i + 1) % m) continue;
      if (cross(ring[v[(k + m - 1) % m]], p, ring[v[(k + 1) % m]]) > 0) continue;  // convex: not inside
      // A copy of a corner (the two ends of a hole's bridge) does not block the ear.
      if (p != a && p != b && p != c && in_triangle(p, a, b, c)) ear = false;
    }
    if (!ear && cross(a, b, c) == 0 && misses >= m) ear = true;  // a straight vertex: dropped
    if (ear) {
      if (cross(a, b, c) != 0) triangles.insert(triangles.end(), {a, b, c});
      v.erase(v.begin() + static_cast<std::ptrdiff_t>(i % m));
      misses = 0;
      continue;
    }
    if (++misses > 2 * m) {  // no ear: not a simple polygon
      triangles.resize(start);
      return false;
    }
    i = (i + 1) % m;
  }
  triangles.insert(triangles.end(), {ring[v[0]], ring[v[1]], ring[v[2]]});
  return true;
}

namespace {

// Whether the open segments p-q and a-b cross (touching at an end point does not count).
bool crosses(scene::Vec2 p, scene::Vec2 q, scene::Vec2 a, scene::Vec2 b) {
  if (p == a || p == b || q == a || q == b) return false;
  const double d1 = cross(p, q, a), d2 = cross(p, q, b), d3 = cross(a, b, p), d4 = cross(a, b, q);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 && d4 != 0;
}

bool inside(scene::Vec2 p, const std::vector<scene::Vec2>& ring) {  // even-odd
  bool in = false;
  for (size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++)
    if ((ring[i].y > p.y) != (ring[j].y > p.y) &&
        p.x < (ring[j].x - ring[i].x) * (p.y - ring[i].y) / (ring[j].y - ring[i].y) + ring[i].x)
      in = !in;
  return in;
}

// A ring with a hole inside it as one simple ring: the hole joined to the outer ring along a
// bridge (the nearest outer vertex to the hole's rightmost one that no edge crosses), walked
// the other way round. Empty when there is no such bridge.
std::vector<scene::Vec2> bridged(const std::vector<scene::Vec2>& outer, const std::vector<scene::Vec2>& hole) {
  const auto area = [](const std::vector<scene::Vec2>& r) {
    double a = 0;
    for (size_t i = 0; i < r.size(); ++i) a += cross({0, 0}, r[i], r[(i + 1) % r.size()]);
    return a;
  };
  std::vector<scene::Vec2> o = outer, h = hole;
  if (area(o) < 0) std::reverse(o.begin(), o.end());
  if (area(h) > 0) std::reverse(h.begin(), h.end());
  const size_t hi = static_cast<size_t>(
      std::max_element(h.begin(), h.end(), [](scene::Vec2 a, scene::Vec2 b) { return a.x < b.x; }) - h.begin());
  std::vector<size_t> order(o.size());
  for (size_t j = 0; j < o.size(); ++j) order[j] = j;
  const auto d2 = [&](size_t j) { return std::pow(o[j].x - h[hi].x, 2) + std::pow(o[j].y - h[hi].y, 2); };
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return d2(a) < d2(b); });
  for (const size_t j : order) {
    bool clear = true;
    for (const auto* r : {&o, &h})
      for (size_t k = 0; clear && k < r->size(); ++k) clear = !crosses(h[hi], o[j], (*r)[k], (*r)[(k + 1) % r->size()]);
    if (!clear) continue;
    std::vector<scene::Vec2> out(o.begin(), o.begin() + static_cast<std::ptrdiff_t>(j) + 1);
    for (size_t k = 0; k <= h.size(); ++k) out.push_back(h[(hi + k) % h.size()]);
    out.insert(out.end(), o.begin() + static_cast<std::ptrdiff_t>(j), o.end());
    return out;
  }
  return {};
}

// One ring's triangles covering every pixel centre inside it once (a convex ring's fan, or
// ear clipping); false when the ring is not simple.
bool covering(const std::vector<scene::Vec2>& ring, std::vector<CoverageVertex>& out) {
  if (is_convex(ring)) {
    for (size_t i = 1; i + 1 < ring.size(); ++i) interior_triangle(ring[0], ring[i], ring[i + 1], out);
    return true;
  }
  std::vector<scene::Vec2> tris;
  if (!ear_clip(ring, tris)) return false;
  for (size_t i = 0; i + 2 < tris.size(); i += 3) interior_triangle(tris[i], tris[i + 1], tris[i + 2], out);
  return true;
}

// The interior as triangles that cover every pixel centre inside once: one simple ring, a ring
// with a hole bridged into one, or rings far apart; otherwise (covers_once false) the fans of
// every ring, for the even-odd rule through the stencil.
void interior(const std::vector<std::vector<scene::Vec2>>& rings, CoverageShape& s, std::vector<CoverageVertex>& out) {
  const size_t start = out.size();
  s.covers_once = true;
  if (rings.size() == 2 && inside(rings[1][0], rings[0])) {
    const std::vector<scene::Vec2> one = bridged(rings[0], rings[1]);
    if (!one.empty() && covering(one, out)) return;
  } else {
    std::vector<scene::ViewBox> boxes;
    for (const auto& ring : rings) boxes.push_back(geom_bounds(ring));
    bool apart = true;
    for (size_t i = 0; i < boxes.size(); ++i)
      for (size_t j = i + 1; j < boxes.size(); ++j)
        apart = apart && (boxes[i].x_max < boxes[j].x_min || boxes[j].x_max < boxes[i].x_min ||
                          boxes[i].y_max < boxes[j].y_min || boxes[j].y_max < boxes[i].y_min);
    bool ok = apart;
    for (size_t i = 0; ok && i < rings.size(); ++i) ok = covering(rings[i], out);
    if (ok) return;
  }
  out.resize(start);
  s.covers_once = false;
  for (const auto& ring : rings)
    for (size_t i = 1; i + 1 < ring.size(); ++i) interior_triangle(ring[0], ring[i], ring[i + 1], out);
}

// Drops the points of a polyline (pixels) that lie within kSimplify of the chord that skips
// them (rounded corners and small circles are drawn with many points a pixel): fewer
// triangles, which llvmpipe sets up one by one, for a shape that moves by < 0.1 px.
constexpr double kSimplify = 0.1;

void simplify(std::vector<scene::Vec2>& path, bool closed) {
  const size_t n = path.size();
  if (n < 3) return;
  std::vector<scene::Vec2> out{path[0]};
  size_t anchor = 0;
  const size_t end = closed ? n : n - 1;  // a closed ring comes back to its first point
  for (size_t j = anchor + 2; j <= end; ++j) {
    const scene::Vec2 a = path[anchor], b = path[j % n];
    const double dx = b.x - a.x, dy = b.y - a.y, len = std::hypot(dx, dy);
    bool near = len > 0;
    for (size_t k = anchor + 1; near && k < j; ++k)
      near = std::abs(dx * (path[k].y - a.y) - dy * (path[k].x - a.x)) <= kSimplify * len &&
             (path[k].x - a.x) * dx + (path[k].y - a.y) * dy >= 0 &&
             (b.x - path[k].x) * dx + (b.y - path[k].y) * dy >= 0;
    if (!near) {
      anchor = j - 1;
      out.push_back(path[anchor]);
    }
  }
  if (!closed) out.push_back(path[n - 1]);
  if (out.size() >= (closed ? 3u : 2u)) path = std::move(out);
}

void coverage_fill(const scene::Shape& shape, const ToPixels& to_px, CoverageShape& s, CoverageMesh& m) {
  std::vector<std::vector<scene::Vec2>> rings;
  for (const auto& world : shape.paths) {
    if (world.size() < 3) continue;
    rings.emplace_back();
    for (const scene::Vec2& w : world) rings.back().push_back(to_px(w));
    simplify(rings.back(), true);
  }
  s.fan_first = static_cast<uint32_t>(m.vertices.size());
  interior(rings, s, m.vertices);
  s.fan_count = static_cast<uint32_t>(m.vertices.size()) - s.fan_first;
  s.edge_first = static_cast<uint32_t>(m.vertices.size());
  for (const auto& ring : rings)
    for (size_t i = 0; i < ring.size(); ++i)
      segment_quad(ring[i], ring[(i + 1) % ring.size()], kFringe, kFringe, 0.0f, CoverageKind::FillEdge, m.vertices);
  s.edge_count = static_cast<uint32_t>(m.vertices.size()) - s.edge_first;
}

void coverage_stroke(const scene::Shape& shape, const ToPixels& to_px, double px, CoverageShape& s, CoverageMesh& m) {
  const bool round = round_stroke(shape, px);
  const double h = 0.5 * shape.width / px;
  const CoverageKind kind = round ? CoverageKind::RoundStroke : CoverageKind::SquareStroke;
  s.edge_first = static_cast<uint32_t>(m.vertices.size());
  std::vector<scene::Vec2> path;
  for (const auto& world : shape.paths) {
    path.clear();
    for (const scene::Vec2& w : world) path.push_back(to_px(w));
    simplify(path, shape.closed);
    const size_t n = path.size();
    if (n < 2) continue;
    const size_t segments = shape.closed ? n : n - 1;
    for (size_t i = 0; i < segments; ++i) {
      const scene::Vec2 a = path[i], b = path[(i + 1) % n];
      if (a.x == b.x && a.y == b.y) continue;
      segment_quad(a, b, h + kFringe, h + kFringe, static_cast<float>(h), kind, m.vertices);
    }
  }
  s.edge_count = static_cast<uint32_t>(m.vertices.size()) - s.edge_first;
}

}  // namespace

void tessellate_coverage(const scene::Scene& sc, size_t first, size_t last, int width, int height, CoverageMesh& m) {
  const ToPixels to_px{sc.view.x_min, sc.view.y_min, width / sc.view.width(), height / sc.view.height()};
  const double px = sc.view.height() / height;
  for (size_t i = first; i < last && i < sc.shapes.size(); ++i) {
    const scene::Shape& shape = sc.shapes[i];
    CoverageShape s;
    s.colour = shape.color;
    s.fill = shape.kind == scene::Shape::Kind::Fill;
    if (s.fill)
      coverage_fill(shape, to_px, s, m);
    else
      coverage_stroke(shape, to_px, px, s, m);
    if (s.fan_count + s.edge_count > 0) m.shapes.push_back(s);
  }
}

}  // namespace recoil::gl
