// The locked-breech integrator (pistol.action = "short_recoil") checked by physics: the blowback
// limit against the blowback integrator, momentum and angular momentum of a free-floating pistol
// against the impulse of the applied forces (computed here by Simpson's rule), the energy ledger,
// the convergence of the event times, and the design note's reference figures of an independent
// implementation (docs/model.md, "The locked breech", "Checks").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "common/error.h"
#include "model/effect_library.h"
#include "model/locked.h"
#include "sim/simulator.h"
#include "tests/g17_class.h"

using namespace recoil;
using model::Params;

namespace {

Params g17() {
  Params p = test_g17::g17_class();
  p.F_0 = 40;
  p.rtol = p.atol = 1e-10;
  return p;
}

std::vector<const sim::Event*> events_of(const sim::Result& r, model::EventType type, int shot = -1) {
  std::vector<const sim::Event*> out;
  for (const auto& e : r.events)
    if (e.type == type && (shot < 0 || e.shot == shot)) out.push_back(&e);
  return out;
}

double first(const sim::Result& r, model::EventType type, int shot = 0) {
  const auto v = events_of(r, type, shot);
  EXPECT_FALSE(v.empty()) << "no " << model::name(type) << " in shot " << shot;
  return v.empty() ? std::nan("") : v.front()->t - r.shots.at(shot).t_shot;
}

model::Vec5 q5(const sim::Sample& s, const sim::BarrelSample& b) {
  model::Vec5 q;
  q << s.x[0], s.x[1], s.x[2], s.x[3], b.s_b;
  return q;
}
model::Vec5 qd5(const sim::Sample& s, const sim::BarrelSample& b) {
  model::Vec5 v;
  v << s.x[4], s.x[5], s.x[6], s.x[7], b.ds_b;
  return v;
}

double max_residual(const sim::Result& r) {
  double worst = 0;
  for (const auto& pt : r.ledger) worst = std::max(worst, std::abs(pt.residual));
  return worst;
}

}  // namespace

TEST(ShortRecoilBlowbackLimit, AMasslessBarrelWithoutCamIsTheBlowbackModelOverFourShots) {
  Params blow;  // the P-64
  blow.shots = 4;
  blow.rtol = blow.atol = 1e-10;
  Params lim = blow;
  lim.action = model::Action::ShortRecoil;
  lim.barrel.m_b = lim.barrel.J_b = 0.0;
  lim.barrel.d_free = lim.barrel.d_stop = lim.barrel.th_max = 0.0;
  sim::Options o;
  o.dt_out = 1e-5;
  const auto a = sim::simulate(blow, o), b = sim::simulate(lim, o);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (int c = 0; c < 8; ++c) {
    double lo = 1e300, hi = -1e300, err = 0;
    for (size_t i = 0; i < a.samples.size(); ++i) {
      lo = std::min(lo, a.samples[i].x[c]);
      hi = std::max(hi, a.samples[i].x[c]);
      err = std::max(err, std::abs(a.samples[i].x[c] - b.samples[i].x[c]));
    }
    EXPECT_LT(err, 1e-9 * (hi - lo)) << "component " << c;
  }
  // The same events at the same times; the locked breech adds a pickup at each return to battery.
  std::vector<sim::Event> rest;
  for (const auto& e : b.events)
    if (e.type != model::EventType::pickup) rest.push_back(e);
  ASSERT_EQ(rest.size(), a.events.size());
  for (size_t i = 0; i < rest.size(); ++i) {
    EXPECT_EQ(rest[i].type, a.events[i].type) << i;
    EXPECT_NEAR(rest[i].t, a.events[i].t, 1e-10) << model::name(a.events[i].type);
  }
  EXPECT_EQ(events_of(b, model::EventType::pickup).size(), 4u);
  for (const auto* e : events_of(b, model::EventType::pickup))
    EXPECT_EQ(e->t, events_of(b, model::EventType::battery, e->shot).front()->t);
}

// Free flight: no hand, no gravity, at rest at q = 0. The total linear momentum changes only by
// the impulse of P_s along i2 and of Q along -i_b; afterwards it is constant, and so is the
// angular momentum about O, through every impact map.
void check_free_floating(Params p, double tol) {
  p.k_hx = p.k_hy = p.k_hphi = p.b_hx = p.b_hy = p.b_hphi = 0.0;
  p.g = 0.0;
  p.shots = 1;
  std::vector<double> at;
  const int n = 4000;  // Simpson over the pulse
  for (int i = 0; i <= n; ++i) at.push_back(p.t_e * i / n);
  for (double t = p.t_e + 1e-5; t < 0.06; t += 1e-5) at.push_back(t);
  sim::Options o;
  o.at = &at;
  o.initial = sim::State{};
  o.t_end = 0.06;
  const auto r = sim::simulate(p, o);
  ASSERT_EQ(r.samples.size(), at.size());
  ASSERT_EQ(r.barrel.size(), at.size());
  Eigen::Vector2d J = Eigen::Vector2d::Zero();
  for (int i = 0; i <= n; ++i) {
    const auto& s = r.samples[i];
    const double phi = s.x[0], th = model::cam(p.barrel, r.barrel[i].s_b).th;
    const Eigen::Vector2d f = s.load.P_s * Eigen::Vector2d(std::cos(phi), -std::sin(phi)) -
                              s.load.Q * Eigen::Vector2d(std::cos(phi + th), -std::sin(phi + th));
    J += (i == 0 || i == n ? 1.0 : (i % 2 ? 4.0 : 2.0)) * f;
  }
  J *= p.t_e / n / 3.0;
  ASSERT_GT(J.norm(), 1.0);
  const auto m_exit = model::momentum5(p, q5(r.samples[n], r.barrel[n]), qd5(r.samples[n], r.barrel[n]));
  EXPECT_LT((m_exit.p - J).norm(), tol * J.norm()) << m_exit.p.transpose() << " vs " << J.transpose();
  double dp = 0, dL = 0;
  for (size_t i = n; i < at.size(); ++i) {
    const auto m = model::momentum5(p, q5(r.samples[i], r.barrel[i]), qd5(r.samples[i], r.barrel[i]));
    dp = std::max(dp, (m.p - m_exit.p).norm());
    dL = std::max(dL, std::abs(m.L_O - m_exit.L_O));
  }
  EXPECT_LT(dp, tol * J.norm());
  EXPECT_LT(dL, tol * J.norm() * 0.1);  // 0.1 m: the pistol's size as the lever of the impulse
  EXPECT_FALSE(events_of(r, model::EventType::barrel_catch).empty());
  EXPECT_FALSE(events_of(r, model::EventType::battery).empty());
}

TEST(ShortRecoilMomentum, FreeFloatingPistolGainsTheImpulseOfTheBreechAndBoreForcesOnly) {
  check_free_floating(g17(), 1e-9);
}

TEST(ShortRecoilMomentum, FreeFloatingWithoutCamFrictionThroughCatchUpsToo) {
  Params p = g17();
  p.barrel.b_cam = 0.0;
  check_free_floating(p, 1e-9);
  p.P_max = 6500;
  check_free_floating(p, 2e-9);
}

TEST(ShortRecoilEnergy, TheLedgerClosesOverFourShotsWithEveryImpactsLossCounted) {
  Params p = g17();
  p.shots = 4;
  sim::Options o;
  o.dt_out = 1e-4;
  const auto r = sim::simulate(p, o);
  const auto& L = r.ledger.back().ledger;
  EXPECT_LT(max_residual(r), 1e-8 * L.work_breech);
  EXPECT_GT(L.loss_barrel, 0.0);
  EXPECT_GT(L.loss_lock, 0.0);
  EXPECT_GT(L.diss_cam, 0.0);
  EXPECT_GT(L.diss_stop, 0.0);
  // The barrel's losses are not integration noise: leaving one out would open the ledger.
  EXPECT_GT(L.loss_barrel, 1e3 * max_residual(r));
  EXPECT_EQ(events_of(r, model::EventType::battery).size(), 4u);
}

TEST(ShortRecoilConvergence, EventTimesConvergeWithTheTolerance) {
  std::vector<sim::Result> runs;
  for (double tol : {1e-8, 1e-10, 1e-12}) {
    Params p = g17();
    p.rtol = p.atol = tol;
    sim::Options o;
    o.dt_out = 1e-3;
    runs.push_back(sim::simulate(p, o));
  }
  ASSERT_EQ(runs[0].events.size(), runs[2].events.size());
  ASSERT_EQ(runs[1].events.size(), runs[2].events.size());
  double e8 = 0, e10 = 0;
  for (size_t i = 0; i < runs[2].events.size(); ++i) {
    EXPECT_EQ(runs[0].events[i].type, runs[2].events[i].type);
    EXPECT_EQ(runs[1].events[i].type, runs[2].events[i].type);
    e8 = std::max(e8, std::abs(runs[0].events[i].t - runs[2].events[i].t));
    e10 = std::max(e10, std::abs(runs[1].events[i].t - runs[2].events[i].t));
  }
  EXPECT_LT(e10, 1e-9);
  EXPECT_LT(e8, 1e-6);
  EXPECT_LT(e10, e8);
}

// Section 10 of the design note: an independent implementation at rtol 1e-10.
TEST(ShortRecoilReference, TheDefaultGivesTheIndependentImplementationsFigures) {
  const Params p = g17();
  sim::Options o;
  o.dt_out = 1e-5;
  const auto r = sim::simulate(p, o);
  using ET = model::EventType;
  EXPECT_NEAR(first(r, ET::unlock) * 1e6, 0.091, 0.0005);
  EXPECT_NEAR(first(r, ET::barrel_unlock) * 1e3, 0.6325, 0.00005);
  EXPECT_NEAR(first(r, ET::separation) * 1e3, 0.6325, 0.00005);
  EXPECT_NEAR(first(r, ET::barrel_stop) * 1e3, 1.180, 0.0005);
  EXPECT_NEAR(first(r, ET::barrel_catch) * 1e3, 1.315, 0.0005);
  EXPECT_NEAR(first(r, ET::pickup) * 1e3, 28.25, 0.005);
  EXPECT_NEAR(first(r, ET::relock) * 1e3, 29.89, 0.005);
  EXPECT_NEAR(first(r, ET::battery) * 1e3, 33.89, 0.005);
  const auto& s = r.shots[0];
  EXPECT_NEAR(s.s_max.value * 1e3, 31.16, 0.005);
  EXPECT_NEAR(s.s_max.t * 1e3, 6.79, 0.005);
  EXPECT_NEAR((s.phi_max.value - s.before[0]) * 180 / M_PI, 13.49, 0.005);
  EXPECT_NEAR(s.before[0] * 180 / M_PI, -0.51, 0.005);
  EXPECT_NEAR(s.barrel->lambda_min / 1e3, -4.79, 0.005);
  EXPECT_NEAR(s.barrel->v_unlock, 5.80, 0.005);
  EXPECT_NEAR(s.barrel->v_stop, 3.78, 0.005);
  EXPECT_NEAR(s.x_r_max.value * 1e3, 16.4, 0.06);  // 16.35: see docs/model.md
  EXPECT_NEAR(std::abs(s.F_h_max.value), 390, 0.5);
  EXPECT_NEAR(std::abs(s.M_h_max.value), 16.7, 0.05);
  EXPECT_NEAR(r.ledger.back().ledger.loss_lock, 0.015, 0.0005);
}

TEST(ShortRecoilCamFriction, WithoutItThePairStaysCoupledIntoTheRampUnderCompression) {
  Params p = g17();
  p.barrel.b_cam = 0.0;
  sim::Options o;
  o.dt_out = 1e-6;
  o.t_end = 0.05;
  const auto r = sim::simulate(p, o);
  using ET = model::EventType;
  const double t_u = first(r, ET::barrel_unlock), t_s = first(r, ET::separation);
  EXPECT_NEAR(t_s * 1e3, 0.6407, 0.00005);
  EXPECT_NEAR(r.shots[0].barrel->s_b_separation * 1e3, 3.047, 0.0005);
  EXPECT_NEAR(first(r, ET::barrel_stop) * 1e3, 1.078, 0.0005);
  EXPECT_NEAR(first(r, ET::battery) * 1e3, 31.77, 0.005);
  int coupled = 0;
  for (size_t i = 0; i < r.samples.size(); ++i)
    if (r.samples[i].t > t_u + 1e-6 && r.samples[i].t < t_s - 1e-6) {
      EXPECT_EQ(r.barrel[i].mode, model::Mode::Coupled);
      EXPECT_GT(r.barrel[i].lambda, 0.0) << r.samples[i].t;
      ++coupled;
    }
  EXPECT_GT(coupled, 5);
}

TEST(ShortRecoilCamFriction, SeparationFallsMonotonicallyToTheUnlockAndStaysThere) {
  double t_prev = 1.0, t_unlock = 0.0;
  for (double b_cam : {0.0, 1.0, 2.0, 2.5, 3.0, 5.0, 10.0}) {
    Params p = g17();
    p.barrel.b_cam = b_cam;
    sim::Options o;
    o.dt_out = -1;
    o.t_end = 0.002;
    const auto r = sim::simulate(p, o);
    const double tu = first(r, model::EventType::barrel_unlock), ts = first(r, model::EventType::separation);
    if (b_cam == 0.0) t_unlock = tu;
    EXPECT_EQ(tu, t_unlock) << b_cam;  // the state at unlock does not depend on b_cam
    EXPECT_LE(ts, t_prev) << b_cam;
    if (b_cam >= 3.0) {
      EXPECT_EQ(ts, tu) << b_cam;
    } else {
      EXPECT_GT(ts, tu) << b_cam;
    }
    t_prev = ts;
  }
}

TEST(ShortRecoilWeakShot, TurnsBackCoupledRelocksAndReturnsToBattery) {
  Params p = g17();
  p.barrel.b_cam = 0.0;
  p.P_max = 4500;
  const auto r = sim::simulate(p, sim::Options{});
  using ET = model::EventType;
  EXPECT_TRUE(events_of(r, ET::separation).empty());
  EXPECT_NEAR(r.shots[0].s_max.value * 1e3, 4.04, 0.005);
  EXPECT_FALSE(events_of(r, ET::relock).empty());
  EXPECT_FALSE(events_of(r, ET::battery).empty());
}

TEST(ShortRecoilCatchUp, TheSlideMeetsTheBarrelAgainInTheRampAndTheBarrelNeverPassesIt) {
  Params p = g17();
  p.barrel.b_cam = 0.0;
  p.P_max = 5000;
  p.shots = 4;
  sim::Options o;
  o.dt_out = 1e-5;
  const auto r = sim::simulate(p, o);
  using ET = model::EventType;
  EXPECT_NEAR(first(r, ET::separation) * 1e3, 3.426, 0.0005);
  EXPECT_NEAR(r.shots[0].barrel->s_b_separation * 1e3, 3.247, 0.0005);
  const auto cu = events_of(r, ET::catch_up, 0);
  ASSERT_FALSE(cu.empty());
  EXPECT_NEAR(cu.front()->t * 1e3, 5.747, 0.0005);
  EXPECT_NEAR(cu.front()->x[3] * 1e3, 4.466, 0.0005);
  const auto sep = events_of(r, ET::separation, 0);
  ASSERT_EQ(sep.size(), 2u);
  EXPECT_NEAR(sep[1]->t * 1e3, 6.763, 0.0005);
  EXPECT_NEAR(first(r, ET::battery) * 1e3, 24.93, 0.005);
  for (size_t i = 0; i < r.samples.size(); ++i) EXPECT_LE(r.barrel[i].s_b, r.samples[i].x[3] + 1e-9) << i;
  for (const auto& e : r.events)
    if (e.type == ET::catch_up || e.type == ET::pickup) {
      EXPECT_GE(e.x[3], 0.0);
    }
  EXPECT_EQ(events_of(r, ET::battery).size(), 4u);
  EXPECT_LT(max_residual(r), 1e-8 * r.ledger.back().ledger.work_breech);
}

TEST(ShortRecoilRobustness, EveryShotFrom3To15kNReturnsToBattery) {
  for (double b_cam : {0.0, 2.5, 30.0})
    for (double P = 3000; P <= 15000; P += 1000) {
      Params p = g17();
      p.rtol = p.atol = 1e-8;
      p.barrel.b_cam = b_cam;
      p.P_max = P;
      sim::Options o;
      o.dt_out = -1;
      const auto r = sim::simulate(p, o);
      EXPECT_TRUE(r.shots[0].t_battery) << "b_cam " << b_cam << ", P_max " << P;
      if (P <= 4000) {
        EXPECT_TRUE(events_of(r, model::EventType::separation).empty()) << P;
      }
    }
}

// The effect library on a locked breech: every effect with a force changes the motion, its work
// enters the ledger (which closes as tightly as without it), and no effect is the nominal model
// bit for bit. A rebounding lock-up (return_bounce) is a blowback map and is refused.
TEST(ShortRecoilEffects, EveryLibraryEffectActsAndItsWorkClosesTheLedger) {
  Params p = g17();
  p.shots = 2;
  sim::Options o;
  o.dt_out = 1e-4;
  const auto nominal = sim::simulate(model::Model{p, {}}, o);
  for (const auto& spec : model::effect_specs()) {
    if (spec.name == "return_bounce") {
      const model::Model m{p, {model::make_effect(spec.name)}};
      EXPECT_THROW(sim::simulate(m, o), SimulationError);
      continue;
    }
    // Latency short enough that muscle_reaction acts within the shot.
    const auto effect = model::make_effect(
        spec.name, spec.name == "muscle_reaction" ? model::EffectParams{{"t_lat", 0.01}} : model::EffectParams{});
    const auto r = sim::simulate(model::Model{p, {effect}}, o);
    const auto& L = r.ledger.back().ledger;
    EXPECT_NE(L.work_extra, 0.0) << spec.name;
    EXPECT_LT(max_residual(r), 1e-7 * L.work_breech) << spec.name;
    double moved = 0;
    for (size_t i = 0; i < std::min(r.samples.size(), nominal.samples.size()); ++i)
      moved = std::max(moved, std::abs(r.samples[i].x[3] - nominal.samples[i].x[3]) +
                                  std::abs(r.samples[i].x[0] - nominal.samples[i].x[0]));
    EXPECT_GT(moved, 1e-7) << spec.name << " changes nothing";
  }
}
