// The layout of time-history panels in device space: event names, span names, reference-line
// names, callouts and legends never lie on a drawn curve (checked against the polylines as
// drawn, not by counting pixels).
#include <cairo.h>
#include <gtest/gtest.h>

#include <algorithm>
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

// The zoomed first-cycle panel of the spring study: three long names on lines less than a
// name's width apart, in a panel half the report's figure wide (and wider).
TEST(Layout, CrowdedEventNamesGetRowsWhoseLeadersCrossNoOtherName) {
  for (const double width : {723.0, 964.0, 1446.0}) {
    XYPanel panel = hand_force_panel();
    panel.x = {"t", units::Dim::Time, 0.0, 0.044};
    panel.spans.clear();
    panel.markers = {
        {0.0203, "k = 2000 N/m: 20.3 ms"}, {0.0242, "k = 1000 N/m: 24.2 ms"}, {0.0273, "k = 500 N/m: 27.3 ms"}};
    Figure fig;
    fig.panels.push_back(panel);
    const Layout l = layout_of(fig, static_cast<int>(width), 300);
    const Layout::Panel& p = l.panels[0];
    ASSERT_EQ(p.leaders.size(), 3u) << "every name is drawn at " << width;

    for (const auto& leader : p.leaders) {
      for (const LayoutBox& b : p.labels) {
        const bool own = b.x == leader.name.x && b.y == leader.name.y;
        EXPECT_TRUE(own || !segment_in(leader.from, leader.to, b)) << "a leader crosses a name at width " << width;
      }
      EXPECT_LE(std::abs(leader.from.first - leader.to.first), 0.5) << "the name sits over its line";
    }
    for (size_t i = 0; i < p.labels.size(); ++i)
      for (size_t j = i + 1; j < p.labels.size(); ++j) EXPECT_FALSE(overlaps(p.labels[i], p.labels[j]));
  }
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

// A sweep of n spring rates: x_r-like curves whose amplitude grows with k.
XYPanel many_curves_panel(int n, int samples) {
  XYPanel p;
  p.title = "receiver travel";
  p.x = {"t", units::Dim::Time, {}, {}};
  p.y = {"x_r", units::Dim::Length, {}, {}};
  p.color_bar = ColorBar{"spring.k", units::Dim::Stiffness, {}, {}};
  for (int k = 0; k < n; ++k) {
    Series s;
    s.value = 500.0 + 1500.0 * k / std::max(1, n - 1);
    s.line_width = 0.45;
    s.alpha = 0.2;
    for (int i = 0; i < samples; ++i) {
      const double t = 0.03 * i / (samples - 1);
      s.x.push_back(t);
      s.y.push_back(0.01 * (1.0 + *s.value / 2000.0) * std::sin(std::numbers::pi * t / 0.03));
    }
    p.series.push_back(std::move(s));
  }
  return p;
}

TEST(Layout, ManySeriesGetAColourBarBesideThePlotInsteadOfALegend) {
  Figure fig;
  fig.panels.push_back(many_curves_panel(40, 200));
  const Layout l = layout_of(fig, 964, 500);
  const Layout::Panel& p = l.panels[0];
  EXPECT_TRUE(p.legends.empty()) << "no legend of 40 entries";
  ASSERT_EQ(p.color_bars.size(), 1u);
  const LayoutBox& bar = p.color_bars[0];
  EXPECT_GE(bar.x, p.plot.right()) << "the bar is right of the plot frame";
  EXPECT_LE(bar.right(), 964.0) << "and inside the figure";
  EXPECT_GT(bar.w, 20.0) << "with room for its tick labels and the key's name";
  EXPECT_EQ(curve_hits(p, bar), 0);
}

TEST(Layout, AColourBarAndAnOutsideLegendDoNotOverlap) {
  Figure fig;
  XYPanel panel = many_curves_panel(20, 100);
  Series named;
  named.label = "nominal design";
  for (int i = 0; i <= 100; ++i) named.x.push_back(0.03 * i / 100), named.y.push_back(0.015);
  panel.series.push_back(named);
  panel.legend = LegendPlace::Outside;
  fig.panels.push_back(panel);
  const Layout l = layout_of(fig, 964, 500);
  const Layout::Panel& p = l.panels[0];
  ASSERT_EQ(p.legends.size(), 1u) << "the one labelled series without a value";
  ASSERT_EQ(p.color_bars.size(), 1u);
  EXPECT_FALSE(overlaps(p.legends[0], p.color_bars[0]));
  EXPECT_FALSE(overlaps(p.legends[0], p.plot));
  EXPECT_FALSE(overlaps(p.color_bars[0], p.plot));
}

TEST(Layout, ALongTraceIsDrawnWithAtMostFourPointsPerColumnAndKeepsItsExtremes) {
  // 20000 samples of a fast oscillation on a plot some 450 pt wide: the drawn line has far
  // fewer vertices and reaches the same lowest and highest point as the samples.
  Figure fig;
  XYPanel panel;
  panel.x = {"t", units::Dim::Time, {}, {}};
  panel.y = {"x_r", units::Dim::Length, {}, {}};
  Series s;
  for (int i = 0; i < 20000; ++i) {
    s.x.push_back(1e-4 * i);
    s.y.push_back(1e-3 * std::sin(0.37 * i) * (1.0 + i / 20000.0));
  }
  panel.series.push_back(s);
  fig.panels.push_back(panel);
  const Layout l = layout_of(fig, 964, 400);
  const auto& line = l.panels[0].polylines.at(0);
  const double columns = l.panels[0].plot.w / 2.0 / 0.5;  // device px at 2x, 0.5 pt columns
  EXPECT_LT(static_cast<double>(line.size()), 4.0 * (columns + 2.0));
  EXPECT_LT(line.size(), 20000u / 2);
  double lo = 1e300, hi = -1e300;
  for (const auto& [x, y] : line) lo = std::min(lo, y), hi = std::max(hi, y);
  // The same panel with only the samples' extremes: where they map is where the line reaches.
  Figure ref = fig;
  auto& rs = std::get<XYPanel>(ref.panels[0]).series[0];
  const auto [mn, mx] = std::minmax_element(rs.y.begin(), rs.y.end());
  const double y_min = *mn, y_max = *mx;
  rs.x = {0.0, 1.0, 1.9999};
  rs.y = {y_min, y_max, y_min};
  const Layout lr = layout_of(ref, 964, 400);
  const auto& rline = lr.panels[0].polylines.at(0);
  EXPECT_NEAR(hi, rline[0].second, 0.01) << "the lowest value (bottom in device y)";
  EXPECT_NEAR(lo, rline[1].second, 0.01) << "the highest value";
}

TEST(Layout, AZoomedPanelScalesItsYAxisToTheDataItShows) {
  // A trace that peaks at 10 mm at 5 ms and climbs to 1 m only later: zoomed onto the first
  // 8 ms, the peak reaches the top of the plot instead of a hundredth of its height.
  Figure fig;
  XYPanel panel;
  panel.x = {"t", units::Dim::Time, 0.0, 0.008};
  panel.y = {"s", units::Dim::Length, {}, {}};
  Series s;
  for (int i = 0; i <= 1000; ++i) {
    const double t = 1e-4 * i;
    s.x.push_back(t);
    s.y.push_back(t < 0.01 ? 0.01 * std::sin(std::numbers::pi * t / 0.01) : 10.0 * (t - 0.01));
  }
  panel.series.push_back(s);
  fig.panels.push_back(panel);
  const Layout l = layout_of(fig, 964, 400);
  const auto& p = l.panels[0];
  double top = 1e300;
  for (const auto& [x, y] : p.polylines[0])
    if (std::isfinite(x) && x >= p.plot.x && x <= p.plot.right()) top = std::min(top, y);
  EXPECT_LT(top - p.plot.y, 0.25 * p.plot.h) << "the 10 mm peak reaches the upper quarter of the plot";
}

}  // namespace
}  // namespace recoil::plot
