// What to draw for one animation frame, as pure geometry in world metres (no OpenGL, no
// Cairo): the render/gl stage only fills, strokes and labels what it is given
// (docs/architecture.md: a scene built without any graphics library, then drawn).
//
// Coordinates are docs/model.md's inertial frame: x rearward (towards the shooter, to the right
// of the picture), y up. The receiver frame is i2 = (cos phi, -sin phi), j2 = (sin phi,
// cos phi) at the receiver mass centre r_r; the slide mass centre is r_r + (b+s) i2 + a j2
// and the bore axis runs (a - c) above r_r along i2, the muzzle on the -x2 side.
//
// A locked-breech pistol (pistol.action = "short_recoil") also has a tilting barrel: its tilt
// centre K runs on the bore line at r_r + (d_b - l_p + s_b) i2 + (a - c) j2 and its axis is
// i_b = cos theta i2 - sin theta j2, theta > 0 dropping the breech end (docs/model.md, "The
// locked breech"). Without one the barrel is drawn fixed in the receiver, as in a blowback pistol.
#pragma once
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace recoil::scene {

/// The tilting barrel of a locked-breech pistol: where the model puts it (d_b, l_p, from the
/// configuration) and how long it is drawn.
struct TiltingBarrel {
  double d_b;                   ///< barrel mass centre behind the receiver mass centre along the bore, in battery (m)
  double l_p;                   ///< tilt centre K ahead of the barrel mass centre, on its axis (m)
  double length = 0.114;        ///< drawn barrel length, muzzle to breech (m): the Glock 17's published 114 mm
  double muzzle_ahead = 0.004;  ///< drawn muzzle ahead of K (m): K at the slide's front opening (docs/parameters.md)
};

/// Pistol geometry, from the configuration (SI).
struct Geometry {
  double a;                      ///< slide mass centre above the receiver mass centre (m)
  double b;                      ///< slide mass centre behind the receiver mass centre, signed (m); P-64 -0.015
  double c;                      ///< slide mass centre above the bore axis (m)
  double s_max;                  ///< slide travel limit (m); P-64 0.030
  double e_1;                    ///< backstop contact zone length (m); P-64 0.002
  double e_2;                    ///< front damper zone length (m); P-64 0.002
  double slide_length = 0.155;   ///< drawn slide length (m)
  double slide_height = 0.028;   ///< drawn slide height (m)
  double barrel_length = 0.084;  ///< drawn barrel length, from the muzzle rearward (m)
  /// pistol.action = "short_recoil": the barrel recoils and tilts (Pose::barrel); none: it is
  /// fixed in the receiver.
  std::optional<TiltingBarrel> tilting_barrel = std::nullopt;
};

/// The tilting barrel at one trajectory sample (SI).
struct BarrelPose {
  double s_b = 0.0;    ///< barrel travel relative to the receiver along i2, > 0 rearward (m)
  double theta = 0.0;  ///< barrel tilt relative to the receiver, > 0 drops the breech end (rad)
  std::string lock;    ///< lock state for the HUD, e.g. "locked", "unlocking", "unlocked"
};

/// One trajectory sample (SI).
struct Pose {
  double t;           ///< time (s)
  double phi;         ///< receiver rotation, > 0 muzzle up (rad)
  double x_r;         ///< receiver mass centre, rearward (m)
  double y_r;         ///< receiver mass centre, up (m)
  double s;           ///< slide travel relative to the receiver, > 0 rearward (m)
  bool locked;        ///< slide locked in battery
  std::string phase;  ///< phase name for the HUD, e.g. "free", "backstop"
  double F_h;         ///< horizontal hand load (N)
  double F_v;         ///< vertical hand load (N)
  double M_h;         ///< hand moment (N m)
  /// A locked-breech pistol's barrel; none under blowback.
  std::optional<BarrelPose> barrel = std::nullopt;
};

/// What a frame shows and its size.
struct FrameOptions {
  int width = 1280;      ///< pixels
  int height = 720;      ///< pixels
  double magnify = 1.0;  ///< scale of the receiver motion (x_r, y_r, phi) about the initial pose; never s
  bool ghost = true;     ///< draw the initial pose as a faint outline
  bool trace = true;     ///< draw the muzzle's past positions
  bool hud = true;       ///< time, phase, phi, s, F_h (and the magnification) as text
};

struct Vec2 {
  double x = 0.0;  ///< m
  double y = 0.0;  ///< m
  bool operator==(const Vec2&) const = default;
};

/// Colour, straight (not premultiplied) alpha, components 0..1.
struct Rgba {
  float r, g, b, a;
  bool operator==(const Rgba&) const = default;
};

/// Colours of the drawing; tests look for parts by these.
namespace palette {
inline constexpr Rgba background{1.0f, 1.0f, 1.0f, 1.0f};
inline constexpr Rgba grid{0.91f, 0.92f, 0.94f, 1.0f};
inline constexpr Rgba outline{0.08f, 0.08f, 0.09f, 1.0f};
inline constexpr Rgba frame{0.34f, 0.36f, 0.39f, 1.0f};
inline constexpr Rgba grip{0.20f, 0.17f, 0.15f, 1.0f};
inline constexpr Rgba slide{0.70f, 0.73f, 0.76f, 1.0f};
inline constexpr Rgba barrel{0.45f, 0.47f, 0.50f, 1.0f};
inline constexpr Rgba slide_interior{0.88f, 0.89f, 0.91f, 1.0f};  ///< a tilting barrel's cut-away in the slide
inline constexpr Rgba hidden{0.18f, 0.18f, 0.20f, 1.0f};
inline constexpr Rgba centre_line{0.35f, 0.35f, 0.40f, 1.0f};
inline constexpr Rgba spring{0.05f, 0.30f, 0.62f, 1.0f};
inline constexpr Rgba ghost{0.25f, 0.25f, 0.30f, 0.35f};
inline constexpr Rgba trace{0.82f, 0.12f, 0.10f, 1.0f};
inline constexpr Rgba hand{0.10f, 0.10f, 0.12f, 1.0f};
inline constexpr Rgba text{0.08f, 0.08f, 0.10f, 1.0f};
inline constexpr Rgba marker_light{1.0f, 1.0f, 1.0f, 1.0f};
}  // namespace palette

/// A filled region (even-odd over all rings, so a ring inside another is a hole) or a stroked
/// set of polylines (their union is painted once, so a translucent stroke has no dark joins).
struct Shape {
  enum class Kind { Fill, Stroke };
  Kind kind = Kind::Fill;
  std::vector<std::vector<Vec2>> paths;  ///< rings (Fill) or polylines (Stroke), world m
  Rgba color{0, 0, 0, 1};
  double width = 0.0;   ///< stroke width (m); round joins and caps
  bool closed = false;  ///< Stroke: close every polyline
  bool operator==(const Shape&) const = default;
};

/// Text placed at a world point.
struct Label {
  enum class Align { Left, Centre, Right };
  Vec2 at;           ///< anchor, world m (the text's baseline-left/centre/right)
  std::string text;  ///< UTF-8
  double size_px;    ///< font size, pixels of the frame the scene was built for
  Align align = Align::Left;
  Rgba color = palette::text;
};

/// A mass-centre marker (drawn as the usual quartered circle).
struct Marker {
  std::string name;  ///< "receiver", "slide" or (a tilting barrel) "barrel"
  Vec2 centre;       ///< world m
  double radius;     ///< m
};

/// The world rectangle mapped onto the whole image (same aspect ratio as the image).
struct ViewBox {
  double x_min, x_max, y_min, y_max;  ///< m
  double width() const { return x_max - x_min; }
  double height() const { return y_max - y_min; }
  bool operator==(const ViewBox&) const = default;
};

/// Everything one frame shows, in drawing order (later shapes cover earlier ones).
struct Scene {
  ViewBox view;
  int width = 0, height = 0;  ///< pixels the scene was built for
  Rgba background = palette::background;
  std::vector<Shape> shapes;
  /// The first `backdrop` shapes (grid, ghost) depend only on the geometry, the initial pose
  /// and the options, so they are the same in every frame of an animation: the renderer draws
  /// them once and starts each frame from a copy while they stay the same (render/gl).
  size_t backdrop = 0;
  std::vector<Label> labels;
  std::vector<std::string> hud;  ///< text block at the top right, one entry per line
  double hud_size_px = 16.0;     ///< font size of the HUD block (px)
  std::vector<Marker> markers;   ///< also drawn as shapes; listed here as data
  Vec2 muzzle;                   ///< muzzle position as drawn (world m)
};

/// The receiver motion scaled by `magnify` about `initial` (x_r, y_r, phi); s, t and the loads
/// are kept.
Pose magnified(const Pose& pose, const Pose& initial, double magnify);

/// Muzzle point (front end of the bore axis) of a pose, world m.
Vec2 muzzle_position(const Geometry& geometry, const Pose& pose);

/// The view box of an animation: depends on the geometry, the initial pose and the image
/// aspect only, never on the pose shown, so frames do not jump.
ViewBox view_box(const Geometry& geometry, const Pose& initial, const FrameOptions& options);

/// HUD text of a pose: time (ms), phase, and unless `brief` phi (deg), s (mm), F_h (N); plus
/// "receiver motion xM" whenever magnify != 1. A pose with a barrel adds its lock state and,
/// unless `brief`, s_b (mm) and theta_b (deg) after s. Display units from common/units.h.
std::vector<std::string> hud_lines(const Pose& pose, double magnify, bool brief);

/// Builds the scene of `pose`. `initial` is the ghost and the reference of the magnification;
/// `history` holds the poses shown before this one (for the muzzle trace, unmagnified).
Scene build_scene(const Geometry& geometry, const Pose& pose, const Pose& initial, const std::vector<Pose>& history,
                  const FrameOptions& options);

}  // namespace recoil::scene
