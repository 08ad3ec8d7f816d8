// The figures of `recoil sweep` (report/sweep_figures): many points read on a colour bar, the
// first cycle zoomed when the points run several shots, the tornado chart of the swept keys.
// Layout checked in device space (render/plot's Layout), not by pixels.
#include "report/sweep_figures.h"

#include <cairo.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "render/plot/draw.h"

namespace recoil::report {
namespace {

// A sweep of spring.k over n points, `shots` shots of 250 ms each, the return to battery
// later for a softer spring (t_b = 20 ms * sqrt(2000 / k)).
analysis::SweepResult spring_sweep(size_t n, int shots, size_t samples_per_shot = 500) {
  analysis::SweepResult r;
  r.keys = {"spring.k"};
  r.shots = shots;
  for (size_t i = 0; i < n; ++i) {
    analysis::SweepPoint p;
    const double k = 500.0 + 1500.0 * static_cast<double>(i) / static_cast<double>(std::max<size_t>(n - 1, 1));
    p.text = {std::to_string(k)};
    p.values = {k};
    p.ok = true;
    const double tb = 0.02 * std::sqrt(2000.0 / k);
    p.metrics.run.t_battery = tb;
    const size_t m = samples_per_shot * static_cast<size_t>(shots);
    for (size_t j = 0; j < m; ++j) {
      const double t = 0.25 * shots * static_cast<double>(j) / static_cast<double>(m - 1);
      const double tau = std::fmod(t, 0.25);
      p.t.push_back(t);
      p.x_r.push_back(tau < tb ? 0.02 * std::sin(std::numbers::pi * tau / tb) : 0.0);
      p.phi.push_back(tau < tb ? 0.1 * std::sin(std::numbers::pi * tau / tb) : 0.0);
    }
    r.points.push_back(std::move(p));
  }
  return r;
}

plot::Layout layout_of(const plot::Figure& fig, int width, int height) {
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height), &cairo_surface_destroy);
  cairo_t* cr = cairo_create(surface.get());
  cairo_scale(cr, 2.0, 2.0);
  plot::Layout layout;
  plot::draw(cr, fig, width / 2.0, height / 2.0, &layout);
  EXPECT_EQ(cairo_status(cr), CAIRO_STATUS_SUCCESS);
  cairo_destroy(cr);
  return layout;
}

bool overlaps(const plot::LayoutBox& a, const plot::LayoutBox& b) {
  return a.x < b.right() && b.x < a.right() && a.y < b.bottom() && b.y < a.bottom();
}

TEST(SweepOverlay, AFewPointsAreNamedInALegend) {
  const plot::Figure fig = sweep_overlay_figure(spring_sweep(3, 1));
  ASSERT_EQ(fig.panels.size(), 2u);
  for (const auto& panel : fig.panels) {
    const auto& p = std::get<plot::XYPanel>(panel);
    EXPECT_FALSE(p.color_bar);
    ASSERT_EQ(p.series.size(), 3u);
    EXPECT_NE(p.series[0].label.find("spring.k = "), std::string::npos);
  }
}

TEST(SweepOverlay, AThousandPointsAreColouredByTheSweptKeyOnAColourBarWithItsUnit) {
  const plot::Figure fig = sweep_overlay_figure(spring_sweep(1000, 1, 100));
  ASSERT_EQ(fig.panels.size(), 2u);
  for (const auto& panel : fig.panels) {
    const auto& p = std::get<plot::XYPanel>(panel);
    ASSERT_TRUE(p.color_bar);
    EXPECT_EQ(p.color_bar->name, "spring.k");
    EXPECT_EQ(p.color_bar->dim, units::Dim::Stiffness) << "the key's dimension from the schema";
    ASSERT_EQ(p.series.size(), kMaxLines + 2 + 3)
        << "evenly spread members, the envelope's two lines, the lowest, middle and highest in bold";
    for (const auto& s : p.series) EXPECT_TRUE(s.label.empty()) << "no legend entries";
    for (size_t i = 0; i < kMaxLines; ++i) ASSERT_TRUE(p.series[i].value);
    EXPECT_DOUBLE_EQ(*p.series.front().value, 500.0);
    EXPECT_DOUBLE_EQ(*p.series[kMaxLines - 1].value, 2000.0) << "the members span the whole range";
    EXPECT_LT(p.series.front().alpha, 0.5) << "many lines are light";
    EXPECT_LT(p.series.front().line_width, 1.0) << "and thin";
    // The envelope is the lowest and highest of all 1000 points at every instant.
    const auto& lo = p.series[kMaxLines];
    const auto& hi = p.series[kMaxLines + 1];
    EXPECT_FALSE(lo.value);
    EXPECT_TRUE(lo.dashed);
    const bool climb = p.title == "climb";
    const auto r = spring_sweep(1000, 1, 100);
    for (size_t i = 0; i < lo.y.size(); i += 7) {
      double a = INFINITY, b = -INFINITY;
      for (const auto& pt : r.points) {
        const double v = climb ? pt.phi[i] : pt.x_r[i];
        a = std::min(a, v), b = std::max(b, v);
      }
      EXPECT_EQ(lo.y[i], a);
      EXPECT_EQ(hi.y[i], b);
    }
    const auto& last = p.series.back();
    EXPECT_DOUBLE_EQ(*p.series[p.series.size() - 3].value, 500.0);
    EXPECT_DOUBLE_EQ(*last.value, 2000.0);
    EXPECT_GT(last.line_width, p.series.front().line_width);
  }
  const plot::Layout l = layout_of(fig, 1440, 1000);
  ASSERT_EQ(l.panels.size(), 2u);
  EXPECT_TRUE(l.legends.empty());
  for (const auto& p : l.panels) {
    EXPECT_TRUE(p.legends.empty());
    ASSERT_EQ(p.color_bars.size(), 1u);
    EXPECT_FALSE(overlaps(p.color_bars[0], p.plot)) << "the bar is beside the data";
  }
  EXPECT_NE(fig.caption.find("coloured by spring.k"), std::string::npos) << fig.caption;
}

TEST(SweepOverlay, PointsOverSeveralShotsGetAFirstCyclePanelRow) {
  // 4 shots over 1000 ms: the return to battery (20 to 40 ms) is a sliver of the series.
  const plot::Figure fig = sweep_overlay_figure(spring_sweep(3, 4));
  ASSERT_EQ(fig.panels.size(), 4u);
  const auto& zoom = std::get<plot::XYPanel>(fig.panels[2]);
  ASSERT_TRUE(zoom.x.min && zoom.x.max);
  EXPECT_EQ(*zoom.x.min, 0.0);
  const double slowest = 0.02 * std::sqrt(2000.0 / 500.0);
  EXPECT_GT(*zoom.x.max, slowest) << "every point's return to battery is inside the zoom";
  EXPECT_LT(*zoom.x.max, 0.25) << "and the zoom ends before the next shot";
  // In the zoomed panel the points' different returns are far apart in device space.
  const plot::Layout l = layout_of(fig, 1440, 1000);
  ASSERT_EQ(l.panels.size(), 4u);
  EXPECT_GT(l.panels[2].plot.w * (0.04 - 0.02) / *zoom.x.max, 40.0) << "20 ms spread over more than 40 px";
}

TEST(SweepOverlay, ASingleShotSweepHasNoZoomRow) {
  EXPECT_EQ(sweep_overlay_figure(spring_sweep(3, 1)).panels.size(), 2u);
}

TEST(SweepTornado, ShowsEachSweptKeyOverItsRangeAroundTheNominalPoint) {
  // A 3 x 2 grid of spring.k and spring.F_0 with phi_max = 0.1 rad * (k / 1000 N/m) + F_0 / 100 N:
  // along k (F_0 at the grid value nearest its nominal 20 N) from 500 to 2000 N/m, relative to
  // the point at k = 1000 N/m.
  analysis::SweepResult r;
  r.keys = {"spring.k", "spring.F_0"};
  for (double k : {500.0, 1000.0, 2000.0})
    for (double f : {10.0, 30.0}) {
      analysis::SweepPoint p;
      p.values = {k, f};
      p.text = {std::to_string(k), std::to_string(f)};
      p.ok = true;
      p.metrics.run.phi_max = 0.1 * k / 1000.0 + f / 100.0;
      r.points.push_back(p);
    }
  analysis::SensitivityResult s;
  s.metrics = {"phi_max"};
  s.rows = {{"spring.k", 1100.0, {}, {}, {}, ""}, {"spring.F_0", 18.0, {}, {}, {}, ""}};
  const plot::Figure fig = tornado_figure(r, s);
  ASSERT_EQ(fig.panels.size(), 1u);
  const auto& bars = std::get<plot::BarPanel>(fig.panels[0]);
  ASSERT_EQ(bars.rows.size(), 2u) << "one bar per swept key, no other parameter";
  EXPECT_EQ(bars.rows[0].label.rfind("spring.k ", 0), 0u) << bars.rows[0].label;
  EXPECT_EQ(bars.rows[1].label.rfind("spring.F_0 ", 0), 0u) << bars.rows[1].label;
  // F_0 nearest 18 N is 10 N; k nearest 1100 N/m is 1000 N/m.
  const double m0 = 0.1 + 0.1;
  EXPECT_NEAR(bars.rows[0].low, (0.05 + 0.1) / m0 - 1.0, 1e-12);
  EXPECT_NEAR(bars.rows[0].high, (0.2 + 0.1) / m0 - 1.0, 1e-12);
  EXPECT_NEAR(bars.rows[1].low, 0.0, 1e-12) << "F_0 = 10 N is the reference point itself";
  EXPECT_NEAR(bars.rows[1].high, (0.1 + 0.3) / m0 - 1.0, 1e-12);
}

}  // namespace
}  // namespace recoil::report
