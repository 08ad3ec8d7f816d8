#include "render/plot/draw.h"

#include <cairo.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "render/plot/palette.h"
#include "tests/plot/figures.h"

namespace recoil::plot {
namespace {

// An RGB24 image with `fig` drawn on it at one pixel per unit.
struct Image {
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface;
  int w, h;
  Image(const Figure& fig, int width, int height)
      : surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height), &cairo_surface_destroy),
        w(width),
        h(height) {
    cairo_t* cr = cairo_create(surface.get());
    draw(cr, fig, width, height);
    EXPECT_EQ(cairo_status(cr), CAIRO_STATUS_SUCCESS);
    cairo_destroy(cr);
    cairo_surface_flush(surface.get());
  }
  Rgb at(int x, int y) const {
    const unsigned char* row =
        cairo_image_surface_get_data(surface.get()) + y * cairo_image_surface_get_stride(surface.get());
    const uint32_t px = reinterpret_cast<const uint32_t*>(row)[x];
    return {((px >> 16) & 0xFF) / 255.0, ((px >> 8) & 0xFF) / 255.0, (px & 0xFF) / 255.0};
  }
  /// Pixels in columns [x0, x1) within `tol` of colour `c` in every channel.
  int count(Rgb c, int x0, int x1, double tol = 0.06) const {
    int n = 0;
    for (int y = 0; y < h; ++y)
      for (int x = x0; x < x1; ++x) {
        const Rgb p = at(x, y);
        n += std::abs(p.r - c.r) < tol && std::abs(p.g - c.g) < tol && std::abs(p.b - c.b) < tol;
      }
    return n;
  }
  /// Pixels that are not white.
  int inked() const { return w * h - count({1, 1, 1}, 0, w, 0.01); }
};

Series line(const std::string& label, double level) {
  Series s{label, {0.0, 1.0, 2.0}, {level, level, level}, SeriesStyle::Line, -1, 3.0, false};
  return s;
}

TEST(Draw, AHeatMapDrawsCellsAndItsColourBar) {
  Figure f;
  f.panels = {test::gap_panel()};
  const Image img(f, 400, 200);
  EXPECT_GT(img.inked(), 400 * 200 / 5);
}

TEST(Draw, ABarChartDrawsLowAndHighBars) {
  Figure f;
  f.panels = {test::tornado_panel()};
  const Image img(f, 400, 200);
  EXPECT_GT(img.count(palette_color(0), 0, 400), 100);
  EXPECT_GT(img.count(palette_color(1), 0, 400), 100);
}

TEST(SeriesColors, GiveTheSameLabelTheSameColourInEveryPanel) {
  XYPanel a, b;
  a.series = {line("alpha", 1), line("beta", 2)};
  b.series = {line("beta", 2), line("gamma", 3), line("alpha", 1)};
  Figure f;
  f.panels = {a, b};
  const SeriesColors colors(f);
  const auto& pa = std::get<XYPanel>(f.panels[0]);
  const auto& pb = std::get<XYPanel>(f.panels[1]);
  EXPECT_EQ(colors.index(pa.series[0]), 0);
  EXPECT_EQ(colors.index(pa.series[1]), 1);
  EXPECT_EQ(colors.index(pb.series[0]), 1);
  EXPECT_EQ(colors.index(pb.series[1]), 2);
  EXPECT_EQ(colors.index(pb.series[2]), 0);
}

TEST(SeriesColors, KeepExplicitColoursAndSkipThemForTheOthers) {
  XYPanel a, b;
  a.series = {line("auto", 1), line("fixed", 2)};
  a.series[1].color = 0;
  b.series = {line("fixed", 2)};
  Figure f;
  f.panels = {a, b};
  const SeriesColors colors(f);
  EXPECT_EQ(colors.index(std::get<XYPanel>(f.panels[0]).series[0]), 1);
  EXPECT_EQ(colors.index(std::get<XYPanel>(f.panels[1]).series[0]), 0);
}

TEST(Draw, UsesTheSeriesColourOfTheFirstPanelInTheSecond) {
  // Panel 2 draws only "beta": it must be beta's colour (palette 1), not the first (0).
  XYPanel a, b;
  a.series = {line("alpha", 1), line("beta", 2)};
  b.series = {line("beta", 2)};
  a.y.min = 0.0;  // keep both lines clear of the frame
  a.y.max = 3.0;
  Figure f;
  f.columns = 2;
  f.panels = {a, b};
  const Image img(f, 600, 240);
  EXPECT_GT(img.count(palette_color(1), 300, 600), 100);
  EXPECT_EQ(img.count(palette_color(0), 300, 600), 0);
  EXPECT_GT(img.count(palette_color(0), 0, 300), 100);
}

TEST(Draw, APanelWithAnEmptyOrAllNaNSeriesDrawsWithoutCrashing) {
  XYPanel empty = test::rise_panel();
  empty.series = {Series{"empty", {}, {}, SeriesStyle::Line, -1, 1.0, false}};
  XYPanel nan = test::rise_panel();
  nan.series = {Series{"nan", {NAN, NAN}, {NAN, INFINITY}, SeriesStyle::LineMarkers, -1, 1.0, false}};
  nan.ref_lines.clear();
  XYPanel mismatched = test::rise_panel();
  mismatched.series[0].y.resize(3);
  HeatMapPanel heat = test::gap_panel();
  heat.values = {{NAN, NAN, NAN}, {NAN}};
  BarPanel bars = test::tornado_panel();
  bars.rows.clear();
  Figure f;
  f.columns = 3;
  f.panels = {empty, nan, mismatched, heat, bars, XYPanel{}};
  const Image img(f, 900, 400);
  EXPECT_GT(img.inked(), 0);
}

TEST(Draw, ATinyCanvasDrawsWithoutCrashing) {
  const Image img(test::three_panels(), 30, 20);
  EXPECT_GT(img.inked(), 0);
}

}  // namespace
}  // namespace recoil::plot
