// The scene of one frame: grid, ghost of the initial pose, muzzle trace, the pistol at the
// (magnified) pose, the hand as spring-damper pairs to ground, mass-centre markers, axes,
// scale bar and the HUD text.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "common/units.h"
#include "render/scene/pistol.h"
#include "render/scene/scene.h"
#include "render/scene/shapes.h"

namespace recoil::scene {
namespace {

using geom::Path;
constexpr double mm = 1e-3;

// Ground anchors of the hand elements, fixed in the inertial frame: a wall behind the grip
// for the horizontal pair and a floor under the grip for the vertical pair.
struct HandLayout {
  double x_wall;    ///< m
  double y_ground;  ///< m
};

HandLayout hand_layout(const Geometry& g) {
  const ViewBox box = geom::bounds(pistol::extent_local(g));
  return {box.x_max + 30 * mm, box.y_min - 22 * mm};
}

// Pixel-based sizes: strokes and symbols keep their look at any resolution, with a floor so
// that small frames (contact sheets) still show thin lines.
struct Sizes {
  double px;  ///< one pixel (m)
  double ui;  ///< image height / 720
  double line(double px_at_720) const { return std::max(px_at_720 * ui, 0.9) * px; }
  double text(double px_at_720) const { return std::max(px_at_720 * ui, 9.0); }
  double len(double px_at_720) const { return px_at_720 * ui * px; }
};

Shape fill(std::vector<Path> rings, Rgba color) { return {Shape::Kind::Fill, std::move(rings), color, 0.0, false}; }
Shape stroke(std::vector<Path> paths, Rgba color, double width, bool closed = false) {
  return {Shape::Kind::Stroke, std::move(paths), color, width, closed};
}

std::vector<Path> placed(const geom::Placement& at, const std::vector<Path>& local) {
  std::vector<Path> out;
  for (const Path& p : local) out.push_back(at(p));
  return out;
}

// The outlines of a pose: a tilting barrel at the pose's s_b and theta (in battery without one).
pistol::Outlines outlines_of(const Geometry& g, const Pose& p) {
  if (!g.tilting_barrel || !p.barrel) return pistol::outlines(g, p.s);
  return pistol::outlines(g, p.s, p.barrel->s_b, p.barrel->theta);
}

// The tilt centre: a small circle with a cross, the machine-drawing pivot.
void add_pivot(Scene& sc, Vec2 k, const Sizes& z) {
  const double r = z.len(4.0);
  sc.shapes.push_back(fill({geom::circle(k, r, 20)}, palette::marker_light));
  sc.shapes.push_back(stroke({geom::circle(k, r, 20),
                              {{k.x - 1.6 * r, k.y}, {k.x + 1.6 * r, k.y}},
                              {{k.x, k.y - 1.6 * r}, {k.x, k.y + 1.6 * r}}},
                             palette::outline, z.line(1.0)));
}

void add_grid(Scene& sc, const Sizes& z) {
  const double step = 10 * mm;
  std::vector<Path> lines;
  for (double x = std::ceil(sc.view.x_min / step) * step; x < sc.view.x_max; x += step)
    lines.push_back({{x, sc.view.y_min}, {x, sc.view.y_max}});
  for (double y = std::ceil(sc.view.y_min / step) * step; y < sc.view.y_max; y += step)
    lines.push_back({{sc.view.x_min, y}, {sc.view.x_max, y}});
  sc.shapes.push_back(stroke(std::move(lines), palette::grid, z.line(1.0)));
}

// The pistol as solid parts with outlines, hidden barrel, spring and the bore centre line. A
// tilting barrel shows through a cut-away of the slide over the chamber (a broken-out section):
// its hood against the cut-away's top edge while locked, the breech end dropped below it when
// unlocked, and the cut-away's rear edge, the breech face, running away from it.
void add_pistol(Scene& sc, const Geometry& g, const Pose& p, const Sizes& z) {
  const geom::Placement at{{p.x_r, p.y_r}, p.phi};
  const pistol::Outlines o = outlines_of(g, p);
  const double outline_w = z.line(1.4), thin = z.line(1.0);

  sc.shapes.push_back(fill(placed(at, o.frame), palette::frame));
  sc.shapes.push_back(stroke(placed(at, o.frame), palette::outline, outline_w, true));
  sc.shapes.push_back(fill({at(o.grip_panel)}, palette::grip));
  sc.shapes.push_back(stroke({at(o.grip_panel), at(o.grip_screw)}, palette::outline, thin, true));
  sc.shapes.push_back(fill({at(o.trigger)}, palette::frame));
  sc.shapes.push_back(stroke({at(o.trigger)}, palette::outline, thin, true));

  // The slide's rings: its outline, and the cut-away as a hole (even-odd).
  std::vector<Path> slide{at(o.slide)};
  if (o.tilting) {
    slide.push_back(at(o.slide_window));
    sc.shapes.push_back(fill({slide.back()}, palette::slide_interior));
  }
  // The barrel shows in front of the slide when the slide recoils.
  sc.shapes.push_back(fill({at(o.barrel)}, palette::barrel));
  sc.shapes.push_back(stroke({at(o.barrel)}, palette::outline, outline_w, true));
  sc.shapes.push_back(fill(slide, palette::slide));
  sc.shapes.push_back(stroke(placed(at, o.serrations), palette::hidden, thin));
  // A tilting-barrel service pistol (the Glock 17 class of reports/g17-class.toml) has no
  // slide-mounted safety; the P-64's lever would also hide the cut-away's corner at the breech face.
  if (!o.tilting) {
    sc.shapes.push_back(fill({at(o.safety)}, palette::frame));
    sc.shapes.push_back(stroke({at(o.safety)}, palette::outline, thin, true));
  }
  // Hidden barrel (dashed, machine-drawing convention), the spring over it, the bore axis
  // as a dash-dot centre line.
  const double d = z.len(7.0), gap = z.len(4.0);
  sc.shapes.push_back(stroke(geom::dashed(at(o.barrel), {d, gap}, true), palette::hidden, thin));
  sc.shapes.push_back(stroke({at(o.spring)}, palette::spring, z.line(1.6)));
  // The receiver's bore line under the barrel's axis: the angle between them is the tilt.
  if (o.tilting)
    sc.shapes.push_back(stroke(geom::dashed(at(o.reference_bore), {z.len(3), z.len(3)}), palette::ghost, thin));
  sc.shapes.push_back(
      stroke(geom::dashed(at(o.bore_axis), {z.len(18), gap, z.len(2), gap}), palette::centre_line, thin));
  sc.shapes.push_back(stroke(slide, palette::outline, outline_w, true));
  if (o.tilting) add_pivot(sc, at(o.pivot), z);
}

// The initial pose as a faint outline only.
void add_ghost(Scene& sc, const Geometry& g, const Pose& initial, const Sizes& z) {
  const geom::Placement at{{initial.x_r, initial.y_r}, initial.phi};
  const pistol::Outlines o = pistol::outlines(g, initial.s);
  std::vector<Path> rings = placed(at, o.frame);
  rings.push_back(at(o.slide));
  sc.shapes.push_back(stroke(std::move(rings), palette::ghost, z.line(1.0), true));
}

// Horizontal and vertical spring-damper pairs from the receiver mass centre to ground.
void add_hand(Scene& sc, const Geometry& g, const Pose& p, const Sizes& z) {
  const HandLayout h = hand_layout(g);
  const double pair = 5 * mm, amp = 2.4 * mm, span = 44 * mm, w = z.line(1.2);
  const Vec2 r{p.x_r, p.y_r};
  std::vector<Path> paths;
  auto add = [&paths](const std::vector<Path>& more) { paths.insert(paths.end(), more.begin(), more.end()); };

  // Horizontal: rod rearward to a yoke, spring above, damper below, wall behind.
  const double x_yoke = r.x + (h.x_wall - span);  // rod length fixed: the pair takes x_r
  paths.push_back({r, {x_yoke, r.y}});
  paths.push_back({{x_yoke, r.y - pair}, {x_yoke, r.y + pair}});
  paths.push_back(geom::zigzag({x_yoke, r.y + pair}, {h.x_wall, r.y + pair}, 8, amp, 5 * mm));
  add(geom::damper({x_yoke, r.y - pair}, {h.x_wall, r.y - pair}, 4.5 * mm));
  add(geom::ground({h.x_wall, -18 * mm}, {h.x_wall, 18 * mm}, 3.5 * mm));

  // Vertical: rod down to a yoke, spring left, damper right, floor below.
  const double y_yoke = r.y + (h.y_ground + span);
  paths.push_back({r, {r.x, y_yoke}});
  paths.push_back({{r.x - pair, y_yoke}, {r.x + pair, y_yoke}});
  paths.push_back(geom::zigzag({r.x - pair, y_yoke}, {r.x - pair, h.y_ground}, 8, amp, 5 * mm));
  add(geom::damper({r.x + pair, y_yoke}, {r.x + pair, h.y_ground}, 4.5 * mm));
  add(geom::ground({18 * mm, h.y_ground}, {-18 * mm, h.y_ground}, 3.5 * mm));
  sc.shapes.push_back(stroke(std::move(paths), palette::hand, w));

  const double fs = z.text(12);
  sc.labels.push_back({{h.x_wall - 0.5 * span, r.y + pair + amp + z.len(6)}, "k_hx, b_hx", fs, Label::Align::Centre});
  sc.labels.push_back({{r.x - pair - amp - z.len(6), h.y_ground + 0.5 * span}, "k_hy, b_hy", fs, Label::Align::Right});
}

// Quartered circle: white disc, two opposite black quadrants turning with the receiver.
void add_marker(Scene& sc, std::string name, Vec2 c, double phi, const Sizes& z) {
  const double r = std::max(z.len(6.5), 3.5 * z.px);
  sc.markers.push_back({std::move(name), c, r});
  sc.shapes.push_back(fill({geom::circle(c, r)}, palette::marker_light));
  for (const double a0 : {-phi, -phi + std::numbers::pi}) {  // one shape each: convex, painted directly
    Path q = geom::arc(c, r, a0, a0 + 0.5 * std::numbers::pi, 10);
    q.insert(q.begin(), c);
    sc.shapes.push_back(fill({std::move(q)}, palette::outline));
  }
  sc.shapes.push_back(stroke({geom::circle(c, r)}, palette::outline, z.line(1.2), true));
}

// Axes (x rearward, y up) and a 20 mm scale bar in the bottom-left corner.
void add_axes(Scene& sc, const Sizes& z) {
  const Vec2 o{sc.view.x_min + z.len(36), sc.view.y_min + z.len(34)};
  const double len = z.len(46), head = z.len(8), w = z.line(1.4);
  sc.shapes.push_back(stroke({{o, {o.x + len, o.y}}, {o, {o.x, o.y + len}}}, palette::outline, w));
  sc.shapes.push_back(fill({{{o.x + len + head, o.y}, {o.x + len, o.y + 0.4 * head}, {o.x + len, o.y - 0.4 * head}},
                            {{o.x, o.y + len + head}, {o.x - 0.4 * head, o.y + len}, {o.x + 0.4 * head, o.y + len}}},
                           palette::outline));
  const double fs = z.text(13);
  sc.labels.push_back({{o.x + len + head + z.len(5), o.y - z.len(4)}, "x (rearward)", fs});
  sc.labels.push_back({{o.x - z.len(4), o.y + len + head + z.len(4)}, "y", fs});

  const double bar = 20 * mm, x0 = o.x + z.len(200), tick = z.len(5);
  sc.shapes.push_back(stroke({{{x0, o.y}, {x0 + bar, o.y}},
                              {{x0, o.y - tick}, {x0, o.y + tick}},
                              {{x0 + bar, o.y - tick}, {x0 + bar, o.y + tick}}},
                             palette::outline, w));
  sc.labels.push_back({{x0 + 0.5 * bar, o.y + tick + z.len(4)}, "20 mm", fs, Label::Align::Centre});
}

std::string format(const char* fmt, double v, std::string_view unit) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return std::string(buf) + " " + std::string(unit);
}

}  // namespace

std::vector<std::string> hud_lines(const Pose& p, double magnify, bool brief) {
  using units::Dim;
  auto shown = [](double si, Dim d) { return units::to_display(si, d); };
  auto sym = [](Dim d) { return units::display(d).symbol; };
  std::string phase = p.phase.empty() ? std::string(p.locked ? "locked" : "free") : p.phase;
  if (!p.phase.empty() && p.phase != "locked" && p.phase != "free")
    phase += p.locked ? " (slide locked)" : " (slide free)";
  std::vector<std::string> lines{
      "t = " + format("%.2f", shown(p.t, Dim::Time), sym(Dim::Time)),
      "phase: " + phase,
  };
  if (p.barrel) lines.push_back("lock: " + p.barrel->lock);
  if (!brief) {
    lines.push_back("phi = " + format("%.2f", shown(p.phi, Dim::Angle), sym(Dim::Angle)));
    std::string travel = "s = " + format("%.1f", shown(p.s, Dim::Length), sym(Dim::Length));
    if (p.barrel) travel += ", s_b = " + format("%.1f", shown(p.barrel->s_b, Dim::Length), sym(Dim::Length));
    lines.push_back(std::move(travel));
    if (p.barrel) lines.push_back("theta_b = " + format("%.2f", shown(p.barrel->theta, Dim::Angle), sym(Dim::Angle)));
    lines.push_back("F_h = " + format("%.0f", shown(p.F_h, Dim::Force), sym(Dim::Force)));
  }
  if (magnify != 1.0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "receiver motion x%g", magnify);
    lines.emplace_back(buf);
  }
  return lines;
}

Pose magnified(const Pose& pose, const Pose& initial, double magnify) {
  Pose out = pose;
  out.phi = initial.phi + magnify * (pose.phi - initial.phi);
  out.x_r = initial.x_r + magnify * (pose.x_r - initial.x_r);
  out.y_r = initial.y_r + magnify * (pose.y_r - initial.y_r);
  return out;
}

Vec2 muzzle_position(const Geometry& geometry, const Pose& pose) {
  return geom::Placement{{pose.x_r, pose.y_r}, pose.phi}(pistol::muzzle_local(geometry));
}

ViewBox view_box(const Geometry& geometry, const Pose& initial, const FrameOptions& options) {
  const geom::Placement at{{initial.x_r, initial.y_r}, initial.phi};
  std::vector<Vec2> pts = at(pistol::extent_local(geometry));
  const HandLayout h = hand_layout(geometry);
  pts.push_back({h.x_wall + 6 * mm, h.y_ground - 6 * mm});
  ViewBox box = geom::bounds(pts);
  // Room for the muzzle climb (front and top) and the HUD block (top right).
  box.x_min -= 35 * mm;
  box.y_max += 40 * mm;
  if (geometry.tilting_barrel) box.y_max += 14 * mm;  // the HUD's lock and theta_b lines
  box.y_min -= 8 * mm;
  // Grow the short side to the image aspect ratio, keeping the centre.
  const double aspect = static_cast<double>(std::max(options.width, 1)) / std::max(options.height, 1);
  const double cx = 0.5 * (box.x_min + box.x_max), cy = 0.5 * (box.y_min + box.y_max);
  double w = box.width(), hgt = box.height();
  if (w / hgt < aspect)
    w = hgt * aspect;
  else
    hgt = w / aspect;
  return {cx - 0.5 * w, cx + 0.5 * w, cy - 0.5 * hgt, cy + 0.5 * hgt};
}

Scene build_scene(const Geometry& geometry, const Pose& pose, const Pose& initial, const std::vector<Pose>& history,
                  const FrameOptions& options) {
  Scene sc;
  sc.width = options.width;
  sc.height = options.height;
  sc.view = view_box(geometry, initial, options);
  const Sizes z{sc.view.height() / std::max(options.height, 1), std::max(options.height, 1) / 720.0};
  const Pose p = magnified(pose, initial, options.magnify);

  add_grid(sc, z);
  if (options.ghost) add_ghost(sc, geometry, initial, z);
  sc.backdrop = sc.shapes.size();
  sc.muzzle = muzzle_position(geometry, p);
  if (options.trace) {
    Path trace;
    for (const Pose& h : history) trace.push_back(muzzle_position(geometry, magnified(h, initial, options.magnify)));
    trace.push_back(sc.muzzle);
    sc.shapes.push_back(stroke({std::move(trace)}, palette::trace, z.line(1.8)));
  }
  add_pistol(sc, geometry, p, z);
  add_hand(sc, geometry, p, z);

  const geom::Placement at{{p.x_r, p.y_r}, p.phi};
  add_marker(sc, "receiver", {p.x_r, p.y_r}, p.phi, z);
  const pistol::Outlines o = outlines_of(geometry, p);
  add_marker(sc, "slide", at(o.slide_centre), p.phi, z);
  if (o.tilting) add_marker(sc, "barrel", at(o.barrel_centre), p.phi + (p.barrel ? p.barrel->theta : 0.0), z);
  if (options.trace) sc.shapes.push_back(fill({geom::circle(sc.muzzle, z.len(3.5), 16)}, palette::trace));
  add_axes(sc, z);

  if (options.hud) {
    sc.hud = hud_lines(pose, options.magnify, /*brief=*/false);
    sc.hud_size_px = z.text(16);
  }
  return sc;
}

}  // namespace recoil::scene
