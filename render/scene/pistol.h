// The P-64 side view in the receiver frame (x2 rearward, y2 up, origin at the receiver mass
// centre; metres). Parts are placed from the model's a, b, c so that the drawing agrees with
// the dynamics: slide mass centre at (b + s, a), bore axis at y2 = a - c. A tilting barrel
// (Geometry::tilting_barrel) is placed as docs/model.md's locked breech puts it: turned by theta
// about its tilt centre K = (d_b - l_p + s_b, a - c), its mass centre at (U, W).
#pragma once
#include <vector>

#include "render/scene/scene.h"
#include "render/scene/shapes.h"

namespace recoil::scene::pistol {

/// Outlines of every part for slide travel s (m), receiver-frame metres.
struct Outlines {
  std::vector<geom::Path> frame;  ///< outer ring and the trigger-guard opening (even-odd)
  geom::Path grip_panel;          ///< grip plate
  geom::Path grip_screw;          ///< grip plate screw head
  geom::Path trigger;
  geom::Path slide;                    ///< slide outline with both sights
  geom::Path safety;                   ///< slide-mounted safety lever disc
  std::vector<geom::Path> serrations;  ///< rear grip serrations on the slide
  geom::Path barrel;                   ///< barrel outline (hidden inside the slide)
  geom::Path bore_axis;                ///< centre line of the bore: fixed to the receiver, or the barrel's axis
  geom::Path spring;                   ///< recoil spring around the barrel, compressed by s
  Vec2 muzzle;                         ///< front end of the bore axis
  Vec2 slide_centre;                   ///< slide mass centre (b + s, a)
  // A tilting barrel only (`tilting`), else empty or zero:
  bool tilting = false;
  geom::Path slide_window;    ///< cut-away of the slide over the chamber; its rear edge is the breech face
  geom::Path reference_bore;  ///< the receiver's bore line: where the barrel's axis lies in battery
  Vec2 pivot;                 ///< the barrel's tilt centre K
  Vec2 barrel_centre;         ///< the barrel's mass centre (U, W)
};

/// Outlines at slide travel s (m) and, for a tilting barrel, barrel travel s_b (m) and tilt
/// theta (rad); a fixed barrel ignores s_b and theta.
Outlines outlines(const Geometry& geometry, double s, double s_b = 0.0, double theta = 0.0);

/// A tilting barrel's outline relative to its tilt centre K, along its own axis (x rearward, y
/// up; metres): tube, the chamber's hood with its locking shoulder on top, the cam lug below.
geom::Path tilting_barrel_local(const TiltingBarrel& barrel);

/// Where the model puts a tilting barrel's tilt centre K in battery, receiver frame.
Vec2 pivot_in_battery(const Geometry& geometry);

/// Muzzle in the receiver frame: (b - slide_length / 2, a - c).
Vec2 muzzle_local(const Geometry& geometry);

/// Receiver-frame extreme points of the drawing over the full slide travel (for the view box).
std::vector<Vec2> extent_local(const Geometry& geometry);

}  // namespace recoil::scene::pistol
