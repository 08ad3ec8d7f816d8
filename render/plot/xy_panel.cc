// Time-history panel: spans, grid, reference lines, series, event markers, callouts, legend.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

#include "render/plot/panels.h"

namespace recoil::plot {
namespace {

constexpr std::array<double, 2> kDash{4.0, 2.5};

bool finite(double v) { return std::isfinite(v); }

struct Point {
  double x, y;
};

// Series points in user space; a NaN point (a break in the line) stays NaN. Consecutive
// points within one `column` of x (user units) are reduced to their first, lowest, highest
// and last point, in order: the line looks the same and a 20000-point trace costs only what
// the plot can show.
std::vector<Point> to_user(const Series& s, double sx_scale, double sy_scale, const Scale& sx, const Scale& sy,
                           double column = 0.5) {
  const size_t n = std::min(s.x.size(), s.y.size());
  std::vector<Point> out;
  out.reserve(std::min<size_t>(n, 8192));
  struct Run {
    size_t first = 0, lo = 0, hi = 0, last = 0, count = 0;
    double col = NAN;
  } run;
  std::vector<Point> pts(n);
  auto flush = [&] {
    if (run.count == 0) return;
    std::array<size_t, 4> idx{run.first, run.lo, run.hi, run.last};
    std::sort(idx.begin(), idx.end());
    for (size_t k = 0; k < idx.size(); ++k)
      if (k == 0 || idx[k] != idx[k - 1]) out.push_back(pts[idx[k]]);
    run.count = 0;
  };
  for (size_t i = 0; i < n; ++i) {
    const double x = s.x[i] * sx_scale, y = s.y[i] * sy_scale;
    if (!finite(x) || !finite(y)) {
      flush();
      out.push_back({NAN, NAN});
      continue;
    }
    pts[i] = {sx(x), sy(y)};
    const double col = std::floor(pts[i].x / column);
    if (run.count == 0 || col != run.col) {
      flush();
      run = {i, i, i, i, 1, col};
      continue;
    }
    if (pts[i].y < pts[run.lo].y) run.lo = i;
    if (pts[i].y > pts[run.hi].y) run.hi = i;
    run.last = i;
    ++run.count;
  }
  flush();
  return out;
}

bool segment_hits(Point a, Point b, const Rect& r) {
  auto inside = [&](Point p) { return p.x >= r.x && p.x <= r.right() && p.y >= r.y && p.y <= r.bottom(); };
  if (inside(a) || inside(b)) return true;
  // Liang-Barsky: does the segment cross the rectangle?
  double t0 = 0.0, t1 = 1.0;
  const double dx = b.x - a.x, dy = b.y - a.y;
  const std::array<double, 4> p{-dx, dx, -dy, dy};
  const std::array<double, 4> q{a.x - r.x, r.right() - a.x, a.y - r.y, r.bottom() - a.y};
  for (size_t i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0.0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
    if (t0 > t1) return false;
  }
  return true;
}

void stroke_style(cairo_t* cr, const Series& s) {
  cairo_set_line_width(cr, s.line_width);
  if (s.dashed)
    cairo_set_dash(cr, kDash.data(), static_cast<int>(kDash.size()), 0.0);
  else
    cairo_set_dash(cr, nullptr, 0, 0.0);
}

double marker_radius(const Series& s) { return 1.2 + 0.5 * s.line_width; }

void draw_series(const Canvas& c, const Series& s, const std::vector<Point>& pts, Rgb color) {
  set_color(c.cr, color, std::clamp(s.alpha, 0.0, 1.0));
  if (s.style != SeriesStyle::Markers) {
    bool pen_down = false;
    for (const Point& q : pts) {
      if (!finite(q.x)) {
        pen_down = false;
        continue;
      }
      if (pen_down)
        cairo_line_to(c.cr, q.x, q.y);
      else
        cairo_move_to(c.cr, q.x, q.y);
      pen_down = true;
    }
    stroke_style(c.cr, s);
    cairo_stroke(c.cr);
    cairo_set_dash(c.cr, nullptr, 0, 0.0);
  }
  if (s.style != SeriesStyle::Line) {
    for (const Point& q : pts) {
      if (!finite(q.x)) continue;
      cairo_new_sub_path(c.cr);
      cairo_arc(c.cr, q.x, q.y, marker_radius(s), 0.0, 2 * std::numbers::pi);
    }
    cairo_fill(c.cr);
  }
}

struct Legend {
  std::vector<const Series*> entries;
  double w = 0, h = 0, row_h = 0;
};

Legend make_legend(const Canvas& c, const XYPanel& p) {
  Legend l;
  l.entries = legend_series(p);
  if (l.entries.empty()) return l;
  double text_w = 0.0;
  for (const Series* s : l.entries) {
    const TextSize t = c.text.measure(s->label, Font::Legend);
    text_w = std::max(text_w, t.w);
    l.row_h = std::max(l.row_h, t.h);
  }
  l.w = kPad + kLegendSample + kPad + text_w + kPad;
  l.h = kPad / 2 + l.row_h * static_cast<double>(l.entries.size()) + kPad / 2;
  return l;
}

void draw_legend(const Canvas& c, const Legend& l, const Rect& box) {
  cairo_rectangle(c.cr, box.x, box.y, l.w, l.h);
  cairo_set_source_rgba(c.cr, 1, 1, 1, 0.88);
  cairo_fill_preserve(c.cr);
  set_grey(c.cr, 0.8);
  cairo_set_line_width(c.cr, 0.5);
  cairo_stroke(c.cr);
  double mid = box.y + kPad / 2 + l.row_h / 2;
  for (const Series* s : l.entries) {
    draw_legend_sample(c, *s, box.x + kPad, box.x + kPad + kLegendSample, mid);
    set_grey(c.cr, 0.15);
    c.text.draw(s->label, Font::Legend, box.x + 2 * kPad + kLegendSample, mid, 0.0, 0.5);
    mid += l.row_h;
  }
}

// Legend boxes in the corners of `plot`: top right, top left, bottom right, bottom left.
std::array<Rect, 4> legend_corners(const Rect& plot, const Legend& l) {
  const double m = 4.0;
  const double left = plot.x + m, right = plot.right() - m - l.w;
  const double top = plot.y + m, bottom = plot.bottom() - m - l.h;
  return {{{right, top, l.w, l.h}, {left, top, l.w, l.h}, {right, bottom, l.w, l.h}, {left, bottom, l.w, l.h}}};
}

size_t segments_hitting(const std::vector<std::vector<Point>>& user, const Rect& r) {
  size_t hits = 0;
  for (const auto& pts : user)
    for (size_t i = 0; i < pts.size(); ++i) {
      const Point a = pts[i], b = i + 1 < pts.size() && finite(pts[i + 1].x) ? pts[i + 1] : a;
      if (finite(a.x) && segment_hits(a, b, r)) ++hits;
    }
  return hits;
}

struct SpanLabel {
  const Span* span;
  double a, b;  ///< visible span, user x
  double x, w;  ///< label box
  int row;      ///< 0 = next to the plot, 1 = above
  bool elide;   ///< cut to the span's width
};

// Span names centred on their span, in up to two rows; a name that fits in neither is cut
// to its span's width.
std::vector<SpanLabel> place_span_labels(const Canvas& c, const std::vector<Span>& spans, const Scale& sx, double scale,
                                         const Rect& plot) {
  std::vector<SpanLabel> out;
  for (const auto& s : spans) {
    const double a = std::clamp(sx(std::min(s.x0, s.x1) * scale), plot.x, plot.right());
    const double b = std::clamp(sx(std::max(s.x0, s.x1) * scale), plot.x, plot.right());
    if (s.label.empty() || !(b - a > 12.0)) continue;
    const double w = c.text.measure(s.label, Font::Note).w;
    const double x = std::clamp((a + b - w) / 2, plot.x, std::max(plot.x, plot.right() - w));
    out.push_back({&s, a, b, x, w, 0, false});
  }
  std::sort(out.begin(), out.end(), [](const SpanLabel& l, const SpanLabel& r) { return l.a < r.a; });
  std::array<double, 2> row_end{-1e300, -1e300};
  for (auto& l : out) {
    const double gap = 4.0;
    if (l.x >= row_end[0] + gap)
      l.row = 0;
    else if (l.x >= row_end[1] + gap)
      l.row = 1;
    else
      l.row = 0, l.elide = true, l.x = l.a + 1.0, l.w = l.b - l.a - 2.0;
    row_end[static_cast<size_t>(l.row)] = l.x + l.w;
  }
  return out;
}

struct EventLabel {
  const EventMarker* marker;
  double line;  ///< user x of the event line
  double x, w;  ///< label box
  int row;      ///< 0 = next to the plot frame, counting upwards
  bool elide;   ///< cut to w
};

// Event names in a strip of at most `max_rows` rows above the plot frame. Each name's leader
// runs from the name down to the frame, through the rows below it, and never through another
// name. A name sits centred on its line, or with its line at its left or right end. When no
// such placement exists, a name that finds no room is moved right of the names in the
// emptiest row, or cut, or (no room at all) left out (its line stays).

enum class Anchor { Centre, LineAtLeft, LineAtRight };

double anchored_x(const EventLabel& l, Anchor a, const Rect& plot) {
  constexpr double inset = 3.0;  // the line this far inside the name's box
  const double x = a == Anchor::Centre       ? l.line - l.w / 2
                   : a == Anchor::LineAtLeft ? l.line - inset
                                             : l.line - l.w + inset;
  return std::clamp(x, plot.x, std::max(plot.x, plot.right() - l.w));
}

// The horizontal extent of a name's leader (it starts at the line when the line is under the
// name, else at the name's centre), widened by a pixel each side.
std::pair<double, double> leader_extent(const EventLabel& l) {
  const double start = l.line >= l.x && l.line <= l.x + l.w ? l.line : l.x + l.w / 2;
  return {std::min(start, l.line) - 1.0, std::max(start, l.line) + 1.0};
}

// Can `l` go in its row next to the names already placed, without a box or a leader crossing?
bool fits(const EventLabel& l, const std::vector<EventLabel>& placed) {
  constexpr double gap = 4.0;
  const auto [lo, hi] = leader_extent(l);
  for (const auto& k : placed) {
    if (k.row == l.row && l.x < k.x + k.w + gap && k.x < l.x + l.w + gap) return false;
    if (k.row < l.row && lo < k.x + k.w && k.x < hi) return false;  // my leader through a name below
    const auto [klo, khi] = leader_extent(k);
    if (k.row > l.row && klo < l.x + l.w && l.x < khi) return false;  // its leader through me
  }
  return true;
}

// The placement of every name at an anchor in the fewest rows, then nearest to centred:
// a depth-first search over (row, anchor) for each name, left to right, pruned by the best
// found so far and stopped after a bounded number of steps (a panel has a handful of names).
struct Placement {
  std::vector<EventLabel> labels;
  double cost = std::numeric_limits<double>::infinity();  // rows used x 1e6 + summed distance from centred
};

void search_placement(const std::vector<EventLabel>& names, size_t i, std::vector<EventLabel>& placed, int rows,
                      double offset, const Rect& plot, int max_rows, Placement& best, int& budget) {
  if (--budget < 0) return;
  const double cost = rows * 1e6 + offset;
  if (cost >= best.cost) return;
  if (i == names.size()) {
    best = {placed, cost};
    return;
  }
  EventLabel l = names[i];
  const double centred = anchored_x(l, Anchor::Centre, plot);
  for (int r = 0; r < max_rows; ++r)
    for (Anchor a : {Anchor::Centre, Anchor::LineAtLeft, Anchor::LineAtRight}) {
      l.row = r;
      l.x = anchored_x(l, a, plot);
      if (!fits(l, placed)) continue;
      placed.push_back(l);
      search_placement(names, i + 1, placed, std::max(rows, r + 1), offset + std::abs(l.x - centred), plot, max_rows,
                       best, budget);
      placed.pop_back();
    }
}

// No placement of all names at their anchors: the older rule, left to right.
std::vector<EventLabel> place_crowded(std::vector<EventLabel> out, const Rect& plot, int max_rows) {
  constexpr double gap = 4.0, min_w = 14.0;
  std::vector<double> row_end(static_cast<size_t>(std::max(max_rows, 1)), -1e300);
  std::vector<EventLabel> kept;
  for (auto l : out) {
    size_t row = row_end.size();
    for (size_t r = 0; r < row_end.size(); ++r)
      if (l.x >= row_end[r] + gap) {
        row = r;
        break;
      }
    if (row == row_end.size()) {
      row = static_cast<size_t>(std::min_element(row_end.begin(), row_end.end()) - row_end.begin());
      l.x = row_end[row] + gap;
      if (l.x + l.w > plot.right()) {
        l.w = plot.right() - l.x;
        l.elide = true;
      }
      if (l.w < min_w) continue;
    }
    l.row = static_cast<int>(row);
    row_end[row] = l.x + l.w;
    kept.push_back(l);
  }
  return kept;
}

std::vector<EventLabel> place_event_labels(const Canvas& c, const std::vector<EventMarker>& markers, const Scale& sx,
                                           double scale, const Rect& plot, int max_rows) {
  std::vector<EventLabel> out;
  for (const auto& m : markers) {
    const double line = sx(m.x * scale);
    if (m.label.empty() || !(line >= plot.x && line <= plot.right())) continue;
    const double w = c.text.measure(m.label, Font::Note).w;
    EventLabel l{&m, line, 0.0, w, 0, false};
    l.x = anchored_x(l, Anchor::Centre, plot);
    out.push_back(l);
  }
  std::sort(out.begin(), out.end(), [](const EventLabel& a, const EventLabel& b) { return a.line < b.line; });
  max_rows = std::max(max_rows, 1);
  Placement best;
  std::vector<EventLabel> placed;
  int budget = 20000;
  search_placement(out, 0, placed, 0, 0.0, plot, max_rows, best, budget);
  return std::isfinite(best.cost) ? best.labels : place_crowded(out, plot, max_rows);
}

int rows_used(const std::vector<EventLabel>& labels) {
  int rows = 0;
  for (const auto& l : labels) rows = std::max(rows, l.row + 1);
  return rows;
}

// White, slightly transparent box behind an annotation so it reads over grid and data.
void text_backdrop(cairo_t* cr, const Rect& r) {
  cairo_rectangle(cr, r.x - 1, r.y - 0.5, r.w + 2, r.h + 1);
  cairo_set_source_rgba(cr, 1, 1, 1, 0.8);
  cairo_fill(cr);
}

// The axes of a panel: display units and labels.
struct Axes {
  const units::Display& ux;
  const units::Display& uy;
  std::string x_label, y_label;
};

Axes axes_of(const XYPanel& p) {
  return {units::display(p.x.dim), units::display(p.y.dim), p.x.name.empty() ? "" : units::label(p.x.name, p.x.dim),
          p.y.name.empty() ? "" : units::label(p.y.name, p.y.dim)};
}

// The data ranges in display units: the x range final, the y range before it is widened to its ticks.
struct DataRange {
  bool has_data = false;
  double x_lo = 0.0, x_hi = 1.0, y_lo = 0.0, y_hi = 1.0;
};

// Series, plus reference lines on y; markers and spans set the x range only when there is no data.
DataRange data_range(const XYPanel& p, const Axes& a) {
  const units::Display &ux = a.ux, &uy = a.uy;
  Extent ex, ey;
  for (const auto& s : p.series) {
    const size_t n = std::min(s.x.size(), s.y.size());
    for (size_t i = 0; i < n; ++i) {
      if (!finite(s.x[i]) || !finite(s.y[i])) continue;
      if ((p.x.min && s.x[i] < *p.x.min) || (p.x.max && s.x[i] > *p.x.max)) continue;  // not shown
      ex.add(s.x[i] * ux.scale);
      ey.add(s.y[i] * uy.scale);
    }
  }
  DataRange d;
  d.has_data = !ex.empty();
  for (const auto& r : p.ref_lines) ey.add(r.y * uy.scale);
  if (!d.has_data) {
    for (const auto& m : p.markers) ex.add(m.x * ux.scale);
    for (const auto& s : p.spans) ex.add(s.x0 * ux.scale), ex.add(s.x1 * ux.scale);
  }
  const Ticks x_range = make_ticks(p.x.min      ? *p.x.min * ux.scale
                                   : ex.empty() ? 0.0
                                                : ex.lo,
                                   p.x.max      ? *p.x.max * ux.scale
                                   : ex.empty() ? 1.0
                                                : ex.hi,
                                   2,
                                   false);  // kept as is, only a zero-width range is widened
  d.x_lo = x_range.lo, d.x_hi = x_range.hi;
  d.y_lo = p.y.min ? *p.y.min * uy.scale : ey.empty() ? 0.0 : ey.lo;
  d.y_hi = p.y.max ? *p.y.max * uy.scale : ey.empty() ? 1.0 : ey.hi;
  return d;
}

// Where a panel's parts go, worked out (title aside) before anything is drawn.
struct XYLayout {
  Rect plot;
  double name_row_h = 0.0;     ///< one row of span or event names
  int event_rows = 0;          ///< rows of the event strip above the plot
  double event_strip_h = 0.0;  ///< its height
  Ticks yt, xt;
  std::optional<ColorBarLayout> bar;
  double right_edge = 0.0;  ///< of the plot, legend and colour bar
  Legend legend;
  LegendPlace place = LegendPlace::None;
  size_t corner = 0;  ///< of an inside legend, see legend_corners
  std::vector<SpanLabel> span_names;
  Scale sx{}, sy{};
  std::vector<std::vector<Point>> user;  ///< each series in user space
};

// Vertical layout, first estimate: title (drawn), one row of span names, the event strip,
// plot, x axis. The strip has as many rows (up to 3) as the names need on a first estimate of
// the plot width; the final placement keeps to that number.
void lay_out_rows(const Canvas& c, const XYPanel& p, const Rect& cell, const Axes& a, const DataRange& d, XYLayout& g) {
  const double title_h = draw_panel_title(c, p.title, cell);
  g.name_row_h = c.text.measure("Ag", Font::Note).h + 1.0;
  const bool span_names = std::any_of(p.spans.begin(), p.spans.end(), [](const Span& s) { return !s.label.empty(); });
  g.plot = cell;
  g.plot.y += title_h + (span_names ? g.name_row_h + 1.0 : 0.0);
  constexpr int kMaxEventRows = 3;
  const Rect guess{cell.x + 40.0, 0.0, std::max(10.0, cell.w - 48.0), 0.0};
  g.event_rows = rows_used(
      place_event_labels(c, p.markers, {d.x_lo, d.x_hi, guess.x, guess.right()}, a.ux.scale, guess, kMaxEventRows));
  g.event_strip_h = g.event_rows > 0 ? g.event_rows * g.name_row_h + 2.0 : 0.0;
  g.plot.y += g.event_strip_h;
  g.plot.h = cell.bottom() - x_axis_height(c, !a.x_label.empty()) - g.plot.y;
}

// The y ticks (the range widened to its outer ticks unless both limits are fixed), then the
// horizontal layout: y label, y tick labels, plot, a colour bar's zone at the right.
void lay_out_columns(const Canvas& c, const XYPanel& p, const Rect& cell, const Axes& a, const DataRange& d,
                     XYLayout& g) {
  g.yt = fit_y_ticks(d.y_lo, d.y_hi, g.plot.h, !(p.y.min && p.y.max));
  double tick_w = 0.0;
  for (const auto& l : g.yt.labels) tick_w = std::max(tick_w, c.text.measure(l, Font::Tick).w);
  const double y_label_w = a.y_label.empty() ? 0.0 : c.text.measure(a.y_label, Font::Label).h + kPad;
  g.plot.x += y_label_w + tick_w + kTickGap + kTickLength;
  if (p.color_bar) {
    const units::Display& ub = units::display(p.color_bar->dim);
    Extent ev;
    for (const auto& s : p.series)
      if (s.value) ev.add(*s.value * ub.scale);
    const double lo = p.color_bar->min ? *p.color_bar->min * ub.scale : ev.empty() ? 0.0 : ev.lo;
    const double hi = p.color_bar->max ? *p.color_bar->max * ub.scale : ev.empty() ? 1.0 : ev.hi;
    g.bar = lay_out_color_bar(c, lo, hi, std::min(g.plot.h, 160.0),
                              p.color_bar->name.empty() ? "" : units::label(p.color_bar->name, p.color_bar->dim));
  }
  g.right_edge = g.bar ? cell.right() - g.bar->zone_w() : cell.right() - 8.0;
  g.plot.w = g.right_edge - g.plot.x;
}

// The series in user space on the current plot rectangle.
void map_series(const XYPanel& p, const Axes& a, const DataRange& d, XYLayout& g) {
  const Scale sx{d.x_lo, d.x_hi, g.plot.x, g.plot.right()};
  const Scale sy{g.yt.lo, g.yt.hi, g.plot.bottom(), g.plot.y};
  g.user.resize(p.series.size());
  for (size_t i = 0; i < p.series.size(); ++i) g.user[i] = to_user(p.series[i], a.ux.scale, a.uy.scale, sx, sy);
}

// Legend: inside, in the corner crossed by no data; outside top right when all are crowded
// (the plot narrows for it).
void place_legend(const Canvas& c, const XYPanel& p, bool figure_legend, const Axes& a, const DataRange& d,
                  XYLayout& g) {
  g.legend = make_legend(c, p);
  g.place = g.legend.entries.empty() || figure_legend ? LegendPlace::None : p.legend;
  if (g.place == LegendPlace::Auto || g.place == LegendPlace::Inside) {
    map_series(p, a, d, g);
    const auto corners = legend_corners(g.plot, g.legend);
    size_t best_hits = SIZE_MAX;
    for (size_t k = 0; k < corners.size(); ++k)
      if (const size_t hits = segments_hitting(g.user, corners[k]); hits < best_hits) g.corner = k, best_hits = hits;
    const bool fits = g.legend.w < 0.6 * g.plot.w && g.legend.h < 0.5 * g.plot.h;
    if (g.place == LegendPlace::Auto) g.place = best_hits == 0 && fits ? LegendPlace::Inside : LegendPlace::Outside;
  }
  if (g.place == LegendPlace::Outside) g.plot.w = g.right_edge - g.legend.w - 2 * kPad - g.plot.x;
}

// Span names in one or two rows above the plot (the plot gives up a row when two are used);
// then the final scales, the series on them and the x ticks.
void finish_layout(const Canvas& c, const XYPanel& p, const Axes& a, const DataRange& d, XYLayout& g) {
  g.sx = {d.x_lo, d.x_hi, g.plot.x, g.plot.right()};
  g.span_names = place_span_labels(c, p.spans, g.sx, a.ux.scale, g.plot);
  if (std::any_of(g.span_names.begin(), g.span_names.end(), [](const SpanLabel& l) { return l.row == 1; })) {
    g.plot.y += g.name_row_h;
    g.plot.h -= g.name_row_h;
  }
  g.sy = {g.yt.lo, g.yt.hi, g.plot.bottom(), g.plot.y};
  map_series(p, a, d, g);
  g.xt = fit_x_ticks(c, d.x_lo, d.x_hi, g.plot.w, false);
}

// Every name drawn and every event leader, for the layout record.
struct DrawnLeader {
  Point from, to;
  Rect name;
};
struct Drawn {
  std::vector<Rect> labels;
  std::vector<DrawnLeader> leaders;
};

// Spans: light fills (alternating greys unless coloured) and their names.
void draw_spans(const Canvas& c, const XYPanel& p, const Axes& a, const XYLayout& g, Drawn& drawn) {
  const Rect& plot = g.plot;
  int grey_turn = 0;
  for (const auto& s : p.spans) {
    const double lo = std::clamp(g.sx(std::min(s.x0, s.x1) * a.ux.scale), plot.x, plot.right());
    const double hi = std::clamp(g.sx(std::max(s.x0, s.x1) * a.ux.scale), plot.x, plot.right());
    if (!(hi > lo)) continue;
    cairo_rectangle(c.cr, lo, plot.y, hi - lo, plot.h);
    if (s.color >= 0)
      set_color(c.cr, palette_color(s.color), 0.13);
    else
      set_grey(c.cr, grey_turn++ % 2 ? 0.955 : 0.915);
    cairo_fill(c.cr);
  }
  set_grey(c.cr, 0.35);
  for (const auto& l : g.span_names) {
    const double base = plot.y - 1.0 - g.event_strip_h - l.row * g.name_row_h;
    c.text.draw(l.span->label, Font::Note, l.x, base, 0.0, 1.0, 0.0, l.elide ? l.w : -1.0,
                l.elide ? Fit::Ellipsize : Fit::None);
    drawn.labels.push_back({l.x, base - g.name_row_h + 1.0, l.w, g.name_row_h - 1.0});
  }
}

// Event names in their strip, with a leader down to the frame where the line starts.
void draw_event_names(const Canvas& c, const XYPanel& p, const Axes& a, const XYLayout& g, Drawn& drawn) {
  const Rect& plot = g.plot;
  const auto events = place_event_labels(c, p.markers, g.sx, a.ux.scale, plot, std::max(g.event_rows, 1));
  for (const auto& l : events) {
    const double base = plot.y - 2.0 - l.row * g.name_row_h;
    set_grey(c.cr, 0.55);
    cairo_set_line_width(c.cr, 0.5);
    const double centre = l.x + l.w / 2;
    const double foot = std::clamp(l.line, l.x, l.x + l.w);
    const Point from{foot == l.line ? l.line : centre, base}, to{l.line, plot.y};
    cairo_move_to(c.cr, from.x, from.y);
    cairo_line_to(c.cr, to.x, to.y);
    cairo_stroke(c.cr);
    set_grey(c.cr, 0.2);
    c.text.draw(l.marker->label, Font::Note, l.x, base, 0.0, 1.0, 0.0, l.elide ? l.w : -1.0,
                l.elide ? Fit::Ellipsize : Fit::None);
    drawn.labels.push_back({l.x, base - g.name_row_h + 1.0, l.w, g.name_row_h - 1.0});
    drawn.leaders.push_back({from, to, drawn.labels.back()});
  }
}

using RefName = std::pair<const RefLine*, Rect>;

// Reference lines; each name's box above its line at the right end, else below it, else at
// the left end: the first that covers no data and no inside legend (the right end above when
// all do; below the line at the very top). The names are drawn last (draw_ref_names).
std::vector<RefName> draw_ref_lines(const Canvas& c, const XYPanel& p, const Axes& a, const XYLayout& g) {
  const Rect& plot = g.plot;
  const bool legend_inside = g.place == LegendPlace::Inside;
  const Rect legend = legend_inside ? legend_corners(plot, g.legend)[g.corner] : Rect{};
  std::vector<RefName> ref_names;
  for (const auto& r : p.ref_lines) {
    const double y = g.sy(r.y * a.uy.scale);
    set_grey(c.cr, 0.25);
    cairo_set_line_width(c.cr, 0.8);
    cairo_set_dash(c.cr, kDash.data(), 2, 0.0);
    cairo_move_to(c.cr, plot.x, y);
    cairo_line_to(c.cr, plot.right(), y);
    cairo_stroke(c.cr);
    cairo_set_dash(c.cr, nullptr, 0, 0.0);
    if (r.label.empty()) continue;
    const TextSize t = c.text.measure(r.label, Font::Note);
    const double xr = plot.right() - 3.0 - t.w, xl = plot.x + 3.0;
    const Rect tries[] = {
        {xr, y - 1.0 - t.h, t.w, t.h}, {xr, y + 1.5, t.w, t.h}, {xl, y - 1.0 - t.h, t.w, t.h}, {xl, y + 1.5, t.w, t.h}};
    Rect box = tries[0];
    for (const Rect& b : tries)
      if (b.y >= plot.y && b.bottom() <= plot.bottom() && segments_hitting(g.user, b) == 0 &&
          !(legend_inside && legend.intersects(b))) {
        box = b;
        break;
      }
    if (box.y < plot.y + 1.0) box.y = y + 1.5;
    ref_names.emplace_back(&r, box);
  }
  return ref_names;
}

// The series (those on the colour bar take their colour from it, clamped to its ends), then
// the event markers: thin lines across the plot (their names are in the strip above it).
void draw_data(const Canvas& c, const XYPanel& p, const Axes& a, const XYLayout& g) {
  auto color_of = [&](const Series& s) {
    if (!g.bar || !s.value) return palette_color(c.colors.index(s));
    const double v = *s.value * units::display(p.color_bar->dim).scale;
    return ramp(kLineStops, (v - g.bar->ticks.lo) / (g.bar->ticks.hi - g.bar->ticks.lo));
  };
  for (size_t i = 0; i < p.series.size(); ++i) draw_series(c, p.series[i], g.user[i], color_of(p.series[i]));
  for (const auto& m : p.markers) {
    const double x = g.sx(m.x * a.ux.scale);
    if (!(x >= g.plot.x && x <= g.plot.right())) continue;
    set_grey(c.cr, 0.3);
    cairo_set_line_width(c.cr, 0.6);
    cairo_move_to(c.cr, x, g.plot.y);
    cairo_line_to(c.cr, x, g.plot.bottom());
    cairo_stroke(c.cr);
  }
}

// Callouts: a dot and its value beside it, on the side that covers no data and no other name
// (`taken`: the reference names' boxes, then each callout's).
void draw_callouts(const Canvas& c, const XYPanel& p, const Axes& a, const XYLayout& g, std::vector<Rect> taken,
                   Drawn& drawn) {
  const Rect& plot = g.plot;
  for (const auto& k : p.callouts) {
    const double x = g.sx(k.x * a.ux.scale), y = g.sy(k.y * a.uy.scale);
    if (!finite(x) || !finite(y)) continue;
    set_grey(c.cr, 0.1);
    cairo_new_sub_path(c.cr);
    cairo_arc(c.cr, x, y, 2.2, 0.0, 2 * std::numbers::pi);
    cairo_fill(c.cr);
    if (k.label.empty()) continue;
    const TextSize t = c.text.measure(k.label, Font::Note);
    const double d = 4.0;
    const Rect tries[] = {{x + d, y - d - t.h, t.w, t.h},
                          {x - d - t.w, y - d - t.h, t.w, t.h},
                          {x + d, y + d, t.w, t.h},
                          {x - d - t.w, y + d, t.w, t.h},
                          {x + d, y - t.h / 2, t.w, t.h},
                          {x - d - t.w, y - t.h / 2, t.w, t.h},
                          {x - t.w / 2, y - 2 * d - t.h, t.w, t.h},
                          {x - t.w / 2, y + 2 * d, t.w, t.h}};
    const Rect* best = nullptr;
    size_t best_hits = SIZE_MAX;
    for (const Rect& b : tries) {
      if (b.x < plot.x || b.right() > plot.right() || b.y < plot.y || b.bottom() > plot.bottom()) continue;
      if (std::any_of(taken.begin(), taken.end(), [&](const Rect& o) { return o.intersects(b); })) continue;
      const size_t hits = segments_hitting(g.user, b);
      if (hits < best_hits) best = &b, best_hits = hits;
      if (hits == 0) break;
    }
    if (!best) continue;
    taken.push_back(*best);
    text_backdrop(c.cr, *best);
    set_grey(c.cr, 0.1);
    c.text.draw(k.label, Font::Note, best->x, best->y, 0.0, 0.0);
    drawn.labels.push_back(*best);
  }
}

void draw_ref_names(const Canvas& c, const std::vector<RefName>& ref_names, Drawn& drawn) {
  for (const auto& [r, box] : ref_names) {
    text_backdrop(c.cr, box);
    set_grey(c.cr, 0.2);
    c.text.draw(r->label, Font::Note, box.x, box.y, 0.0, 0.0);
    drawn.labels.push_back(box);
  }
}

// Grid, then the data, reference and event lines, callouts and names, clipped to the plot;
// then its frame.
void draw_plot_area(const Canvas& c, const XYPanel& p, const Axes& a, const DataRange& d, const XYLayout& g,
                    Drawn& drawn) {
  draw_grid_x(c, g.xt, g.sx, g.plot);
  draw_grid_y(c, g.yt, g.sy, g.plot);
  cairo_save(c.cr);
  cairo_rectangle(c.cr, g.plot.x, g.plot.y, g.plot.w, g.plot.h);
  cairo_clip(c.cr);
  const auto ref_names = draw_ref_lines(c, p, a, g);
  std::vector<Rect> taken;  // annotation boxes already placed
  for (const auto& [r, box] : ref_names) taken.push_back(box);
  draw_data(c, p, a, g);
  draw_callouts(c, p, a, g, std::move(taken), drawn);
  draw_ref_names(c, ref_names, drawn);
  cairo_restore(c.cr);
  draw_frame(c, g.plot);
  if (!d.has_data) draw_note(c, "no data", g.plot);
}

// Axes: y tick labels right-aligned at the left edge, rotated y label, x axis below.
void draw_axes(const Canvas& c, const Rect& cell, const Axes& a, const XYLayout& g) {
  const Rect& plot = g.plot;
  set_grey(c.cr, 0.35);
  cairo_set_line_width(c.cr, 0.6);
  for (double v : g.yt.values) {
    cairo_move_to(c.cr, plot.x - kTickLength, g.sy(v));
    cairo_line_to(c.cr, plot.x, g.sy(v));
  }
  cairo_stroke(c.cr);
  set_grey(c.cr, 0.15);
  for (size_t i = 0; i < g.yt.values.size(); ++i)
    c.text.draw(g.yt.labels[i], Font::Tick, plot.x - kTickLength - kTickGap, g.sy(g.yt.values[i]), 1.0, 0.5);
  if (!a.y_label.empty())
    c.text.draw(a.y_label, Font::Label, cell.x, plot.y + plot.h / 2, 0.5, 0.0, std::numbers::pi / 2, plot.h,
                Fit::Ellipsize);
  draw_x_axis(c, g.xt, g.sx, plot, a.x_label);
}

// The colour bar and the legend, where the layout put them; their boxes (empty when not drawn).
struct KeyBoxes {
  Rect bar, legend;
};
KeyBoxes draw_keys(const Canvas& c, const XYLayout& g) {
  KeyBoxes k;
  if (g.bar) k.bar = draw_color_bar(c, *g.bar, kLineStops, {g.right_edge + 2 * kPad, g.plot.y, g.bar->bar_w, g.plot.h});
  if (g.place == LegendPlace::Inside)
    draw_legend(c, g.legend, k.legend = legend_corners(g.plot, g.legend)[g.corner]);
  else if (g.place == LegendPlace::Outside)
    draw_legend(c, g.legend, k.legend = {g.plot.right() + 2 * kPad, g.plot.y, g.legend.w, g.legend.h});
  return k;
}

// The layout record of the panel, in device space: plot, names, leaders, legend, colour bar, polylines.
void record_layout(const Canvas& c, const XYLayout& g, const Drawn& drawn, const KeyBoxes& keys) {
  Layout::Panel rec;
  rec.plot = device_box(c, g.plot);
  for (const Rect& r : drawn.labels) rec.labels.push_back(device_box(c, r));
  auto device_point = [&](Point q) {
    cairo_user_to_device(c.cr, &q.x, &q.y);
    return std::pair{q.x, q.y};
  };
  for (const auto& l : drawn.leaders)
    rec.leaders.push_back({device_point(l.from), device_point(l.to), device_box(c, l.name)});
  if (g.place == LegendPlace::Inside || g.place == LegendPlace::Outside)
    rec.legends.push_back(device_box(c, keys.legend));
  if (g.bar) rec.color_bars.push_back(device_box(c, keys.bar));
  for (const auto& pts : g.user) {
    auto& line = rec.polylines.emplace_back();
    for (const Point& q : pts) {
      double x = q.x, y = q.y;
      if (finite(x)) cairo_user_to_device(c.cr, &x, &y);
      line.emplace_back(x, y);
    }
  }
  c.layout->panels.push_back(std::move(rec));
}

}  // namespace

std::vector<const Series*> legend_series(const XYPanel& p) {
  std::vector<const Series*> out;
  for (const auto& s : p.series)
    if (!s.label.empty() && !(p.color_bar && s.value) &&
        std::none_of(out.begin(), out.end(), [&](const Series* o) { return o->label == s.label; }))
      out.push_back(&s);
  return out;
}

void draw_legend_sample(const Canvas& c, const Series& s, double x0, double x1, double y) {
  set_color(c.cr, palette_color(c.colors.index(s)));
  if (s.style != SeriesStyle::Markers) {
    cairo_move_to(c.cr, x0, y);
    cairo_line_to(c.cr, x1, y);
    stroke_style(c.cr, s);
    cairo_stroke(c.cr);
    cairo_set_dash(c.cr, nullptr, 0, 0.0);
  }
  if (s.style != SeriesStyle::Line) {
    cairo_arc(c.cr, (x0 + x1) / 2, y, marker_radius(s), 0.0, 2 * std::numbers::pi);
    cairo_fill(c.cr);
  }
}

void draw_xy_panel(const Canvas& c, const XYPanel& p, const Rect& cell, bool figure_legend) {
  // The layout first (the title drawn on the way), then the parts from the back to the front.
  const Axes a = axes_of(p);
  const DataRange d = data_range(p, a);
  XYLayout g;
  lay_out_rows(c, p, cell, a, d, g);
  if (g.plot.h < 10) return;
  lay_out_columns(c, p, cell, a, d, g);
  place_legend(c, p, figure_legend, a, d, g);
  if (g.plot.w < 10) return;
  finish_layout(c, p, a, d, g);

  Drawn drawn;
  draw_spans(c, p, a, g, drawn);
  draw_event_names(c, p, a, g, drawn);
  draw_plot_area(c, p, a, d, g, drawn);
  draw_axes(c, cell, a, g);
  const KeyBoxes keys = draw_keys(c, g);
  if (c.layout) record_layout(c, g, drawn, keys);
}

}  // namespace recoil::plot
