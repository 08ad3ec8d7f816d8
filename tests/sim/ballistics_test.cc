// The fixed-breech interior ballistics (sim/ballistics.h), checked by physics: the momentum
// identity, energy closure, the adiabatic expansion after burnout in closed form, the
// instantaneous-burn limit, the shot-start state, the events, convergence with tolerance; and
// the figures of the specification's default loads as a cross-check.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/error.h"
#include "model/ballistics.h"
#include "sim/ballistics.h"
#include "sim/simulator.h"

namespace recoil {
namespace {

using model::Ballistics;

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

// 9x19 mm Parabellum from a 114 mm barrel (docs/parameters.md).
Ballistics parabellum() {
  Ballistics in;
  in.A_b = in.A_h = M_PI / 4.0 * 8.92e-3 * 8.92e-3;
  in.l_g = 99.65e-3;
  in.m = 8.0e-3;
  in.omega = 0.36e-3;
  in.web = 63.93e-6;
  in.p_0 = 40e6;
  return in;
}

// The Makarov PM's 93.5 mm barrel: the 9x18 load burns out before exit.
Ballistics makarov_pm() {
  Ballistics in;
  in.l_g = 93.5e-3 - (18.1e-3 - 4.2e-3);
  return in;
}

double limit_velocity(const Ballistics& in) {
  const auto g = model::gas_of(in);
  return std::sqrt(2.0 * g.f_e * in.omega / (g.theta * g.phi * in.m));
}

TEST(Ballistics, ImpulseOfBreechMinusBarrelForceEqualsBulletAndGasMomentum) {
  for (const Ballistics& in : {Ballistics{}, parabellum(), makarov_pm()}) {
    const auto r = sim::solve_fixed_breech(in);
    EXPECT_LT(rel(r.impulse, (in.m + 0.5 * in.omega) * r.v_e), 1e-9);
  }
}

TEST(Ballistics, ImpulseIdentityHoldsWithAChamberStepAndHeatLoss) {
  Ballistics in;
  in.A_h = 1.2 * in.A_b;
  in.eta_h = 0.1;
  in.kappa_f = 0.15;
  const auto r = sim::solve_fixed_breech(in);
  EXPECT_LT(rel(r.impulse, (in.m + 0.5 * in.omega) * r.v_e), 1e-9);
}

TEST(Ballistics, EnergyReleasedEqualsGasEnergyPlusWorkOnTheBulletAtExit) {
  for (const Ballistics& in : {Ballistics{}, parabellum(), makarov_pm()}) {
    const auto r = sim::solve_fixed_breech(in);
    // The work is integrated as its own quadrature of A_b p v, independent of the energy equation.
    EXPECT_LT(rel(r.energy_released - r.energy_gas, r.work), 1e-9);
    const auto g = model::gas_of(in);
    EXPECT_LT(rel(r.work, 0.5 * g.phi * in.m * r.v_e * r.v_e), 1e-9);
  }
}

TEST(Ballistics, AfterBurnoutTheGasExpandsAdiabaticallyInClosedForm) {
  // With psi = 1 the energy equation gives p V^gamma = const (Noble-Abel gas, V the free volume).
  const Ballistics in = makarov_pm();
  const auto r = sim::solve_fixed_breech(in);
  ASSERT_TRUE(r.burnout);
  const auto g = model::gas_of(in);
  const double V_k = model::free_volume(g, 1.0, r.burnout->l, 0.0);
  const double V_e = model::free_volume(g, 1.0, in.l_g, 0.0);
  EXPECT_LT(rel(r.at_exit.p * std::pow(V_e, in.gamma), r.burnout->p * std::pow(V_k, in.gamma)), 1e-9);
  // and the velocity from the work of that expansion: phi m (v_e^2 - v_k^2) / 2 = p_k V_k (1 - (V_k/V_e)^theta) / theta
  const double dT = 0.5 * g.phi * in.m * (r.v_e * r.v_e - r.burnout->v * r.burnout->v);
  EXPECT_LT(rel(dT, r.burnout->p * V_k * (1.0 - std::pow(V_k / V_e, g.theta)) / g.theta), 1e-9);
}

TEST(Ballistics, InstantaneousBurnApproachesTheAdiabaticClosedForm) {
  // A web -> 0 burns the charge before the bullet moves: v_e^2 -> v_lim^2 (1 - (V_1 / V_e)^theta),
  // V_1 = V_0 - alpha omega. The gap shrinks in proportion to the web.
  double previous = 1.0;
  for (double web : {1e-7, 1e-8, 1e-9}) {
    Ballistics in;
    in.web = web;
    const auto r = sim::solve_fixed_breech(in);
    const auto g = model::gas_of(in);
    const double V_1 = model::free_volume(g, 1.0, 0.0, 0.0), V_e = model::free_volume(g, 1.0, in.l_g, 0.0);
    const double v = limit_velocity(in) * std::sqrt(1.0 - std::pow(V_1 / V_e, g.theta));
    const double err = rel(r.v_e, v);
    EXPECT_LT(err, 0.2 * previous) << web;
    previous = err;
  }
  EXPECT_LT(previous, 1e-5);
}

TEST(Ballistics, TheShotStartStateHasTheShotStartPressure) {
  for (const Ballistics& in : {Ballistics{}, parabellum()}) {
    const auto g = model::gas_of(in);
    const auto s = model::shot_start(g);
    EXPECT_GT(s.psi_0, 0.0);
    EXPECT_LT(s.psi_0, 1.0);
    EXPECT_LT(rel(g.form.psi(s.Z_0), s.psi_0), 1e-14);
    const auto p = model::pressures(g, {s.Z_0, 0.0, 0.0, 0.0}, 0.0);
    EXPECT_LT(rel(p.p, in.p_0), 1e-13);
    const auto r = sim::solve_fixed_breech(in);
    EXPECT_LT(rel(r.samples.front().p, in.p_0), 1e-13);
    EXPECT_EQ(r.samples.front().v, 0.0);
  }
}

TEST(Ballistics, ALoadThatCannotReachTheShotStartPressureIsRefused) {
  Ballistics weak;
  weak.p_0 = 1e10;
  EXPECT_THROW(sim::solve_fixed_breech(weak), InputError);
  Ballistics dense;
  dense.V_0 = 0.9 * dense.omega / dense.rho_p;
  EXPECT_THROW(sim::solve_fixed_breech(dense), InputError);
}

TEST(Ballistics, ExitAndBurnoutAreLocatedToAPicosecond) {
  const Ballistics in = makarov_pm();
  const auto a = sim::solve_fixed_breech(in, {.rtol = 1e-12});
  const auto b = sim::solve_fixed_breech(in, {.rtol = 1e-14});
  ASSERT_TRUE(a.burnout && b.burnout);
  EXPECT_LT(std::abs(a.t_e - b.t_e), 1e-12);
  EXPECT_LT(std::abs(a.burnout->t - b.burnout->t), 1e-12);
  EXPECT_LT(std::abs(a.t_m - b.t_m), 1e-12);
  // On the event: the exit sample is at the muzzle, the burnout sample burnt out.
  EXPECT_LT(rel(a.samples.back().l, in.l_g), 1e-13);
  EXPECT_EQ(a.burnout->psi, 1.0);
}

TEST(Ballistics, ThePeakIsARootOfThePressureRateAboveEverySample) {
  const Ballistics in;
  const auto r = sim::solve_fixed_breech(in, {.dt_out = 1e-7});
  ASSERT_EQ(r.peak_at, sim::PeakAt::Root);
  for (const auto& s : r.samples) EXPECT_LE(s.p, r.peak.p * (1.0 + 1e-14));
  const auto g = model::gas_of(in);
  EXPECT_GT(r.t_m, 0.0);
  EXPECT_LT(r.t_m, r.t_e);
  EXPECT_LT(rel(r.peak.p_b, g.k_b / g.k_s * r.peak.p), 1e-15);
}

TEST(Ballistics, MuzzleVelocityConvergesWithTheTolerance) {
  const Ballistics in;
  const double ref = sim::solve_fixed_breech(in, {.rtol = 1e-14}).v_e;
  double previous = 1.0;
  for (double rtol : {1e-6, 1e-8, 1e-10, 1e-12}) {
    const double err = rel(sim::solve_fixed_breech(in, {.rtol = rtol}).v_e, ref);
    EXPECT_LT(err, std::max(previous * 0.2, 1e-13)) << rtol;
    previous = err;
  }
  EXPECT_LT(previous, 1e-11);
}

TEST(Ballistics, TheDefaultLoadsGiveTheSpecificationsFigures) {
  // Figures stated with the load's provenance (docs/parameters.md), to their printed digits.
  const auto m = sim::solve_fixed_breech(Ballistics{});
  EXPECT_NEAR(m.v_e, 305.9, 0.05);
  EXPECT_NEAR(m.peak.p * 1e-6, 130.9, 0.05);
  EXPECT_NEAR(m.peak.p_b * 1e-6, 131.7, 0.05);
  EXPECT_NEAR(m.t_e * 1e3, 0.403, 0.0005);
  EXPECT_NEAR(m.psi_e, 0.985, 0.0005);
  const auto p = sim::solve_fixed_breech(parabellum());
  EXPECT_NEAR(p.v_e, 337.8, 0.05);
  EXPECT_NEAR(p.peak.p * 1e-6, 202.6, 0.05);
  EXPECT_NEAR(p.peak.p_b * 1e-6, 203.9, 0.05);
  EXPECT_NEAR(p.t_e * 1e3, 0.480, 0.0005);
  // The webs were tuned to 315.0 m/s from the PM's 93.5 mm barrel and 360.0 m/s from 150 mm.
  EXPECT_NEAR(sim::solve_fixed_breech(makarov_pm()).v_e, 315.0, 0.05);
  Ballistics long_barrel = parabellum();
  long_barrel.l_g = 150e-3 - (19.15e-3 - 4.8e-3);
  EXPECT_NEAR(sim::solve_fixed_breech(long_barrel).v_e, 360.0, 0.05);
}

}  // namespace
}  // namespace recoil

// --- Coupled to the slide (breech.model = "ballistics", sim/simulator.h) ---------------------

namespace recoil {
namespace {

model::Params coupled(double rtol = 1e-11) {
  model::Params p;
  p.breech_model = model::BreechModel::Ballistics;
  p.rtol = p.atol = rtol;
  return p;
}

sim::Options first_shot() {
  sim::Options o;
  o.dt_out = 0.0;
  o.t_end = 0.03;
  return o;
}

TEST(CoupledBallistics, ALockedSlideIsTheFixedBreech) {
  model::Params p = coupled(1e-12);
  p.F_0 = 1e5;  // above A_h p_b(0): the slide never unlocks, s = 0 and W_s = 0 exactly
  sim::Options o = first_shot();
  o.t_end = 1e-3;
  const auto r = sim::simulate(p, o);
  ASSERT_FALSE(r.shots.front().t_unlock);
  const auto& g = *r.shots.front().gas;
  const auto f = sim::solve_fixed_breech(p.ballistics);
  EXPECT_LT(rel(g.v_e, f.v_e), 1e-10);
  EXPECT_LT(rel(*r.shots.front().t_exit, f.t_e), 1e-10);
  EXPECT_LT(rel(g.peak.p, f.peak.p), 1e-10);
  EXPECT_LT(rel(g.peak.p_b, f.peak.p_b), 1e-10);
  EXPECT_LT(rel(g.psi_e, f.psi_e), 1e-10);
  EXPECT_LT(std::abs(g.t_m - f.t_m), 1e-10 * f.t_m);
  EXPECT_EQ(g.W_s_e, 0.0);
}

TEST(CoupledBallistics, AnEverHeavierPistolApproachesTheFixedBreechAsOneOverItsMass) {
  // Slide and receiver F times heavier (no gravity, which would tilt a heavy pistol in the hand):
  // the breech opens F times less, and the coupling's cost in v_e and p_max falls as 1 / F.
  const auto f = sim::solve_fixed_breech(model::Ballistics{});
  double previous = 0.0;
  for (double F : {1e2, 1e3, 1e4}) {
    model::Params p = coupled(1e-12);
    p.m_s *= F;
    p.J_s *= F;
    p.m_r *= F;
    p.J_r *= F;
    p.g = 0.0;
    sim::Options o = first_shot();
    o.t_end = 1e-3;
    const auto& g = *sim::simulate(p, o).shots.front().gas;
    const double dv = f.v_e - g.v_e;
    EXPECT_GT(dv, 0.0);
    EXPECT_LT(rel(g.peak.p, f.peak.p), 2e-2 / F);
    if (previous > 0.0) {
      EXPECT_NEAR(previous / dv, 10.0, 0.1) << F;
    }
    previous = dv;
  }
}

TEST(CoupledBallistics, ImpulseOfBreechMinusBarrelForceIsBulletAndGasMomentum) {
  const model::Params p = coupled();
  const auto r = sim::simulate(p, first_shot());
  const auto& g = *r.shots.front().gas;
  EXPECT_LT(rel(g.impulse, (p.ballistics.m + 0.5 * p.ballistics.omega) * g.v_e), 1e-9);
}

TEST(CoupledBallistics, TheGasLosesTheWorkThatTheSlideGains) {
  const model::Params p = coupled();
  sim::Options o = first_shot();
  const auto r = sim::simulate(p, o);
  const auto& g = *r.shots.front().gas;
  // At exit: W_s, integrated with the gas, against the mechanism's quadrature of P_s s'.
  const auto at_exit = std::find_if(r.ledger.begin(), r.ledger.end(),
                                    [&](const sim::LedgerPoint& l) { return l.t >= *r.shots.front().t_exit; });
  ASSERT_NE(at_exit, r.ledger.end());
  EXPECT_GT(g.W_s_e, 1.0);
  EXPECT_LT(rel(at_exit->ledger.work_slide, g.W_s_e), 1e-8);
  // The gas's own balance: released = internal + kinetic + work on the slide.
  const auto& l = at_exit->ledger;
  EXPECT_LT(std::abs(l.gas_released - l.gas_internal - l.gas_kinetic - l.gas_slide), 1e-9 * l.gas_released);
  // And the pistol's ledger closes over the whole cycle with the gas's forces as its breech load.
  double worst = 0.0;
  for (const auto& pt : r.ledger) worst = std::max(worst, std::abs(pt.residual));
  EXPECT_LT(worst, 1e-7 * r.ledger.back().ledger.work_breech);
}

TEST(CoupledBallistics, TheOpeningSlideCostsTheBulletVelocityAndPressure) {
  // The specification's coupling figures are for a slide on a fixed receiver: the receiver made
  // immovable here; the free receiver of the 4-DOF model is the next test.
  model::Params p = coupled(1e-10);
  p.m_r = 1e6;
  p.J_r = 1e3;
  const auto r = sim::simulate(p, first_shot());
  const auto& g = *r.shots.front().gas;
  const auto f = sim::solve_fixed_breech(p.ballistics);
  // The specification's figures for the P-64 defaults, to their printed digits: about 1.4 % of
  // v_e (306 -> 301.5 m/s) and 1.6 % of p_max; at exit s ≈ 1.8 mm, s' ≈ 7.3 m/s, W_s ≈ 8.0 J.
  EXPECT_LT(g.v_e, f.v_e);
  EXPECT_NEAR(g.v_e, 301.5, 0.5);
  EXPECT_NEAR(1.0 - g.peak.p / f.peak.p, 0.016, 0.002);
  EXPECT_NEAR(g.s_e * 1e3, 1.8, 0.1);
  EXPECT_NEAR(r.shots.front().at_exit[7], 7.3, 0.1);
  EXPECT_NEAR(g.W_s_e, 8.0, 0.1);
  // The events of the shot's gas, in order.
  std::vector<model::EventType> kinds;
  for (const auto& e : r.events)
    if (e.t <= *r.shots.front().t_exit) kinds.push_back(e.type);
  EXPECT_EQ(kinds, (std::vector<model::EventType>{model::EventType::shot, model::EventType::unlock,
                                                  model::EventType::peak_pressure, model::EventType::bullet_exit}));
}

TEST(CoupledBallistics, AReceiverFreeInTheHandOpensTheBreechFurther) {
  // The receiver moves forward under Q and turns in the hand: the breech opens more than on a
  // fixed receiver, the gas does more work on the slide and the bullet is a little slower.
  model::Params fixed = coupled(1e-10);
  fixed.m_r = 1e6;
  fixed.J_r = 1e3;
  const auto a = *sim::simulate(fixed, first_shot()).shots.front().gas;
  const auto b = *sim::simulate(coupled(1e-10), first_shot()).shots.front().gas;
  EXPECT_GT(b.s_e, a.s_e);
  EXPECT_GT(b.W_s_e, a.W_s_e);
  EXPECT_LT(b.v_e, a.v_e);
  EXPECT_LT(a.v_e - b.v_e, 1e-3 * a.v_e);
}

TEST(CoupledBallistics, ExitIsLocatedToAPicosecond) {
  const auto a = sim::simulate(coupled(1e-12), first_shot());
  const auto b = sim::simulate(coupled(1e-13), first_shot());
  EXPECT_LT(std::abs(*a.shots.front().t_exit - *b.shots.front().t_exit), 1e-12);
  EXPECT_LT(std::abs(a.shots.front().gas->t_m - b.shots.front().gas->t_m), 1e-12);
}

}  // namespace
}  // namespace recoil
