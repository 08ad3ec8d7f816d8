// The fixed-breech interior-ballistics solve (docs/model.md, "Interior ballistics"): what a
// proof barrel measures. The state (Z, l, v) of model/ballistics.h, plus two quadratures (the
// impulse of P_s - Q and the work of the mean pressure on the bullet), integrated from shot
// start to bullet exit by Boost.Odeint's Dormand-Prince 5(4) with its dense output. Burnout
// (Z = 1, a restart), the pressure peak (dp/dt from + to -, from the exact dp/dt on the dense
// output) and bullet exit (l = l_g) are events located by TOMS 748 on the dense output.
// Returns data only; it writes nothing.
#pragma once
#include <optional>
#include <vector>

#include "model/ballistics.h"

namespace recoil::sim {

struct BallisticsOptions {
  double rtol = 1e-12;       ///< relative tolerance of the reduced state (Z, l / l_g, v / v_lim)
  double dt_out = 1e-6;      ///< output grid step (s); <= 0: no samples but the exit
  long max_steps = 1000000;  ///< step attempts before giving up
  double t_max = 1.0;        ///< the bullet must leave the barrel before this (s)
};

/// One output sample.
struct BallisticsSample {
  double t = 0;    ///< since shot start (s)
  double p = 0;    ///< space-mean pressure (Pa)
  double p_b = 0;  ///< breech pressure (Pa)
  double p_s = 0;  ///< base pressure (Pa)
  double v = 0;    ///< bullet velocity (m/s)
  double l = 0;    ///< bullet travel (m)
  double psi = 0;  ///< burnt fraction
};

/// Where the largest mean pressure lies: a root of dp/dt, the burnout kink, shot start (p only
/// falls) or exit (p only rises).
enum class PeakAt { Root, Burnout, Start, Exit };

struct BallisticsResult {
  model::ShotStart start;                   ///< psi_0, Z_0
  double t_e = 0, v_e = 0;                  ///< bullet exit: time (s) and muzzle velocity (m/s)
  model::Pressures at_exit;                 ///< pressures at exit (Pa)
  double psi_e = 0;                         ///< burnt fraction at exit
  model::Pressures peak;                    ///< p_max, p_s,max, p_b,max (Pa)
  double t_m = 0, l_m = 0;                  ///< time (s) and travel (m) of the peak
  PeakAt peak_at = PeakAt::Root;            ///< how the peak was found
  std::optional<BallisticsSample> burnout;  ///< the state at burnout; none when psi_e < 1
  double impulse = 0;                       ///< integral of (P_s - Q) dt over the bore period (N s)
  double work = 0;                          ///< integral of A_b p v dt: work of the mean pressure (J)
  double energy_released = 0;               ///< f_e omega psi_e / theta (J)
  double energy_gas = 0;                    ///< p_e V_e / theta: the gas's internal energy at exit (J)
  model::AfterEffect after;                 ///< Bravin's after-effect from the exit state
  std::vector<BallisticsSample> samples;
  long steps = 0, rejected = 0;
};

/// Solves one shot in a fixed breech (s = 0, W_s = 0). Throws InputError when the load cannot
/// reach its shot-start pressure, SimulationError on a step limit, a non-finite state or a bullet
/// that does not leave the barrel by t_max.
BallisticsResult solve_fixed_breech(const model::Ballistics& in, const BallisticsOptions& o = {});

}  // namespace recoil::sim
