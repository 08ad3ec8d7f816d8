#include "render/plot/writers.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>

#include <cmath>
#include <memory>

#include "common/error.h"
#include "render/plot/draw.h"

namespace recoil::plot {
namespace {

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* cr) const { cairo_destroy(cr); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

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

// Draws one page on a vector surface and finishes it (which writes the file).
void write_vector(const std::string& what, const std::string& path, Surface surface, const Figure& fig, double w,
                  double h) {
  check(what, path, surface.get());
  Context cr(cairo_create(surface.get()));
  check(what, path, cr.get());
  draw(cr.get(), fig, w, h);
  cairo_show_page(cr.get());
  check(what, path, cr.get());
  cr.reset();
  cairo_surface_finish(surface.get());
  check(what, path, surface.get());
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
  if (cairo_status_t st = cairo_surface_write_to_png(surface.get(), path.c_str()); st != CAIRO_STATUS_SUCCESS)
    fail(what, path, st);
}

void write_svg(const Figure& fig, const std::string& path, double width_pt, double height_pt) {
  check_size("SVG", path, width_pt, height_pt);
  write_vector("SVG", path, Surface(cairo_svg_surface_create(path.c_str(), width_pt, height_pt)), fig, width_pt,
               height_pt);
}

void write_pdf(const Figure& fig, const std::string& path, double width_pt, double height_pt) {
  check_size("PDF", path, width_pt, height_pt);
  Surface surface(cairo_pdf_surface_create(path.c_str(), width_pt, height_pt));
  // No clock in the file: Cairo stamps the current time unless told otherwise (byte-identical figures).
  if (cairo_surface_status(surface.get()) == CAIRO_STATUS_SUCCESS)
    cairo_pdf_surface_set_metadata(surface.get(), CAIRO_PDF_METADATA_CREATE_DATE, "");
  if (cairo_surface_status(surface.get()) == CAIRO_STATUS_SUCCESS && !fig.title.empty())
    cairo_pdf_surface_set_metadata(surface.get(), CAIRO_PDF_METADATA_TITLE, fig.title.c_str());
  write_vector("PDF", path, std::move(surface), fig, width_pt, height_pt);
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
