#include "results/metrics.h"

#include <cmath>

namespace recoil::results {
namespace {

Metrics shot_metrics(const sim::ShotStats& s) {
  Metrics m;
  m.phi_max = s.phi_max.value - s.before[0];
  m.t_phi_max = s.phi_max.t;
  m.x_r_max = s.x_r_max.value - s.before[1];
  m.s_peak = s.s_max.value;
  if (s.t_backstop) m.v_backstop = s.v_backstop;
  if (s.t_battery) m.t_battery = *s.t_battery - s.t_shot;
  m.F_h_max = std::abs(s.F_h_max.value);
  m.F_v_max = std::abs(s.F_v_max.value);
  m.M_h_max = std::abs(s.M_h_max.value);
  if (s.t_exit) {
    m.x_r_exit = s.at_exit[1] - s.before[1];
    m.phi_exit = s.at_exit[0] - s.before[0];
  }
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
  Metrics& m = out.run;
  m = out.shots.front();
  for (const auto& s : out.shots) {
    if (s.phi_max > m.phi_max) {
      m.phi_max = s.phi_max;
      m.t_phi_max = s.t_phi_max;
    }
    m.x_r_max = std::max(m.x_r_max, s.x_r_max);
    m.s_peak = std::max(m.s_peak, s.s_peak);
    m.F_h_max = std::max(m.F_h_max, s.F_h_max);
    m.F_v_max = std::max(m.F_v_max, s.F_v_max);
    m.M_h_max = std::max(m.M_h_max, s.M_h_max);
  }
  out.drift = out.x_r_before_shot.back() - out.x_r_before_shot.front();
  return out;
}

std::optional<double> metric_value(const Metrics& m, std::string_view name) {
  if (name == "phi_max") return m.phi_max;
  if (name == "t_phi_max") return m.t_phi_max;
  if (name == "x_r_max") return m.x_r_max;
  if (name == "s_peak") return m.s_peak;
  if (name == "v_backstop") return m.v_backstop;
  if (name == "t_battery") return m.t_battery;
  if (name == "F_h_max") return m.F_h_max;
  if (name == "F_v_max") return m.F_v_max;
  if (name == "M_h_max") return m.M_h_max;
  if (name == "x_r_exit") return m.x_r_exit;
  if (name == "phi_exit") return m.phi_exit;
  return std::nullopt;
}

}  // namespace recoil::results
