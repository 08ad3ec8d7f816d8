#include "common/metric_info.h"

namespace recoil {

const std::vector<MetricInfo>& metric_table() {
  using units::Dim;
  static const std::vector<MetricInfo> table{
#define RECOIL_METRIC(name, dim, kind, over_run, limitable, meaning, of_shot) {#name, Dim::dim, meaning, limitable},
#include "common/metrics.def"
#undef RECOIL_METRIC
  };
  return table;
}

}  // namespace recoil
