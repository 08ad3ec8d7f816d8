#include "model/breech.h"

#include "model/ballistics.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <boost/math/tools/roots.hpp>

namespace recoil::model {
namespace {

double pulse(const Params& p, double tau) { return p.P_max * (tau / p.t_m) * std::exp(1.0 - tau / p.t_m); }

BreechLoad table_load(const BreechTable& tb, double tau) {
  if (tb.tau.size() < 2 || tau < tb.tau.front() || tau > tb.tau.back()) return {};
  const auto it = std::upper_bound(tb.tau.begin(), tb.tau.end(), tau);
  const size_t i = std::min<size_t>(static_cast<size_t>(it - tb.tau.begin()), tb.tau.size() - 1);
  const size_t i0 = i - 1;
  const double w = (tau - tb.tau[i0]) / (tb.tau[i] - tb.tau[i0]);
  return {tb.P_s[i0] + w * (tb.P_s[i] - tb.P_s[i0]), tb.Q[i0] + w * (tb.Q[i] - tb.Q[i0])};
}

}  // namespace

BreechLoad breech_load(const Params& p, double tau, bool active) {
  if (!active) return {};
  if (p.breech_model == BreechModel::Table) return table_load(p.table, tau);
  if (tau <= 0.0 || tau > p.t_e * (1.0 + 1e-12)) return {};
  const double P_s = pulse(p, tau);
  return {P_s, p.kappa_Q * P_s};
}

double unlock_delay(const Params& p) {
  if (p.F_0 <= 0.0) return 0.0;
  if (p.breech_model == BreechModel::Ballistics) {
    // P_s jumps to A_h p_b(0) at shot start and the slide unlocks at once when that exceeds F_0.
    const Gas g = gas_of(p.ballistics);
    return p.ballistics.A_h * g.k_b / g.k_s * p.ballistics.p_0 > p.F_0 ? 0.0 : -1.0;
  }
  if (p.breech_model == BreechModel::Table) {
    // First crossing of F_0 on a piecewise-linear table: exact on the segment.
    const auto& tb = p.table;
    for (size_t i = 1; i < tb.tau.size(); ++i) {
      const double f0 = tb.P_s[i - 1], f1 = tb.P_s[i];
      if (f0 > p.F_0) return tb.tau[i - 1];
      if (f1 > p.F_0) return tb.tau[i - 1] + (p.F_0 - f0) / (f1 - f0) * (tb.tau[i] - tb.tau[i - 1]);
    }
    return -1.0;
  }
  // The pulse rises monotonically to P_max at t_m: the crossing, if any, is in (0, min(t_m, t_e)].
  const double t_hi = std::min(p.t_m, p.t_e);
  if (pulse(p, t_hi) <= p.F_0) return -1.0;
  auto f = [&](double tau) { return pulse(p, tau) - p.F_0; };
  std::uintmax_t iters = 100;
  const auto r = boost::math::tools::toms748_solve(f, 0.0, t_hi, -p.F_0, f(t_hi),
                                                   boost::math::tools::eps_tolerance<double>(52), iters);
  return 0.5 * (r.first + r.second);
}

std::vector<double> breech_breakpoints(const Params& p) {
  if (p.breech_model == BreechModel::Table) return p.table.tau;
  if (p.breech_model == BreechModel::Ballistics) return {};  // exit and the end are events of the gas
  return {p.t_e};
}

double breech_end(const Params& p) {
  if (p.breech_model == BreechModel::Table) return p.table.tau.empty() ? 0.0 : p.table.tau.back();
  return p.t_e;
}

}  // namespace recoil::model
