// The layout of time-history panels in device space: event names, span names, reference-line
// names, callouts and legends never lie on a drawn curve (checked against the polylines as
// drawn, not by counting pixels).
#include <cairo.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "render/plot/draw.h"

namespace recoil::plot {
namespace {

Layout layout_of(const Figure& fig, int width, int height, double scale = 2.0) {
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height), &cairo_surface_destroy);
  cairo_t* cr = cairo_create(surface.get());
  cairo_scale(cr, scale, scale);
  Layout layout;
  draw(cr, fig, width / scale, height / scale, &layout);
  EXPECT_EQ(cairo_status(cr), CAIRO_STATUS_SUCCESS);
  cairo_destroy(cr);
  return layout;
}

bool overlaps(const LayoutBox& a, const LayoutBox& b) {
  return a.x < b.right() && b.x < a.right() && a.y < b.bottom() && b.y < a.bottom();
}

// Does the segment p-q pass through box b? (sampled finely: boxes are tens of pixels)
bool segment_in(std::pair<double, double> p, std::pair<double, double> q, const LayoutBox& b) {
  const double len = std::hypot(q.first - p.first, q.second - p.second);
  const int n = std::max(1, static_cast<int>(len / 0.25));
  for (int i = 0; i <= n; ++i) {
    const double x = p.first + (q.first - p.first) * i / n, y = p.second + (q.second - p.second) * i / n;
    if (x > b.x && x < b.right() && y > b.y && y < b.bottom()) return true;
  }
  return false;
}

// Number of drawn curve segments that cross `b`.
int curve_hits(const Layout::Panel& panel, const LayoutBox& b) {
  int hits = 0;
  for (const auto& line : panel.polylines)
    for (size_t i = 0; i + 1 < line.size(); ++i)
      if (std::isfinite(line[i].first) && std::isfinite(line[i + 1].first) && segment_in(line[i], line[i + 1], b))
        ++hits;
  return hits;
}

// The hand-force panel of the report: a sharp peak right after the shot, at the bullet exit
// and backstop lines, with the phases shaded; F_h in N over 0..30 ms.
XYPanel hand_force_panel() {
  XYPanel p;
  p.title = "horizontal force F_h";
  p.x = {"t", units::Dim::Time, 0.0, 0.03};
  p.y = {"F_h", units::Dim::Force, {}, {}};
  Series s;
  for (int i = 0; i <= 600; ++i) {
    const double t = 0.03 * i / 600, tau = t - 0.001;
    s.x.push_back(t);
    s.y.push_back(tau <= 0 ? 0.0 : 650.0 * tau / 0.0004 * std::exp(1.0 - tau / 0.0004) - 90.0 * std::sin(300.0 * t));
  }
  p.series.push_back(s);
  p.markers = {{0.00105, "bullet exit"}, {0.0049, "backstop"}, {0.0241, "in battery"}};
  p.spans = {{0.001, 0.00105, "breech pressure", -1},
             {0.00105, 0.0049, "recoil", -1},
             {0.0049, 0.0241, "counter-recoil", -1},
             {0.0241, 0.03, "in battery", -1}};
  return p;
}

TEST(Layout, EventNamesSitInAStripAboveThePlotFrameAndCoverNoCurve) {
  Figure fig;
  fig.panels.push_back(hand_force_panel());
  const Layout l = layout_of(fig, 964, 400);
  ASSERT_EQ(l.panels.size(), 1u);
  const Layout::Panel& p = l.panels[0];
  ASSERT_GE(p.labels.size(), 3u + 4u - 1u) << "event and span names";
  for (const LayoutBox& b : p.labels) {
    EXPECT_LE(b.bottom(), p.plot.y + 0.5) << "a name inside the plot frame at " << b.x << "," << b.y;
    EXPECT_EQ(curve_hits(p, b), 0);
  }
  // No two names on top of each other.
  for (size_t i = 0; i < p.labels.size(); ++i)
    for (size_t j = i + 1; j < p.labels.size(); ++j) EXPECT_FALSE(overlaps(p.labels[i], p.labels[j])) << i << " " << j;
}

TEST(Layout, TheCurvesPeakUnderTheEventLinesStaysVisible) {
  // The peak is at the top of the plot right of the bullet-exit line: nothing is drawn over it.
  Figure fig;
  XYPanel panel = hand_force_panel();
  panel.callouts.push_back({0.0014, 650.0, "peak 650 N"});
  fig.panels.push_back(panel);
  const Layout l = layout_of(fig, 964, 400);
  const Layout::Panel& p = l.panels[0];
  for (const LayoutBox& b : p.labels) EXPECT_EQ(curve_hits(p, b), 0) << b.x << "," << b.y << " " << b.w << "x" << b.h;
  for (const LayoutBox& b : p.legends) EXPECT_EQ(curve_hits(p, b), 0);
}

TEST(Layout, ALimitLineAndThePeakCalloutAreNamedWhereNoCurveRuns) {
  Figure fig;
  XYPanel panel = hand_force_panel();
  panel.ref_lines.push_back({1000.0, "limit F_h_max 1000 N"});
  panel.callouts.push_back({0.0014, 650.0, "649.5 N"});
  fig.panels.push_back(panel);
  const Layout l = layout_of(fig, 964, 400);
  const Layout::Panel& p = l.panels[0];
  size_t inside = 0;
  for (const LayoutBox& b : p.labels) {
    EXPECT_EQ(curve_hits(p, b), 0) << b.x << "," << b.y;
    inside += b.y >= p.plot.y && b.bottom() <= p.plot.bottom();
  }
  EXPECT_EQ(inside, 2u) << "the limit's name and the callout are inside the plot";
}

TEST(Layout, ALegendGoesOutsideWhenCurvesCrossEveryCorner) {
  Figure fig;
  XYPanel panel;
  panel.x = {"t", units::Dim::Time, {}, {}};
  panel.y = {"s", units::Dim::Length, {}, {}};
  for (int k = 0; k < 3; ++k) {
    Series s;
    s.label = "variant " + std::to_string(k + 1);
    for (int i = 0; i <= 200; ++i) {
      s.x.push_back(0.03 * i / 200);
      s.y.push_back(0.028 * (0.5 + 0.5 * std::sin(2 * std::numbers::pi * (i / 25.0 + k / 3.0))));
    }
    panel.series.push_back(s);
  }
  fig.panels.push_back(panel);
  const Layout l = layout_of(fig, 964, 400);
  const Layout::Panel& p = l.panels[0];
  ASSERT_EQ(p.legends.size(), 1u);
  EXPECT_FALSE(overlaps(p.legends[0], p.plot)) << "the legend is beside the plot";
  EXPECT_EQ(curve_hits(p, p.legends[0]), 0);
}

TEST(Layout, ALegendStaysInsideOnlyInACornerNoCurveCrosses) {
  Figure fig;
  XYPanel panel;
  panel.x = {"t", units::Dim::Time, {}, {}};
  panel.y = {"s", units::Dim::Length, {}, {}};
  for (int k = 0; k < 2; ++k) {
    Series s;
    s.label = k ? "b" : "a";
    for (int i = 0; i <= 100; ++i) s.x.push_back(i * 1e-4), s.y.push_back((k + 1) * 1e-4 * i);  // rising lines
    panel.series.push_back(s);
  }
  fig.panels.push_back(panel);
  const Layout l = layout_of(fig, 964, 400);
  const Layout::Panel& p = l.panels[0];
  ASSERT_EQ(p.legends.size(), 1u);
  EXPECT_EQ(curve_hits(p, p.legends[0]), 0);
}

}  // namespace
}  // namespace recoil::plot
