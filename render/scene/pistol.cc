#include "render/scene/pistol.h"

#include <algorithm>

namespace recoil::scene::pistol {
namespace {

constexpr double mm = 1e-3;
using geom::Corner;
using geom::Path;

// Corners given in mm relative to an anchor point (receiver-frame metres); radii in mm too.
Path outline_mm(Vec2 anchor, std::vector<Corner> corners) {
  for (Corner& c : corners) c = {anchor.x + c.x * mm, anchor.y + c.y * mm, c.r * mm};
  return geom::rounded(corners);
}

// The drawn hood's top above the bore. The slide's cut-away ends there, so that a locked barrel's
// hood reaches its top edge and a tilted one leaves a gap: the breech end's drop, true to scale
// (about 2 mm for reports/g17-class.toml's 1.03 degrees).
constexpr double kHoodTop = 8.5 * mm;
constexpr double kWindowLength = 40 * mm;  // cut-away from the breech face forward

// The tilting barrel placed at s_b, theta (model: K on the bore line, axis turned by theta), the
// slide's cut-away at s and the receiver's bore line for reference.
void place_tilting_barrel(const Geometry& g, double s, double s_b, double theta, Outlines& o) {
  const TiltingBarrel& tb = *g.tilting_barrel;
  const Vec2 k0 = pivot_in_battery(g);
  const geom::Placement barrel{{k0.x + s_b, k0.y}, theta};
  o.tilting = true;
  o.barrel = barrel(tilting_barrel_local(tb));
  o.pivot = barrel.origin;
  o.barrel_centre = barrel(Vec2{tb.l_p, 0.0});
  // The axis line reaches as far as the fixed one (front and rear), in the barrel's own frame.
  o.reference_bore = o.bore_axis;
  o.bore_axis = barrel(Path{{o.bore_axis.front().x - k0.x, 0.0}, {o.bore_axis.back().x - k0.x, 0.0}});
  const double breech_face = k0.x + tb.length - tb.muzzle_ahead + s;
  const double bottom = g.a - 0.5 * g.slide_height + 1.2 * mm;
  const double top = std::min(k0.y + kHoodTop, g.a + 0.5 * g.slide_height - 2 * mm);
  o.slide_window = geom::rounded({{breech_face - kWindowLength, bottom, 0.5 * mm},
                                  {breech_face, bottom, 0.5 * mm},
                                  {breech_face, top, 0.0},
                                  {breech_face - kWindowLength, top, 0.5 * mm}});
}

}  // namespace

Vec2 muzzle_local(const Geometry& g) { return {g.b - 0.5 * g.slide_length, g.a - g.c}; }

Vec2 pivot_in_battery(const Geometry& g) { return {g.tilting_barrel->d_b - g.tilting_barrel->l_p, g.a - g.c}; }

Path tilting_barrel_local(const TiltingBarrel& tb) {
  const double x_m = -tb.muzzle_ahead / mm, x_b = (tb.length - tb.muzzle_ahead) / mm, hood = kHoodTop / mm;
  return outline_mm({0.0, 0.0}, {{x_m, -6.5, 0.8},
                                 {x_b - 24, -6.5, 0},
                                 {x_b - 21, -8.5, 1},
                                 {x_b - 12, -8.5, 1},
                                 {x_b - 7, -6.5, 0},
                                 {x_b, -6.5, 0.8},
                                 {x_b, hood, 0.8},
                                 {x_b - 26, hood, 0.5},
                                 {x_b - 27.5, 6.5, 0},
                                 {x_m, 6.5, 0.8}});
}

Outlines outlines(const Geometry& g, double s, double s_b, double theta) {
  const double L = g.slide_length / mm, H = g.slide_height / mm;
  // Frame anchor: slide rear face in battery, slide bottom (the frame rails' top).
  const Vec2 rails{g.b + 0.5 * g.slide_length, g.a - 0.5 * g.slide_height};
  // Slide anchor: its rear face and top, moved by s along x2.
  const Vec2 slide_top{rails.x + s, g.a + 0.5 * g.slide_height};
  const Vec2 muzzle = muzzle_local(g);
  const double bore_y = g.a - g.c;

  Outlines o;
  // Frame with the grip sloping down and rearward and the trigger guard (P-64 proportions).
  o.frame = {
      outline_mm(rails, {{-L + 4.5, 0, 1},
                         {-2.5, 0, 0},
                         {0.5, -4, 1.5},
                         {-0.5, -10, 3},
                         {-7.5, -17, 6},
                         {5.5, -86, 3},
                         {-33.5, -86, 3},
                         {-46, -38, 6},
                         {-56, -41, 4},
                         {-100.5, -41, 8},
                         {-112.5, -29, 8},
                         {-114, -15, 3},
                         {-118, -13, 2},
                         {-L + 6.5, -13, 2},
                         {-L + 4.5, -9, 1}}),
      outline_mm(rails, {{-52, -18, 2}, {-51, -37, 5}, {-99, -37, 6}, {-109, -27, 6}, {-110, -18, 2}}),
  };
  o.grip_panel = outline_mm(
      rails, {{-38.5, -25, 3}, {-10.5, -23, 4}, {1.5, -79, 4}, {-1.5, -83, 3}, {-27.5, -83, 3}, {-30.5, -79, 3}});
  o.grip_screw = geom::circle({rails.x - 19 * mm, rails.y - 53 * mm}, 2.2 * mm, 20);
  o.trigger = outline_mm(rails, {{-83, -18, 0},
                                 {-76, -18, 0},
                                 {-77, -24, 3},
                                 {-80, -29, 3},
                                 {-85, -32, 1.5},
                                 {-86.5, -30.5, 1},
                                 {-83.5, -26, 3}});

  // Slide: rounded muzzle end, rear sight and front sight blade.
  o.slide = outline_mm(slide_top, {{0, -H, 0.5},
                                   {0, -3.5, 2},
                                   {-3, 0, 1},
                                   {-4.5, 0, 0},
                                   {-5.5, 3.2, 0.5},
                                   {-12, 3.2, 0.5},
                                   {-14, 0, 0},
                                   {-L + 14, 0, 0},
                                   {-L + 13, 2.6, 0.4},
                                   {-L + 9.5, 2.6, 0.4},
                                   {-L + 8, 0, 0},
                                   {-L + 3, 0, 3},
                                   {-L, -5, 3},
                                   {-L, -H + 1.5, 1},
                                   {-L + 1.5, -H, 0.5}});
  o.safety = geom::circle({slide_top.x - 27 * mm, slide_top.y - 9 * mm}, 3.2 * mm, 24);
  for (int k = 0; k < 9; ++k) {
    const double x = slide_top.x - (6.0 + 1.9 * k) * mm;
    o.serrations.push_back({{x, slide_top.y - 5 * mm}, {x, slide_top.y - (H - 4) * mm}});
  }

  // Barrel (fixed to the receiver; the P-64 is a straight blowback) and its bore axis; a
  // tilting barrel replaces both below.
  const double r_barrel = 6.5 * mm, x_breech = muzzle.x + g.barrel_length;
  o.barrel = {{muzzle.x, bore_y - r_barrel},
              {x_breech, bore_y - r_barrel},
              {x_breech, bore_y + r_barrel},
              {muzzle.x, bore_y + r_barrel}};
  o.bore_axis = {{muzzle.x - 12 * mm, bore_y}, {rails.x + 6 * mm, bore_y}};
  o.muzzle = muzzle;

  // Recoil spring around the barrel: from the slide's inner front wall (moves with s) to the
  // frame shoulder near the chamber (fixed).
  const double x_front = muzzle.x + s + 7 * mm;
  const double x_rear = std::max(x_breech - 8 * mm, x_front + 4 * mm);
  o.spring = geom::zigzag({x_front, bore_y}, {x_rear, bore_y}, 16, 7.5 * mm, 1.5 * mm);
  o.slide_centre = {g.b + s, g.a};
  if (g.tilting_barrel) place_tilting_barrel(g, s, s_b, theta, o);
  return o;
}

std::vector<Vec2> extent_local(const Geometry& g) {
  std::vector<Vec2> pts;
  for (const double s : {0.0, g.s_max}) {
    const Outlines o = outlines(g, s);
    for (const Path& ring : o.frame) pts.insert(pts.end(), ring.begin(), ring.end());
    pts.insert(pts.end(), o.slide.begin(), o.slide.end());
    pts.insert(pts.end(), o.bore_axis.begin(), o.bore_axis.end());
  }
  return pts;
}

}  // namespace recoil::scene::pistol
