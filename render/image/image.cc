#include "render/image/image.h"

namespace recoil::image {

Image::Image(int w, int h, uint32_t rgba_fill)
    : width(w), height(h), rgba(4 * static_cast<size_t>(w > 0 ? w : 0) * (h > 0 ? h : 0)) {
  const uint8_t px[4] = {static_cast<uint8_t>(rgba_fill >> 24), static_cast<uint8_t>(rgba_fill >> 16),
                         static_cast<uint8_t>(rgba_fill >> 8), static_cast<uint8_t>(rgba_fill)};
  for (size_t i = 0; i < rgba.size(); i += 4)
    for (int c = 0; c < 4; ++c) rgba[i + c] = px[c];
}

}  // namespace recoil::image
