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

// Adds the colours of `image` to `table` (counts); false when the table filled up.
bool add_histogram(const Image& image, ColourTable& table, size_t& distinct) {
  const size_t n = static_cast<size_t>(image.width) * static_cast<size_t>(image.height);
  const uint8_t* px = image.rgba.data();
  // Runs of one colour (the common case) cost one compare.
  uint32_t last = ColourTable::kEmpty, *last_slot = nullptr;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t rgb = rgb_of(px + 4 * i);
    if (rgb != last) {
      last = rgb;
      last_slot = table.find_or_add(rgb, distinct);
      if (!last_slot) return false;
    }
    ++*last_slot;
  }
  return true;
}

// The histogram of the images in one table (it starts cache-sized, a frame has a few thousand
// colours, and grows when it fills; millions of colours, a photograph, keep those seen so far),
// as colours sorted by value, so that the cut does not depend on the table's layout.
std::vector<Colour> histogram(const std::vector<const Image*>& images, ColourTable& table) {
  size_t distinct = 0;
  for (int bits = 15;; bits += 3) {
    table.reset(bits);
    distinct = 0;
    bool full = false;
    for (const Image* image : images)
      if (!add_histogram(*image, table, distinct)) {
        full = true;
        break;
      }
    if (!full || bits >= 21) break;
  }
  std::vector<Colour> colours;
  colours.reserve(distinct);
  table.each([&](uint32_t rgb, uint32_t count) {
    colours.push_back({{int(rgb >> 16), int(rgb >> 8 & 0xff), int(rgb & 0xff)}, count, rgb});
  });
  std::sort(colours.begin(), colours.end(), [](const Colour& a, const Colour& b) { return a.rgb < b.rgb; });
  return colours;
}

// The exact colours when there are at most max_colours, else the variance cut's box means.
std::vector<uint8_t> cut(std::vector<Colour>& colours, int max_colours) {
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
      const double at = b.mean[axis];
      auto mid = std::stable_partition(colours.begin() + b.begin, colours.begin() + b.end,
                                       [&](const Colour& c) { return c.c[axis] < at; });
      size_t m = static_cast<size_t>(mid - colours.begin());
      if (m == b.begin || m == b.end) m = b.begin + (b.end - b.begin) / 2;
      *worst = make_box(colours, b.begin, m);
      boxes.push_back(make_box(colours, m, b.end));
    }
    for (const Box& b : boxes) entries.push_back({int(b.mean[0] + 0.5), int(b.mean[1] + 0.5), int(b.mean[2] + 0.5)});
  }
  std::vector<uint8_t> palette;
  palette.reserve(3 * entries.size());
  for (const auto& e : entries)
    for (int k = 0; k < 3; ++k) palette.push_back(static_cast<uint8_t>(std::clamp(e[k], 0, 255)));
  return palette;
}

void check_count(int max_colours) {
  if (max_colours < 2 || max_colours > 256)
    throw OutputError("palette: the number of colours must be 2..256, got " + std::to_string(max_colours));
}

void check_buffer(const Image& image) {
  if (image.rgba.size() != 4 * static_cast<size_t>(image.width) * static_cast<size_t>(image.height))
    throw OutputError("palette: the pixel buffer does not match the image size");
}

}  // namespace

// The nearest entry of each colour met, in an open-addressing table of its own.
struct PaletteMapper::Cache {
  ColourTable table;
  size_t distinct = 0;
};

PaletteMapper::PaletteMapper(std::vector<uint8_t> palette) : palette_(std::move(palette)), cache_(new Cache) {
  if (palette_.empty() || palette_.size() % 3 != 0 || palette_.size() > 3 * 256)
    throw OutputError("palette: 1..256 RGB entries expected, got " + std::to_string(palette_.size()) + " bytes");
  cache_->table.reset(15);
}

PaletteMapper::~PaletteMapper() = default;
PaletteMapper::PaletteMapper(PaletteMapper&&) noexcept = default;
PaletteMapper& PaletteMapper::operator=(PaletteMapper&&) noexcept = default;

uint8_t PaletteMapper::nearest(uint32_t rgb) const {
  const int r = int(rgb >> 16), g = int(rgb >> 8 & 0xff), b = int(rgb & 0xff);
  uint32_t best = 0;
  int best_d = 1 << 30;
  for (size_t k = 0; 3 * k < palette_.size(); ++k) {
    const int dr = r - palette_[3 * k], dg = g - palette_[3 * k + 1], db = b - palette_[3 * k + 2];
    const int d = dr * dr + dg * dg + db * db;
    if (d < best_d) best_d = d, best = static_cast<uint32_t>(k);
  }
  return static_cast<uint8_t>(best);
}

void PaletteMapper::map(const Image& image, Indexed& out) {
  check_buffer(image);
  const size_t n = static_cast<size_t>(image.width) * static_cast<size_t>(image.height);
  out.width = image.width;
  out.height = image.height;
  out.palette = palette_;
  out.index.resize(n);
  const uint8_t* px = image.rgba.data();
  // Runs of one colour cost one compare of pixel words (alpha masked off); a colour's entry is
  // found once (a cache slot holds index + 1, 0 while unknown) and the cache restarts when it
  // fills.
  uint32_t last = ColourTable::kEmpty;
  uint8_t last_index = 0;
  uint8_t* index = out.index.data();
  for (size_t i = 0; i < n; ++i) {
    uint32_t word;
    std::memcpy(&word, px + 4 * i, 4);
    if ((word & 0x00ffffffu) != last) {  // little-endian R, G, B in the low three bytes
      last = word & 0x00ffffffu;
      const uint32_t rgb = rgb_of(px + 4 * i);
      uint32_t* slot = cache_->table.find_or_add(rgb, cache_->distinct);
      if (!slot) {
        cache_->table.reset(15);
        cache_->distinct = 0;
        slot = cache_->table.find_or_add(rgb, cache_->distinct);
      }
      if (*slot == 0) *slot = nearest(rgb) + 1u;
      last_index = static_cast<uint8_t>(*slot - 1);
    }
    index[i] = last_index;
  }
}

std::vector<uint8_t> make_palette(const std::vector<const Image*>& images, int max_colours) {
  check_count(max_colours);
  for (const Image* image : images) check_buffer(*image);
  ColourTable table;
  std::vector<Colour> colours = histogram(images, table);
  if (colours.empty()) return {0, 0, 0};
  return cut(colours, max_colours);
}

Indexed quantize(const Image& image, int max_colours) {
  check_count(max_colours);
  check_buffer(image);
  // One table per thread, reused (frames are quantized on several threads at once).
  thread_local ColourTable table;
  std::vector<Colour> colours = histogram({&image}, table);
  Indexed out;
  out.width = image.width;
  out.height = image.height;
  out.palette = colours.empty() ? std::vector<uint8_t>{0, 0, 0} : cut(colours, max_colours);
  PaletteMapper(out.palette).map(image, out);
  return out;
}

}  // namespace recoil::image
