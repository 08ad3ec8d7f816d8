// One attempt of an adaptive Dormand-Prince step, shared by the blowback and the locked-breech
// integrators (sim/simulator.cc, sim/short_recoil.cc): what stays the same between them whatever
// their state, right-hand side and events.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <boost/numeric/odeint/stepper/controlled_step_result.hpp>

#include "common/error.h"
#include "sim/simulator.h"

namespace recoil::sim {

/// The step from (t, z, dz) towards tb is tried with dt, clamped to what is left (then the step
/// ends at tb exactly). Each attempt counts towards max_steps (SimulationError past it: the
/// integration stalled). Rejected: false, dt the smaller step to try again (SimulationError where
/// it underflows). Accepted: true, the state z1, dz1 at t1, dt the stepper's next step; a
/// non-finite state is a SimulationError. `stats` counts both.
template <class Stepper, class Rhs, class Z>
bool attempt_step(Stepper& stepper, Rhs&& rhs, double t, const Z& z, const Z& dz, double tb, double& dt, Z& z1, Z& dz1,
                  double& t1, long& attempts, long max_steps, Stats& stats) {
  const auto at = [](const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return std::string(buf);
  };
  const bool last = dt >= tb - t;
  if (last) dt = tb - t;
  if (++attempts > max_steps)
    throw SimulationError("step limit of " + std::to_string(max_steps) + " reached at t = " + at("%.9g", t) +
                          " s: the integration stalled (check stiffness and tolerances)");
  double t_try = t, dt_try = dt;
  if (stepper.try_step(rhs, z, dz, t_try, z1, dz1, dt_try) == boost::numeric::odeint::fail) {
    ++stats.rejected;
    dt = dt_try;
    if (dt < 1e-14 * std::max(1.0, std::abs(t)))
      throw SimulationError("step size underflow at t = " + at("%.9g", t) + " s (dt = " + at("%.3g", dt) + " s)");
    return false;
  }
  for (double v : z1)
    if (!std::isfinite(v)) throw SimulationError("non-finite state at t = " + at("%.9g", t) + " s");
  ++stats.steps;
  t1 = last ? tb : t_try;
  dt = dt_try;
  return true;
}

}  // namespace recoil::sim
