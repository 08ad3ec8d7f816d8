// Text through Pango for the plot drawing (internal to render/plot). One Pango context per
// drawing, at 72 dpi so a font size in points is that many user units on every surface
// (Pango's default 96 dpi makes PDF/SVG text a third too large).
#pragma once
#include <cairo.h>
#include <pango/pangocairo.h>

#include <array>
#include <string_view>

namespace recoil::plot {

/// Text roles and their sizes (pt at a 170 mm wide figure).
enum class Font { Title, PanelTitle, Label, Tick, Legend, Note, Cell, Caption, Count };

struct TextSize {
  double w, h;  ///< logical extent, user units
};

/// How text is laid out in a box of a given width.
enum class Fit { None, Wrap, Ellipsize };

class Text {
 public:
  /// Creates the context for `cr` and checks a font is found.
  /// Throws recoil::OutputError naming the fonts-dejavu-core package when none is.
  explicit Text(cairo_t* cr);
  ~Text();
  Text(const Text&) = delete;
  Text& operator=(const Text&) = delete;

  /// Extent of `s` in role `f`; `width` > 0 wraps or ellipsizes (per `fit`) at that width.
  TextSize measure(std::string_view s, Font f, double width = -1, Fit fit = Fit::None) const;

  /// Draws `s` so that the point (ax, ay) of its box (0..1 each, 0,0 = top left) lands on
  /// (x, y), the box rotated by `angle` radians counter-clockwise (pi/2 reads upwards).
  /// Returns the extent (unrotated).
  TextSize draw(std::string_view s, Font f, double x, double y, double ax, double ay, double angle = 0.0,
                double width = -1, Fit fit = Fit::None) const;

 private:
  void release();
  void set(std::string_view s, Font f, double width, Fit fit) const;

  cairo_t* cr_;
  PangoContext* context_;
  PangoLayout* layout_;
  std::array<PangoFontDescription*, static_cast<size_t>(Font::Count)> fonts_{};
};

}  // namespace recoil::plot
