// Heat map panel: coloured cells with their values, column and row labels, a colour bar.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "render/plot/panels.h"

namespace recoil::plot {
namespace {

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
  const Stops& stops = diverging ? kDivergingStops : kSequentialStops;

  Rect area = cell;
  const double title_h = draw_panel_title(c, p.title, cell);
  area.y += title_h;
  area.h -= title_h;
  if (n_rows == 0 || n_cols == 0) {
    draw_note(c, "no data", area);
    return;
  }

  // Colour bar on the right: bar, tick labels, rotated label.
  const ColorBarLayout bar_layout = lay_out_color_bar(
      c, lo, hi, std::min(area.h, 160.0), p.value_name.empty() ? "" : units::label(p.value_name, p.value_dim));
  lo = bar_layout.ticks.lo;  // a zero-width range has been widened
  hi = bar_layout.ticks.hi;
  const double bar_zone = bar_layout.zone_w();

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
  draw_color_bar(c, bar_layout, stops, {grid.right() + 2 * kPad, grid.y, bar_layout.bar_w, std::max(grid.h, 40.0)});
}

}  // namespace recoil::plot
