// Drawing primitives of the scene builder: curves, machine-drawing symbols and the rigid
// placement of receiver-frame outlines (all in metres, no graphics library).
#pragma once
#include <vector>

#include "render/scene/scene.h"

namespace recoil::scene::geom {

using Path = std::vector<Vec2>;

/// A rigid placement: origin (world m) and rotation phi with docs/model.md's i2 = (cos, -sin),
/// j2 = (sin, cos); local x2 rearward, y2 up.
struct Placement {
  Vec2 origin;
  double phi = 0.0;  ///< rad
  Vec2 operator()(Vec2 local) const;
  Path operator()(const Path& local) const;
};

/// A polygon corner with its fillet radius (m; 0 = sharp).
struct Corner {
  double x, y, r = 0.0;
};

/// Closed outline through `corners`, each corner rounded by its radius (quadratic blend
/// that is tangent to both edges). The last point does not repeat the first.
Path rounded(const std::vector<Corner>& corners, int segments = 6);

/// Circle of radius r (m) with n points.
Path circle(Vec2 centre, double r, int n = 40);

/// Arc from angle a0 to a1 (rad, counter-clockwise from +x), n + 1 points.
Path arc(Vec2 centre, double r, double a0, double a1, int n = 16);

/// Spring zig-zag from p0 to p1: straight leads of `lead` (m) at both ends, `peaks`
/// alternating peaks of half-height `amplitude` (m) in between.
Path zigzag(Vec2 p0, Vec2 p1, int peaks, double amplitude, double lead);

/// Dashpot symbol from p0 (rod side) to p1 (cylinder side), cylinder `width` (m) wide.
std::vector<Path> damper(Vec2 p0, Vec2 p1, double width);

/// Ground: the line p0-p1 with short hatches of length `tick` (m) on its left-hand side
/// (seen walking from p0 to p1).
std::vector<Path> ground(Vec2 p0, Vec2 p1, double tick);

/// Splits a polyline into dashes: `pattern` alternates drawn and gap lengths (m).
std::vector<Path> dashed(const Path& path, const std::vector<double>& pattern, bool closed = false);

/// The axis-aligned bounding box of points, grown by `margin` (m).
ViewBox bounds(const std::vector<Vec2>& points, double margin = 0.0);

}  // namespace recoil::scene::geom
