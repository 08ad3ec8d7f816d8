// Text over rendered frames: labels at world points and the HUD block, drawn with Pango on
// the pixels wrapped as a Cairo ARGB32 surface.
#pragma once
#include <cstdint>
#include <memory>
#include <string>

#include "render/scene/scene.h"

namespace recoil::gl {

class TextPainter {
 public:
  /// Loads `family` and checks that Pango really found it (not a substitute).
  /// Throws recoil::OutputError naming the missing font and the package to install.
  explicit TextPainter(const std::string& family = "DejaVu Sans");
  ~TextPainter();
  TextPainter(const TextPainter&) = delete;
  TextPainter& operator=(const TextPainter&) = delete;

  /// Byte order of the pixels drawn on: Cairo's ARGB32 (B, G, R, A bytes on little-endian) or
  /// R, G, B, A (image::Image), which Cairo draws as ARGB32 with red and blue swapped in every
  /// colour (exact: the text is greyscale-antialiased, never subpixel).
  enum class Order { Bgra, Rgba };

  /// Draws the labels and the HUD of `scene` onto `pixels`: top-down rows, `stride` bytes per
  /// row, opaque, width x height pixels. Throws recoil::OutputError on a Cairo failure.
  void draw(const scene::Scene& scene, uint8_t* pixels, int width, int height, int stride, Order order = Order::Bgra);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace recoil::gl
