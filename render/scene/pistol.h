// The P-64 side view in the receiver frame (x2 rearward, y2 up, origin at the receiver mass
// centre; metres). Parts are placed from the model's a, b, c so that the drawing agrees with
// the dynamics: slide mass centre at (b + s, a), bore axis at y2 = a - c.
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
  geom::Path bore_axis;                ///< centre line of the bore, fixed to the receiver
  geom::Path spring;                   ///< recoil spring around the barrel, compressed by s
  Vec2 muzzle;                         ///< front end of the bore axis
  Vec2 slide_centre;                   ///< slide mass centre (b + s, a)
};

Outlines outlines(const Geometry& geometry, double s);

/// Muzzle in the receiver frame: (b - slide_length / 2, a - c).
Vec2 muzzle_local(const Geometry& geometry);

/// Receiver-frame extreme points of the drawing over the full slide travel (for the view box).
std::vector<Vec2> extent_local(const Geometry& geometry);

}  // namespace recoil::scene::pistol
