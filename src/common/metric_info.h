// The one table of scalar metrics of a run: name (as in summary.json), dimension, meaning,
// and whether [limits] may hold a design limit for it, from the rows of common/metrics.def.
// Below both results (which computes the metrics from the same rows) and config (whose [limits]
// keys are these names), so each metric is described once, in one wording.
#pragma once
#include <string_view>
#include <vector>

#include "common/units.h"

namespace recoil {

struct MetricInfo {
  std::string_view name;     ///< e.g. "phi_max"
  units::Dim dim;            ///< SI dimension of the value
  std::string_view meaning;  ///< e.g. "peak climb above the pre-shot angle"
  bool limitable = true;     ///< [limits] accepts an upper design limit for it
};

/// Every scalar metric, in the order of summary.json.
const std::vector<MetricInfo>& metric_table();

}  // namespace recoil
