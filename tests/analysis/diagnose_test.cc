// The sim-to-real gap diagnosis on synthetic data made by synth's truth forms (never the
// library's): a strong feed resistance is found in counter-recoil and attributed; data
// without an effect gives no_gap. The full blind bench is tests/diagnose (gap_bench).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "analysis/diagnose.h"
#include "analysis/observe.h"
#include "analysis/synth.h"
#include "common/budget_clock.h"
#include "config/loader.h"

namespace recoil::analysis {
namespace {

// One experiment of a truth (pistol and hand perturbed by `seed`), with its own noise.
// truth_sets: the truth's parameters only (a parameter the configuration has wrong); sensors:
// faulty channels of the truth's sensor.
Experiment experiment(const std::vector<TruthSetting>& effects, const std::vector<std::string>& sets,
                      std::uint64_t seed, std::uint64_t noise_seed, double offset,
                      const std::vector<std::string>& truth_sets = {},
                      const std::map<std::string, config::SensorSpec>& sensors = {},
                      const std::vector<std::string>& channels = {}) {
  const config::Config c = config::load_default(sets);
  SynthSpec s;
  auto all = sets;
  all.insert(all.end(), truth_sets.begin(), truth_sets.end());
  s.params = config::load_default(all).params;
  s.sensor.channel_sensors = sensors;
  if (!channels.empty()) s.sensor.channels = channels;
  s.sets = sets;
  s.effects = effects;
  s.sensor.rate = 10000.0;
  s.sensor.duration = 0.3;
  s.sensor.time_offset = offset;
  s.perturb = 0.1;
  s.seed = seed;
  s.noise_seed = noise_seed;
  s.name = "seed" + std::to_string(seed) + "-" + std::to_string(noise_seed) + ".csv";
  return {c, synthesize(s).measurement};
}

std::string dump(const Diagnosis& d) {
  std::string s = std::string(to_string(d.verdict.status)) + "\n gaps: start " + std::to_string(d.start_gap) +
                  ", recalibrated " + std::to_string(d.recalibrated_gap) + ", held-out " +
                  std::to_string(d.recalibrated_heldout_gap) + ", max z " + std::to_string(d.max_z) + "\n";
  for (const auto& c : d.candidates) {
    s += " " + to_string(c.cause) + " (" + to_string(c.cause.kind) + "): screen " + std::to_string(c.screen_reduction) +
         " held-out gap " + std::to_string(c.heldout_gap) + " shrink " + std::to_string(c.heldout_shrink);
    for (const auto& [k, v] : c.params) s += " " + k + "=" + std::to_string(v);
    s += "\n";
  }
  s += " " + to_string(d.control.cause) + ": shrink " + std::to_string(d.control.heldout_shrink);
  for (const auto& [k, v] : d.control.params) s += " " + k + "=" + std::to_string(v);
  s += "\n";
  for (const auto& f : d.forces)
    s += " force " + std::string(model::name(f.coordinate)) + "@" + std::string(model::name(f.phase)) + " " +
         std::to_string(f.force) + " +- " + std::to_string(f.se) + "\n";
  return s;
}

DiagnoseOptions options() {
  DiagnoseOptions o;
  o.build_model = config::build_model;
  o.progress = [](const std::string& m) { std::fprintf(stderr, "diagnose: %s\n", m.c_str()); };
  return o;
}

TEST(Diagnose, GapOfIsExcessRmsInNoiseUnits) {
  EXPECT_DOUBLE_EQ(gap_of(100.0, 100), 0.0);    // at the noise level
  EXPECT_DOUBLE_EQ(gap_of(50.0, 100), 0.0);     // below it: no negative gap
  EXPECT_NEAR(gap_of(500.0, 100), 2.0, 1e-12);  // mean r^2 = 5 = 1 + 2^2
}

TEST(Diagnose, StrongFeedResistanceIsAttributedInCounterRecoil) {
  const std::vector<TruthSetting> truth{{"feed_resistance", {{"F_fd", 40.0}}}};
  const auto fit = experiment(truth, {}, 11, 1, 12e-6);
  const auto held = experiment(truth, {"breech.P_max=9000"}, 11, 2, -8e-6);
  const Diagnosis d = diagnose({fit}, {held}, options());
  EXPECT_FALSE(d.budget.stopped);
  EXPECT_TRUE(d.budget.not_tried.empty());
  ASSERT_FALSE(d.localization.empty());
  EXPECT_EQ(d.localization.front().channel, "s");
  EXPECT_EQ(d.localization.front().phase, model::Phase::counter_recoil);
  EXPECT_EQ(d.verdict.status, VerdictStatus::Attributed) << dump(d);
  ASSERT_TRUE(d.verdict.cause.has_value());
  EXPECT_EQ(to_string(*d.verdict.cause), "feed_resistance");
  EXPECT_GT(*d.verdict.heldout_shrink, 0.7);
  // The reconstructed force on s in counter-recoil is forward... the truth resists the
  // forward stroke (+s): positive, of the order of the truth's level.
  const auto f = std::find_if(d.forces.begin(), d.forces.end(), [](const auto& w) {
    return w.coordinate == model::Coordinate::s && w.phase == model::Phase::counter_recoil;
  });
  ASSERT_NE(f, d.forces.end()) << "no force reconstructed on s in counter-recoil";
  EXPECT_GT(f->force, 5.0);
}

// A locked breech (reports/g17-class.toml): its cam friction 2.5x the configured value in the
// truth only is named as that parameter, with the factor's interval holding 2.5 (measured 2.5008,
// 2.4988-2.5028); the same pistol's record without an error has no gap. Camera channels at 20 kHz,
// hand and contacts perturbed, a second load held out.
TEST(Diagnose, ALockedBreechsCamFrictionHigherThanConfiguredIsNamedAsItsParameter) {
  const std::string cfg = std::string(RECOIL_SOURCE_DIR) + "/reports/g17-class.toml";
  auto record = [&](const std::vector<std::string>& sets, const std::vector<std::string>& truth_sets,
                    std::uint64_t noise_seed) {
    SynthSpec s;
    auto all = sets;
    all.insert(all.end(), truth_sets.begin(), truth_sets.end());
    s.params = config::load_config(cfg, all).params;
    s.sets = sets;
    s.sensor.rate = 20000.0;
    s.sensor.duration = 0.25;
    s.perturb = 0.1;
    s.seed = 3;
    s.noise_seed = noise_seed;
    s.name = "g17-" + std::to_string(noise_seed) + ".csv";
    return Experiment{config::load_config(cfg, sets), synthesize(s).measurement};
  };
  const std::vector<std::string> wrong{"barrel.b_cam=250"};
  const Diagnosis d = diagnose({record({}, wrong, 1)}, {record({"breech.P_max=17000"}, wrong, 9)}, options());
  EXPECT_EQ(d.verdict.status, VerdictStatus::Attributed) << dump(d);
  ASSERT_TRUE(d.verdict.cause.has_value()) << dump(d);
  EXPECT_EQ(d.verdict.cause->kind, CauseKind::Parameter) << dump(d);
  EXPECT_EQ(d.verdict.cause->subject(), "barrel.b_cam") << dump(d);
  ASSERT_TRUE(d.verdict.params.count("factor") && d.verdict.ci95.count("factor")) << dump(d);
  const auto [lo, hi] = d.verdict.ci95.at("factor");
  EXPECT_LE(lo, 2.5);
  EXPECT_GE(hi, 2.5);
  EXPECT_GT(*d.verdict.heldout_shrink, 0.9);
  const Diagnosis clean = diagnose({record({}, {}, 1)}, {record({"breech.P_max=17000"}, {}, 9)}, options());
  EXPECT_EQ(clean.verdict.status, VerdictStatus::NoGap) << dump(clean);
}

TEST(Diagnose, AWrongSlideMassIsNamedAsAParameterNotAnEffect) {
  // The slide 8 % heavier than configured, in the truth only.
  const std::vector<std::string> wrong{"pistol.m_s=0.2592"};
  const auto fit = experiment({}, {}, 31, 1, 9e-6, wrong);
  const auto held = experiment({}, {"breech.P_max=9000"}, 31, 2, -12e-6, wrong);
  const Diagnosis d = diagnose({fit}, {held}, options());
  ASSERT_TRUE(d.verdict.cause.has_value()) << dump(d);
  EXPECT_EQ(d.verdict.cause->kind, CauseKind::Parameter) << dump(d);
  EXPECT_EQ(to_string(*d.verdict.cause), "m_s") << dump(d);
  EXPECT_EQ(d.verdict.cause->subject(), "pistol.m_s");
  EXPECT_EQ(d.verdict.status, VerdictStatus::Attributed) << dump(d);
  ASSERT_TRUE(d.verdict.params.count("factor"));
  EXPECT_NEAR(d.verdict.params.at("factor"), 1.08, 0.02) << dump(d);
}

TEST(Diagnose, ALaggingSlideSensorIsNamedAsASensorNotAsPhysics) {
  // The slide's sensor 100 us late (the others on time): the measurement chain, not the pistol.
  config::SensorSpec late;
  late.delay = 100e-6;
  const auto fit = experiment({}, {}, 41, 1, 6e-6, {}, {{"s", late}});
  const auto held = experiment({}, {"breech.P_max=9000"}, 41, 2, -10e-6, {}, {{"s", late}});
  const Diagnosis d = diagnose({fit}, {held}, options());
  ASSERT_TRUE(d.verdict.cause.has_value()) << dump(d);
  EXPECT_EQ(d.verdict.cause->kind, CauseKind::Sensor) << dump(d);
  EXPECT_EQ(to_string(*d.verdict.cause), "delay:s") << dump(d);
  EXPECT_EQ(d.verdict.status, VerdictStatus::Attributed) << dump(d);
  // Delay relative to the other channels (the trigger offsets absorb a common shift).
  EXPECT_NEAR(d.verdict.params.at("delay"), 100e-6, 15e-6) << dump(d);
}

// A 30 N feed resistance measured on `channels` only (pistol and hand of seed 3), diagnosed with
// the library effects: the held-out file at another load and noise seed.
Diagnosis feed_resistance_on(const std::vector<std::string>& channels, std::uint64_t holdout_noise_seed) {
  const std::vector<TruthSetting> truth{{"feed_resistance", {{"F_fd", 30.0}}}};
  const auto fit = experiment(truth, {}, 3, 1, 5e-6, {}, {}, channels);
  const auto held = experiment(truth, {"breech.P_max=9000"}, 3, holdout_noise_seed, -7e-6, {}, {}, channels);
  DiagnoseOptions o = options();
  o.parameters = o.sensors = false;
  return diagnose({fit}, {held}, o);
}

// Without x_r and y_r the vertical hand coefficients are barely seen (through phi alone): the
// one-start recalibration runs them to their bounds (a stiff model, slow fits), so they are held
// at their configured values and the effect is still found.
TEST(Diagnose, HandCoefficientsLeftNextToABoundAreHeldAtTheirConfiguredValues) {
  const Diagnosis d = feed_resistance_on({"phi", "s"}, 7);
  for (const auto& p : d.calibration.params) {
    EXPECT_NE(p.key, "hand.k_hy");
    EXPECT_NE(p.key, "hand.b_hy");
    if (p.key.starts_with("hand.")) {
      EXPECT_FALSE(p.at_bound) << p.key << " = " << p.value;
    }
  }
  EXPECT_EQ((d.verdict.cause ? to_string(*d.verdict.cause) : ""), "feed_resistance") << dump(d);
}

// With x_r and phi alone the recalibration bends the vertical hand (seen through phi only) into
// a stiff, nearly undamped mode that absorbs part of the gap: a damping ratio of 0.003 where a
// hand is heavily damped (the configured grip: 1.3), and every later simulation steps through its
// ringing (a 0.5 s diagnosis took 14-19 s). Both coefficients are held at their configured
// values; the effect is still found.
TEST(Diagnose, ANearlyUndampedHandDirectionIsHeldAtItsConfiguredValues) {
  const Diagnosis d = feed_resistance_on({"x_r", "phi"}, 2);
  std::vector<std::string> fitted;
  for (const auto& p : d.calibration.params) fitted.push_back(p.key);
  EXPECT_EQ(std::count(fitted.begin(), fitted.end(), "hand.k_hy"), 0) << dump(d);
  EXPECT_EQ(std::count(fitted.begin(), fitted.end(), "hand.b_hy"), 0) << dump(d);
  EXPECT_EQ(std::count(fitted.begin(), fitted.end(), "hand.k_hx"), 1) << "the horizontal hand is seen: fitted";
  std::vector<std::string> held_keys;
  for (const auto& h : d.held) {
    held_keys.push_back(h.key);
    if (h.key == "hand.k_hy") {
      EXPECT_EQ(h.value, 5000.0) << "held at the configured value";
      EXPECT_NE(h.why.find("undamped"), std::string::npos) << h.why;
    }
  }
  EXPECT_EQ(std::count(held_keys.begin(), held_keys.end(), "hand.k_hy"), 1) << "listed as held";
  EXPECT_EQ(std::count(held_keys.begin(), held_keys.end(), "hand.b_hy"), 1) << "listed as held";
  EXPECT_EQ((d.verdict.cause ? to_string(*d.verdict.cause) : ""), "feed_resistance") << dump(d);
}

// Two sensor faults at once (the slide channel 100 us late, the angle 120 us late): both named as
// sensor faults, on their channels, with their delays from the joint fit.
TEST(Diagnose, TwoLateSensorsAreBothNamedAsSensorFaults) {
  config::SensorSpec s_late, phi_late;
  s_late.delay = 100e-6;
  phi_late.delay = 120e-6;
  const std::map<std::string, config::SensorSpec> sensors{{"s", s_late}, {"phi", phi_late}};
  const auto fit = experiment({}, {}, 51, 1, 7e-6, {}, sensors);
  const auto held = experiment({}, {"breech.P_max=9000"}, 51, 2, -9e-6, {}, sensors);
  DiagnoseOptions o = options();
  o.effects = o.parameters = false;
  const Diagnosis d = diagnose({fit}, {held}, o);
  EXPECT_EQ(d.verdict.status, VerdictStatus::Attributed) << dump(d);
  ASSERT_EQ(d.verdict.effects.size(), 2u) << dump(d);
  std::map<std::string, double> delays;
  for (const auto& c : d.verdict.effects) {
    EXPECT_EQ(c.cause.kind, CauseKind::Sensor) << to_string(c.cause);
    delays[to_string(c.cause)] = c.params.at("delay");
  }
  ASSERT_TRUE(delays.count("delay:s") && delays.count("delay:phi")) << dump(d);
  // Relative to the other channels (the trigger offsets absorb a common shift).
  EXPECT_NEAR(delays["delay:s"], 100e-6, 10e-6);
  EXPECT_NEAR(delays["delay:phi"], 120e-6, 10e-6);
}

// Faults on one channel compose: two delays add, a gain and an offset apply in turn.
TEST(Observe, FaultsOnOneChannelCompose) {
  const auto e = experiment({}, {}, 3, 1, 0.0);
  const model::Model m = config::build_model(e.config);
  ObserveOptions oo;
  oo.max_offset = 5e-5;
  const auto once = observe(m, e.data, 0.0, oo, std::vector<SensorFault>{{"s", 80e-6, 0, 2.0, 1e-4}});
  const auto twice =
      observe(m, e.data, 0.0, oo, std::vector<SensorFault>{{"s", 30e-6, 0, 1.0, 0.0}, {"s", 50e-6, 0, 2.0, 1e-4}});
  const auto plain = observe(m, e.data, 0.0, oo, std::vector<SensorFault>{});
  size_t s = 0;
  while (e.data.channels[s] != "s") ++s;
  double worst = 0, moved = 0;
  for (size_t i = 0; i < e.data.t.size(); ++i) {
    worst = std::max(worst, std::abs(once.values[s][i] - twice.values[s][i]));
    moved = std::max(moved, std::abs(once.values[s][i] - plain.values[s][i]));
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(moved, 1e-3);  // the faults did act
  for (size_t c = 0; c < e.data.channels.size(); ++c)
    if (c != s) {
      EXPECT_EQ(once.values[c], plain.values[c]) << e.data.channels[c];
    }
}

// The budget clock of a test (common/budget_clock.h): model evaluations at 1 ms each, so where
// a budget runs out depends on the evaluations done, not on the machine's speed; the wall clock
// again at the end of the test.
struct EvaluationClock {
  EvaluationClock() { budget::set_evaluation_clock(1e-3); }
  ~EvaluationClock() { budget::set_evaluation_clock(std::nullopt); }
  EvaluationClock(const EvaluationClock&) = delete;
  EvaluationClock& operator=(const EvaluationClock&) = delete;
};

// The time budget: spent at a chosen step (the test lowers it from the progress callback to
// less than one evaluation, on the evaluation clock), the remaining screens, every refit and
// the control are left out and listed, and the verdict, decided from what was done, is
// provisional.
TEST(Diagnose, ASpentTimeBudgetLeavesTheRestOutListsItAndMarksTheVerdictProvisional) {
  const EvaluationClock clock;
  const std::vector<TruthSetting> truth{{"feed_resistance", {{"F_fd", 40.0}}}};
  const auto fit = experiment(truth, {}, 11, 1, 12e-6);
  const auto held = experiment(truth, {"breech.P_max=9000"}, 11, 2, -8e-6);
  DiagnoseOptions o = options();
  o.wall_budget_s = 3600.0;
  o.parameters = o.sensors = false;
  o.candidates = {"rail_friction", "feed_resistance", "gas_aftereffect"};
  o.progress = [&o](const std::string& m) {
    if (m == "screening rail_friction") o.wall_budget_s = 1e-9;  // spent from here on
  };
  const Diagnosis d = diagnose({fit}, {held}, o);
  ASSERT_TRUE(d.budget.stopped);
  EXPECT_GT(d.budget.stopped_after_s, 0.0);
  std::vector<std::string> left;
  for (const auto& n : d.budget.not_tried) left.push_back(n.step + ":" + n.subject);
  const std::vector<std::string> expected{"screen:feed_resistance", "screen:gas_aftereffect", "refit:rail_friction",
                                          "control:the generic control"};
  EXPECT_EQ(left, expected);
  ASSERT_EQ(d.candidates.size(), 1u) << "only rail_friction was screened";
  EXPECT_EQ(to_string(d.candidates.front().cause), "rail_friction");
  EXPECT_FALSE(d.candidates.front().refitted);
  EXPECT_FALSE(d.control.refitted);
  EXPECT_EQ(d.verdict.status, VerdictStatus::NotExplained) << "nothing refitted explains anything";
}

// A budget spent before the calibration ends (less than its first evaluation, on the
// evaluation clock): the calibration stops at its best point, every later step is listed as
// not tried; the run still ends with a diagnosis.
TEST(Diagnose, ABudgetSpentDuringTheCalibrationStillGivesADiagnosis) {
  const EvaluationClock clock;
  const auto fit = experiment({}, {}, 21, 1, 5e-6);
  DiagnoseOptions o = options();
  o.wall_budget_s = 1e-6;
  o.parameters = o.sensors = false;
  o.candidates = {"rail_friction"};
  const Diagnosis d = diagnose({fit}, {}, o);
  EXPECT_TRUE(d.calibration.budget_exhausted);
  ASSERT_TRUE(d.budget.stopped);
  std::vector<std::string> steps;
  for (const auto& n : d.budget.not_tried) steps.push_back(n.step);
  EXPECT_NE(std::find(steps.begin(), steps.end(), "unfinished"), steps.end()) << "the calibration";
  EXPECT_NE(std::find(steps.begin(), steps.end(), "reconstruct"), steps.end());
  EXPECT_TRUE(d.candidates.empty());
  EXPECT_TRUE(d.forces.empty());
}

TEST(Diagnose, NoEffectGivesNoGap) {
  const auto fit = experiment({}, {}, 21, 1, 5e-6);
  const auto held = experiment({}, {"breech.P_max=9000"}, 21, 2, -15e-6);
  const Diagnosis d = diagnose({fit}, {held}, options());
  EXPECT_EQ(d.verdict.status, VerdictStatus::NoGap) << dump(d);
  EXPECT_FALSE(d.verdict.cause.has_value());
}

}  // namespace
}  // namespace recoil::analysis

// ---------------------------------------------------------------------------------------
// The verdict rules (step 7) on hand-made rankings: no simulation.
// ---------------------------------------------------------------------------------------
namespace recoil::analysis {
namespace {

CandidateFit refitted(const std::string& effect, std::map<std::string, double> params, double shrink, double gap) {
  CandidateFit c;
  c.cause = CauseId::of_effect(effect);
  c.params = std::move(params);
  c.refitted = true;
  c.heldout_shrink = shrink;
  c.heldout_gap = gap;
  c.fit_gap = gap;
  return c;
}

CandidateFit control(model::Coordinate coordinate, model::Phase phase, double shrink, double gap) {
  CandidateFit c = refitted("control", {{"F", 1.0}}, shrink, gap);
  c.cause = CauseId::of_control(ControlWindow{coordinate, phase});
  return c;
}

Diagnosis ranked(std::vector<CandidateFit> candidates, CandidateFit ctl) {
  Diagnosis d;
  d.candidates = std::move(candidates);
  d.control = std::move(ctl);
  d.localization = {{"s", model::Phase::free_recoil, 1.0, 50.0, 3.0, 1000}};
  return d;
}

TEST(DiagnoseVerdict, AttributesOnlyWhenTheHeldOutGapLeftIsNearTheNoise) {
  // The issue's wrong slide mass: a 62 % shrink with 2.2 noise RMS left is partial, not attributed.
  auto d = ranked({refitted("spring_preload", {{"dF_0", 4.0}}, 0.62, 2.2)},
                  control(model::Coordinate::x_r, model::Phase::recovery, 0.1, 5.0));
  EXPECT_EQ(decide(d, {}, false, true).status, VerdictStatus::Partial);
  d.candidates[0].heldout_gap = 0.3;
  EXPECT_EQ(decide(d, {}, false, true).status, VerdictStatus::Attributed);
  // A cause that removes 90 % of a large gap: the rest is its form's mismatch, not another cause.
  d.candidates[0].heldout_shrink = 0.9;
  d.candidates[0].heldout_gap = 1.5;
  EXPECT_EQ(decide(d, {}, false, true).status, VerdictStatus::Attributed);
}

TEST(DiagnoseVerdict, AParameterAtItsDeclaredOffBoundIsNoReasonForPartial) {
  // Hardening in x only: phi_0 ends at 5 rad, the bound where the phi term vanishes.
  auto hard = refitted("hand_hardening", {{"x_0", 0.011}, {"phi_0", 5.0}}, 0.9, 0.2);
  hard.at_bound = {"phi_0"};
  auto d = ranked({hard}, control(model::Coordinate::x_r, model::Phase::free_recoil, 0.85, 0.5));
  EXPECT_EQ(decide(d, {}, false, true).status, VerdictStatus::Attributed);
  // x_0 at its lower search bound 2 mm is a caged fit: partial.
  d.candidates[0].params = {{"x_0", 2e-3}, {"phi_0", 0.3}};
  d.candidates[0].at_bound = {"x_0"};
  EXPECT_EQ(decide(d, {}, false, true).status, VerdictStatus::Partial);
}

TEST(DiagnoseVerdict, ATieWithTheControlAtTheNoiseFloorGoesToTheLibraryEffect) {
  // A weak gas after-effect: both reach the noise, the control (outside gas' signature) by a
  // hair more; the shrink, capped at 1, cannot separate them.
  auto d = ranked({refitted("gas_aftereffect", {{"P_r", 309.0}, {"tau_g", 1e-4}}, 0.97, 0.05)},
                  control(model::Coordinate::s, model::Phase::breech, 1.0, 0.0));
  const Verdict v = decide(d, {}, false, true);
  EXPECT_EQ(v.status, VerdictStatus::Attributed);
  ASSERT_TRUE(v.cause.has_value());
  EXPECT_EQ(to_string(*v.cause), "gas_aftereffect");
  // Off the noise floor, a control outside the signature that does better still wins.
  d.candidates[0].heldout_gap = 1.5;
  d.candidates[0].heldout_shrink = 0.7;
  d.control.heldout_gap = 1.0;
  d.control.heldout_shrink = 0.8;
  EXPECT_EQ(decide(d, {}, false, true).status, VerdictStatus::NotExplained);
}

}  // namespace
}  // namespace recoil::analysis
