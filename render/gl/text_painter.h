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

  /// Draws the labels and the HUD of `scene` onto `bgra`: top-down rows, `stride` bytes per
  /// row, Cairo ARGB32 layout (B, G, R, A bytes on little-endian), width x height pixels.
  /// Throws recoil::OutputError on a Cairo failure.
  void draw(const scene::Scene& scene, uint8_t* bgra, int width, int height, int stride);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace recoil::gl
