// A plot is pure data: a Figure of Panels, built by the caller and drawn by draw() into any
// cairo_t (docs/architecture.md, render/plot). Nothing here knows about Cairo or files.
//
// Units: every data value (series x/y, axis limits, markers, spans, reference lines, bar
// values) is SI; the drawing converts to the display unit of the axis' units::Dim, so tick
// labels and the axis label ("phi (deg)") come from the one display table in common/units.
#pragma once
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "common/units.h"

namespace recoil::plot {

/// One axis of an XY panel. The label reads units::label(name, dim), e.g. "phi (deg)".
struct Axis {
  std::string name;                   ///< quantity name, e.g. "t", "phi"
  units::Dim dim = units::Dim::None;  ///< dimension; selects the display unit
  std::optional<double> min;          ///< fixed lower limit (SI); automatic when empty
  std::optional<double> max;          ///< fixed upper limit (SI); automatic when empty
};

enum class SeriesStyle { Line, Markers, LineMarkers };

/// A curve. Non-finite points are skipped (a line breaks there). x and y are paired up to
/// the shorter of the two.
struct Series {
  std::string label;         ///< legend text; empty = not in the legend
  std::vector<double> x, y;  ///< SI
  SeriesStyle style = SeriesStyle::Line;
  int color = -1;           ///< palette index; -1 = by label, see SeriesColors
  double line_width = 1.2;  ///< pt
  bool dashed = false;
  /// Position on the panel's colour bar (SI, in the bar's dimension): with XYPanel::color_bar
  /// set, the series takes its colour from there instead of the palette.
  std::optional<double> value = {};
  double alpha = 1.0;  ///< opacity of the line (many thin overlaid lines read as a density)
};

/// A vertical event line (e.g. "bullet exit"), named in a strip above the plot frame.
struct EventMarker {
  double x;  ///< SI
  std::string label;
};

/// A shaded x interval (e.g. a firing-cycle phase), named above the plot.
struct Span {
  double x0, x1;  ///< SI
  std::string label;
  int color = -1;  ///< palette index (light tint); -1 = alternating grey
};

/// A horizontal reference line (e.g. a design limit), labelled at its right end.
struct RefLine {
  double y;  ///< SI, in the y axis' dimension
  std::string label;
};

/// A marked point with its value (e.g. the peak of a metric that has a design limit): a dot
/// and the label beside it, placed where it covers no data.
struct Callout {
  double x, y;  ///< SI
  std::string label;
};

enum class LegendPlace { Auto, Inside, Outside, None };

/// A continuous colour scale for panels of many series (beyond ~8 a legend cannot be read):
/// series with a `value` are coloured by it, and a bar right of the plot shows the scale with
/// the quantity's name and unit, "spring.k (N/mm)".
struct ColorBar {
  std::string name;
  units::Dim dim = units::Dim::None;
  std::optional<double> min, max;  ///< SI; automatic (the series' values) when empty
};

/// Time-history panel. Auto legend: inside, in the corner that hides no data; outside at
/// the top right when every corner is crowded.
struct XYPanel {
  std::string title;
  Axis x, y;
  std::vector<Series> series;
  std::vector<EventMarker> markers;
  std::vector<Span> spans;
  std::vector<RefLine> ref_lines;
  std::vector<Callout> callouts;
  LegendPlace legend = LegendPlace::Auto;
  std::optional<ColorBar> color_bar = {};  ///< set: series with a value are coloured by it
};

enum class ColorScale { Auto, Sequential, Diverging };

/// Matrix of values (e.g. the sim-to-real gap map: channel x phase), each cell coloured and
/// printed. Values are in the display unit of `value_dim` after conversion; NaN = no data.
struct HeatMapPanel {
  std::string title;
  std::vector<std::string> rows;            ///< row labels (top to bottom)
  std::vector<std::string> columns;         ///< column labels (left to right)
  std::vector<std::vector<double>> values;  ///< values[row][column], SI
  std::string value_name;                   ///< colour-bar label, e.g. "gap"
  units::Dim value_dim = units::Dim::None;
  ColorScale scale = ColorScale::Auto;  ///< Auto: Diverging when values have both signs
  std::optional<double> min, max;       ///< colour-scale limits (SI); automatic when empty
  int decimals = 2;                     ///< digits after the point in the cells
};

/// Tornado chart: one row per parameter with the signed change of a result at the low and
/// the high setting, in the order given, around a zero line.
struct BarPanel {
  struct Row {
    std::string label;
    double low, high;  ///< SI, in the value axis' dimension
  };
  std::string title;
  Axis value;  ///< horizontal value axis
  std::vector<Row> rows;
  std::string low_label = "low";
  std::string high_label = "high";
};

using Panel = std::variant<XYPanel, HeatMapPanel, BarPanel>;

/// Panels in a grid of `columns`, filled row by row. Panels share only the palette.
struct Figure {
  std::string title;  ///< empty = no title line
  std::vector<Panel> panels;
  int columns = 1;
  std::string caption;  ///< empty = no caption line
  /// When two or more XY panels (legend Auto) list the same series labels, one legend row
  /// under the title replaces their own legends.
  bool shared_legend = true;
};

}  // namespace recoil::plot
