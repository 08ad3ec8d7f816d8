// Draws a Figure (spec.h) into a caller's cairo_t. Writers (writers.h) own the surfaces.
#pragma once
#include <cairo.h>

#include <utility>
#include <vector>

#include "render/plot/spec.h"

namespace recoil::plot {

/// Draws `fig` on a white background filling (0, 0)-(width, height) in the current user
/// units of `cr`. Units are taken as points of the printed figure: text is 8-10.5 units high
/// (axis labels 9, ticks 8), readable at A4 width when a 170 mm figure is 482 units wide.
/// The state of `cr` is saved and restored. Cairo errors are left in `cr` for the caller to
/// check (cairo_status). Throws recoil::OutputError when Pango finds no font.
void draw(cairo_t* cr, const Figure& fig, double width, double height);

/// A rectangle in device units of the cairo_t drawn on (pixels of a PNG).
struct LayoutBox {
  double x = 0, y = 0, w = 0, h = 0;
  double right() const { return x + w; }
  double bottom() const { return y + h; }
};

/// Where draw() put things, in device units: for tests of the layout (no label or legend on
/// the data) and for tools.
struct Layout {
  struct Panel {
    LayoutBox plot;                                                 ///< the plot frame
    std::vector<LayoutBox> labels;                                  ///< event, span, reference and callout names
    std::vector<LayoutBox> legends;                                 ///< the panel's legend, if any
    std::vector<LayoutBox> color_bars;                              ///< its colour bar with labels, if any
    std::vector<std::vector<std::pair<double, double>>> polylines;  ///< each series as drawn (NaN breaks)
    struct Leader {
      std::pair<double, double> from, to;  ///< from the event name down to the plot frame
      LayoutBox name;                      ///< the name it belongs to
    };
    std::vector<Leader> leaders;  ///< of the event names
  };
  std::vector<Panel> panels;       ///< XY panels, in order
  std::vector<LayoutBox> legends;  ///< the figure's shared legend, if any
};

/// Same, recording the layout into `layout` (cleared first).
void draw(cairo_t* cr, const Figure& fig, double width, double height, Layout* layout);

/// Draws `fig` into the region (x, y, w, h) of a page the caller owns (e.g. a report's PDF
/// surface), clipped to it; the state of `cr` is restored. Throws OutputError when `cr` is
/// in an error state afterwards. (Defined in writers.cc.)
void draw_on_page(cairo_t* cr, const Figure& fig, double x, double y, double w, double h);

}  // namespace recoil::plot
