#include "model/ballistics.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include <boost/math/tools/roots.hpp>

#include "common/error.h"
#include "common/text.h"

namespace recoil::model {

double FormFunction::psi(double Z) const {
  if (Z >= 1.0) return 1.0;
  if (Z <= 0.0) return 0.0;
  return chi * Z * (1.0 + Z * (lambda + mu * Z));
}

double FormFunction::dpsi(double Z) const {
  if (Z >= 1.0) return 0.0;
  const double z = std::max(Z, 0.0);
  return chi * (1.0 + z * (2.0 * lambda + 3.0 * mu * z));
}

double FormFunction::Z_of(double target) const {
  if (target <= 0.0) return 0.0;
  if (target >= 1.0) return 1.0;
  // psi is increasing on [0, 1] (every shape of form_function): one root, bracketed.
  auto f = [&](double Z) { return chi * Z * (1.0 + Z * (lambda + mu * Z)) - target; };
  std::uintmax_t iters = 200;
  const auto r = boost::math::tools::toms748_solve(f, 0.0, 1.0, -target, 1.0 - target,
                                                   boost::math::tools::eps_tolerance<double>(53), iters);
  return 0.5 * (r.first + r.second);
}

FormFunction form_function(GrainShape shape, double R1, double R2) {
  const double a = 1.0 / R1, c = 1.0 / R2;
  switch (shape) {
    case GrainShape::Flake: {
      const double chi = 1.0 + a + c;
      return {chi, -(a + c + a * c) / chi, a * c / chi};
    }
    case GrainShape::Tube:
      return {1.0 + c, -c / (1.0 + c), 0.0};
    case GrainShape::Sphere:
      return {3.0, -1.0, 1.0 / 3.0};
    case GrainShape::Cylinder: {
      const double chi = 2.0 + c;
      return {chi, -(1.0 + 2.0 * c) / chi, c / chi};
    }
  }
  return {};
}

Gas gas_of(const Ballistics& in) {
  Gas g;
  g.in = &in;
  g.form = form_function(in.shape, in.R1, in.R2);
  g.e_1 = 0.5 * in.web;
  g.theta = in.gamma - 1.0;
  g.f_e = (1.0 - in.eta_h) * in.f;
  g.phi_1 = 1.0 / (1.0 - in.kappa_f);
  g.phi = g.phi_1 + kLambda2 * in.omega / in.m;
  g.k_s = 1.0 + kLambda2 * in.omega / (g.phi_1 * in.m);
  g.k_b = 1.0 + kLambda1 * in.omega / (g.phi_1 * in.m);
  return g;
}

double burnt(const Gas& g, const GasState& x) { return g.form.psi(x.Z); }

double free_volume(const Gas& g, double psi, double l, double s) {
  const Ballistics& in = *g.in;
  return in.V_0 + in.A_b * l + in.A_h * s - (in.omega / in.rho_p) * (1.0 - psi) - in.alpha * in.omega * psi;
}

Pressures pressures(const Gas& g, const GasState& x, double s) {
  const Ballistics& in = *g.in;
  const double psi = burnt(g, x);
  const double energy = g.f_e * in.omega * psi - g.theta * (0.5 * g.phi * in.m * x.v * x.v + x.W_s);
  Pressures r;
  r.p = energy / free_volume(g, psi, x.l, s);
  r.p_s = r.p / g.k_s;
  r.p_b = g.k_b * r.p_s;
  return r;
}

BreechLoad bore_load(const Gas& g, const Pressures& p) {
  const Ballistics& in = *g.in;
  return {in.A_h * p.p_b, in.kappa_f * in.A_b * p.p_s + (in.A_h - in.A_b) * p.p_b};
}

GasState derivative(const Gas& g, const GasState& x, const Pressures& p, bool burning, double ds) {
  const Ballistics& in = *g.in;
  GasState d;
  d.Z = burning ? in.u_1 * std::pow(std::max(p.p, 0.0), in.n) / g.e_1 : 0.0;
  d.l = x.v;
  d.v = in.A_b * p.p / (g.phi * in.m);
  d.W_s = in.A_h * p.p_b * ds;
  return d;
}

double pressure_rate(const Gas& g, const GasState& x, const Pressures& p, bool burning, double s, double ds) {
  const Ballistics& in = *g.in;
  const double psi = burnt(g, x);
  const double dZ = burning ? in.u_1 * std::pow(std::max(p.p, 0.0), in.n) / g.e_1 : 0.0;
  const double dpsi = burning ? g.form.dpsi(x.Z) : 0.0;
  const double P_s = in.A_h * p.p_b;
  const double num = in.omega * dpsi * dZ * (g.f_e + p.p * (in.alpha - 1.0 / in.rho_p)) -
                     (1.0 + g.theta) * in.A_b * p.p * x.v - (g.theta * P_s + p.p * in.A_h) * ds;
  return num / free_volume(g, psi, x.l, s);
}

double shot_start_fraction(const Ballistics& in) {
  const double f_e = (1.0 - in.eta_h) * in.f;
  return (in.V_0 / in.omega - 1.0 / in.rho_p) / (f_e / in.p_0 + in.alpha - 1.0 / in.rho_p);
}

ShotStart shot_start(const Gas& g) {
  const double psi_0 = shot_start_fraction(*g.in);
  if (!(psi_0 < 1.0))
    throw InputError("ballistics: the charge cannot reach the shot-start pressure p_0 (burnt fraction at shot start " +
                     text::shortest(psi_0) + " >= 1): lower p_0 or raise the charge omega");
  if (!(psi_0 > 0.0))
    throw InputError("ballistics: the loading density is too high for p_0 (burnt fraction at shot start " +
                     text::shortest(psi_0) + " <= 0): the charge leaves no free volume V_0");
  return {psi_0, g.form.Z_of(psi_0)};
}

AfterEffect after_effect(const Gas& g, double v_e, double p_b_e) {
  const Ballistics& in = *g.in;
  AfterEffect a;
  a.beta = in.c_beta / v_e;
  a.p_b_e = p_b_e;
  a.b = (a.beta - 0.5) * in.omega * v_e / (in.A_b * p_b_e);
  a.impulse = (a.beta - 0.5) * in.omega * v_e * (1.0 - std::exp(-kAfterEffectSpan));
  return a;
}

BreechLoad after_effect_load(const Gas& g, const AfterEffect& a, double tau) {
  if (tau < 0.0 || a.b <= 0.0) return {};
  const Ballistics& in = *g.in;
  const double p_b = a.p_b_e * std::exp(-tau / a.b);
  return {in.A_h * p_b, (in.A_h - in.A_b) * p_b};
}

}  // namespace recoil::model
