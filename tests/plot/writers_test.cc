#include "render/plot/writers.h"

#include <cairo-pdf.h>
#include <cairo.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>

#include "common/error.h"
#include "render/plot/draw.h"
#include "tests/app/cli_support.h"
#include "tests/plot/figures.h"

namespace recoil::plot {
namespace {

namespace fs = std::filesystem;
using cli::command_output;

// A fresh directory per test under the system temp directory.
class Writers : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("recoil_plot_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(Writers, WriteANonEmptyPngOfTheRequestedPixelSize) {
  const std::string png = path("fig.png");
  write_png(test::three_panels(), png, 964, 600, 2.0);
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 10000u);
  cairo_surface_t* img = cairo_image_surface_create_from_png(png.c_str());
  ASSERT_EQ(cairo_surface_status(img), CAIRO_STATUS_SUCCESS);
  EXPECT_EQ(cairo_image_surface_get_width(img), 964);
  EXPECT_EQ(cairo_image_surface_get_height(img), 600);
  cairo_surface_destroy(img);
}

TEST_F(Writers, WriteANonEmptySvg) {
  const std::string svg = path("fig.svg");
  write_svg(test::three_panels(), svg, 482, 300);
  ASSERT_TRUE(fs::exists(svg));
  EXPECT_GT(fs::file_size(svg), 10000u);
}

TEST_F(Writers, WriteAPdfWhoseTextHoldsTheAxisLabelAndTicks) {
  const std::string pdf = path("fig.pdf");
  write_pdf(test::three_panels(), pdf, 482, 300);
  ASSERT_TRUE(fs::exists(pdf));
  EXPECT_GT(fs::file_size(pdf), 5000u);
  const std::string text = command_output("pdftotext -layout '" + pdf + "' - 2>&1");
  EXPECT_NE(text.find("phi (deg)"), std::string::npos) << text;
  EXPECT_NE(text.find("t (ms)"), std::string::npos) << text;
  EXPECT_NE(text.find("10"), std::string::npos) << text;  // top y tick: 0..10 deg
  EXPECT_NE(text.find("20"), std::string::npos) << text;  // last x tick: 0..20 ms
  EXPECT_NE(text.find("design limit"), std::string::npos) << text;
}

TEST_F(Writers, PdfPageIsTheRequestedSizeInPoints) {
  const std::string pdf = path("fig.pdf");
  write_pdf(test::three_panels(), pdf, 482, 300);
  const std::string info = command_output("pdfinfo '" + pdf + "' 2>&1");
  EXPECT_NE(info.find("482 x 300 pts"), std::string::npos) << info;
}

TEST_F(Writers, ThrowOutputErrorNamingTheFileWhenThePathIsUnwritable) {
  const std::string bad = "/nonexistent_recoil_dir/fig";
  const Figure fig = test::three_panels();
  for (const auto& [ext, write] : {std::pair<std::string, std::function<void(const std::string&)>>{
                                       ".png", [&](const std::string& p) { write_png(fig, p, 200, 100); }},
                                   {".svg", [&](const std::string& p) { write_svg(fig, p, 200, 100); }},
                                   {".pdf", [&](const std::string& p) { write_pdf(fig, p, 200, 100); }}}) {
    try {
      write(bad + ext);
      ADD_FAILURE() << "no exception for " << ext;
    } catch (const OutputError& e) {
      EXPECT_NE(std::string(e.what()).find(bad + ext), std::string::npos) << e.what();
    }
  }
}

TEST_F(Writers, RejectANonPositiveSize) {
  EXPECT_THROW(write_png(test::three_panels(), path("a.png"), 0, 100), OutputError);
  EXPECT_THROW(write_pdf(test::three_panels(), path("a.pdf"), 100, -1), OutputError);
}

TEST_F(Writers, DrawOnPagePlacesAFigureInARegionAndRestoresTheContext) {
  const std::string pdf = path("page.pdf");
  cairo_surface_t* page = cairo_pdf_surface_create(pdf.c_str(), 595, 842);
  cairo_t* cr = cairo_create(page);
  cairo_set_line_width(cr, 7.0);
  draw_on_page(cr, test::three_panels(), 56, 100, 482, 300);
  draw_on_page(cr, test::three_panels(), 56, 450, 241, 200);
  EXPECT_DOUBLE_EQ(cairo_get_line_width(cr), 7.0);
  double x0, y0, x1, y1;
  cairo_clip_extents(cr, &x0, &y0, &x1, &y1);
  EXPECT_DOUBLE_EQ(x1 - x0, 595.0);
  cairo_show_page(cr);
  cairo_destroy(cr);
  cairo_surface_finish(page);
  EXPECT_EQ(cairo_surface_status(page), CAIRO_STATUS_SUCCESS);
  cairo_surface_destroy(page);
  const std::string text = command_output("pdftotext '" + pdf + "' - 2>&1");
  EXPECT_NE(text.find("phi (deg)"), std::string::npos) << text;
}

TEST_F(Writers, ThrowOutputErrorNamingTheFontPackageWhenNoFontIsInstalled) {
  // A fontconfig configuration without font directories: Pango finds no font at all.
  const std::string conf = path("fonts.conf");
  std::FILE* f = std::fopen(conf.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fprintf(f, "<?xml version=\"1.0\"?>\n<fontconfig><cachedir>%s</cachedir></fontconfig>\n", path("cache").c_str());
  std::fclose(f);
  const std::string out =
      command_output("FONTCONFIG_FILE='" + conf + "' " PLOT_DEMO " '" + dir_.string() + "' 2>&1; echo \"exit=$?\"");
  EXPECT_NE(out.find("fonts-dejavu-core"), std::string::npos) << out;
  EXPECT_NE(out.find("exit=4"), std::string::npos) << out;
}

}  // namespace
}  // namespace recoil::plot
