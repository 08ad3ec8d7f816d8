// Colours: the Okabe-Ito colour-blind-safe palette, and the assignment of palette entries to
// series so that one label has one colour in every panel of a figure.
#pragma once
#include <map>
#include <string>

#include "render/plot/spec.h"

namespace recoil::plot {

struct Rgb {
  double r, g, b;  ///< 0..1
};

/// Number of palette entries; indices wrap around.
int palette_size();

/// Palette entry `index` (any integer; wraps, negative indices too).
Rgb palette_color(int index);

/// Palette index of every series in a figure. An explicit Series::color is kept (and used by
/// every series with that label); the others get, in order of first appearance, the next
/// index not taken explicitly, one per distinct label (an unlabelled series gets its own).
class SeriesColors {
 public:
  explicit SeriesColors(const Figure& fig);
  /// Index for a series of the figure this was built from.
  int index(const Series& s) const;

 private:
  std::map<std::string, int> by_label_;
  std::map<const Series*, int> unlabelled_;
};

}  // namespace recoil::plot
