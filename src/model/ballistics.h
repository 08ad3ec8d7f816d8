// Interior ballistics: the lumped-parameter (0-D) model in Serebryakov's form (docs/model.md,
// "Interior ballistics"). SI throughout; t = 0 at shot start.
//
//   psi(Z)  = chi Z (1 + lambda Z + mu Z^2) for Z < 1, 1 after burnout      form function
//   V       = V_0 + A_b l + A_h s - (omega / rho_p)(1 - psi) - alpha omega psi   free volume (Noble-Abel)
//   p V     = f_e omega psi - theta (phi m v^2 / 2 + W_s)                  energy (Resal)
//   dZ/dt   = u_1 p^n / e_1 while Z < 1                                    burn law (Vieille)
//   dl/dt   = v,  dv/dt = A_b p / (phi m),  dW_s/dt = P_s s'
//   p_s = p / k_s (bullet base),  p_b = k_b p_s (breech face)              Lagrange gradient
//   P_s = A_h p_b (on the slide),  Q = kappa_f A_b p_s + (A_h - A_b) p_b  (on the barrel)
// with phi_1 = 1 / (1 - kappa_f), phi = phi_1 + omega / (3 m), f_e = (1 - eta_h) f, theta = gamma - 1,
// k_s = 1 + omega / (3 phi_1 m), k_b = 1 + omega / (2 phi_1 m). After bullet exit, Bravin's
// exponential blowdown p_b(t) = p_b,e exp(-(t - t_e) / b) for 20 b.
// Pure functions of the inputs and the state: the integration is sim's (sim/ballistics.h,
// sim/simulator.h).
#pragma once
#include "model/dynamics.h"
#include "model/params.h"

namespace recoil::model {

/// Lagrange gradient constants (fixed: the mean pressure's and the breech's share of the gas).
inline constexpr double kLambda1 = 0.5;
inline constexpr double kLambda2 = 1.0 / 3.0;
/// The after-effect lasts this many time constants b; then P_s = Q = 0.
inline constexpr double kAfterEffectSpan = 20.0;

/// Serebryakov's form-function coefficients: psi = chi Z (1 + lambda Z + mu Z^2).
struct FormFunction {
  double chi = 0, lambda = 0, mu = 0;
  double psi(double Z) const;     ///< burnt fraction; 1 for Z >= 1, 0 for Z <= 0
  double dpsi(double Z) const;    ///< dpsi/dZ; 0 for Z >= 1
  double Z_of(double psi) const;  ///< the root of psi(Z) = psi in [0, 1] (psi in [0, 1])
};
FormFunction form_function(GrainShape shape, double R1, double R2);

/// The derived constants of a load (docs/model.md): everything the right-hand side needs.
struct Gas {
  const Ballistics* in = nullptr;  ///< the inputs (not owned)
  FormFunction form;
  double e_1 = 0;    ///< half web (m)
  double theta = 0;  ///< gamma - 1
  double f_e = 0;    ///< impetus net of heat loss (J/kg)
  double phi_1 = 0;  ///< secondary-work coefficient of the bullet alone
  double phi = 0;    ///< including the gas (Lagrange)
  double k_s = 0;    ///< p / p_s
  double k_b = 0;    ///< p_b / p_s
};
Gas gas_of(const Ballistics& in);

/// The interior-ballistics state of one shot.
struct GasState {
  double Z = 0;    ///< relative burnt web (0 unburnt, 1 burnt out)
  double l = 0;    ///< bullet travel relative to the barrel (m)
  double v = 0;    ///< bullet velocity relative to the barrel (m/s)
  double W_s = 0;  ///< work of the gas on the slide (J); 0 for a fixed breech
};

struct Pressures {
  double p = 0;    ///< space-mean pressure (Pa)
  double p_s = 0;  ///< at the bullet base (Pa)
  double p_b = 0;  ///< at the breech face (Pa)
};

/// Free volume behind the bullet (m^3) at burnt fraction psi, travel l and slide travel s.
double free_volume(const Gas& g, double psi, double l, double s);
/// The pressures from the energy equation; s is the slide's travel (0 for a fixed breech).
Pressures pressures(const Gas& g, const GasState& x, double s);
/// Burnt fraction of a state (psi(Z), 1 after burnout).
double burnt(const Gas& g, const GasState& x);
/// P_s on the slide (rearward) and Q on the barrel (forward), N, in the bore period.
BreechLoad bore_load(const Gas& g, const Pressures& p);

/// The time derivative of the state. `burning`: Z < 1 (false after the burnout event);
/// ds: the slide's rate s' (0 for a fixed breech), P_s the breech force that does work on it.
GasState derivative(const Gas& g, const GasState& x, const Pressures& p, bool burning, double ds);
/// dp/dt (Pa/s) exactly, at slide travel s and rate ds (the peak is its root).
double pressure_rate(const Gas& g, const GasState& x, const Pressures& p, bool burning, double s, double ds);

/// Shot start: the charge burnt at constant volume up to p_0 (docs/model.md). Throws InputError
/// when psi_0 is not in (0, 1) ("the charge cannot reach the shot-start pressure",
/// "the loading density is too high for p_0").
struct ShotStart {
  double psi_0 = 0, Z_0 = 0;
};
ShotStart shot_start(const Gas& g);
/// psi_0 without the check (for the configuration's rule).
double shot_start_fraction(const Ballistics& in);

/// Bravin's after-effect from the exit state (docs/model.md).
struct AfterEffect {
  double beta = 0;     ///< c_beta / v_e
  double b = 0;        ///< time constant (s)
  double p_b_e = 0;    ///< breech pressure at exit (Pa)
  double impulse = 0;  ///< impulse of P_s - Q over the after-effect (N s)
};
AfterEffect after_effect(const Gas& g, double v_e, double p_b_e);
/// P_s and Q tau >= 0 seconds after exit (0 before exit). The blowdown ends at kAfterEffectSpan b:
/// the caller stops it there (an event of the integration), so the load itself stays smooth.
BreechLoad after_effect_load(const Gas& g, const AfterEffect& a, double tau);

}  // namespace recoil::model
