// Breech force P_s(tau) on the slide and bore resistance Q(tau) on the receiver, tau = t - t_k
// (docs/model.md, "Breech force and barrel force").
//   pulse: P_s = P_max (tau / t_m) exp(1 - tau / t_m) for 0 < tau <= t_e, else 0; Q = kappa_Q P_s
//   table: linear interpolation of (tau, P_s, Q), zero outside the table.
#pragma once
#include <vector>

#include "model/dynamics.h"
#include "model/params.h"

namespace recoil::model {

/// Breech load at tau seconds after the shot. The pulse is evaluated as a smooth function on
/// the open interval; callers decide (through `active`) which side of a breakpoint they are on.
BreechLoad breech_load(const Params& p, double tau, bool active = true);

/// Delay tau_u after the shot at which P_s first exceeds the spring preload F_0 (s);
/// 0 when F_0 = 0, and for "ballistics" when P_s at shot start A_h p_b(0) exceeds F_0. Returns a negative value when
/// P_s never exceeds F_0 (the slide stays locked).
double unlock_delay(const Params& p);

/// Times after the shot (s) at which the breech load is not smooth: for the pulse, its end t_e;
/// for a table, every node. The integrator stops and restarts there.
std::vector<double> breech_breakpoints(const Params& p);

/// Time after the shot at which the breech load vanishes for good (s); for "ballistics" the end
/// follows from the shot's own exit (an event), and this is the pulse's t_e.
double breech_end(const Params& p);

}  // namespace recoil::model
