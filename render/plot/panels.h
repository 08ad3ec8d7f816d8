// Drawing pieces shared by the panel kinds (internal to render/plot). Sizes are in user
// units, which are points of a figure printed at its nominal size.
#pragma once
#include <cairo.h>

#include <array>
#include <string>
#include <vector>

#include "render/plot/draw.h"
#include "render/plot/palette.h"
#include "render/plot/spec.h"
#include "render/plot/text.h"
#include "render/plot/ticks.h"

namespace recoil::plot {

struct Rect {
  double x = 0, y = 0, w = 0, h = 0;
  double right() const { return x + w; }
  double bottom() const { return y + h; }
  bool intersects(const Rect& o) const { return x < o.right() && o.x < right() && y < o.bottom() && o.y < bottom(); }
};

/// Linear map from data (display units) to user space.
struct Scale {
  double d0, d1, p0, p1;
  double operator()(double v) const { return p0 + (v - d0) * (p1 - p0) / (d1 - d0); }
};

/// What every panel draws with; `layout`, when set, records where things went.
struct Canvas {
  cairo_t* cr;
  const Text& text;
  const SeriesColors& colors;
  Layout* layout = nullptr;
};

/// `r` (user units of c.cr) in device units.
LayoutBox device_box(const Canvas& c, const Rect& r);

// Layout constants (pt).
inline constexpr double kPad = 4.0;
inline constexpr double kTickLength = 3.0;
inline constexpr double kTickGap = 2.0;

void set_color(cairo_t* cr, Rgb c, double alpha = 1.0);
void set_grey(cairo_t* cr, double level, double alpha = 1.0);

/// Draws the panel title at the top left of `cell`; returns the height it takes (0 if none).
double draw_panel_title(const Canvas& c, const std::string& title, const Rect& cell);

/// Ticks for a horizontal axis of `width`, as many as fit without their labels touching.
Ticks fit_x_ticks(const Canvas& c, double lo, double hi, double width, bool expand);

/// Ticks for a vertical axis of `height`, about one per 36 pt.
Ticks fit_y_ticks(double lo, double hi, double height, bool expand);

/// Height of an x axis below a plot: tick marks, tick labels and, if any, the axis label.
double x_axis_height(const Canvas& c, bool has_label);

/// Light grid lines at the ticks across `plot`.
void draw_grid_x(const Canvas& c, const Ticks& t, const Scale& sx, const Rect& plot);
void draw_grid_y(const Canvas& c, const Ticks& t, const Scale& sy, const Rect& plot);

/// Tick marks and labels below `plot`, and the axis label (if not empty) under them.
void draw_x_axis(const Canvas& c, const Ticks& t, const Scale& sx, const Rect& plot, const std::string& label);

/// A colour ramp: colours at equally spaced stops, linear between them.
using Stops = std::array<Rgb, 5>;
/// ColorBrewer YlGnBu (low = light) for cells.
extern const Stops kSequentialStops;
/// ColorBrewer RdBu reversed (low = blue) for signed cells.
extern const Stops kDivergingStops;
/// Viridis up to 0.9 (dark at both ends, no light yellow) for lines on white.
extern const Stops kLineStops;

/// Colour at u in [0, 1] (clamped) on `stops`, as the colour bar's gradient shows it.
Rgb ramp(const Stops& stops, double u);

/// A vertical colour bar: the ramp from `ticks.lo` (bottom) to `ticks.hi`, its tick labels and
/// the rotated `label` on the right.
struct ColorBarLayout {
  Ticks ticks;
  std::string label;
  double bar_w = 9.0;
  double tick_w = 0.0;   ///< widest tick label
  double label_h = 0.0;  ///< height of the rotated label (0 when none)
  /// Width taken right of the data, the gap before the bar included.
  double zone_w() const { return 2 * kPad + bar_w + kTickLength + kTickGap + tick_w + kPad + label_h; }
};
ColorBarLayout lay_out_color_bar(const Canvas& c, double lo, double hi, double height, const std::string& label);
/// Draws the bar in `bar` (x, y, bar_w, h); returns the box taken by the bar and its labels.
Rect draw_color_bar(const Canvas& c, const ColorBarLayout& l, const Stops& stops, const Rect& bar);

/// Thin dark frame around `plot`.
void draw_frame(const Canvas& c, const Rect& plot);

/// A centred grey note (e.g. "no data") in `plot`.
void draw_note(const Canvas& c, const std::string& note, const Rect& plot);

/// Length of the line sample in a legend entry.
inline constexpr double kLegendSample = 18.0;

/// Series of an XY panel that appear in a legend: labelled, the first of each label.
std::vector<const Series*> legend_series(const XYPanel& p);

/// A legend sample of `s` (line, marker or both, in its colour) from x0 to x1 at height y.
void draw_legend_sample(const Canvas& c, const Series& s, double x0, double x1, double y);

/// `figure_legend`: the figure draws one legend for all panels, so the panel draws none.
void draw_xy_panel(const Canvas& c, const XYPanel& p, const Rect& cell, bool figure_legend);
void draw_heat_map(const Canvas& c, const HeatMapPanel& p, const Rect& cell);
void draw_bar_panel(const Canvas& c, const BarPanel& p, const Rect& cell);

}  // namespace recoil::plot
