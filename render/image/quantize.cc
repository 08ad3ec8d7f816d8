// Colour quantization for palette PNGs of flat drawings: exact when the image has few colours,
// otherwise a variance-splitting cut of the colour histogram (the box with the largest squared
// error is split at its mean along its widest axis) and each colour mapped to its nearest entry.
#include <algorithm>
#include <array>
#include <cstring>

#include "common/error.h"
#include "render/image/image.h"

namespace recoil::image {
namespace {

// Open-addressing table of the distinct RGB colours (alpha ignored: frames are opaque).
class ColourTable {
 public:
  static constexpr uint32_t kEmpty = 0xffffffffu;
  // Empties the table and sizes it to 2^bits slots, reusing its memory.
  void reset(int bits) {
    mask_ = (1u << bits) - 1;
    keys_.assign(mask_ + 1, kEmpty);
    values_.assign(mask_ + 1, 0);
  }
  // The slot of `rgb`, inserting it; returns nullptr when the table is half full.
  uint32_t* find_or_add(uint32_t rgb, size_t& distinct) {
    uint32_t h = (rgb * 2654435761u) >> 8;
    for (;; ++h) {
      const uint32_t i = h & mask_;
      if (keys_[i] == rgb) return &values_[i];
      if (keys_[i] == kEmpty) {
        if (2 * (distinct + 1) > keys_.size()) return nullptr;
        keys_[i] = rgb;
        ++distinct;
        return &values_[i];
      }
    }
  }
  uint32_t* find(uint32_t rgb) {
    for (uint32_t h = (rgb * 2654435761u) >> 8;; ++h) {
      const uint32_t i = h & mask_;
      if (keys_[i] == rgb) return &values_[i];
      if (keys_[i] == kEmpty) return nullptr;
    }
  }
  template <class F>
  void each(F f) {
    for (size_t i = 0; i < keys_.size(); ++i)
      if (keys_[i] != kEmpty) f(keys_[i], values_[i]);
  }

 private:
  uint32_t mask_ = 0;
  std::vector<uint32_t> keys_, values_;
};

uint32_t rgb_of(const uint8_t* p) { return uint32_t(p[0]) << 16 | uint32_t(p[1]) << 8 | p[2]; }

struct Colour {
  int c[3];
  uint32_t count;
  uint32_t rgb;
};

struct Box {
  size_t begin, end;  // range of colours
  double sse;         // weighted squared error about the mean
  int axis;           // the axis of largest variance
  double mean[3];
};

Box make_box(const std::vector<Colour>& colours, size_t begin, size_t end) {
  Box b{begin, end, 0.0, 0, {0, 0, 0}};
  double n = 0, s[3] = {0, 0, 0}, s2[3] = {0, 0, 0};
  for (size_t i = begin; i < end; ++i) {
    const double w = colours[i].count;
    n += w;
    for (int k = 0; k < 3; ++k) s[k] += w * colours[i].c[k], s2[k] += w * colours[i].c[k] * colours[i].c[k];
  }
  double best = -1;
  for (int k = 0; k < 3; ++k) {
    b.mean[k] = s[k] / n;
    const double var = s2[k] - s[k] * s[k] / n;
    b.sse += var;
    if (var > best) best = var, b.axis = k;
  }
  if (end - begin < 2) b.sse = 0;
  return b;
}

}  // namespace

Indexed quantize(const Image& image, int max_colours) {
  if (max_colours < 2 || max_colours > 256)
    throw OutputError("palette: the number of colours must be 2..256, got " + std::to_string(max_colours));
  const size_t n = static_cast<size_t>(image.width) * static_cast<size_t>(image.height);
  if (image.rgba.size() != 4 * n) throw OutputError("palette: the pixel buffer does not match the image size");

  // Histogram of distinct colours; runs of one colour (the common case) cost one compare. The
  // table starts cache-sized (a frame has a few thousand colours) and grows when it fills; one
  // per thread, reused (frames are quantized on several threads at once).
  thread_local ColourTable table;
  size_t distinct = 0;
  const uint8_t* px = image.rgba.data();
  uint32_t last = ColourTable::kEmpty, *last_slot = nullptr;
  for (int bits = 15;; bits += 3) {
    table.reset(bits);
    distinct = 0;
    last = ColourTable::kEmpty;
    bool full = false;
    for (size_t i = 0; i < n && !full; ++i) {
      const uint32_t rgb = rgb_of(px + 4 * i);
      if (rgb != last) {
        last = rgb;
        last_slot = table.find_or_add(rgb, distinct);
        full = !last_slot;
        if (full) break;
      }
      ++*last_slot;
    }
    if (!full) break;
    if (bits >= 21) {  // millions of colours (a photograph): the cut uses those seen so far
      break;
    }
  }
  std::vector<Colour> colours;
  colours.reserve(distinct);
  table.each([&](uint32_t rgb, uint32_t count) {
    colours.push_back({{int(rgb >> 16), int(rgb >> 8 & 0xff), int(rgb & 0xff)}, count, rgb});
  });

  Indexed out;
  out.width = image.width;
  out.height = image.height;
  std::vector<std::array<int, 3>> entries;
  if (colours.size() <= static_cast<size_t>(max_colours)) {
    for (const Colour& c : colours) entries.push_back({c.c[0], c.c[1], c.c[2]});
  } else {
    std::vector<Box> boxes{make_box(colours, 0, colours.size())};
    while (boxes.size() < static_cast<size_t>(max_colours)) {
      auto worst =
          std::max_element(boxes.begin(), boxes.end(), [](const Box& a, const Box& b) { return a.sse < b.sse; });
      if (worst->sse <= 0) break;
      const Box b = *worst;
      const int axis = b.axis;
      const double cut = b.mean[axis];
      auto mid = std::partition(colours.begin() + b.begin, colours.begin() + b.end,
                                [&](const Colour& c) { return c.c[axis] < cut; });
      size_t m = static_cast<size_t>(mid - colours.begin());
      if (m == b.begin || m == b.end) m = b.begin + (b.end - b.begin) / 2;
      *worst = make_box(colours, b.begin, m);
      boxes.push_back(make_box(colours, m, b.end));
    }
    for (const Box& b : boxes) entries.push_back({int(b.mean[0] + 0.5), int(b.mean[1] + 0.5), int(b.mean[2] + 0.5)});
  }
  out.palette.reserve(3 * entries.size());
  for (const auto& e : entries)
    for (int k = 0; k < 3; ++k) out.palette.push_back(static_cast<uint8_t>(std::clamp(e[k], 0, 255)));

  // Each distinct colour to its nearest entry (squared RGB distance), stored in the table.
  const auto nearest = [&](int r, int g, int b) {
    uint32_t best = 0;
    int best_d = 1 << 30;
    for (size_t k = 0; k < entries.size(); ++k) {
      const int dr = r - entries[k][0], dg = g - entries[k][1], db = b - entries[k][2];
      const int d = dr * dr + dg * dg + db * db;
      if (d < best_d) best_d = d, best = static_cast<uint32_t>(k);
    }
    return best;
  };
  table.each(
      [&](uint32_t rgb, uint32_t& value) { value = nearest(int(rgb >> 16), int(rgb >> 8 & 0xff), int(rgb & 0xff)); });

  out.index.resize(n);
  last = ColourTable::kEmpty;
  uint8_t last_index = 0;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t rgb = rgb_of(px + 4 * i);
    if (rgb != last) {
      last = rgb;
      const uint32_t* slot = table.find(rgb);
      last_index = static_cast<uint8_t>(slot ? *slot : nearest(int(rgb >> 16), int(rgb >> 8 & 0xff), int(rgb & 0xff)));
    }
    out.index[i] = last_index;
  }
  return out;
}

}  // namespace recoil::image
