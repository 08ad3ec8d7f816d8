#include "render/plot/text.h"

#include <string>

#include "common/error.h"

namespace recoil::plot {
namespace {

constexpr const char* kFamily = "DejaVu Sans";

struct FontRole {
  double size_pt;
  PangoWeight weight;
  PangoStyle style;
};

// Indexed by Font. Axis labels 9 pt, ticks 8 pt: readable at A4 width.
constexpr std::array<FontRole, static_cast<size_t>(Font::Count)> kRoles{{
    {10.5, PANGO_WEIGHT_BOLD, PANGO_STYLE_NORMAL},   // Title
    {9.0, PANGO_WEIGHT_BOLD, PANGO_STYLE_NORMAL},    // PanelTitle
    {9.0, PANGO_WEIGHT_NORMAL, PANGO_STYLE_NORMAL},  // Label
    {8.0, PANGO_WEIGHT_NORMAL, PANGO_STYLE_NORMAL},  // Tick
    {8.0, PANGO_WEIGHT_NORMAL, PANGO_STYLE_NORMAL},  // Legend
    {7.0, PANGO_WEIGHT_NORMAL, PANGO_STYLE_NORMAL},  // Note
    {7.5, PANGO_WEIGHT_NORMAL, PANGO_STYLE_NORMAL},  // Cell
    {8.0, PANGO_WEIGHT_NORMAL, PANGO_STYLE_ITALIC},  // Caption
}};

}  // namespace

Text::Text(cairo_t* cr) : cr_(cr), context_(pango_cairo_create_context(cr)) {
  pango_cairo_context_set_resolution(context_, 72.0);
  // Unhinted metrics: the same layout on PNG, SVG and PDF.
  cairo_font_options_t* options = cairo_font_options_create();
  cairo_font_options_set_hint_metrics(options, CAIRO_HINT_METRICS_OFF);
  cairo_font_options_set_hint_style(options, CAIRO_HINT_STYLE_NONE);
  pango_cairo_context_set_font_options(context_, options);
  cairo_font_options_destroy(options);

  for (size_t i = 0; i < fonts_.size(); ++i) {
    fonts_[i] = pango_font_description_new();
    pango_font_description_set_family(fonts_[i], kFamily);
    pango_font_description_set_size(fonts_[i], static_cast<int>(kRoles[i].size_pt * PANGO_SCALE));
    pango_font_description_set_weight(fonts_[i], kRoles[i].weight);
    pango_font_description_set_style(fonts_[i], kRoles[i].style);
  }
  layout_ = pango_layout_new(context_);

  // With no fonts installed Pango hands out NULL fonts; fail here, clearly, not in a draw.
  PangoFont* font = pango_font_map_load_font(pango_context_get_font_map(context_), context_, fonts_[0]);
  if (font == nullptr) {
    release();
    throw OutputError(std::string("plot: no font found for \"") + kFamily +
                      "\" (Pango returned none); install the Debian package fonts-dejavu-core");
  }
  g_object_unref(font);
}

Text::~Text() { release(); }

void Text::release() {
  if (layout_) g_object_unref(layout_);
  for (auto*& f : fonts_)
    if (f) pango_font_description_free(f), f = nullptr;
  if (context_) g_object_unref(context_);
  layout_ = nullptr;
  context_ = nullptr;
}

void Text::set(std::string_view s, Font f, double width, Fit fit) const {
  pango_layout_set_font_description(layout_, fonts_[static_cast<size_t>(f)]);
  pango_layout_set_text(layout_, s.data(), static_cast<int>(s.size()));
  const bool boxed = width > 0 && fit != Fit::None;
  pango_layout_set_width(layout_, boxed ? static_cast<int>(width * PANGO_SCALE) : -1);
  pango_layout_set_wrap(layout_, PANGO_WRAP_WORD_CHAR);
  pango_layout_set_ellipsize(layout_, boxed && fit == Fit::Ellipsize ? PANGO_ELLIPSIZE_END : PANGO_ELLIPSIZE_NONE);
  pango_layout_set_alignment(layout_, PANGO_ALIGN_CENTER);
}

TextSize Text::measure(std::string_view s, Font f, double width, Fit fit) const {
  set(s, f, width, fit);
  PangoRectangle logical;
  pango_layout_get_extents(layout_, nullptr, &logical);
  return {static_cast<double>(logical.width) / PANGO_SCALE, static_cast<double>(logical.height) / PANGO_SCALE};
}

TextSize Text::draw(std::string_view s, Font f, double x, double y, double ax, double ay, double angle, double width,
                    Fit fit) const {
  set(s, f, width, fit);
  PangoRectangle logical;
  pango_layout_get_extents(layout_, nullptr, &logical);
  const double lx = static_cast<double>(logical.x) / PANGO_SCALE;
  const double ly = static_cast<double>(logical.y) / PANGO_SCALE;
  const double lw = static_cast<double>(logical.width) / PANGO_SCALE;
  const double lh = static_cast<double>(logical.height) / PANGO_SCALE;

  cairo_save(cr_);
  cairo_translate(cr_, x, y);
  cairo_rotate(cr_, -angle);
  cairo_move_to(cr_, -(lx + ax * lw), -(ly + ay * lh));
  pango_cairo_update_context(cr_, context_);
  pango_layout_context_changed(layout_);
  pango_cairo_show_layout(cr_, layout_);
  cairo_new_path(cr_);  // the path is not part of the saved state: leave no current point
  cairo_restore(cr_);
  return {lw, lh};
}

}  // namespace recoil::plot
