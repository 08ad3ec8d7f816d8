// Metrics of a run (docs/interface.md, summary.json "metrics"), all SI, and the one table that
// names them with their dimension and meaning (used by summary.json, sweep.csv and reports).
#pragma once
#include <optional>
#include <string_view>
#include <vector>

#include "common/metric_info.h"
#include "common/units.h"
#include "model/params.h"
#include "sim/simulator.h"

namespace recoil::results {

/// Metrics of one shot, or of a whole run (then each is the worst over its shots, except
/// v_backstop, t_battery, x_r_exit, phi_exit: those of the first shot). How each is computed
/// from a shot and over the run is its row of the rules in metrics.cc (one per metric_table()
/// row, in its order); a field here holds it.
struct Metrics {
  double phi_max = 0;                ///< peak climb above the pre-shot angle (rad)
  double t_phi_max = 0;              ///< when (s, absolute)
  double x_r_max = 0;                ///< peak rearward receiver travel from its pre-shot position (m)
  double s_peak = 0;                 ///< largest slide travel (m)
  std::optional<double> v_backstop;  ///< slide speed relative to the receiver at first backstop contact (m/s)
  std::optional<double> t_battery;   ///< time from the shot to back in battery (s)
  double F_h_max = 0;                ///< largest |F_h| (N)
  double F_v_max = 0;                ///< largest |F_v| (N)
  double M_h_max = 0;                ///< largest |M_h| (N m)
  double x_r_exit = 0;               ///< x_r change from the pre-shot state at bullet exit (m)
  double phi_exit = 0;               ///< phi change from the pre-shot state at bullet exit (rad)
};

struct RunMetrics {
  Metrics run;                          ///< over the whole run
  std::vector<Metrics> shots;           ///< one per shot
  std::vector<double> x_r_before_shot;  ///< x_r just before each shot fires (m)
  double drift = 0;                     ///< x_r before the last shot minus before the first (m)
};

RunMetrics compute_metrics(const model::Params& p, const sim::Result& r);

/// The one table of metrics (name, dimension, meaning) lives in common/metric_info.h.
using recoil::metric_table;
using recoil::MetricInfo;

/// A metric's value by name (std::nullopt if undefined, e.g. no backstop contact).
std::optional<double> metric_value(const Metrics& m, std::string_view name);

}  // namespace recoil::results
