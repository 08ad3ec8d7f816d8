#include "report/sweep_figures.h"

#include <algorithm>
#include <cmath>

#include "common/text.h"

namespace recoil::report {
namespace {

std::string point_label(const analysis::SweepResult& r, const analysis::SweepPoint& p) {
  std::string s;
  for (size_t i = 0; i < r.keys.size(); ++i) s += (i ? ", " : "") + r.keys[i] + " = " + p.text[i];
  return s;
}

}  // namespace

plot::Figure sweep_overlay_figure(const analysis::SweepResult& r) {
  plot::Figure fig;
  fig.title = "Sweep: climb and receiver travel of every point";
  plot::XYPanel phi, x_r;
  phi.title = "climb";
  phi.x = x_r.x = {"t", units::Dim::Time, {}, {}};
  phi.y = {"phi", units::Dim::Angle, {}, {}};
  x_r.title = "receiver travel";
  x_r.y = {"x_r", units::Dim::Length, {}, {}};
  for (const auto& p : r.points) {
    if (!p.ok) continue;
    const std::string label = point_label(r, p);
    phi.series.push_back({label, p.t, p.phi, plot::SeriesStyle::Line, -1, 1.2, false});
    x_r.series.push_back({label, p.t, p.x_r, plot::SeriesStyle::Line, -1, 1.2, false});
  }
  fig.panels = {phi, x_r};
  size_t failed = 0;
  for (const auto& p : r.points) failed += p.ok ? 0 : 1;
  if (failed) fig.caption = std::to_string(failed) + " failed point(s) not shown: see sweep.csv";
  return fig;
}

plot::Figure tornado_figure(const analysis::SensitivityResult& s) {
  plot::Figure fig;
  fig.title =
      "Sensitivity: change of each metric for a " + text::shortest(100 * s.rel_step) + " % change of one parameter";
  for (size_t q = 0; q < s.metrics.size(); ++q) {
    plot::BarPanel panel;
    panel.title = s.metrics[q];
    panel.value = {"relative change", units::Dim::None, {}, {}};
    panel.low_label = "-" + text::shortest(100 * s.rel_step) + " %";
    panel.high_label = "+" + text::shortest(100 * s.rel_step) + " %";
    std::vector<const analysis::SensitivityRow*> rows;
    for (const auto& r : s.rows)
      if (r.s[q]) rows.push_back(&r);
    std::stable_sort(rows.begin(), rows.end(),
                     [&](auto* a, auto* b) { return std::abs(*a->s[q]) > std::abs(*b->s[q]); });
    if (rows.size() > 10) rows.resize(10);
    const double m0 = *s.nominal[q];
    for (auto* r : rows) panel.rows.push_back({r->key, *r->low[q] / m0 - 1.0, *r->high[q] / m0 - 1.0});
    if (!panel.rows.empty()) fig.panels.emplace_back(std::move(panel));
  }
  fig.columns = 2;
  return fig;
}

}  // namespace recoil::report
