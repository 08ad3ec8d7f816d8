#include "render/scene/shapes.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace recoil::scene::geom {
namespace {

Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
Vec2 operator*(double k, Vec2 a) { return {k * a.x, k * a.y}; }
double length(Vec2 a) { return std::hypot(a.x, a.y); }
Vec2 unit(Vec2 a) {
  const double n = length(a);
  return n > 0.0 ? Vec2{a.x / n, a.y / n} : Vec2{1.0, 0.0};
}
Vec2 left_normal(Vec2 d) { return {-d.y, d.x}; }

}  // namespace

Vec2 Placement::operator()(Vec2 local) const {
  const double c = std::cos(phi), s = std::sin(phi);
  // world = origin + x2 * i2 + y2 * j2
  return {origin.x + local.x * c + local.y * s, origin.y - local.x * s + local.y * c};
}

Path Placement::operator()(const Path& local) const {
  Path out;
  out.reserve(local.size());
  for (const Vec2& p : local) out.push_back((*this)(p));
  return out;
}

Path rounded(const std::vector<Corner>& corners, int segments) {
  Path out;
  const size_t n = corners.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec2 v{corners[i].x, corners[i].y};
    const Corner& pc = corners[(i + n - 1) % n];
    const Corner& nc = corners[(i + 1) % n];
    const Vec2 prev{pc.x, pc.y}, next{nc.x, nc.y};
    if (corners[i].r <= 0.0) {
      out.push_back(v);
      continue;
    }
    // Cut back along both edges by the tangent length of the fillet, at most half an edge.
    const Vec2 d0 = unit(prev - v), d1 = unit(next - v);
    const double cos_t = std::clamp(d0.x * d1.x + d0.y * d1.y, -1.0, 1.0);
    const double half = 0.5 * std::acos(cos_t);
    double cut = half > 1e-9 ? corners[i].r / std::tan(half) : 0.0;
    cut = std::min({cut, 0.5 * length(prev - v), 0.5 * length(next - v)});
    const Vec2 a = v + cut * d0, b = v + cut * d1;
    for (int k = 0; k <= segments; ++k) {
      const double t = static_cast<double>(k) / segments;
      out.push_back((1 - t) * (1 - t) * a + 2 * t * (1 - t) * v + t * t * b);
    }
  }
  return out;
}

Path circle(Vec2 centre, double r, int n) {
  Path out = arc(centre, r, 0.0, 2.0 * std::numbers::pi, n);
  out.pop_back();  // closed shapes do not repeat their first point
  return out;
}

Path arc(Vec2 centre, double r, double a0, double a1, int n) {
  Path out;
  out.reserve(static_cast<size_t>(n) + 1);
  for (int k = 0; k <= n; ++k) {
    const double a = a0 + (a1 - a0) * k / n;
    out.push_back({centre.x + r * std::cos(a), centre.y + r * std::sin(a)});
  }
  return out;
}

Path zigzag(Vec2 p0, Vec2 p1, int peaks, double amplitude, double lead) {
  const Vec2 d = unit(p1 - p0), nrm = left_normal(d);
  const double len = length(p1 - p0);
  lead = std::min(lead, 0.25 * len);
  const double pitch = (len - 2.0 * lead) / (peaks + 1);
  Path out{p0, p0 + lead * d};
  for (int k = 1; k <= peaks; ++k) {
    const double side = (k % 2) ? 1.0 : -1.0;
    out.push_back(p0 + (lead + k * pitch) * d + side * amplitude * nrm);
  }
  out.push_back(p1 - lead * d);
  out.push_back(p1);
  return out;
}

std::vector<Path> damper(Vec2 p0, Vec2 p1, double width) {
  const Vec2 d = unit(p1 - p0), nrm = left_normal(d);
  const double len = length(p1 - p0), h = 0.5 * width;
  // Cylinder (open towards the rod) fixed to p1; piston plate on the rod from p0.
  const double cyl_open = 0.30 * len, cyl_end = 0.70 * len, piston = 0.50 * len;
  const Vec2 c0 = p0 + cyl_open * d, c1 = p0 + cyl_end * d, pp = p0 + piston * d;
  return {
      {p0, pp},
      {pp + 0.75 * h * nrm, pp - 0.75 * h * nrm},
      {c0 + h * nrm, c1 + h * nrm, c1 - h * nrm, c0 - h * nrm},
      {c1, p1},
  };
}

std::vector<Path> ground(Vec2 p0, Vec2 p1, double tick) {
  const Vec2 d = unit(p1 - p0), nrm = left_normal(d);
  const double len = length(p1 - p0);
  std::vector<Path> out{{p0, p1}};
  const int n = std::max(2, static_cast<int>(len / (0.8 * tick)));
  for (int k = 0; k <= n; ++k) {
    const Vec2 p = p0 + (len * k / n) * d;
    out.push_back({p, p + tick * nrm - 0.6 * tick * d});
  }
  return out;
}

std::vector<Path> dashed(const Path& path, const std::vector<double>& pattern, bool closed) {
  std::vector<Path> out;
  if (path.size() < 2 || pattern.empty()) return out;
  Path pts = path;
  if (closed) pts.push_back(path.front());
  size_t which = 0;          // index into pattern; even = drawn
  double left = pattern[0];  // length left in the current dash or gap
  Path current{pts[0]};
  for (size_t i = 1; i < pts.size(); ++i) {
    Vec2 a = pts[i - 1];
    const Vec2 b = pts[i];
    double seg = length(b - a);
    const Vec2 d = unit(b - a);
    while (seg > left) {
      a = a + left * d;
      seg -= left;
      if (which % 2 == 0) {
        current.push_back(a);
        out.push_back(current);
      }
      current = {a};
      which = (which + 1) % pattern.size();
      left = pattern[which];
    }
    left -= seg;
    if (which % 2 == 0)
      current.push_back(b);
    else
      current = {b};
  }
  if (which % 2 == 0 && current.size() > 1) out.push_back(current);
  return out;
}

ViewBox bounds(const std::vector<Vec2>& points, double margin) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  ViewBox box{inf, -inf, inf, -inf};
  for (const Vec2& p : points) {
    box.x_min = std::min(box.x_min, p.x);
    box.x_max = std::max(box.x_max, p.x);
    box.y_min = std::min(box.y_min, p.y);
    box.y_max = std::max(box.y_max, p.y);
  }
  return {box.x_min - margin, box.x_max + margin, box.y_min - margin, box.y_max + margin};
}

}  // namespace recoil::scene::geom
