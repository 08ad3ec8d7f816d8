// PNG writing and reading (libpng), round trips and failures.
#include <gtest/gtest.h>

#include <filesystem>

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

}  // namespace
}  // namespace recoil::image
