#include "render/plot/draw.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "render/plot/panels.h"

namespace recoil::plot {

void set_color(cairo_t* cr, Rgb c, double alpha) { cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha); }

void set_grey(cairo_t* cr, double level, double alpha) { cairo_set_source_rgba(cr, level, level, level, alpha); }

double draw_panel_title(const Canvas& c, const std::string& title, const Rect& cell) {
  if (title.empty()) return 0.0;
  set_grey(c.cr, 0.1);
  const TextSize s = c.text.draw(title, Font::PanelTitle, cell.x, cell.y, 0.0, 0.0, 0.0, cell.w, Fit::Ellipsize);
  return s.h + kPad;
}

Ticks fit_x_ticks(const Canvas& c, double lo, double hi, double width, bool expand) {
  // Start from one tick per ~50 pt and thin out until the widest label has room.
  for (int target = std::max(2, static_cast<int>(std::lround(width / 50.0)));; --target) {
    Ticks t = make_ticks(lo, hi, target, expand);
    double widest = 0.0;
    for (const auto& l : t.labels) widest = std::max(widest, c.text.measure(l, Font::Tick).w);
    const double spacing = width * t.step / std::max(t.hi - t.lo, 1e-300);
    if (spacing >= widest + 6.0 || target <= 2) return t;
  }
}

Ticks fit_y_ticks(double lo, double hi, double height, bool expand) {
  return make_ticks(lo, hi, std::clamp(static_cast<int>(height / 36.0), 2, 8), expand);
}

double x_axis_height(const Canvas& c, bool has_label) {
  double h = kTickLength + kTickGap + c.text.measure("0", Font::Tick).h;
  if (has_label) h += kTickGap + c.text.measure("t", Font::Label).h;
  return h;
}

void draw_grid_x(const Canvas& c, const Ticks& t, const Scale& sx, const Rect& plot) {
  set_grey(c.cr, 0.88);
  cairo_set_line_width(c.cr, 0.4);
  for (double v : t.values) {
    const double x = sx(v);
    cairo_move_to(c.cr, x, plot.y);
    cairo_line_to(c.cr, x, plot.bottom());
  }
  cairo_stroke(c.cr);
}

void draw_grid_y(const Canvas& c, const Ticks& t, const Scale& sy, const Rect& plot) {
  set_grey(c.cr, 0.88);
  cairo_set_line_width(c.cr, 0.4);
  for (double v : t.values) {
    const double y = sy(v);
    cairo_move_to(c.cr, plot.x, y);
    cairo_line_to(c.cr, plot.right(), y);
  }
  cairo_stroke(c.cr);
}

void draw_x_axis(const Canvas& c, const Ticks& t, const Scale& sx, const Rect& plot, const std::string& label) {
  set_grey(c.cr, 0.35);
  cairo_set_line_width(c.cr, 0.6);
  for (double v : t.values) {
    cairo_move_to(c.cr, sx(v), plot.bottom());
    cairo_line_to(c.cr, sx(v), plot.bottom() + kTickLength);
  }
  cairo_stroke(c.cr);
  set_grey(c.cr, 0.15);
  double bottom = plot.bottom() + kTickLength + kTickGap;
  double label_h = 0.0;
  for (size_t i = 0; i < t.values.size(); ++i)
    label_h = c.text.draw(t.labels[i], Font::Tick, sx(t.values[i]), bottom, 0.5, 0.0).h;
  if (label.empty()) return;
  if (label_h == 0.0) label_h = c.text.measure("0", Font::Tick).h;
  c.text.draw(label, Font::Label, plot.x + plot.w / 2, bottom + label_h + kTickGap, 0.5, 0.0);
}

namespace {
constexpr Rgb hex(unsigned v) { return {((v >> 16) & 0xFF) / 255.0, ((v >> 8) & 0xFF) / 255.0, (v & 0xFF) / 255.0}; }
}  // namespace

const Stops kSequentialStops{hex(0xFFFFCC), hex(0xA1DAB4), hex(0x41B6C4), hex(0x2C7FB8), hex(0x253494)};
const Stops kDivergingStops{hex(0x0571B0), hex(0x92C5DE), hex(0xF7F7F7), hex(0xF4A582), hex(0xCA0020)};
const Stops kLineStops{hex(0x440154), hex(0x3B528B), hex(0x21918C), hex(0x5EC962), hex(0xAADC32)};

Rgb ramp(const Stops& stops, double u) {
  u = std::clamp(std::isfinite(u) ? u : 0.0, 0.0, 1.0) * (stops.size() - 1);
  const size_t i = std::min(static_cast<size_t>(u), stops.size() - 2);
  const double f = u - static_cast<double>(i);
  const Rgb a = stops[i], b = stops[i + 1];
  return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b)};
}

ColorBarLayout lay_out_color_bar(const Canvas& c, double lo, double hi, double height, const std::string& label) {
  ColorBarLayout l;
  l.ticks = fit_y_ticks(lo, hi, height, false);
  l.label = label;
  for (const auto& t : l.ticks.labels) l.tick_w = std::max(l.tick_w, c.text.measure(t, Font::Tick).w);
  l.label_h = label.empty() ? 0.0 : c.text.measure(label, Font::Label).h;
  return l;
}

Rect draw_color_bar(const Canvas& c, const ColorBarLayout& l, const Stops& stops, const Rect& bar) {
  cairo_pattern_t* g = cairo_pattern_create_linear(0, bar.bottom(), 0, bar.y);
  for (size_t i = 0; i < stops.size(); ++i)
    cairo_pattern_add_color_stop_rgb(g, static_cast<double>(i) / (stops.size() - 1), stops[i].r, stops[i].g,
                                     stops[i].b);
  cairo_rectangle(c.cr, bar.x, bar.y, bar.w, bar.h);
  cairo_set_source(c.cr, g);
  cairo_fill(c.cr);
  cairo_pattern_destroy(g);
  draw_frame(c, bar);
  const Scale sb{l.ticks.lo, l.ticks.hi, bar.bottom(), bar.y};
  set_grey(c.cr, 0.35);
  cairo_set_line_width(c.cr, 0.6);
  for (double v : l.ticks.values) {
    cairo_move_to(c.cr, bar.right(), sb(v));
    cairo_line_to(c.cr, bar.right() + kTickLength, sb(v));
  }
  cairo_stroke(c.cr);
  set_grey(c.cr, 0.15);
  double labels_w = 0.0;
  for (size_t i = 0; i < l.ticks.values.size(); ++i)
    labels_w = std::max(labels_w, c.text
                                      .draw(l.ticks.labels[i], Font::Tick, bar.right() + kTickLength + kTickGap,
                                            sb(l.ticks.values[i]), 0.0, 0.5)
                                      .w);
  const double label_x = bar.right() + kTickLength + kTickGap + labels_w + kPad;
  if (!l.label.empty())
    c.text.draw(l.label, Font::Label, label_x, bar.y + bar.h / 2, 0.5, 0.0, std::numbers::pi / 2, bar.h + 40.0,
                Fit::Ellipsize);
  return {bar.x, bar.y, label_x + l.label_h - bar.x, bar.h};
}

void draw_frame(const Canvas& c, const Rect& plot) {
  set_grey(c.cr, 0.35);
  cairo_set_line_width(c.cr, 0.6);
  cairo_rectangle(c.cr, plot.x, plot.y, plot.w, plot.h);
  cairo_stroke(c.cr);
}

void draw_note(const Canvas& c, const std::string& note, const Rect& plot) {
  set_grey(c.cr, 0.5);
  c.text.draw(note, Font::Label, plot.x + plot.w / 2, plot.y + plot.h / 2, 0.5, 0.5);
}

namespace {

// The legend shared by the XY panels, or empty when they do not all list the same labels.
std::vector<const Series*> shared_legend(const Figure& fig) {
  if (!fig.shared_legend) return {};
  std::vector<const Series*> first;
  int panels = 0;
  for (const auto& panel : fig.panels) {
    const auto* xy = std::get_if<XYPanel>(&panel);
    if (!xy) continue;
    const auto entries = legend_series(*xy);
    if (xy->legend != LegendPlace::Auto || entries.empty()) return {};
    if (panels++ == 0) {
      first = entries;
      continue;
    }
    if (entries.size() != first.size()) return {};
    for (size_t i = 0; i < entries.size(); ++i)
      if (entries[i]->label != first[i]->label) return {};
  }
  return panels >= 2 ? first : std::vector<const Series*>{};
}

// One centred line of legend entries (wrapping to more lines if needed) from `top`;
// returns the height used.
double draw_figure_legend(const Canvas& c, const std::vector<const Series*>& entries, double x, double top,
                          double width) {
  const double entry_gap = 3 * kPad;
  std::vector<std::vector<std::pair<const Series*, double>>> lines(1);
  double line_w = 0.0, row_h = 0.0;
  for (const Series* s : entries) {
    const TextSize t = c.text.measure(s->label, Font::Legend);
    const double w = kLegendSample + kPad + t.w;
    row_h = std::max(row_h, t.h);
    if (!lines.back().empty() && line_w + entry_gap + w > width) lines.emplace_back(), line_w = 0;
    line_w += (lines.back().empty() ? 0.0 : entry_gap) + w;
    lines.back().emplace_back(s, w);
  }
  double y = top + row_h / 2;
  for (const auto& line : lines) {
    double total = 0.0;
    for (const auto& e : line) total += e.second;
    total += entry_gap * static_cast<double>(line.size() - 1);
    double ex = x + (width - total) / 2;
    for (const auto& [s, w] : line) {
      draw_legend_sample(c, *s, ex, ex + kLegendSample, y);
      set_grey(c.cr, 0.15);
      c.text.draw(s->label, Font::Legend, ex + kLegendSample + kPad, y, 0.0, 0.5);
      ex += w + entry_gap;
    }
    y += row_h;
  }
  return row_h * static_cast<double>(lines.size()) + kPad;
}

}  // namespace

LayoutBox device_box(const Canvas& c, const Rect& r) {
  double x0 = r.x, y0 = r.y, x1 = r.right(), y1 = r.bottom();
  cairo_user_to_device(c.cr, &x0, &y0);
  cairo_user_to_device(c.cr, &x1, &y1);
  return {std::min(x0, x1), std::min(y0, y1), std::abs(x1 - x0), std::abs(y1 - y0)};
}

void draw(cairo_t* cr, const Figure& fig, double width, double height) { draw(cr, fig, width, height, nullptr); }

void draw(cairo_t* cr, const Figure& fig, double width, double height, Layout* layout) {
  const Text text(cr);  // checks the fonts first
  const SeriesColors colors(fig);
  if (layout) *layout = Layout{};
  const Canvas c{cr, text, colors, layout};
  constexpr double kMargin = 6.0;
  constexpr double kCellInset = 5.0;

  cairo_save(cr);
  cairo_rectangle(cr, 0, 0, width, height);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_fill(cr);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);

  // Title at the top, caption (wrapped) at the bottom, the panel grid between.
  double top = kMargin;
  double bottom = height - kMargin;
  const double inner_w = width - 2 * kMargin;
  if (!fig.title.empty()) {
    set_grey(cr, 0.05);
    top += text.draw(fig.title, Font::Title, width / 2, top, 0.5, 0.0, 0.0, inner_w, Fit::Ellipsize).h + kPad;
  }
  const auto legend = shared_legend(fig);
  if (!legend.empty()) {
    const double h = draw_figure_legend(c, legend, kMargin, top, inner_w);
    if (layout) layout->legends.push_back(device_box(c, {kMargin, top, inner_w, h}));
    top += h;
  }
  if (!fig.caption.empty()) {
    const TextSize s = text.measure(fig.caption, Font::Caption, inner_w, Fit::Wrap);
    set_grey(cr, 0.25);
    text.draw(fig.caption, Font::Caption, width / 2, bottom, 0.5, 1.0, 0.0, inner_w, Fit::Wrap);
    bottom -= s.h + kPad;
  }

  const int n = static_cast<int>(fig.panels.size());
  const int columns = std::clamp(fig.columns, 1, std::max(n, 1));
  const int rows = (n + columns - 1) / columns;
  const double cell_w = inner_w / columns;
  const double cell_h = rows > 0 ? (bottom - top) / rows : 0.0;
  for (int i = 0; i < n; ++i) {
    const int row = i / columns, column = i % columns;  // row-major grid
    const Rect cell{kMargin + column * cell_w + kCellInset, top + row * cell_h + kCellInset, cell_w - 2 * kCellInset,
                    cell_h - 2 * kCellInset};
    if (cell.w <= 0 || cell.h <= 0) continue;
    cairo_save(cr);
    std::visit(
        [&](const auto& p) {
          using P = std::decay_t<decltype(p)>;
          if constexpr (std::is_same_v<P, XYPanel>)
            draw_xy_panel(c, p, cell, !legend.empty());
          else if constexpr (std::is_same_v<P, HeatMapPanel>)
            draw_heat_map(c, p, cell);
          else
            draw_bar_panel(c, p, cell);
        },
        fig.panels[static_cast<size_t>(i)]);
    cairo_restore(cr);
  }
  cairo_restore(cr);
}

}  // namespace recoil::plot
