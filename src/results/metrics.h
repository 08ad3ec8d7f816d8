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
/// v_backstop, t_battery, x_r_exit, phi_exit: those of the first shot). One field per row of
/// common/metrics.def (its name, SI; `plain` rows a double that is 0 where undefined,
/// `optional` rows std::nullopt there), computed from a shot and over the run as that row says.
struct Metrics {
#define RECOIL_METRIC_plain double
#define RECOIL_METRIC_optional std::optional<double>
#define RECOIL_METRIC(name, dim, kind, over_run, limitable, meaning, of_shot) RECOIL_METRIC_##kind name{};
#include "common/metrics.def"
#undef RECOIL_METRIC
#undef RECOIL_METRIC_plain
#undef RECOIL_METRIC_optional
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
