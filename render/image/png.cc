// PNG writing and reading with libpng. Every libpng call is covered by the error callback
// (longjmp back into a function that holds no C++ objects) and reported as an OutputError
// naming the file.
#include <png.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <vector>

#include "common/error.h"
#include "render/image/image.h"

namespace recoil::image {
namespace {

constexpr size_t kWhySize = 256;

// libpng error callback: keep the message, jump back to the setjmp in encode().
[[noreturn]] void on_png_error(png_structp png, png_const_charp message) {
  auto* why = static_cast<char*>(png_get_error_ptr(png));
  std::snprintf(why, kWhySize, "%s", message ? message : "unknown libpng error");
  png_longjmp(png, 1);
}

// Warnings (e.g. about ancillary chunks) do not make a file unusable: not reported.
void on_png_warning(png_structp, png_const_charp) {}

// The libpng write sequence. Only plain C data lives in this frame, so the longjmp of an
// error is well defined. Returns false with `why` filled on any failure.
// `palette` (3 bytes per entry, `palette_size` entries) makes it an 8-bit palette PNG whose rows
// hold one index per pixel.
bool encode(FILE* fp, int width, int height, png_bytep* rows, const PngOptions& options, const uint8_t* palette,
            int palette_size, char* why) {
  const bool drop_alpha = options.drop_alpha;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, why, on_png_error, on_png_warning);
  if (!png) {
    std::snprintf(why, kWhySize, "libpng: cannot create the write structure (out of memory?)");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    std::snprintf(why, kWhySize, "libpng: cannot create the info structure (out of memory?)");
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, fp);
  const int colour_type = palette ? PNG_COLOR_TYPE_PALETTE : drop_alpha ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGBA;
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, colour_type,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (palette) {
    png_color entries[256];
    for (int i = 0; i < palette_size; ++i) entries[i] = {palette[3 * i], palette[3 * i + 1], palette[3 * i + 2]};
    png_set_PLTE(png, info, entries, palette_size);
  }
  // Flat drawings: SUB for true colour (~4x faster than libpng's defaults), none or UP for
  // indices (a difference of indices means nothing, but a row equal to the one above becomes
  // zeros), low zlib level.
  png_set_filter(png, PNG_FILTER_TYPE_BASE,
                 palette ? (options.filter_up ? PNG_FILTER_UP : PNG_FILTER_NONE) : PNG_FILTER_SUB);
  png_set_compression_level(png, options.zlib_level);
  png_set_compression_strategy(png, options.zlib_strategy);
  png_write_info(png, info);
  if (drop_alpha && !palette) png_set_filler(png, 0, PNG_FILLER_AFTER);  // RGBA rows in, RGB out
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

[[noreturn]] void fail(const std::string& path, const std::string& why) {
  throw OutputError("cannot write PNG '" + path + "': " + why);
}

// Opens, encodes and closes `path`; `indexed.palette` non-empty means `rows` hold indices.
void write_rows(const std::string& path, int width, int height, png_bytep* rows, const PngOptions& options,
                const Indexed& indexed) {
  FILE* fp = std::fopen(path.c_str(), "wb");
  if (!fp) fail(path, std::strerror(errno));
  char why[kWhySize] = {0};
  const bool has_palette = !indexed.palette.empty();
  const bool ok = encode(fp, width, height, rows, options, has_palette ? indexed.palette.data() : nullptr,
                         static_cast<int>(indexed.palette.size() / 3), why);
  const bool flushed = std::fflush(fp) == 0 && !std::ferror(fp);
  const int flush_errno = errno;
  const bool closed = std::fclose(fp) == 0;
  if (!ok) fail(path, why);
  if (!flushed || !closed) fail(path, std::strerror(flushed ? errno : flush_errno));
}

}  // namespace

void write_png(const std::string& path, int width, int height, const uint8_t* rgba, RowOrder order,
               const PngOptions& options) {
  if (width <= 0 || height <= 0 || !rgba)
    fail(path, "empty image (" + std::to_string(width) + "x" + std::to_string(height) + ")");
  if (options.zlib_level < 0 || options.zlib_level > 9)
    fail(path, "zlib level must be 0..9, got " + std::to_string(options.zlib_level));

  // Row pointers in file order: a bottom-up buffer is flipped here, without a copy.
  const size_t stride = 4 * static_cast<size_t>(width);
  std::vector<png_bytep> rows(static_cast<size_t>(height));
  for (int y = 0; y < height; ++y) {
    const int src = order == RowOrder::TopDown ? y : height - 1 - y;
    rows[static_cast<size_t>(y)] = const_cast<png_bytep>(rgba + stride * static_cast<size_t>(src));
  }

  Indexed indexed;
  if (options.palette_colours > 0) {
    if (options.palette_colours < 2 || options.palette_colours > 256)
      fail(path, "palette colours must be 2..256, got " + std::to_string(options.palette_colours));
    Image copy;
    copy.width = width;
    copy.height = height;
    copy.rgba.resize(stride * static_cast<size_t>(height));
    for (int y = 0; y < height; ++y) std::memcpy(copy.rgba.data() + stride * y, rows[y], stride);
    indexed = quantize(copy, options.palette_colours);
    for (int y = 0; y < height; ++y) rows[y] = indexed.index.data() + static_cast<size_t>(width) * y;
  }
  write_rows(path, width, height, rows.data(), options, indexed);
}

void write_png(const Image& image, const std::string& path, const PngOptions& options) {
  if (image.rgba.size() != 4 * static_cast<size_t>(image.width) * static_cast<size_t>(image.height))
    fail(path, "pixel buffer does not match " + std::to_string(image.width) + "x" + std::to_string(image.height));
  if (options.palette_colours <= 0) {
    write_png(path, image.width, image.height, image.rgba.data(), RowOrder::TopDown, options);
    return;
  }
  if (options.palette_colours < 2 || options.palette_colours > 256)
    fail(path, "palette colours must be 2..256, got " + std::to_string(options.palette_colours));
  if (options.zlib_level < 0 || options.zlib_level > 9)
    fail(path, "zlib level must be 0..9, got " + std::to_string(options.zlib_level));
  if (image.width <= 0 || image.height <= 0)
    fail(path, "empty image (" + std::to_string(image.width) + "x" + std::to_string(image.height) + ")");
  write_png(quantize(image, options.palette_colours), path, options);
}

void write_png(const Indexed& indexed, const std::string& path, const PngOptions& options) {
  if (indexed.width <= 0 || indexed.height <= 0)
    fail(path, "empty image (" + std::to_string(indexed.width) + "x" + std::to_string(indexed.height) + ")");
  if (indexed.index.size() != static_cast<size_t>(indexed.width) * static_cast<size_t>(indexed.height) ||
      indexed.palette.empty() || indexed.palette.size() % 3 != 0 || indexed.palette.size() > 3 * 256)
    fail(path, "palette image does not match " + std::to_string(indexed.width) + "x" + std::to_string(indexed.height));
  if (options.zlib_level < 0 || options.zlib_level > 9)
    fail(path, "zlib level must be 0..9, got " + std::to_string(options.zlib_level));
  std::vector<png_bytep> rows(static_cast<size_t>(indexed.height));
  for (int y = 0; y < indexed.height; ++y)
    rows[static_cast<size_t>(y)] =
        const_cast<png_bytep>(indexed.index.data() + static_cast<size_t>(indexed.width) * static_cast<size_t>(y));
  write_rows(path, indexed.width, indexed.height, rows.data(), options, indexed);
}

Image read_png(const std::string& path) {
  // libpng's simplified API reports every failure through its return value and message.
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str()))
    throw OutputError("cannot read PNG '" + path + "': " + png.message);
  png.format = PNG_FORMAT_RGBA;
  Image out;
  out.width = static_cast<int>(png.width);
  out.height = static_cast<int>(png.height);
  out.rgba.resize(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, out.rgba.data(), 0, nullptr))
    throw OutputError("cannot decode PNG '" + path + "': " + png.message);
  return out;
}

}  // namespace recoil::image
