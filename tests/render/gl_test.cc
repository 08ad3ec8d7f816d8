// GL stage and frames writer: positions of drawn parts measured in pixels (tolerances,
// never byte-exact), sizes, files and failures.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "common/error.h"
#include "context_fixture.h"
#include "render/gl/frames.h"
#include "render/gl/offscreen_context.h"
#include "render/image/image.h"
#include "test_poses.h"

namespace recoil::gl {
namespace {

using scene::Pose;
using test::p64_geometry;
using test::plain;
using test::pose;

class Render : public test::ContextTest {};

bool is_colour(const image::Image& img, int x, int y, scene::Rgba c, int tol = 4) {
  const uint8_t* p = img.at(x, y);
  const float want[3] = {c.r, c.g, c.b};
  for (int k = 0; k < 3; ++k)
    if (std::abs(p[k] - std::lround(255.0f * want[k])) > tol) return false;
  return true;
}

// World y -> image row and world x -> image column of a scene's view box.
int row_of(const scene::Scene& sc, double y) {
  return static_cast<int>((sc.view.y_max - y) / sc.view.height() * sc.height);
}
int column_of(const scene::Scene& sc, double x) {
  return static_cast<int>((x - sc.view.x_min) / sc.view.width() * sc.width);
}

// Rightmost pixel of the slide's colour along a row (-1 if none).
int rightmost_slide_pixel(const image::Image& img, int row) {
  for (int x = img.width - 1; x >= 0; --x)
    if (is_colour(img, x, row, scene::palette::slide)) return x;
  return -1;
}

// Topmost pixel of the slide's colour down a column (-1 if none).
int topmost_slide_pixel(const image::Image& img, int column) {
  for (int y = 0; y < img.height; ++y)
    if (is_colour(img, column, y, scene::palette::slide)) return y;
  return -1;
}

std::string temp_dir(const std::string& name) {
  const auto dir = std::filesystem::path(testing::TempDir()) / ("recoil_render_" + name);
  std::filesystem::remove_all(dir);
  return dir.string();
}

TEST_F(Render, TheDrawnSlideMovesByTheSimulatedSlideTravel) {
  const scene::Geometry g = p64_geometry();
  const Pose initial = pose(0, 0, 0, 0), back = pose(0, 0, 0, 0.025);
  const scene::Scene sc0 = scene::build_scene(g, initial, initial, {}, plain());
  const scene::Scene sc1 = scene::build_scene(g, back, initial, {}, plain());
  const image::Image img0 = context_->render(sc0, 1280, 720);
  const image::Image img1 = context_->render(sc1, 1280, 720);

  // A row through the slide's upper half, clear of the frame and the hand.
  const int row = row_of(sc0, g.a + 0.002);
  const int x0 = rightmost_slide_pixel(img0, row), x1 = rightmost_slide_pixel(img1, row);
  ASSERT_GT(x0, 0);
  ASSERT_GT(x1, 0);
  const double px_per_m = 1280.0 / sc0.view.width();
  EXPECT_NEAR(x1 - x0, 0.025 * px_per_m, 2.0);
  // And the rear face sits at b + slide_length / 2 behind the receiver mass centre (pixel x0
  // spans [x0, x0 + 1); the outline starts there).
  EXPECT_NEAR(x0 + 1, (g.b + 0.5 * g.slide_length - sc0.view.x_min) * px_per_m, 2.0);
}

TEST_F(Render, PositivePhiPutsTheMuzzleEndHigherThanTheRear) {
  const scene::Geometry g = p64_geometry();
  const Pose level = pose(0, 0, 0, 0);
  for (const double phi : {0.1, -0.1}) {
    const scene::Scene sc = scene::build_scene(g, pose(phi, 0, 0, 0), level, {}, plain());
    const image::Image img = context_->render(sc, 1280, 720);
    // Slide top edge near its front and near its rear (columns at phi = 0).
    const int front = topmost_slide_pixel(img, column_of(sc, g.b - 0.5 * g.slide_length + 0.025));
    const int rear = topmost_slide_pixel(img, column_of(sc, g.b + 0.5 * g.slide_length - 0.030));
    ASSERT_GT(front, 0);
    ASSERT_GT(rear, 0);
    if (phi > 0)
      EXPECT_LT(front, rear - 10) << "muzzle up = climb: the front is higher (smaller row)";
    else
      EXPECT_GT(front, rear + 10);
  }
}

// Topmost pixel of the barrel's colour down a column (-1 if none).
int topmost_barrel_pixel(const image::Image& img, int column) {
  for (int y = 0; y < img.height; ++y)
    if (is_colour(img, column, y, scene::palette::barrel)) return y;
  return -1;
}

// The locked breech with the slide at the rear: the barrel's hood shows in the slide's cut-away,
// and tilting the barrel by th_max drops it by (x - x_K) tan theta at a column x behind the tilt
// centre K (docs/model.md: the barrel turns about K, theta > 0 drops the breech end).
TEST_F(Render, TheTiltedBarrelsBreechEndIsDrawnLowerByTheTilt) {
  const scene::Geometry g = test::g17_geometry();
  const double th = 0.018, s_b = 0.005;
  const Pose level = test::barrel_pose(0, 0, 0, 0.033, s_b, 0.0), tilted = test::barrel_pose(0, 0, 0, 0.033, s_b, th);
  const scene::Scene sc0 = scene::build_scene(g, level, level, {}, plain());
  const scene::Scene sc1 = scene::build_scene(g, tilted, level, {}, plain());
  const image::Image img0 = context_->render(sc0, 1280, 720), img1 = context_->render(sc1, 1280, 720);
  // 4 mm ahead of the barrel's breech end: on the hood, inside the cut-away.
  const scene::TiltingBarrel& tb = *g.tilting_barrel;
  const double x_k = tb.d_b - tb.l_p + s_b, x = x_k + tb.length - tb.muzzle_ahead - 0.004;
  const int column = column_of(sc0, x);
  const int y0 = topmost_barrel_pixel(img0, column), y1 = topmost_barrel_pixel(img1, column);
  ASSERT_GT(y0, 0);
  ASSERT_GT(y1, 0);
  const double px_per_m = 720.0 / sc0.view.height();
  EXPECT_NEAR(y1 - y0, (x - x_k) * std::tan(th) * px_per_m, 1.5) << "about 7 px at 1280x720";
  EXPECT_GE(y1 - y0, 5);
}

TEST_F(Render, TheImageHasTheRequestedSize) {
  const Pose p = pose(0, 0, 0, 0);
  const image::Image img = context_->render(scene::build_scene(p64_geometry(), p, p, {}, plain(321, 203)), 321, 203);
  EXPECT_EQ(img.width, 321);
  EXPECT_EQ(img.height, 203);
  EXPECT_EQ(img.rgba.size(), 4u * 321 * 203);
}

TEST_F(Render, TheHudIsDrawnAsTextInTheTopRightCorner) {
  const Pose p = pose(0, 0, 0, 0.01);
  scene::FrameOptions with = plain(), without = plain();
  with.hud = true;
  auto dark_pixels = [&](const scene::FrameOptions& o) {
    const image::Image img = context_->render(scene::build_scene(p64_geometry(), p, p, {}, o), 1280, 720);
    int n = 0;
    for (int y = 20; y < 140; ++y)
      for (int x = 1000; x < 1260; ++x) n += img.at(x, y)[0] < 100;
    return n;
  };
  EXPECT_GT(dark_pixels(with), 200);
  EXPECT_EQ(dark_pixels(without), 0);
}

TEST_F(Render, AnImpossibleSizeThrowsOutputErrorWithAClearMessage) {
  const Pose p = pose(0, 0, 0, 0);
  const scene::Scene sc = scene::build_scene(p64_geometry(), p, p, {}, plain());
  try {
    context_->render(sc, 0, 0);
    FAIL() << "0x0 rendered";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("0x0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("at least 1 pixel"), std::string::npos) << e.what();
  }
  try {
    context_->render(sc, 100000, 100000);
    FAIL() << "100000x100000 rendered";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("100000x100000"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("at most"), std::string::npos) << e.what();
  }
  // The context is still usable afterwards.
  EXPECT_EQ(context_->render(sc, 64, 36).width, 64);
}

TEST_F(Render, TheFramesWriterWritesOneZeroPaddedPngPerPoseAtTheRequestedSize) {
  const std::vector<Pose> poses{pose(0, 0, 0, 0, 0.0), pose(0.02, 0.001, 0, 0.01, 0.001),
                                pose(0.05, 0.002, 0, 0.02, 0.002)};
  scene::FrameOptions o;
  o.width = 160;
  o.height = 90;
  const std::string dir = temp_dir("frames");
  const std::vector<std::string> paths = write_frames(*context_, p64_geometry(), poses, o, dir);
  ASSERT_EQ(paths.size(), 3u);
  for (size_t i = 0; i < paths.size(); ++i) {
    EXPECT_EQ(std::filesystem::path(paths[i]).filename(), "frame_000" + std::to_string(i) + ".png");
    const image::Image img = image::read_png(paths[i]);
    EXPECT_EQ(img.width, 160);
    EXPECT_EQ(img.height, 90);
  }
  // What was written is what was drawn, mapped onto the animation's 64-colour palette, and
  // looks the same.
  const std::vector<Pose> before(poses.begin(), poses.begin() + 2);
  const image::Image drawn =
      context_->render(scene::build_scene(p64_geometry(), poses[2], poses[0], before, o), 160, 90);
  const image::Image written = image::read_png(paths[2]);
  ASSERT_EQ(written.rgba.size(), drawn.rgba.size());
  double error = 0;
  for (size_t i = 0; i < written.rgba.size(); i += 4)
    for (int k = 0; k < 3; ++k) error += std::abs(int(written.rgba[i + k]) - int(drawn.rgba[i + k]));
  EXPECT_LT(error / (3.0 * 160 * 90), 1.0) << "mean error in levels of 255";
}

TEST_F(Render, EveryFrameOfAnAnimationHasTheSamePalette) {
  std::vector<Pose> poses;
  for (int i = 0; i < 12; ++i) poses.push_back(pose(0.01 * i, 0.0003 * i, 0, 0.0025 * i, 0.001 * i));
  const std::vector<std::string> paths =
      write_frames(*context_, p64_geometry(), poses, plain(160, 90), temp_dir("pal"));
  // The PLTE chunk follows the 13-byte IHDR: the same bytes in every file.
  auto plte = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t at = bytes.find("PLTE");
    if (at == std::string::npos || at < 4) return std::string();
    size_t length = 0;
    for (size_t k = at - 4; k < at; ++k) length = length << 8 | static_cast<unsigned char>(bytes[k]);
    return bytes.substr(at, 4 + length);
  };
  const std::string first = plte(paths.front());
  ASSERT_FALSE(first.empty());
  for (const std::string& p : paths) EXPECT_EQ(plte(p), first) << p;
}

TEST_F(Render, TheFramesWriterNamesADirectoryItCannotCreate) {
  const Pose p = pose(0, 0, 0, 0);
  try {
    write_frames(*context_, p64_geometry(), {p}, plain(32, 18), "/proc/recoil-frames");
    FAIL() << "no exception";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/recoil-frames"), std::string::npos) << e.what();
  }
}

TEST_F(Render, TheContactSheetTilesTheKeyPosesInTheGivenColumns) {
  std::vector<Pose> keys;
  for (int k = 0; k < 5; ++k) keys.push_back(pose(0.01 * k, 0.0005 * k, 0, 0.005 * k, 0.001 * k));
  scene::FrameOptions tile;
  tile.width = 120;
  tile.height = 68;
  const std::string path = temp_dir("sheet") + ".png";
  write_contact_sheet(*context_, p64_geometry(), keys, tile, path, 3);
  const image::Image sheet = image::read_png(path);
  EXPECT_EQ(sheet.width, 3 * 120);
  EXPECT_EQ(sheet.height, 2 * 68);
  EXPECT_THROW(write_contact_sheet(*context_, p64_geometry(), keys, tile, path, 0), OutputError);
}

}  // namespace
}  // namespace recoil::gl
