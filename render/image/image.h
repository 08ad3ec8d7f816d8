// RGBA images and PNG files (libpng). Pixels are 8-bit RGBA, rows top-down.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace recoil::image {

/// An 8-bit RGBA image; row 0 is the top row, `rgba.size() == 4 * width * height`.
struct Image {
  int width = 0;              ///< pixels
  int height = 0;             ///< pixels
  std::vector<uint8_t> rgba;  ///< R, G, B, A per pixel, rows top-down, no padding

  Image() = default;
  /// A width x height image filled with one colour (default opaque black).
  Image(int w, int h, uint32_t rgba_fill = 0x000000ff);

  /// Pointer to pixel (x, y), y counted from the top.
  uint8_t* at(int x, int y) { return rgba.data() + 4 * (static_cast<size_t>(y) * width + x); }
  const uint8_t* at(int x, int y) const { return rgba.data() + 4 * (static_cast<size_t>(y) * width + x); }
};

/// Order of the rows in a pixel buffer handed to write_png.
enum class RowOrder { TopDown, BottomUp };

/// Tuning of the PNG encoder; the defaults favour speed (docs/dependencies.md: ~8 ms per 1280x720).
struct PngOptions {
  int zlib_level = 2;       ///< 0..9
  bool drop_alpha = false;  ///< write RGB (the buffer stays RGBA): 25 % less to compress for opaque frames
  /// > 0: write an 8-bit palette PNG of at most this many colours (2..256; opaque images, alpha
  /// dropped), quantized by quantize(). A flat 1280x720 frame: ~4x smaller and faster to encode.
  int palette_colours = 0;
  /// zlib's strategy: 0 (Z_DEFAULT_STRATEGY) or 3 (Z_RLE: runs only; fast, and for flat
  /// drawings with the UP filter within ~15 % of level 6's size).
  int zlib_strategy = 0;
  /// Palette rows: the UP filter (a row like the one above compresses to zeros) instead of none.
  bool filter_up = false;
};

/// A palette image: `index` holds one palette entry per pixel (rows top-down), `palette` three
/// bytes (R, G, B) per entry.
struct Indexed {
  int width = 0, height = 0;
  std::vector<uint8_t> palette;
  std::vector<uint8_t> index;
};

/// Reduces `image` (alpha ignored) to at most `max_colours` (2..256) colours: the exact colours
/// when there are no more, otherwise a variance-splitting cut of the colour histogram with each
/// pixel mapped to its nearest entry. Throws recoil::OutputError for a bad count or buffer.
Indexed quantize(const Image& image, int max_colours);

/// A palette for many images (the frames of an animation): the variance cut of their joint
/// histogram, as quantize() makes it for one image (3 bytes per entry, at most max_colours).
/// Throws recoil::OutputError for a bad count or buffer.
std::vector<uint8_t> make_palette(const std::vector<const Image*>& images, int max_colours);

/// Maps images onto one fixed palette, each colour to its nearest entry (squared RGB distance,
/// the first of equals); remembers the entry of every colour it met, so that the frames of an
/// animation cost a table look-up a run of pixels. One per thread.
class PaletteMapper {
 public:
  /// `palette`: 3 bytes (R, G, B) per entry, 1..256 entries. Throws recoil::OutputError.
  explicit PaletteMapper(std::vector<uint8_t> palette);
  ~PaletteMapper();
  PaletteMapper(PaletteMapper&&) noexcept;
  PaletteMapper& operator=(PaletteMapper&&) noexcept;

  /// `image` (alpha ignored) as indices into the palette, into `out` (its memory reused).
  void map(const Image& image, Indexed& out);
  const std::vector<uint8_t>& palette() const { return palette_; }

 private:
  struct Cache;
  uint8_t nearest(uint32_t rgb) const;
  std::vector<uint8_t> palette_;
  std::unique_ptr<Cache> cache_;
};

/// Writes `image` to `path` as an 8-bit RGBA PNG.
/// Throws recoil::OutputError naming the file when it cannot be opened or written.
void write_png(const Image& image, const std::string& path, const PngOptions& options = {});

/// Writes a palette image as an 8-bit palette PNG (options.zlib_level, .zlib_strategy and
/// .filter apply). Throws recoil::OutputError naming the file.
void write_png(const Indexed& indexed, const std::string& path, const PngOptions& options = {});

/// Writes a raw RGBA buffer of `width` x `height` (stride 4 * width) as a PNG; a bottom-up
/// buffer is flipped by the order of the row pointers, not copied.
/// Throws recoil::OutputError naming the file.
void write_png(const std::string& path, int width, int height, const uint8_t* rgba, RowOrder order,
               const PngOptions& options = {});

/// Reads any PNG into 8-bit RGBA (for tests and tools).
/// Throws recoil::OutputError naming the file when it cannot be read or decoded.
Image read_png(const std::string& path);

}  // namespace recoil::image
