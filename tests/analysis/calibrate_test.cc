// Calibration recovers known coefficients from synthetic data made with perturbed
// coefficients, a tighter tolerance and seeded noise (nine parameters, basins, intervals, misfits).
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/calibrate.h"
#include "analysis/synth.h"
#include "common/error.h"
#include "config/loader.h"
#include "synth.h"

using namespace recoil;
using analysis::CalibrationOptions;
using analysis::Experiment;

namespace {

// The truth: each fitted coefficient off its default by a known factor.
const std::vector<std::string> kTruth{"slide.k_c1=6.5e7", "slide.b_c1=1100", "hand.b_hx=260", "hand.k_hphi=14",
                                      "hand.b_hphi=0.65"};
const std::map<std::string, double> kTrueValue{
    {"slide.k_c1", 6.5e7}, {"slide.b_c1", 1100}, {"hand.b_hx", 260}, {"hand.k_hphi", 14}, {"hand.b_hphi", 0.65}};

Experiment experiment(const config::Measurement& m) { return {config::load_default(m.sets), m}; }

CalibrationOptions options() {
  CalibrationOptions o;
  o.fit = {"slide.k_c1", "slide.b_c1", "hand.b_hx", "hand.k_hphi", "hand.b_hphi"};
  return o;
}

void expect_recovered(const analysis::CalibrationResult& r) {
  ASSERT_TRUE(r.converged) << r.reason;
  for (const auto& p : r.params) {
    const double truth = kTrueValue.at(p.key);
    ASSERT_TRUE(p.lo95 && p.hi95) << p.key;
    EXPECT_LE(*p.lo95, truth) << p.key << " = " << p.value;
    EXPECT_GE(*p.hi95, truth) << p.key << " = " << p.value;
    EXPECT_NEAR(p.value / truth, 1.0, 0.05) << p.key;
    EXPECT_FALSE(p.at_bound) << p.key;
  }
  // The noise level is reached: residuals of ~1 sigma, on every channel.
  EXPECT_NEAR(r.nrmse, 1.0, 0.05);
  for (const auto& c : r.channels) EXPECT_NEAR(c.nrmse, 1.0, 0.1) << c.channel;
  EXPECT_LT(r.cost, r.start_cost);
}

}  // namespace

TEST(Calibrate, RecoversPerturbedCoefficientsFromNoisyData) {
  testdata::SynthSpec s;
  s.truth_sets = kTruth;
  const auto m = testdata::synthesize(s);
  const auto r = analysis::calibrate({experiment(m)}, options());
  expect_recovered(r);
  EXPECT_EQ(r.singular_values.size(), 5u);
  EXPECT_TRUE(r.unidentifiable.empty());
  EXPECT_EQ(r.files.size(), 1u);
  EXPECT_FALSE(r.files[0].bullet_exits.empty());
  EXPECT_EQ(r.files[0].model_values.size(), 4u);
}

TEST(Calibrate, FitsTwoLoadsJointly) {
  testdata::SynthSpec light, heavy;
  light.truth_sets = heavy.truth_sets = kTruth;
  light.file_sets = {"breech.P_max=7 kN"};
  heavy.file_sets = {"breech.P_max=10 kN"};
  heavy.seed = 2;
  const auto a = testdata::synthesize(light), b = testdata::synthesize(heavy);
  const auto r = analysis::calibrate({experiment(a), experiment(b)}, options());
  expect_recovered(r);
  ASSERT_EQ(r.files.size(), 2u);
  for (const auto& f : r.files) EXPECT_NEAR(f.nrmse, 1.0, 0.1) << f.name;
}

// The measurement behind the default solver: both reach the same optimum; the own projected
// LM needs fewer Jacobians (the cost of a fit: one simulation per parameter each).
TEST(Calibrate, OwnAndEigenSolversAgree) {
  testdata::SynthSpec s;
  s.truth_sets = kTruth;
  s.t_end = 0.03;
  const auto m = testdata::synthesize(s);
  auto o = options();
  const auto own = analysis::calibrate({experiment(m)}, o);
  o.solver.solver = analysis::Solver::Eigen;
  const auto eig = analysis::calibrate({experiment(m)}, o);
  ASSERT_TRUE(own.converged) << own.reason;
  ASSERT_TRUE(eig.converged) << eig.reason;
  EXPECT_NEAR(own.cost / eig.cost, 1.0, 1e-4);
  for (size_t j = 0; j < own.params.size(); ++j)
    EXPECT_NEAR(own.params[j].value / eig.params[j].value, 1.0, 1e-3) << own.params[j].key;
  EXPECT_LE(own.jacobians, eig.jacobians);
  std::printf(
      "[ solvers  ] own: %d iterations, %d evaluations, %d Jacobians, %.2f s; eigen: %d "
      "iterations, %d evaluations, %d Jacobians, %.2f s\n",
      own.iterations, own.evaluations, own.jacobians, own.wall_time_s, eig.iterations, eig.evaluations, eig.jacobians,
      eig.wall_time_s);
}

TEST(Calibrate, RecoversASensorLagAsATimeOffset) {
  testdata::SynthSpec s;
  s.truth_sets = {"hand.b_hx=260"};
  s.lag = 20e-6;
  s.t_end = 0.03;
  const auto m = testdata::synthesize(s);
  auto o = options();
  o.fit = {"hand.b_hx"};
  o.fit_time_offset = true;
  const auto r = analysis::calibrate({experiment(m)}, o);
  ASSERT_TRUE(r.converged) << r.reason;
  ASSERT_TRUE(r.files[0].time_offset && r.files[0].time_offset_ci95);
  // The model is read `offset` later than the file's clock: a lagging sensor gives -lag.
  EXPECT_NEAR(*r.files[0].time_offset, -s.lag, *r.files[0].time_offset_ci95);
  EXPECT_LT(*r.files[0].time_offset_ci95, 2e-6);
  EXPECT_NEAR(r.params[0].value / 260.0, 1.0, 0.05);
  EXPECT_NEAR(r.nrmse, 1.0, 0.05);
}

TEST(Calibrate, NamesTheDirectionsTheDataCannotPinDown) {
  // A 2 ms window ends long before the hand's slow horizontal spring matters: k_hx stays unknown.
  testdata::SynthSpec s;
  s.t_end = 0.002;
  const auto m = testdata::synthesize(s);
  auto o = options();
  o.fit = {"hand.k_hx", "hand.b_hx"};
  const auto r = analysis::calibrate({experiment(m)}, o);
  ASSERT_FALSE(r.unidentifiable.empty());
  EXPECT_EQ(r.unidentifiable.front().components.front().first, "hand.k_hx");
}

TEST(Calibrate, RejectsBadFitKeys) {
  EXPECT_EQ(analysis::resolve_fit_keys({"k_c1", "hand.b_hx"}), (std::vector<std::string>{"slide.k_c1", "hand.b_hx"}));
  auto message = [](std::vector<std::string> keys) {
    try {
      analysis::resolve_fit_keys(keys);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message({"k_hz"}), "--fit k_hz: unknown key, did you mean 'hand.k_hx'?");
  EXPECT_EQ(message({"series.shots"}),
            "--fit series.shots: series.shots cannot be fitted (only real-valued model parameters can)");
  EXPECT_EQ(message({"k_c1", "slide.k_c1"}), "--fit slide.k_c1: given twice");
}

TEST(Calibrate, RefusesASettingNamingTheRule) {
  // A run limit is a real number but not a property of the pistol (accepted before the roles).
  try {
    analysis::resolve_fit_keys({"limits.run.max_samples"});
    FAIL() << "limits.run.max_samples was accepted as a fit key";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--fit limits.run.max_samples: limits.run.max_samples is a setting, not a property of the pistol: only "
              "physical, calibrated and candidate keys can be fitted (roles: recoil doc config)");
  }
  EXPECT_THROW(analysis::resolve_fit_keys({"solver.rtol"}), InputError);
  EXPECT_EQ(analysis::resolve_fit_keys({"slide.e_1", "s_max"}),
            (std::vector<std::string>{"slide.e_1", "slide.s_max"}));  // physical and candidate
}

TEST(Calibrate, RejectsAFileThatSetsAFittedKey) {
  testdata::SynthSpec s;
  s.t_end = 0.002;
  auto m = testdata::synthesize(s);
  m.sets = {"hand.b_hx=300"};
  m.set_lines = {2};
  auto o = options();
  try {
    analysis::calibrate({experiment(m)}, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "synth-1.csv:2: set: hand.b_hx is fitted (--fit), so a file may not set it");
  }
}

// A benchmark: 9 parameters on two 0.5 s files at 20 kHz (goal: under 20 s).
// A measurement: run with --gtest_also_run_disabled_tests.
TEST(Calibrate, DISABLED_NineParametersOnTwoHalfSecondFiles) {
  const std::vector<std::string> truth{"slide.k_c1=6.5e7", "slide.b_c1=1100", "slide.b_c2=180",
                                       "hand.k_hx=1300",   "hand.k_hy=4000",  "hand.k_hphi=14",
                                       "hand.b_hx=260",    "hand.b_hy=120",   "hand.b_hphi=0.65"};
  testdata::SynthSpec a, b;
  a.truth_sets = b.truth_sets = truth;
  a.t_end = b.t_end = 0.5;
  a.file_sets = {"series.shots=2"};
  b.file_sets = {"series.shots=2", "breech.P_max=10 kN"};
  b.seed = 2;
  const auto ma = testdata::synthesize(a), mb = testdata::synthesize(b);
  for (int threads : {1, 2}) {
    CalibrationOptions o;
    o.threads = threads;
    const auto r = analysis::calibrate({experiment(ma), experiment(mb)}, o);
    EXPECT_TRUE(r.converged) << r.reason;
    double worst = 0;
    for (const auto& p : r.params) {
      const double t = std::stod(truth[static_cast<size_t>(&p - r.params.data())].substr(p.key.size() + 1));
      worst = std::max(worst, std::abs(p.value / t - 1));
      EXPECT_TRUE(p.lo95 && *p.lo95 <= t && t <= *p.hi95) << p.key;
    }
    std::printf(
        "[ bench    ] calibrate, %d thread(s): %.2f s, %d iterations, %d Jacobians, %d "
        "evaluations, nrmse %.3f, worst relative error %.2e\n",
        threads, r.wall_time_s, r.iterations, r.jacobians, r.evaluations, r.nrmse, worst);
  }
}

namespace {

// A synthetic record of 0.3 s at 10 kHz (the data of `recoil synth --truth-set ... --rate 10000
// --duration 0.3 --time-offset ...`) made with `truth`, to be calibrated from the defaults.
Experiment hard_case(const std::map<std::string, double>& truth, double offset, std::uint64_t seed) {
  std::vector<std::string> sets;
  for (const auto& [k, v] : truth) sets.push_back(k + "=" + std::to_string(v));
  analysis::SynthSpec s;
  s.params = config::load_default(sets).params;
  s.sensor.rate = 10000.0;
  s.sensor.duration = 0.3;
  s.sensor.time_offset = offset;
  s.seed = seed;
  s.name = "hand.csv";
  return {config::load_default({}), analysis::synthesize(s).measurement};
}

// The global search's hard case: a stiff, well-damped backstop far from the defaults' basin
// (k_c1 = 3e7, b_c1 = 2000, b_c2 = 120) with hand coefficients off theirs and a 20 us trigger offset.
const std::map<std::string, double> kStiffBackstop{{"slide.k_c1", 3e7}, {"slide.b_c1", 2000}, {"slide.b_c2", 120},
                                                   {"hand.k_hx", 1300}, {"hand.k_hy", 4000},  {"hand.k_hphi", 26},
                                                   {"hand.b_hx", 150},  {"hand.b_hy", 190},   {"hand.b_hphi", 0.4}};
// A second one of another kind: a soft backstop under a firm grip (b_hx 600).
const std::map<std::string, double> kFirmGrip{{"slide.k_c1", 1e7}, {"slide.b_c1", 1000}, {"slide.b_c2", 200},
                                              {"hand.k_hx", 1600}, {"hand.k_hy", 6000},  {"hand.k_hphi", 15},
                                              {"hand.b_hx", 600},  {"hand.b_hy", 250},   {"hand.b_hphi", 0.8}};

void expect_at_the_noise(const analysis::CalibrationResult& r) {
  ASSERT_TRUE(r.converged) << r.reason;
  for (const auto& c : r.channels) EXPECT_LE(c.nrmse, 1.1) << c.channel;
  EXPECT_FALSE(r.misfit);
  EXPECT_TRUE(r.intervals_valid);
  ASSERT_EQ(r.starts.size(), 2u);
  // The configuration's start stops in a wrong basin (a cost several times the noise's); the
  // staged start leaves it.
  EXPECT_EQ(r.starts[0].kind, "configuration");
  EXPECT_GT(r.starts[0].cost, 3.0 * r.cost);
  EXPECT_EQ(r.starts[static_cast<size_t>(r.best_start)].kind, "staged");
  ASSERT_EQ(r.starts[1].stages.size(), 3u);
  EXPECT_EQ(r.starts[1].stages[1].name, "contact");
}

void expect_interval_holds(const analysis::FittedParam& p, double truth) {
  ASSERT_TRUE(p.lo95 && p.hi95) << p.key;
  EXPECT_LE(*p.lo95, truth) << p.key << " = " << p.value;
  EXPECT_GE(*p.hi95, truth) << p.key << " = " << p.value;
}

// The hard case's record calibrated from the defaults with `starts` starts, offsets fitted.
analysis::CalibrationResult calibrate_hard_case(const std::map<std::string, double>& truth, double offset,
                                                std::uint64_t seed, int starts) {
  CalibrationOptions o;
  o.fit_time_offset = true;
  o.starts = starts;
  return analysis::calibrate({hard_case(truth, offset, seed)}, o);
}

}  // namespace

// From the defaults one start stops in a soft-backstop basin (k_c1 ~ 3e6, nrmse ~4.4 on s) and
// says "converged"; the staged start (hand with the contact damping, a grid over the contact's
// damping ratio and stiffness, then all jointly) reaches the noise on every channel, and the
// hand's intervals hold the truth. The data come from synthesize(), the library behind `recoil synth`.
TEST(Calibrate, StagedSearchLeavesTheSoftBackstopBasinAndReachesTheNoise) {
  const auto r = calibrate_hard_case(kStiffBackstop, 20e-6, 3, 2);
  expect_at_the_noise(r);
  for (const auto& p : r.params)
    if (p.key.starts_with("hand.")) expect_interval_holds(p, kStiffBackstop.at(p.key));
  // The backstop lies on the truth's restitution: b_c1 / sqrt(k_c1) within 1 %.
  const double ratio = r.params[1].value / std::sqrt(r.params[0].value);
  EXPECT_NEAR(ratio / (2000.0 / std::sqrt(3e7)), 1.0, 0.01);
}

TEST(Calibrate, StagedSearchFindsASoftBackstopUnderAFirmGrip) {
  const auto r = calibrate_hard_case(kFirmGrip, -15e-6, 5, 2);
  expect_at_the_noise(r);
  for (const auto& p : r.params) expect_interval_holds(p, kFirmGrip.at(p.key));
}

// The stiff backstop with the command line's 8 starts: the fit reaches the noise and every 95 %
// interval holds the truth. Along the restitution valley (b_c1 with sqrt(k_c1)) the cost is
// rippled at the scale of a percent (with k_c1 = 3e7, b_c1 at 1990 or 2010 costs 3x more than at
// 2000) and the fit stops at an equal cost beside the truth (k_c1 2.84e7, b_c1 1946, linearised
// intervals [2.82e7, 2.86e7] and [1938, 1954]); the contact's intervals therefore also cover its
// profile likelihood along that valley.
TEST(Calibrate, GlobalSearchOnTheStiffBackstopGivesIntervalsHoldingTheTruth) {
  const auto r = calibrate_hard_case(kStiffBackstop, 20e-6, 3, 8);
  ASSERT_TRUE(r.converged) << r.reason;
  for (const auto& c : r.channels) EXPECT_LE(c.nrmse, 1.1) << c.channel;
  EXPECT_FALSE(r.misfit);
  EXPECT_GE(r.starts_in_best_basin, 1);
  EXPECT_TRUE(r.valley_profiled);
  for (const auto& p : r.params) expect_interval_holds(p, kStiffBackstop.at(p.key));
}

// A fit that cannot reach the noise (a strong feed resistance the nominal model lacks) is a
// misfit, said where (s in counter-recoil among the cells), and its intervals are not valid.
TEST(Calibrate, AnImpossibleFitIsAMisfitWithInvalidIntervals) {
  analysis::SynthSpec s;
  s.params = config::load_default({}).params;
  s.effects = {{"feed_resistance", {{"F_fd", 60.0}}}};
  s.sensor.rate = 10000.0;
  s.sensor.duration = 0.1;
  s.name = "feed.csv";
  const Experiment e{config::load_default({}), analysis::synthesize(s).measurement};
  CalibrationOptions o;
  o.fit_time_offset = true;
  const auto r = analysis::calibrate({e}, o);
  EXPECT_TRUE(r.misfit);
  EXPECT_FALSE(r.intervals_valid);
  bool counter_recoil_on_s = false;
  for (const auto& c : r.cells)
    counter_recoil_on_s |= c.misfit && c.channel == "s" && c.phase == model::Phase::counter_recoil;
  EXPECT_TRUE(counter_recoil_on_s);
}

// A signed effect parameter (spring_preload's dF_0, declared in [-30, 60] N) started near 0 is
// searched over its declared range, not caged within +-100 x |start|; and every interval end
// lies inside the search bounds (an end past a bound is left out: a one-sided interval).
TEST(Calibrate, SearchesASignedEffectParameterWithinItsDeclaredRangeAndKeepsIntervalsInsideTheBounds) {
  testdata::SynthSpec s;
  s.truth_sets = {"slide.b_c1=1100"};
  s.t_end = 0.02;
  const auto m = testdata::synthesize(s);
  const Experiment e{config::load_default({"effects.spring_preload.dF_0=0.001", "effects.hand_hardening.phi_0=4"}), m};
  CalibrationOptions o;
  o.fit = {"effects.spring_preload.dF_0", "effects.hand_hardening.phi_0"};
  o.build_model = config::build_model;
  o.solver.max_iterations = 3;
  const auto r = analysis::calibrate({e}, o);
  ASSERT_EQ(r.params.size(), 2u);
  const auto& dF = r.params[0];
  EXPECT_EQ(dF.lower, -30.0);
  EXPECT_EQ(dF.upper, 60.0);
  EXPECT_FALSE(dF.log_space);
  for (const auto& p : r.params) {
    if (p.lo95) {
      EXPECT_GT(*p.lo95, p.lower) << p.key;
    }
    if (p.hi95) {
      EXPECT_LT(*p.hi95, p.upper) << p.key;
    }
    const auto ci = analysis::interval_of(p);
    EXPECT_EQ(std::isfinite(ci.first), p.lo95.has_value()) << p.key;
    EXPECT_EQ(std::isfinite(ci.second), p.hi95.has_value()) << p.key;
  }
  // No hardening in the data: phi_0 is bounded below at most (a hardening that strong would
  // show), never above inside its search range.
  EXPECT_FALSE(r.params[1].hi95.has_value()) << r.params[1].value;
}

// A locked breech (reports/g17-class.toml): the cam friction and the barrel stop's stiffness and
// damping, off their configured values in the truth, fitted to a 50 kHz record of phi, x_r and s
// made by the truth path (analysis/synth: its own instruments, tighter tolerance), on four noise
// draws. The cam friction acts over the whole 2 mm ramp: recovered within 1 % (measured: 0.1 %
// over ten draws), its interval holding the truth, every draw. The stop acts for about 0.1 ms
// (5 samples): the cost is nearly flat in (k_bs, b_bs) (b_bs anywhere over three decades within a
// cost of 2), so their intervals come from the profile likelihood (profile_loose, as the command
// runs it): wide, one-sided for b_bs, and holding the truth. Measured over ten draws: b_bs 10 of
// 10, k_bs 9 of 10; the linearised intervals held both on 4 of 10. A 95 % interval may miss: each
// must hold the truth on at least 3 of the 4 draws (2 misses or more: 1.4 % if they are right).
TEST(Calibrate, RecoversTheCamFrictionAndBoundsTheBarrelStopOfALockedBreech) {
  const std::string cfg = std::string(RECOIL_SOURCE_DIR) + "/reports/g17-class.toml";
  const std::map<std::string, double> truth{{"barrel.b_cam", 160.0}, {"barrel.k_bs", 3e7}, {"barrel.b_bs", 1200.0}};
  const std::vector<std::string> sets{"series.shots=1"};
  auto truth_sets = sets;
  for (const auto& [k, v] : truth) truth_sets.push_back(k + "=" + std::to_string(v));
  std::map<std::string, int> held;
  constexpr unsigned kDraws = 4;
  for (unsigned seed = 1; seed <= kDraws; ++seed) {
    analysis::SynthSpec spec;
    spec.params = config::load_config(cfg, truth_sets).params;
    spec.sets = sets;
    spec.sensor.rate = 50000.0;
    spec.sensor.duration = 0.05;
    spec.sensor.channels = {"phi", "x_r", "s"};
    spec.seed = seed;
    const auto out = analysis::synthesize(spec);
    CalibrationOptions o;
    o.fit.clear();  // the default fit keys are the hand's and the backstop's
    for (const auto& [k, v] : truth) o.fit.push_back(k);
    o.profile_loose = true;
    const auto r = analysis::calibrate({{config::load_config(cfg, sets), out.measurement}}, o);
    ASSERT_TRUE(r.converged) << r.reason << ", seed " << seed;
    EXPECT_TRUE(r.intervals_valid) << "seed " << seed;
    EXPECT_NEAR(r.nrmse, 1.0, 0.05) << "seed " << seed;
    for (const auto& p : r.params) {
      if (!truth.count(p.key)) continue;
      const double t = truth.at(p.key);
      const auto [lo, hi] = analysis::interval_of(p);
      held[p.key] += lo <= t && t <= hi;
      if (p.key == "barrel.b_cam") {
        EXPECT_TRUE(p.lo95 && p.hi95) << "seed " << seed;
        EXPECT_NEAR(p.value / t, 1.0, 0.01) << "seed " << seed;
        EXPECT_TRUE(lo <= t && t <= hi) << "seed " << seed << ": " << p.value;
      } else {
        EXPECT_NE(std::find(r.profiled.begin(), r.profiled.end(), p.key), r.profiled.end())
            << p.key << ", seed " << seed;
      }
    }
  }
  for (const auto& [k, v] : truth) EXPECT_GE(held[k], static_cast<int>(kDraws) - 1) << k;
}
