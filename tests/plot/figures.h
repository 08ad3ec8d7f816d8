// Figures shared by the plot tests.
#pragma once
#include <cmath>
#include <numbers>

#include "render/plot/spec.h"

namespace recoil::plot::test {

/// Muzzle rise 0..10 deg over 0..20 ms, with markers, spans and a reference line.
inline XYPanel rise_panel() {
  XYPanel p;
  p.title = "Muzzle rise";
  p.x = {"t", units::Dim::Time, {}, {}};
  p.y = {"phi", units::Dim::Angle, {}, {}};
  Series sim{"simulation", {}, {}, SeriesStyle::Line, -1, 1.2, false};
  Series meas{"measured", {}, {}, SeriesStyle::Markers, -1, 1.0, false};
  for (int i = 0; i <= 200; ++i) {
    const double t = 20e-3 * i / 200.0;
    const double deg = 5.0 + 5.0 * std::cos(2 * std::numbers::pi * 50.0 * t);
    sim.x.push_back(t), sim.y.push_back(deg * std::numbers::pi / 180.0);
    if (i % 10 == 0) meas.x.push_back(t), meas.y.push_back(0.98 * sim.y.back());
  }
  p.series = {sim, meas};
  p.markers = {{1e-3, "unlock"}, {6e-3, "slide stop"}};
  p.spans = {{0.0, 1e-3, "barrel", -1}, {1e-3, 6e-3, "recoil", -1}};
  p.ref_lines = {{9.0 * std::numbers::pi / 180.0, "design limit"}};
  return p;
}

inline HeatMapPanel gap_panel() {
  HeatMapPanel h;
  h.title = "Gap map";
  h.rows = {"s", "phi"};
  h.columns = {"barrel", "recoil", "counter-recoil"};
  h.values = {{0.1, 0.2, 0.3}, {0.05, NAN, 0.4}};
  h.value_name = "gap";
  return h;
}

inline BarPanel tornado_panel() {
  BarPanel b;
  b.title = "Sensitivity";
  b.value = {"delta phi", units::Dim::Angle, {}, {}};
  b.rows = {{"k_s", 0.01, -0.008}, {"m_s", -0.005, 0.006}, {"h", 0.001, 0.002}};
  return b;
}

/// The 3-panel figure: a time history, a heat map and a tornado chart.
inline Figure three_panels() {
  Figure f;
  f.title = "Recoil test figure";
  f.columns = 2;
  f.caption = "A caption under the panels.";
  f.panels = {rise_panel(), gap_panel(), tornado_panel()};
  return f;
}

}  // namespace recoil::plot::test
