// Figure writers: each owns its Cairo surface and checks every status. All throw
// recoil::OutputError naming the file and Cairo's reason on failure (and when no font is
// found, see draw.h).
//
// No Cairo type appears here: in the program these are forwarders into the plot module
// (report/plot_module.h, loaded on the first call); recoil_plot, linked into the module and
// into tests that draw directly, holds the real ones (writers.cc).
#pragma once
#include <string>

#include "render/plot/spec.h"

namespace recoil::plot {

/// PNG of exactly width_px x height_px pixels, drawn at `scale` pixels per unit (HiDPI):
/// the figure is laid out on width_px/scale x height_px/scale units (points). A 170 mm
/// figure at 2x is write_png(fig, path, 964, h, 2.0).
void write_png(const Figure& fig, const std::string& path, int width_px, int height_px, double scale = 2.0);

/// SVG of width_pt x height_pt points (text becomes outlines).
void write_svg(const Figure& fig, const std::string& path, double width_pt, double height_pt);

/// One-page PDF of width_pt x height_pt points, text embedded and searchable.
void write_pdf(const Figure& fig, const std::string& path, double width_pt, double height_pt);

}  // namespace recoil::plot
