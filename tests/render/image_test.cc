// PNG writing and reading (libpng), round trips and failures.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "render/image/image.h"

namespace recoil::image {
namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::path(testing::TempDir()) / ("recoil_image_" + name)).string();
}

Image pattern(int w, int h) {
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t* p = img.at(x, y);
      p[0] = static_cast<uint8_t>(7 * x + 3 * y);
      p[1] = static_cast<uint8_t>(11 * y);
      p[2] = static_cast<uint8_t>(x * y);
      p[3] = static_cast<uint8_t>(255 - x);
    }
  return img;
}

TEST(Png, RoundTripKeepsTheSizeAndEveryPixel) {
  const Image img = pattern(37, 23);
  const std::string path = temp_path("round_trip.png");
  write_png(img, path);
  const Image back = read_png(path);
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.height, 23);
  EXPECT_EQ(back.rgba, img.rgba);
}

TEST(Png, ABottomUpBufferIsWrittenTopRowFirst) {
  const Image img = pattern(5, 4);
  Image flipped(5, 4);
  for (int y = 0; y < 4; ++y) std::copy_n(img.at(0, y), 20, flipped.at(0, 3 - y));
  const std::string path = temp_path("bottom_up.png");
  write_png(path, 5, 4, flipped.rgba.data(), RowOrder::BottomUp);
  EXPECT_EQ(read_png(path).rgba, img.rgba);
}

TEST(Png, AnUnwritablePathThrowsOutputErrorNamingTheFile) {
  const std::string path = "/nonexistent-recoil-dir/frame.png";
  try {
    write_png(pattern(4, 4), path);
    FAIL() << "no exception";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(Png, AnEmptyImageIsRefusedNotWritten) { EXPECT_THROW(write_png(Image{}, temp_path("empty.png")), OutputError); }

TEST(Png, AMissingFileThrowsOutputErrorNamingTheFile) {
  try {
    read_png("/nonexistent-recoil-dir/none.png");
    FAIL() << "no exception";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-recoil-dir/none.png"), std::string::npos);
  }
}

// A flat drawing as the frames are: a background, two filled discs with 4x4-supersampled
// (anti-aliased) edges, a diagonal band blending into the background.
Image flat_drawing(int w, int h) {
  const uint8_t bg[3] = {250, 250, 248}, a[3] = {90, 96, 104}, b[3] = {30, 80, 160};
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double cov_a = 0, cov_b = 0;
      for (int sy = 0; sy < 4; ++sy)
        for (int sx = 0; sx < 4; ++sx) {
          const double px = x + (sx + 0.5) / 4, py = y + (sy + 0.5) / 4;
          cov_a += ((px - 0.3 * w) * (px - 0.3 * w) + (py - 0.5 * h) * (py - 0.5 * h) < 0.09 * h * h) / 16.0;
          cov_b += ((px - 0.65 * w) * (px - 0.65 * w) + (py - 0.4 * h) * (py - 0.4 * h) < 0.04 * h * h) / 16.0;
        }
      uint8_t* p = img.at(x, y);
      for (int k = 0; k < 3; ++k) {
        double v = bg[k] * (1 - cov_a) + a[k] * cov_a;
        v = v * (1 - cov_b) + b[k] * cov_b;
        if (std::abs(x - y) < 3) v = 0.5 * v + 0.5 * (40 + 20 * k);  // a translucent stroke
        p[k] = static_cast<uint8_t>(std::lround(v));
      }
    }
  return img;
}

int png_colour_type(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char header[26] = {};
  in.read(header, sizeof header);
  return static_cast<unsigned char>(header[25]);  // IHDR colour type: 2 RGB, 3 palette, 6 RGBA
}

TEST(Palette, AnImageWithFewColoursKeepsEveryPixelExactly) {
  Image img(40, 30, 0xffffffff);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) {
      uint8_t* p = img.at(x, y);
      p[0] = static_cast<uint8_t>(60 * (x / 10)), p[1] = static_cast<uint8_t>(80 * (y / 10)), p[2] = 7;
    }
  const std::string path = temp_path("few.png");
  write_png(img, path, {6, true, 64});
  EXPECT_EQ(png_colour_type(path), 3);
  const Image back = read_png(path);
  ASSERT_EQ(back.rgba.size(), img.rgba.size());
  EXPECT_EQ(back.rgba, img.rgba);
}

TEST(Palette, AnAntialiasedDrawingStaysWithinAFewLevelsWith64Colours) {
  const Image img = flat_drawing(320, 180);
  const Indexed q = quantize(img, 64);
  ASSERT_LE(q.palette.size(), 3u * 64);
  ASSERT_EQ(q.index.size(), 320u * 180);
  double sum = 0;
  int worst = 0;
  for (size_t i = 0; i < q.index.size(); ++i) {
    ASSERT_LT(3u * q.index[i] + 2, q.palette.size());
    for (int k = 0; k < 3; ++k) {
      const int d = std::abs(int(q.palette[3 * q.index[i] + k]) - int(img.rgba[4 * i + k]));
      sum += d;
      worst = std::max(worst, d);
    }
  }
  // The mean error in levels of 255 (invisible below ~2) and the worst single channel.
  EXPECT_LT(sum / (3.0 * q.index.size()), 1.0);
  EXPECT_LT(worst, 24);
  // The flat colours themselves are exact: the background pixel maps to itself.
  const uint8_t* bg = q.palette.data() + 3 * q.index[319];  // (319, 0): background
  EXPECT_EQ(int(bg[0]), 250);
  EXPECT_EQ(int(bg[1]), 250);
  EXPECT_EQ(int(bg[2]), 248);
}

TEST(Palette, APalettePngIsSmallerThanTheRgbOne) {
  const Image img = flat_drawing(320, 180);
  const std::string rgb = temp_path("rgb.png"), pal = temp_path("pal.png");
  write_png(img, rgb, {2, true});
  write_png(img, pal, {2, true, 64});
  EXPECT_EQ(png_colour_type(pal), 3);
  EXPECT_LT(std::filesystem::file_size(pal), std::filesystem::file_size(rgb));
}

TEST(Palette, ABadColourCountThrowsOutputError) {
  const Image img = flat_drawing(16, 9);
  EXPECT_THROW(quantize(img, 1), OutputError);
  EXPECT_THROW(quantize(img, 257), OutputError);
  EXPECT_THROW(write_png(img, temp_path("bad.png"), {2, true, 300}), OutputError);
}

}  // namespace
}  // namespace recoil::image
