// Draws a Figure (spec.h) into a caller's cairo_t. Writers (writers.h) own the surfaces.
#pragma once
#include <cairo.h>

#include "render/plot/spec.h"

namespace recoil::plot {

/// Draws `fig` on a white background filling (0, 0)-(width, height) in the current user
/// units of `cr`. Units are taken as points of the printed figure: text is 8-10.5 units high
/// (axis labels 9, ticks 8), readable at A4 width when a 170 mm figure is 482 units wide.
/// The state of `cr` is saved and restored. Cairo errors are left in `cr` for the caller to
/// check (cairo_status). Throws recoil::OutputError when Pango finds no font.
void draw(cairo_t* cr, const Figure& fig, double width, double height);

}  // namespace recoil::plot
