// Tornado chart: per row a low and a high bar from zero, a zero line, a value axis below.
#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "render/plot/panels.h"

namespace recoil::plot {
namespace {

constexpr int kLowColor = 0;   // palette blue
constexpr int kHighColor = 1;  // palette vermillion

}  // namespace

void draw_bar_panel(const Canvas& c, const BarPanel& p, const Rect& cell) {
  const double scale = units::display(p.value.dim).scale;
  const std::string value_label = p.value.name.empty() ? "" : units::label(p.value.name, p.value.dim);

  // Title, and the low/high swatches right-aligned on its line (below it if they do not fit).
  const double swatch = 7.0;
  const std::array<std::pair<const std::string*, int>, 2> keys{
      {{&p.high_label, kHighColor}, {&p.low_label, kLowColor}}};
  double keys_w = 0.0;
  for (const auto& [name, color] : keys)
    if (!name->empty()) keys_w += swatch + 3.0 + c.text.measure(*name, Font::Legend).w + 3 * kPad;
  const double keys_h = c.text.measure("Ag", Font::Legend).h;
  const double title_w = p.title.empty() ? 0.0 : c.text.measure(p.title, Font::PanelTitle).w;
  const bool own_line = !p.title.empty() && title_w + keys_w > cell.w;
  const double title_h = draw_panel_title(c, p.title, cell);
  const double keys_y = own_line ? cell.y + title_h + keys_h / 2 : cell.y + std::max(title_h - kPad, keys_h) / 2;
  double key_x = cell.right();
  for (const auto& [name, color] : keys) {
    if (name->empty()) continue;
    set_grey(c.cr, 0.15);
    key_x -= c.text.draw(*name, Font::Legend, key_x, keys_y, 1.0, 0.5).w + 3.0;
    cairo_rectangle(c.cr, key_x - swatch, keys_y - swatch / 2, swatch, swatch);
    set_color(c.cr, palette_color(color));
    cairo_fill(c.cr);
    key_x -= swatch + 3 * kPad;
  }
  const double top = own_line ? title_h + keys_h + kPad : std::max(title_h, keys_w > 0 ? keys_h + kPad : 0.0);
  Rect area = cell;
  area.y += top;
  area.h -= top + x_axis_height(c, !value_label.empty());
  if (p.rows.empty()) {
    draw_note(c, "no data", area);
    return;
  }

  // Row labels on the left; rows at most 24 pt high, the axis right under the last one.
  double label_w = 0.0;
  for (const auto& r : p.rows) label_w = std::max(label_w, c.text.measure(r.label, Font::Tick).w);
  label_w = std::min(label_w, 0.35 * area.w);
  const double n = static_cast<double>(p.rows.size());
  const double band = std::min(area.h / n, 24.0);
  const Rect plot{area.x + label_w + kPad, area.y, area.w - label_w - kPad - 8.0, band * n};
  if (plot.w < 10 || plot.h < 4) return;

  Extent ev;
  ev.add(0.0);
  for (const auto& r : p.rows) ev.add(r.low * scale), ev.add(r.high * scale);
  const bool fixed = p.value.min && p.value.max;
  const double lo = p.value.min ? *p.value.min * scale : ev.lo;
  const double hi = p.value.max ? *p.value.max * scale : ev.hi;
  const Ticks t = fit_x_ticks(c, lo, hi, plot.w, !fixed);
  const Scale sx{t.lo, t.hi, plot.x, plot.right()};
  draw_grid_x(c, t, sx, plot);

  // Bars: the longer one first so that a shorter one of the same sign stays visible.
  cairo_save(c.cr);
  cairo_rectangle(c.cr, plot.x, plot.y, plot.w, plot.h);
  cairo_clip(c.cr);
  const double x0 = sx(0.0);
  for (size_t i = 0; i < p.rows.size(); ++i) {
    const auto& r = p.rows[i];
    const double y = plot.y + static_cast<double>(i) * band + 0.2 * band;
    struct Bar {
      double v;
      int color;
    };
    Bar bars[2] = {{r.low * scale, kLowColor}, {r.high * scale, kHighColor}};
    if (std::abs(bars[0].v) < std::abs(bars[1].v)) std::swap(bars[0], bars[1]);
    for (const Bar& b : bars) {
      if (!std::isfinite(b.v)) continue;
      const double x1 = sx(b.v);
      cairo_rectangle(c.cr, std::min(x0, x1), y, std::abs(x1 - x0), 0.6 * band);
      set_color(c.cr, palette_color(b.color));
      cairo_fill(c.cr);
    }
  }
  cairo_restore(c.cr);

  // Zero line, row labels, frame, axis.
  set_grey(c.cr, 0.2);
  cairo_set_line_width(c.cr, 0.8);
  cairo_move_to(c.cr, x0, plot.y);
  cairo_line_to(c.cr, x0, plot.bottom());
  cairo_stroke(c.cr);
  set_grey(c.cr, 0.15);
  for (size_t i = 0; i < p.rows.size(); ++i)
    c.text.draw(p.rows[i].label, Font::Tick, plot.x - kPad, plot.y + (static_cast<double>(i) + 0.5) * band, 1.0, 0.5,
                0.0, label_w, Fit::Ellipsize);
  draw_frame(c, plot);
  draw_x_axis(c, t, sx, plot, value_label);
}

}  // namespace recoil::plot
