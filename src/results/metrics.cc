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

// How one metric of metric_table() is computed: its value for a shot (std::nullopt: undefined,
// e.g. no backstop contact; a plain number field then keeps 0) and over the run. The rows are
// in the order of metric_table(), whose names they repeat (checked at first use).
struct MetricRule {
  std::string_view name;
  Field field;
  std::optional<double> (*of_shot)(const sim::ShotStats& s);
  OverShots over_run;
};

using S = const sim::ShotStats&;
using V = std::optional<double>;
const std::array kRules{
    MetricRule{"phi_max", &Metrics::phi_max, [](S s) -> V { return s.phi_max.value - s.before[0]; }, OverShots::Worst},
    MetricRule{"t_phi_max", &Metrics::t_phi_max, [](S s) -> V { return s.phi_max.t; }, OverShots::AtWorstClimb},
    MetricRule{"x_r_max", &Metrics::x_r_max, [](S s) -> V { return s.x_r_max.value - s.before[1]; }, OverShots::Worst},
    MetricRule{"s_peak", &Metrics::s_peak, [](S s) -> V { return s.s_max.value; }, OverShots::Worst},
    MetricRule{"v_backstop", &Metrics::v_backstop, [](S s) -> V { return s.t_backstop ? V(s.v_backstop) : V(); },
               OverShots::First},
    MetricRule{"t_battery", &Metrics::t_battery,
               [](S s) -> V { return s.t_battery ? V(*s.t_battery - s.t_shot) : V(); }, OverShots::First},
    MetricRule{"F_h_max", &Metrics::F_h_max, [](S s) -> V { return std::abs(s.F_h_max.value); }, OverShots::Worst},
    MetricRule{"F_v_max", &Metrics::F_v_max, [](S s) -> V { return std::abs(s.F_v_max.value); }, OverShots::Worst},
    MetricRule{"M_h_max", &Metrics::M_h_max, [](S s) -> V { return std::abs(s.M_h_max.value); }, OverShots::Worst},
    MetricRule{"x_r_exit", &Metrics::x_r_exit, [](S s) -> V { return s.t_exit ? V(s.at_exit[1] - s.before[1]) : V(); },
               OverShots::First},
    MetricRule{"phi_exit", &Metrics::phi_exit, [](S s) -> V { return s.t_exit ? V(s.at_exit[0] - s.before[0]) : V(); },
               OverShots::First},
};

// The rules, checked once against the table of names.
const std::array<MetricRule, kRules.size()>& rules() {
  static const bool checked = [] {
    const auto& table = metric_table();
    bool same = table.size() == kRules.size();
    for (size_t i = 0; same && i < kRules.size(); ++i) same = table[i].name == kRules[i].name;
    if (!same) throw std::logic_error("results/metrics.cc: the metric rules are not those of metric_table()");
    return true;
  }();
  (void)checked;
  return kRules;
}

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
