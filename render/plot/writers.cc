#include "render/plot/writers.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>

#include <cmath>
#include <memory>

#include "common/error.h"
#include "common/files.h"
#include "render/plot/cairo_owner.h"
#include "render/plot/draw.h"

namespace recoil::plot {
namespace {

[[noreturn]] void fail(const std::string& what, const std::string& path, cairo_status_t status) {
  throw OutputError("cannot write " + what + " '" + path + "': " + cairo_status_to_string(status));
}

void check_size(const std::string& what, const std::string& path, double w, double h) {
  if (!(w > 0 && h > 0 && std::isfinite(w) && std::isfinite(h)))
    throw OutputError("cannot write " + what + " '" + path + "': size must be positive, got " + std::to_string(w) +
                      " x " + std::to_string(h));
}

void check(const std::string& what, const std::string& path, cairo_surface_t* s) {
  if (cairo_status_t st = cairo_surface_status(s); st != CAIRO_STATUS_SUCCESS) fail(what, path, st);
}

void check(const std::string& what, const std::string& path, cairo_t* cr) {
  if (cairo_status_t st = cairo_status(cr); st != CAIRO_STATUS_SUCCESS) fail(what, path, st);
}

// The collected bytes of a figure to `path` in one atomic write: "cannot write PNG 'x.png': why".
void write_bytes(const std::string& what, const std::string& path, const std::string& bytes) {
  try {
    files::write_atomic(path, bytes);
  } catch (const OutputError& e) {
    const std::string text = e.what(), head = "cannot write " + files::in_quotes(path) + ": ";
    throw OutputError("cannot write " + what + " '" + path +
                      "': " + (text.starts_with(head) ? text.substr(head.size()) : text));
  }
}

// Draws one page on a vector surface whose stream collects into `bytes`, finishes it and writes
// the bytes to `path` (append_to_string: Cairo never sees the file).
void write_vector(const std::string& what, const std::string& path, Surface surface, const std::string& bytes,
                  const Figure& fig, double w, double h) {
  check(what, path, surface.get());
  Context cr(cairo_create(surface.get()));
  check(what, path, cr.get());
  draw(cr.get(), fig, w, h);
  cairo_show_page(cr.get());
  check(what, path, cr.get());
  cr.reset();
  cairo_surface_finish(surface.get());
  check(what, path, surface.get());
  surface.reset();
  write_bytes(what, path, bytes);
}

}  // namespace

void write_png(const Figure& fig, const std::string& path, int width_px, int height_px, double scale) {
  const std::string what = "PNG";
  check_size(what, path, width_px, height_px);
  if (!(scale > 0 && std::isfinite(scale)))
    throw OutputError("cannot write PNG '" + path + "': scale must be positive, got " + std::to_string(scale));
  Surface surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width_px, height_px));
  check(what, path, surface.get());
  Context cr(cairo_create(surface.get()));
  check(what, path, cr.get());
  cairo_scale(cr.get(), scale, scale);
  draw(cr.get(), fig, width_px / scale, height_px / scale);
  check(what, path, cr.get());
  cr.reset();
  cairo_surface_flush(surface.get());
  std::string bytes;
  if (cairo_status_t st = cairo_surface_write_to_png_stream(surface.get(), append_to_string, &bytes);
      st != CAIRO_STATUS_SUCCESS)
    fail(what, path, st);
  write_bytes(what, path, bytes);
}

void write_svg(const Figure& fig, const std::string& path, double width_pt, double height_pt) {
  check_size("SVG", path, width_pt, height_pt);
  std::string bytes;
  write_vector("SVG", path, Surface(cairo_svg_surface_create_for_stream(append_to_string, &bytes, width_pt, height_pt)),
               bytes, fig, width_pt, height_pt);
}

void write_pdf(const Figure& fig, const std::string& path, double width_pt, double height_pt) {
  check_size("PDF", path, width_pt, height_pt);
  std::string bytes;
  Surface surface(cairo_pdf_surface_create_for_stream(append_to_string, &bytes, width_pt, height_pt));
  // No clock in the file: Cairo stamps the current time unless told otherwise (byte-identical figures).
  if (cairo_surface_status(surface.get()) == CAIRO_STATUS_SUCCESS)
    cairo_pdf_surface_set_metadata(surface.get(), CAIRO_PDF_METADATA_CREATE_DATE, "");
  if (cairo_surface_status(surface.get()) == CAIRO_STATUS_SUCCESS && !fig.title.empty())
    cairo_pdf_surface_set_metadata(surface.get(), CAIRO_PDF_METADATA_TITLE, fig.title.c_str());
  write_vector("PDF", path, std::move(surface), bytes, fig, width_pt, height_pt);
}

cairo_status_t append_to_string(void* closure, const unsigned char* data, unsigned int length) {
  try {
    static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
    return CAIRO_STATUS_SUCCESS;
  } catch (...) {  // nothing may unwind through Cairo
    return CAIRO_STATUS_NO_MEMORY;
  }
}

void draw_on_page(cairo_t* cr, const Figure& fig, double x, double y, double w, double h) {
  cairo_save(cr);
  cairo_translate(cr, x, y);
  cairo_rectangle(cr, 0, 0, w, h);
  cairo_clip(cr);
  try {
    draw(cr, fig, w, h);
  } catch (...) {
    cairo_restore(cr);
    throw;
  }
  cairo_restore(cr);
  if (cairo_status_t st = cairo_status(cr); st != CAIRO_STATUS_SUCCESS)
    throw OutputError("cannot draw figure '" + fig.title + "' on the page: " + cairo_status_to_string(st));
}

}  // namespace recoil::plot
