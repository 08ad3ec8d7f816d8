#include "results/metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <variant>

namespace recoil::results {
namespace {

// How a run's value of a metric comes from its shots' values.
enum class OverShots {
  Worst,         ///< the largest over the shots
  First,         ///< the first shot's
  AtWorstClimb,  ///< that of the shot with the largest phi_max (the first of equals)
};

// Where a metric is kept in Metrics.
using Field = std::variant<double Metrics::*, std::optional<double> Metrics::*>;

// How one metric is computed (its row of common/metrics.def): its value for a shot (std::nullopt:
// undefined, e.g. no backstop contact; a plain number field then keeps 0) and over the run. In
// the order of metric_table(), made from the same rows.
struct MetricRule {
  std::string_view name;
  Field field;
  std::optional<double> (*of_shot)(const sim::ShotStats& s);
  OverShots over_run;
};

using S = const sim::ShotStats&;
using V = std::optional<double>;
const std::array kRules{
#define RECOIL_METRIC(name, dim, kind, over_run, limitable, meaning, of_shot) \
  MetricRule{#name, &Metrics::name, [](S s) -> V { return of_shot; }, OverShots::over_run},
#include "common/metrics.def"
#undef RECOIL_METRIC
};

const std::array<MetricRule, kRules.size()>& rules() { return kRules; }

std::optional<double> get(const Metrics& m, const Field& f) {
  return std::visit([&](auto member) -> std::optional<double> { return m.*member; }, f);
}

void set(Metrics& m, const Field& f, std::optional<double> v) {
  if (const auto* plain = std::get_if<double Metrics::*>(&f))
    m.** plain = v.value_or(0.0);
  else
    m.*std::get<std::optional<double> Metrics::*>(f) = v;
}

Metrics shot_metrics(const sim::ShotStats& s) {
  Metrics m;
  for (const auto& rule : rules()) set(m, rule.field, rule.of_shot(s));
  return m;
}

}  // namespace

RunMetrics compute_metrics(const model::Params&, const sim::Result& r) {
  RunMetrics out;
  for (const auto& s : r.shots) {
    out.shots.push_back(shot_metrics(s));
    out.x_r_before_shot.push_back(s.before[1]);
  }
  if (out.shots.empty()) return out;
  size_t worst_climb = 0;
  for (size_t k = 1; k < out.shots.size(); ++k)
    if (out.shots[k].phi_max > out.shots[worst_climb].phi_max) worst_climb = k;
  Metrics& m = out.run;
  m = out.shots.front();
  for (const auto& rule : rules()) {
    if (rule.over_run == OverShots::AtWorstClimb) set(m, rule.field, get(out.shots[worst_climb], rule.field));
    if (rule.over_run != OverShots::Worst) continue;
    for (const auto& s : out.shots) {
      const auto a = get(m, rule.field), b = get(s, rule.field);
      if (a && b) set(m, rule.field, std::max(*a, *b));
      if (!a && b) set(m, rule.field, b);
    }
  }
  out.drift = out.x_r_before_shot.back() - out.x_r_before_shot.front();
  return out;
}

std::optional<double> metric_value(const Metrics& m, std::string_view name) {
  for (const auto& rule : rules())
    if (rule.name == name) return get(m, rule.field);
  return std::nullopt;
}

}  // namespace recoil::results
