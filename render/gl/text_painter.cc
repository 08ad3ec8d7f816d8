#include "render/gl/text_painter.h"

#include <pango/pangocairo.h>
#include <strings.h>

#include <algorithm>

#include "common/error.h"

namespace recoil::gl {
namespace {

// A colour as Cairo must be told it for pixels in `order`.
void source(cairo_t* cr, scene::Rgba c, TextPainter::Order order) {
  if (order == TextPainter::Order::Rgba)
    cairo_set_source_rgba(cr, c.b, c.g, c.r, c.a);
  else
    cairo_set_source_rgba(cr, c.r, c.g, c.b, c.a);
}

}  // namespace

struct TextPainter::Impl {
  std::string family;
  PangoFontMap* font_map = nullptr;
  PangoContext* context = nullptr;
  PangoLayout* layout = nullptr;
  PangoFontDescription* font = nullptr;

  ~Impl() {
    if (font) pango_font_description_free(font);
    if (layout) g_object_unref(layout);
    if (context) g_object_unref(context);
    if (font_map) g_object_unref(font_map);
  }

  // Sets the text and size of the shared layout; returns its pixel extent and baseline.
  void set(const std::string& text, double size_px) {
    pango_font_description_set_absolute_size(font, size_px * PANGO_SCALE);
    pango_layout_set_font_description(layout, font);
    pango_layout_set_text(layout, text.c_str(), static_cast<int>(text.size()));
  }
};

TextPainter::TextPainter(const std::string& family) : impl_(std::make_unique<Impl>()) {
  Impl& t = *impl_;
  t.family = family;
  // Our own font map: Pango's default one is per thread (docs/dependencies.md).
  t.font_map = pango_cairo_font_map_new();
  if (!t.font_map) throw OutputError("Pango: cannot create a font map (is fontconfig configured?)");
  t.context = pango_font_map_create_context(t.font_map);
  if (!t.context) throw OutputError("Pango: cannot create a context");
  t.font = pango_font_description_from_string(family.c_str());
  if (!t.font) throw OutputError("Pango: cannot parse the font name '" + family + "'");

  // Pango substitutes silently: make sure the family we asked for is the one we got.
  PangoFont* loaded = pango_font_map_load_font(t.font_map, t.context, t.font);
  if (!loaded)
    throw OutputError("font '" + family +
                      "' not found: Pango loads no font at all "
                      "(install fonts-dejavu-core)");
  PangoFontDescription* got = pango_font_describe(loaded);
  const char* got_family = got ? pango_font_description_get_family(got) : nullptr;
  const std::string found = got_family ? got_family : "";
  if (got) pango_font_description_free(got);
  g_object_unref(loaded);
  if (strcasecmp(found.c_str(), family.c_str()) != 0)
    throw OutputError("font '" + family + "' not found (Pango would substitute '" + found +
                      "'): install fonts-dejavu-core");

  // Greyscale antialiasing whatever fontconfig says: the same coverage in every channel, so
  // that text can be drawn on RGBA pixels as if they were BGRA.
  cairo_font_options_t* options = cairo_font_options_create();
  cairo_font_options_set_antialias(options, CAIRO_ANTIALIAS_GRAY);
  pango_cairo_context_set_font_options(t.context, options);
  cairo_font_options_destroy(options);
  t.layout = pango_layout_new(t.context);
  if (!t.layout) throw OutputError("Pango: cannot create a layout");
}

TextPainter::~TextPainter() = default;

void TextPainter::draw(const scene::Scene& sc, uint8_t* pixels, int width, int height, int stride, Order order) {
  if (sc.labels.empty() && sc.hud.empty()) return;
  Impl& t = *impl_;
  cairo_surface_t* surface = cairo_image_surface_create_for_data(pixels, CAIRO_FORMAT_ARGB32, width, height, stride);
  if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
    const std::string why = cairo_status_to_string(cairo_surface_status(surface));
    cairo_surface_destroy(surface);
    throw OutputError("Cairo: cannot wrap the frame as a surface: " + why);
  }
  cairo_t* cr = cairo_create(surface);
  pango_cairo_update_context(cr, t.context);
  pango_layout_context_changed(t.layout);

  // World -> pixel, y down.
  const double kx = width / sc.view.width(), ky = height / sc.view.height();
  for (const scene::Label& label : sc.labels) {
    t.set(label.text, label.size_px);
    int tw = 0, th = 0;
    pango_layout_get_pixel_size(t.layout, &tw, &th);
    const double baseline = pango_layout_get_baseline(t.layout) / static_cast<double>(PANGO_SCALE);
    double x = (label.at.x - sc.view.x_min) * kx;
    const double y = (sc.view.y_max - label.at.y) * ky - baseline;
    if (label.align == scene::Label::Align::Centre) x -= 0.5 * tw;
    if (label.align == scene::Label::Align::Right) x -= tw;
    source(cr, label.color, order);
    cairo_move_to(cr, x, y);
    pango_cairo_show_layout(cr, t.layout);
  }

  if (!sc.hud.empty()) {
    std::string text;
    for (const std::string& line : sc.hud) text += (text.empty() ? "" : "\n") + line;
    const double size = sc.hud_size_px, pad = 0.6 * size, margin = 1.0 * size;
    t.set(text, size);
    pango_layout_set_spacing(t.layout, static_cast<int>(0.25 * size * PANGO_SCALE));
    int tw = 0, th = 0;
    pango_layout_get_pixel_size(t.layout, &tw, &th);
    // A fixed minimum width keeps the block from jittering as the numbers change.
    const double bw = std::max<double>(tw, 13.0 * size) + 2 * pad, bh = th + 2 * pad;
    const double x0 = width - margin - bw, y0 = margin;
    cairo_rectangle(cr, x0, y0, bw, bh);
    source(cr, {1.0f, 1.0f, 1.0f, 0.88f}, order);
    cairo_fill_preserve(cr);
    source(cr, {0.55f, 0.56f, 0.60f, 1.0f}, order);
    cairo_set_line_width(cr, 1.0);
    cairo_stroke(cr);
    source(cr, scene::palette::text, order);
    cairo_move_to(cr, x0 + pad, y0 + pad);
    pango_cairo_show_layout(cr, t.layout);
    pango_layout_set_spacing(t.layout, 0);
  }

  const cairo_status_t status = cairo_status(cr);
  cairo_destroy(cr);
  cairo_surface_flush(surface);
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS)
    throw OutputError(std::string("Cairo: drawing the frame text failed: ") + cairo_status_to_string(status));
}

}  // namespace recoil::gl
