#include "common/metric_info.h"

namespace recoil {

const std::vector<MetricInfo>& metric_table() {
  using units::Dim;
  static const std::vector<MetricInfo> table{
      {"phi_max", Dim::Angle, "peak climb above the pre-shot angle"},
      {"t_phi_max", Dim::Time, "time of the peak climb", false},
      {"x_r_max", Dim::Length, "peak rearward receiver travel from its pre-shot position"},
      {"s_peak", Dim::Length, "largest slide travel"},
      {"v_backstop", Dim::Velocity, "slide speed relative to the receiver at first backstop contact"},
      {"t_battery", Dim::Time, "first shot: time from the shot to back in battery"},
      {"F_h_max", Dim::Force, "largest horizontal hand force |F_h|"},
      {"F_v_max", Dim::Force, "largest vertical hand force |F_v| (includes the weight)"},
      {"M_h_max", Dim::Torque, "largest hand moment |M_h|"},
      {"x_r_exit", Dim::Length, "receiver travel at the first bullet exit"},
      {"phi_exit", Dim::Angle, "climb at the first bullet exit"},
  };
  return table;
}

}  // namespace recoil
