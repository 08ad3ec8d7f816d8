// Heat map panel: coloured cells with their values, column and row labels, a colour bar.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "render/plot/panels.h"

namespace recoil::plot {
namespace {

using Stops = std::array<Rgb, 5>;

constexpr Rgb hex(unsigned v) { return {((v >> 16) & 0xFF) / 255.0, ((v >> 8) & 0xFF) / 255.0, (v & 0xFF) / 255.0}; }

// ColorBrewer YlGnBu and RdBu (reversed: low = blue), both colour-blind safe.
constexpr Stops kSequential{hex(0xFFFFCC), hex(0xA1DAB4), hex(0x41B6C4), hex(0x2C7FB8), hex(0x253494)};
constexpr Stops kDiverging{hex(0x0571B0), hex(0x92C5DE), hex(0xF7F7F7), hex(0xF4A582), hex(0xCA0020)};

// Colour at u in [0, 1], linear between equally spaced stops (as the bar's gradient is).
Rgb ramp(const Stops& stops, double u) {
  u = std::clamp(u, 0.0, 1.0) * (stops.size() - 1);
  const size_t i = std::min(static_cast<size_t>(u), stops.size() - 2);
  const double f = u - static_cast<double>(i);
  const Rgb a = stops[i], b = stops[i + 1];
  return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b)};
}

double luminance(Rgb c) { return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b; }

}  // namespace

void draw_heat_map(const Canvas& c, const HeatMapPanel& p, const Rect& cell) {
  const double scale = units::display(p.value_dim).scale;
  const size_t n_rows = p.rows.size(), n_cols = p.columns.size();
  auto value = [&](size_t r, size_t k) {
    return r < p.values.size() && k < p.values[r].size() ? p.values[r][k] * scale : NAN;
  };

  // Colour range: given, or from the data; symmetric around zero when diverging.
  Extent ev;
  for (size_t r = 0; r < n_rows; ++r)
    for (size_t k = 0; k < n_cols; ++k) ev.add(value(r, k));
  double lo = p.min ? *p.min * scale : ev.empty() ? 0.0 : ev.lo;
  double hi = p.max ? *p.max * scale : ev.empty() ? 1.0 : ev.hi;
  const bool diverging = p.scale == ColorScale::Diverging || (p.scale == ColorScale::Auto && lo < 0.0 && hi > 0.0);
  if (diverging && !p.min && !p.max) hi = std::max(std::abs(lo), std::abs(hi)), lo = -hi;
  const Stops& stops = diverging ? kDiverging : kSequential;

  Rect area = cell;
  const double title_h = draw_panel_title(c, p.title, cell);
  area.y += title_h;
  area.h -= title_h;
  if (n_rows == 0 || n_cols == 0) {
    draw_note(c, "no data", area);
    return;
  }

  // Colour bar on the right: bar, tick labels, rotated label.
  const std::string bar_label = p.value_name.empty() ? "" : units::label(p.value_name, p.value_dim);
  const double bar_w = 9.0;
  const Ticks bt = fit_y_ticks(lo, hi, std::min(area.h, 160.0), false);
  lo = bt.lo;  // a zero-width range has been widened
  hi = bt.hi;
  double tick_w = 0.0;
  for (const auto& l : bt.labels) tick_w = std::max(tick_w, c.text.measure(l, Font::Tick).w);
  const double label_h = bar_label.empty() ? 0.0 : c.text.measure(bar_label, Font::Label).h;
  const double bar_zone = 2 * kPad + bar_w + kTickLength + kTickGap + tick_w + kPad + label_h;

  // Row labels on the left, column labels (wrapped) on top.
  double row_w = 0.0;
  for (const auto& r : p.rows) row_w = std::max(row_w, c.text.measure(r, Font::Tick).w);
  row_w = std::min(row_w, 0.3 * area.w);
  Rect grid{area.x + row_w + kPad, area.y, area.w - row_w - kPad - bar_zone, area.h};
  const double col_w = grid.w / static_cast<double>(n_cols);
  double head_h = 0.0;
  for (const auto& k : p.columns) head_h = std::max(head_h, c.text.measure(k, Font::Tick, col_w - 2.0, Fit::Wrap).h);
  grid.y += head_h + kPad;
  grid.h -= head_h + kPad;
  if (grid.w < 10 || grid.h < 10) return;
  const double row_h = std::min(grid.h / static_cast<double>(n_rows), 30.0);
  grid.h = row_h * static_cast<double>(n_rows);

  set_grey(c.cr, 0.15);
  for (size_t k = 0; k < n_cols; ++k)
    c.text.draw(p.columns[k], Font::Tick, grid.x + (static_cast<double>(k) + 0.5) * col_w, grid.y - kPad, 0.5, 1.0, 0.0,
                col_w - 2.0, Fit::Wrap);
  for (size_t r = 0; r < n_rows; ++r)
    c.text.draw(p.rows[r], Font::Tick, grid.x - kPad, grid.y + (static_cast<double>(r) + 0.5) * row_h, 1.0, 0.5, 0.0,
                row_w, Fit::Ellipsize);

  // Cells: fill, value in a contrasting colour, white separators; NaN = light grey and a dash.
  for (size_t r = 0; r < n_rows; ++r)
    for (size_t k = 0; k < n_cols; ++k) {
      const double v = value(r, k);
      const Rect box{grid.x + static_cast<double>(k) * col_w, grid.y + static_cast<double>(r) * row_h, col_w, row_h};
      const bool known = std::isfinite(v);
      const Rgb fill = known ? ramp(stops, (v - lo) / (hi - lo)) : Rgb{0.93, 0.93, 0.93};
      cairo_rectangle(c.cr, box.x, box.y, box.w, box.h);
      set_color(c.cr, fill);
      cairo_fill_preserve(c.cr);
      cairo_set_source_rgb(c.cr, 1, 1, 1);
      cairo_set_line_width(c.cr, 1.0);
      cairo_stroke(c.cr);
      if (luminance(fill) < 0.45)
        cairo_set_source_rgb(c.cr, 1, 1, 1);
      else
        set_grey(c.cr, known ? 0.1 : 0.5);
      c.text.draw(known ? format_fixed(v, p.decimals) : "\u2013", Font::Cell, box.x + box.w / 2, box.y + box.h / 2, 0.5,
                  0.5, 0.0, box.w - 2.0, Fit::Ellipsize);
    }

  // Colour bar: the same stops as a gradient, low at the bottom.
  const Rect bar{grid.right() + 2 * kPad, grid.y, bar_w, std::max(grid.h, 40.0)};
  cairo_pattern_t* g = cairo_pattern_create_linear(0, bar.bottom(), 0, bar.y);
  for (size_t i = 0; i < stops.size(); ++i)
    cairo_pattern_add_color_stop_rgb(g, static_cast<double>(i) / (stops.size() - 1), stops[i].r, stops[i].g,
                                     stops[i].b);
  cairo_rectangle(c.cr, bar.x, bar.y, bar.w, bar.h);
  cairo_set_source(c.cr, g);
  cairo_fill(c.cr);
  cairo_pattern_destroy(g);
  draw_frame(c, bar);
  const Scale sb{lo, hi, bar.bottom(), bar.y};
  set_grey(c.cr, 0.35);
  cairo_set_line_width(c.cr, 0.6);
  for (double v : bt.values) {
    cairo_move_to(c.cr, bar.right(), sb(v));
    cairo_line_to(c.cr, bar.right() + kTickLength, sb(v));
  }
  cairo_stroke(c.cr);
  set_grey(c.cr, 0.15);
  double labels_w = 0.0;
  for (size_t i = 0; i < bt.values.size(); ++i)
    labels_w = std::max(
        labels_w,
        c.text.draw(bt.labels[i], Font::Tick, bar.right() + kTickLength + kTickGap, sb(bt.values[i]), 0.0, 0.5).w);
  if (!bar_label.empty())
    c.text.draw(bar_label, Font::Label, bar.right() + kTickLength + kTickGap + labels_w + kPad, bar.y + bar.h / 2, 0.5,
                0.0, std::numbers::pi / 2, bar.h + 40.0, Fit::Ellipsize);
}

}  // namespace recoil::plot
