#include "report/sweep_figures.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include "common/text.h"
#include "config/schema.h"

namespace recoil::report {
namespace {

std::string point_label(const analysis::SweepResult& r, const analysis::SweepPoint& p) {
  std::string s;
  for (size_t i = 0; i < r.keys.size(); ++i) s += (i ? ", " : "") + r.keys[i] + " = " + p.text[i];
  return s;
}

const config::Key* key_info(const std::string& path) { return config::find_key_path(path); }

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
  std::vector<const analysis::SweepPoint*> ok;
  for (const auto& p : r.points)
    if (p.ok) ok.push_back(&p);

  // Beyond kMaxLegend points a legend cannot be read: the lines are coloured by the swept key
  // with the most values on a colour bar, thinner and lighter the more there are, and the
  // lowest, middle and highest of that key drawn bold on top.
  const bool scale = ok.size() > kMaxLegend && !r.keys.empty();
  size_t key = 0;
  if (scale) {
    std::vector<std::set<double>> distinct(r.keys.size());
    for (const auto* p : ok)
      for (size_t k = 0; k < r.keys.size() && k < p->values.size(); ++k) distinct[k].insert(p->values[k]);
    for (size_t k = 1; k < distinct.size(); ++k)
      if (distinct[k].size() > distinct[key].size()) key = k;
    const std::string& path = r.keys[key];
    const config::Key* info = key_info(path);
    phi.color_bar = x_r.color_bar = plot::ColorBar{path, info ? info->dim : units::Dim::None, {}, {}};
    std::stable_sort(ok.begin(), ok.end(), [&](auto* a, auto* b) { return a->values[key] < b->values[key]; });
  }
  const double n = static_cast<double>(ok.size());
  const double width = !scale ? 1.2 : n <= 50 ? 0.8 : 0.45;
  const double alpha = !scale ? 1.0 : std::clamp(6.0 / std::sqrt(n), 0.12, 0.9);
  auto add = [&](const analysis::SweepPoint& p, double w, double a) {
    const std::string label = scale ? "" : point_label(r, p);
    plot::Series sp{label, p.t, p.phi, plot::SeriesStyle::Line, -1, w, false}, sx = sp;
    sx.y = p.x_r;
    if (scale) sp.value = sx.value = p.values[key];
    sp.alpha = sx.alpha = a;
    phi.series.push_back(std::move(sp));
    x_r.series.push_back(std::move(sx));
  };
  // Beyond kMaxLines points, kMaxLines members evenly spread over the key's order are drawn
  // (a PDF of 1000 overlaid traces is tens of MB and no more readable), and the envelope of
  // all of them (lowest and highest value at each instant of the common time grid) in grey.
  const size_t shown = std::min(ok.size(), kMaxLines);
  for (size_t j = 0; j < shown; ++j) {
    const size_t i = shown < 2 ? 0 : j * (ok.size() - 1) / (shown - 1);
    add(*ok[i], width, alpha);
  }
  size_t enveloped = 0;
  if (ok.size() > shown) {
    const auto& grid = ok.front()->t;
    std::vector<double> phi_lo(grid.size(), INFINITY), phi_hi(grid.size(), -INFINITY);
    std::vector<double> x_lo = phi_lo, x_hi = phi_hi;
    for (const auto* p : ok) {
      if (p->t != grid || p->phi.size() != grid.size() || p->x_r.size() != grid.size()) continue;
      ++enveloped;
      for (size_t i = 0; i < grid.size(); ++i) {
        phi_lo[i] = std::min(phi_lo[i], p->phi[i]), phi_hi[i] = std::max(phi_hi[i], p->phi[i]);
        x_lo[i] = std::min(x_lo[i], p->x_r[i]), x_hi[i] = std::max(x_hi[i], p->x_r[i]);
      }
    }
    const int grey = 6;  // the palette's black, drawn light
    for (auto* v : {&phi_lo, &phi_hi, &x_lo, &x_hi}) {
      plot::Series e{"", grid, *v, plot::SeriesStyle::Line, grey, 0.8, true};
      e.alpha = 0.6;
      (v == &phi_lo || v == &phi_hi ? phi : x_r).series.push_back(std::move(e));
    }
  }
  if (scale)
    for (size_t i : {size_t{0}, ok.size() / 2, ok.size() - 1}) add(*ok[i], 1.4, 1.0);

  // Over several shots the first cycle, where the points differ most, gets its own row.
  double t_end = 0.0, battery = 0.0;
  for (const auto* p : ok) {
    if (!p->t.empty()) t_end = std::max(t_end, p->t.back());
    if (p->metrics.run.t_battery) battery = std::max(battery, *p->metrics.run.t_battery);
  }
  const double cycle = std::max(0.03, 1.6 * battery);
  fig.panels = {phi, x_r};
  if (r.shots > 1 && cycle < 0.5 * t_end) {
    plot::XYPanel zphi = phi, zx = x_r;
    zphi.title = "climb, first cycle";
    zx.title = "receiver travel, first cycle";
    zphi.x.min = zx.x.min = 0.0;
    zphi.x.max = zx.x.max = cycle;
    fig.panels.push_back(std::move(zphi));
    fig.panels.push_back(std::move(zx));
    fig.columns = 2;
  }
  size_t failed = 0;
  for (const auto& p : r.points) failed += p.ok ? 0 : 1;
  if (scale)
    fig.caption = std::to_string(ok.size()) + " points coloured by " + r.keys[key] +
                  (shown < ok.size() ? " (" + std::to_string(shown) + " of them drawn, evenly spread)" : "") +
                  "; its lowest, middle and highest value drawn bold" +
                  (enveloped ? "; dashed grey: the envelope of all " + std::to_string(enveloped) + " points" : "") +
                  ".";
  if (failed)
    fig.caption +=
        (fig.caption.empty() ? "" : " ") + std::to_string(failed) + " failed point(s) not shown: see sweep.csv";
  return fig;
}

namespace {

// The grid value of each key closest to its nominal value (the middle one when unknown).
std::vector<double> nearest_to_nominal(const analysis::SweepResult& r, const analysis::SensitivityResult& s) {
  std::vector<double> out;
  for (size_t k = 0; k < r.keys.size(); ++k) {
    std::set<double> values;
    for (const auto& p : r.points)
      if (k < p.values.size()) values.insert(p.values[k]);
    std::optional<double> nominal;
    for (const auto& row : s.rows)
      if (row.key == r.keys[k]) nominal = row.value;
    std::vector<double> v(values.begin(), values.end());
    double best = v.empty() ? 0.0 : v[v.size() / 2];
    if (nominal)
      for (double x : v)
        if (std::abs(x - *nominal) < std::abs(best - *nominal)) best = x;
    out.push_back(best);
  }
  return out;
}

}  // namespace

plot::Figure tornado_figure(const analysis::SweepResult& r, const analysis::SensitivityResult& s) {
  plot::Figure fig;
  fig.title = "Sweep: change of each metric over the swept range of each key";
  fig.caption =
      "Each key from its lowest to its highest swept value, the other keys at the grid value nearest their "
      "nominal one; relative to the point nearest the nominal design.";
  const std::vector<double> centre = nearest_to_nominal(r, s);
  for (const auto& metric : s.metrics) {
    plot::BarPanel panel;
    panel.title = metric;
    panel.value = {"relative change", units::Dim::None, {}, {}};
    panel.low_label = "lowest";
    panel.high_label = "highest";
    for (size_t k = 0; k < r.keys.size(); ++k) {
      // The line through the grid along key k.
      std::vector<const analysis::SweepPoint*> line;
      for (const auto& p : r.points) {
        bool on = p.ok && p.values.size() == r.keys.size();
        for (size_t j = 0; on && j < r.keys.size(); ++j) on = j == k || p.values[j] == centre[j];
        if (on && analysis::study_metric(p.metrics, metric)) line.push_back(&p);
      }
      if (line.size() < 2) continue;
      auto by_value = [&](auto* a, auto* b) { return a->values[k] < b->values[k]; };
      const auto [lo, hi] = std::minmax_element(line.begin(), line.end(), by_value);
      const auto* ref = *std::min_element(line.begin(), line.end(), [&](auto* a, auto* b) {
        return std::abs(a->values[k] - centre[k]) < std::abs(b->values[k] - centre[k]);
      });
      const double m0 = *analysis::study_metric(ref->metrics, metric);
      if (!(std::abs(m0) > 0.0)) continue;
      const config::Key* info = key_info(r.keys[k]);
      const units::Display& u = units::display(info ? info->dim : units::Dim::None);
      const std::string unit = u.symbol.empty() ? "" : " " + std::string(u.symbol);
      panel.rows.push_back({r.keys[k] + " " + text::shortest((*lo)->values[k] * u.scale) + ".." +
                                text::shortest((*hi)->values[k] * u.scale) + unit,
                            *analysis::study_metric((*lo)->metrics, metric) / m0 - 1.0,
                            *analysis::study_metric((*hi)->metrics, metric) / m0 - 1.0});
    }
    if (!panel.rows.empty()) fig.panels.emplace_back(std::move(panel));
  }
  fig.columns = 2;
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
