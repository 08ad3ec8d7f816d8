// The integrator checked by physics: energy balance, momentum, a closed-form limit with its
// convergence order, signs, lock-up, failure modes, and the paper's findings (sec. 8).
#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "model/breech.h"
#include "results/metrics.h"
#include "results/phases.h"
#include "sim/simulator.h"
#include "tests/g17_class.h"

using namespace recoil;
using model::Params;

namespace {

// The first event named `type` of a shot (the name must be an event type's).
const sim::Event* find_event(const sim::Result& r, const std::string& type, int shot = 0) {
  const auto wanted = model::parse<model::EventType>(type);
  EXPECT_TRUE(wanted) << "no event type is named " << type;
  for (const auto& e : r.events)
    if (e.type == wanted && e.shot == shot) return &e;
  return nullptr;
}

// Damped oscillator x'' + 2 zeta w x' + w^2 x = 0, x(0) = x0, x'(0) = 0 (underdamped).
double oscillator(double x0, double w, double zeta, double t) {
  const double wd = w * std::sqrt(1 - zeta * zeta);
  return x0 * std::exp(-zeta * w * t) * (std::cos(wd * t) + zeta * w / wd * std::sin(wd * t));
}

// The pistol reduced to a mass on the horizontal hand spring: slide centre on the receiver
// centre and the bore through it (no coupling), no gravity, no shot.
Params spring_mass() {
  Params p;
  p.a = p.b = p.c = 0.0;
  p.g = 0.0;
  p.P_max = 0.0;
  p.k_hx = 1e5;
  p.b_hx = 20.0;
  return p;
}

double spring_mass_error(const Params& p, sim::Options o) {
  sim::State x0{};
  x0[1] = 0.01;
  o.initial = x0;
  o.t_end = 0.03;
  const auto r = sim::simulate(p, o);
  const double m = p.m_r + p.m_s, w = std::sqrt(p.k_hx / m), zeta = p.b_hx / (2 * std::sqrt(p.k_hx * m));
  double err = 0;
  for (const auto& s : r.samples) err = std::max(err, std::abs(s.x[1] - oscillator(0.01, w, zeta, s.t)));
  return err;
}

}  // namespace

TEST(EnergyBalance, ClosesToIntegrationAccuracyOverAFullShot) {
  Params p;
  const auto r = sim::simulate(p);
  ASSERT_FALSE(r.ledger.empty());
  double worst = 0;
  for (const auto& pt : r.ledger) worst = std::max(worst, std::abs(pt.residual));
  const auto& L = r.ledger.back().ledger;
  EXPECT_GT(L.work_breech, 5.0);  // joules done by the breech force
  EXPECT_LT(worst / L.work_breech, 1e-7);
  // Every dissipation is positive and the lock-up loses energy.
  EXPECT_GT(L.diss_backstop, 0);
  EXPECT_GT(L.diss_front, 0);
  EXPECT_GT(L.diss_hand_x, 0);
  EXPECT_GT(L.loss_lock, 0);
  // Tighter tolerance, smaller residual: the ledger measures the integration error.
  p.rtol = p.atol = 1e-11;
  const auto tight = sim::simulate(p);
  double worst_tight = 0;
  for (const auto& pt : tight.ledger) worst_tight = std::max(worst_tight, std::abs(pt.residual));
  EXPECT_LT(worst_tight, worst / 10);
}

TEST(FreeRecoil, TotalMomentumEqualsTheImpulseOfTheBreechForceLessBoreResistance) {
  Params p;
  p.k_hx = p.k_hy = p.k_hphi = 0;
  p.b_hx = p.b_hy = p.b_hphi = 0;
  p.g = 0;
  p.rtol = p.atol = 1e-11;
  sim::Options o;
  o.t_end = 0.01;
  o.dt_out = 2e-8;
  const auto r = sim::simulate(p, o);
  // Impulse of (P_s - Q) i2, by trapezoids on the fine grid (phi changes over the pulse).
  double Jx = 0, Jy = 0;
  for (size_t i = 1; i < r.samples.size(); ++i) {
    const auto &a = r.samples[i - 1], &b = r.samples[i];
    const double h = b.t - a.t;
    if (b.load.P_s == 0.0) continue;  // a is the last sample of the pulse (t_e, left limit)
    Jx += 0.5 * h * ((a.load.P_s - a.load.Q) * std::cos(a.x[0]) + (b.load.P_s - b.load.Q) * std::cos(b.x[0]));
    Jy -= 0.5 * h * ((a.load.P_s - a.load.Q) * std::sin(a.x[0]) + (b.load.P_s - b.load.Q) * std::sin(b.x[0]));
  }
  const auto& end = r.samples.back().x;
  const model::Vec4 q{end[0], end[1], end[2], end[3]}, qd{end[4], end[5], end[6], end[7]};
  const auto pm = model::generalized_momenta(p, q, qd);
  EXPECT_GT(Jx, 1.5);
  EXPECT_NEAR(pm[1], Jx, 2e-6 * Jx);
  EXPECT_NEAR(pm[2], Jy, 2e-6 * Jx);
}

TEST(SpringMassLimit, MatchesTheClosedFormAndTheErrorFallsWithTheTolerance) {
  Params p = spring_mass();
  p.rtol = p.atol = 1e-6;
  const double e6 = spring_mass_error(p, {});
  p.rtol = p.atol = 1e-9;
  const double e9 = spring_mass_error(p, {});
  EXPECT_LT(e6, 1e-5 * 0.01 * 10);
  EXPECT_LT(e9, e6 / 100) << "error must fall about as fast as the tolerance";
}

TEST(SpringMassLimit, FixedStepErrorFallsAtTheFifthOrderOfDormandPrince) {
  // rtol = atol = 1 never rejects a step, so the step is dt_max throughout: the stepper's
  // own order shows. Steps divide the bullet-exit breakpoint t_e exactly.
  Params p = spring_mass();
  p.rtol = p.atol = 1.0;
  std::vector<double> err;
  for (int n : {2, 4, 8}) {
    sim::Options o;
    o.dt_max = o.dt_first = p.t_e / n;
    err.push_back(spring_mass_error(p, o));
  }
  for (size_t i = 1; i < err.size(); ++i) {
    const double order = std::log2(err[i - 1] / err[i]);
    EXPECT_GT(order, 4.5) << "error " << err[i - 1] << " -> " << err[i];
    EXPECT_LT(order, 6.5);
  }
}

TEST(SignConventions, AShotMovesTheSlideRearwardTheReceiverRearwardAndTheMuzzleUp) {
  Params p;
  const auto r = sim::simulate(p);
  const auto m = results::compute_metrics(p, r).run;
  EXPECT_GT(m.s_peak, 0.02);
  EXPECT_GT(m.x_r_max, 0.0);
  EXPECT_GT(m.phi_max, 0.0);
  EXPECT_GT(r.shots[0].v_backstop, 0.0) << "slide moving rearward when it hits the backstop";
}

TEST(FiringCycle, EventsComeInTheOrderOfTheCycle) {
  const auto r = sim::simulate(Params{});
  const char* order[] = {
      "shot",       "unlock", "bullet_exit", "backstop_contact", "max_slide_travel", "backstop_release",
      "front_zone", "battery"};
  double t = -1;
  for (const char* type : order) {
    const auto* e = find_event(r, type);
    ASSERT_NE(e, nullptr) << type;
    EXPECT_GT(e->t, t) << type;
    t = e->t;
  }
}

TEST(FiringCycle, ReproducesTheIndependentReferenceFigures) {
  // docs/parameters.md ("Checks these defaults pass") and bench/scipy_model.py agree on these.
  const Params p;
  const auto r = sim::simulate(p);
  const auto m = results::compute_metrics(p, r).run;
  EXPECT_NEAR(find_event(r, "unlock")->t, 0.19e-6, 0.01e-6);
  EXPECT_NEAR(m.s_peak, 0.0282, 0.0002);
  EXPECT_NEAR(find_event(r, "max_slide_travel")->t, 4.0e-3, 0.1e-3);
  EXPECT_NEAR(*m.t_battery, 0.024, 0.001);
  EXPECT_NEAR(m.phi_max * 180 / M_PI, 5.8, 0.15);
}

TEST(LockUp, IsPerfectlyPlasticAndLeavesTheSlideInBattery) {
  const Params p;
  const auto r = sim::simulate(p);
  const auto* lock = find_event(r, "battery");
  ASSERT_NE(lock, nullptr);
  EXPECT_LT(lock->x[7], 0.0) << "the slide arrives moving forward";
  for (const auto& s : r.samples)
    if (s.t > lock->t + 1e-9) {
      EXPECT_FALSE(s.free);
      EXPECT_EQ(s.x[3], 0.0);
      EXPECT_EQ(s.x[7], 0.0);
    }
  EXPECT_GT(r.ledger.back().ledger.loss_lock, 0.0);
}

TEST(Failures, ASlideOutOfBatteryWhenTheNextShotIsDueIsASimulationError) {
  Params p;
  p.shots = 2;
  p.interval = 0.01;
  try {
    sim::simulate(p);
    FAIL() << "expected SimulationError";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("out of battery at shot 2 of 2, t = 0.01 s"), std::string::npos) << e.what();
  }
}

TEST(Failures, TheStepLimitStopsAStalledIntegrationWithAClearError) {
  sim::Options o;
  o.max_steps = 50;
  try {
    sim::simulate(Params{}, o);
    FAIL() << "expected SimulationError";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("step limit of 50 reached"), std::string::npos) << e.what();
  }
}

TEST(Outputs, SamplesLieOnTheRequestedGrid) {
  Params p;
  sim::Options o;
  o.dt_out = 1e-4;
  const auto r = sim::simulate(p, o);
  ASSERT_EQ(r.samples.size(), 2501u);
  for (size_t i = 0; i < r.samples.size(); ++i) EXPECT_NEAR(r.samples[i].t, i * 1e-4, 1e-15);
}

TEST(Accuracy, DefaultToleranceIsWithinOneMillionthOfEachChannelsRange) {
  Params p;
  const auto coarse = sim::simulate(p);
  p.rtol = p.atol = 1e-12;
  const auto fine = sim::simulate(p);
  ASSERT_EQ(coarse.samples.size(), fine.samples.size());
  for (int c = 0; c < 8; ++c) {
    double lo = 1e300, hi = -1e300, err = 0;
    for (size_t i = 0; i < fine.samples.size(); ++i) {
      lo = std::min(lo, fine.samples[i].x[c]);
      hi = std::max(hi, fine.samples[i].x[c]);
      // Samples within a microsecond of the lock-up jump are compared on the same side only.
      if (fine.samples[i].free != coarse.samples[i].free) continue;
      err = std::max(err, std::abs(fine.samples[i].x[c] - coarse.samples[i].x[c]));
    }
    EXPECT_LT(err, 1e-6 * (hi - lo)) << "state component " << c;
  }
}

TEST(PaperFindings, DisplacementsAtBulletExitAreNegligible) {
  const Params p;
  const auto m = results::compute_metrics(p, sim::simulate(p)).run;
  EXPECT_LT(std::abs(m.x_r_exit), 0.01 * m.x_r_max);
  EXPECT_LT(std::abs(m.phi_exit), 0.05 * m.phi_max);
  EXPECT_LT(std::abs(m.x_r_exit), 1e-4);  // under 0.1 mm
}

TEST(PaperFindings, ClimbIsDampedOutBeforeTheNextShotAndXrDriftAccumulates) {
  Params p;
  p.shots = 4;
  const auto r = sim::simulate(p);
  const auto m = results::compute_metrics(p, r);
  const double phi0 = r.initial[0];
  for (size_t k = 1; k < r.shots.size(); ++k) {
    EXPECT_LT(std::abs(r.shots[k].before[0] - phi0), 0.05 * m.run.phi_max) << "shot " << k;
    EXPECT_GT(m.x_r_before_shot[k], m.x_r_before_shot[k - 1] + 1e-4) << "shot " << k;
  }
  EXPECT_GT(m.drift, 0.003);
}

TEST(PaperFindings, ALargerBreechForceGivesALargerClimb) {
  Params p;
  const auto base = results::compute_metrics(p, sim::simulate(p)).run;
  p.P_max *= 1.2;
  const auto more = results::compute_metrics(p, sim::simulate(p)).run;
  EXPECT_GT(more.phi_max, base.phi_max * 1.05);
  EXPECT_GT(more.x_r_max, base.x_r_max * 1.05);
  EXPECT_GT(more.F_h_max, base.F_h_max);
}

TEST(PaperModel, WithoutPreloadTheSlideUnlocksAtTheShot) {
  Params p;
  p.F_0 = 0;
  const auto r = sim::simulate(p);
  EXPECT_EQ(find_event(r, "unlock")->t, 0.0);
  EXPECT_NE(find_event(r, "battery"), nullptr);
}

TEST(BreechTable, ATabulatedPulseLikeTheNominalOneGivesTheSameMotion) {
  Params p;
  const auto nominal = results::compute_metrics(p, sim::simulate(p)).run;
  Params t = p;
  t.breech_model = model::BreechModel::Table;
  for (int i = 0; i <= 300; ++i) {
    const double tau = p.t_e * i / 300.0;
    const auto f = model::breech_load(p, tau);
    t.table.tau.push_back(tau);
    t.table.P_s.push_back(f.P_s);
    t.table.Q.push_back(f.Q);
  }
  const auto tab = results::compute_metrics(t, sim::simulate(t)).run;
  EXPECT_NEAR(tab.phi_max, nominal.phi_max, 2e-3 * nominal.phi_max);
  EXPECT_NEAR(tab.s_peak, nominal.s_peak, 2e-3 * nominal.s_peak);
}

TEST(FiringCycle, PhasesCoordinatesAndEventsAreEnumsNamedByOneTableEach) {
  for (const auto ph : model::all<model::Phase>()) EXPECT_EQ(model::parse<model::Phase>(model::name(ph)), ph);
  for (const auto c : model::all<model::Coordinate>()) EXPECT_EQ(model::parse<model::Coordinate>(model::name(c)), c);
  for (const auto e : model::all<model::EventType>()) EXPECT_EQ(model::parse<model::EventType>(model::name(e)), e);
  EXPECT_EQ(model::name(model::Phase::counter_recoil), "counter_recoil");
  EXPECT_EQ(model::index(model::Coordinate::s), 3u);
  EXPECT_FALSE(model::parse<model::Phase>("free recoil")) << "a label is no name";
  EXPECT_FALSE(model::parse<model::EventType>("Battery"));

  // The nominal cycle passes through every phase of a blowback in order, each span named from its
  // enum; locked_recoil and unlocking belong to the locked breech.
  const auto r = sim::simulate(Params{});
  const auto spans = results::phases(r, Params{}.interval);
  using model::Phase;
  const std::vector<Phase> blowback{Phase::breech,         Phase::free_recoil, Phase::backstop,
                                    Phase::counter_recoil, Phase::battery,     Phase::recovery};
  ASSERT_EQ(spans.size(), blowback.size());
  for (size_t i = 0; i < spans.size(); ++i) {
    EXPECT_EQ(spans[i].phase, blowback[i]);
  }
  // A locked breech's cycle passes through all of them, in the enum's order.
  Params g = test_g17::g17_class();
  g.shots = 1;
  const auto locked = results::phases(sim::simulate(g), g.interval);
  ASSERT_EQ(locked.size(), model::all<Phase>().size());
  for (size_t i = 0; i < locked.size(); ++i) {
    EXPECT_EQ(locked[i].phase, static_cast<Phase>(i));
    if (i > 0) {
      EXPECT_EQ(locked[i].t0, locked[i - 1].t1);
    }
  }
  EXPECT_FALSE(results::phase_of(spans, -1.0));
  EXPECT_EQ(results::phase_of(spans, spans[2].t0), model::Phase::backstop);
  EXPECT_EQ(results::phase_label(model::Phase::free_recoil), "free recoil");
  EXPECT_EQ(results::event_label(model::EventType::bullet_exit), "bullet exit");
}

TEST(Metrics, EveryMetricOfTheTableHasAValueRuleAndAnUnknownNameNone) {
  const auto r = sim::simulate(Params{});
  const auto m = results::compute_metrics(Params{}, r);
  for (const auto& info : results::metric_table())
    EXPECT_NO_THROW((void)results::metric_value(m.run, info.name)) << info.name;
  EXPECT_EQ(results::metric_value(m.run, "phi_max"), m.run.phi_max);
  EXPECT_EQ(results::metric_value(m.run, "t_battery"), m.run.t_battery);
  EXPECT_FALSE(results::metric_value(m.run, "no_such_metric"));
}
