// The sim-to-real gap diagnosis on synthetic data made by synth's truth forms (never the
// library's): a strong feed resistance is found in counter-recoil and attributed; data
// without an effect gives no_gap. The full blind bench is tests/diagnose (gap_bench).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "analysis/diagnose.h"
#include "analysis/synth.h"
#include "config/loader.h"

namespace recoil::analysis {
namespace {

// One experiment of a truth (pistol and hand perturbed by `seed`), with its own noise.
Experiment experiment(const std::vector<TruthSetting>& effects, const std::vector<std::string>& sets,
                      std::uint64_t seed, std::uint64_t noise_seed, double offset) {
  const config::Config c = config::load_default(sets);
  SynthSpec s;
  s.params = c.params;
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
    s += " " + c.effect + ": screen " + std::to_string(c.screen_reduction) + " held-out gap " +
         std::to_string(c.heldout_gap) + " shrink " + std::to_string(c.heldout_shrink);
    for (const auto& [k, v] : c.params) s += " " + k + "=" + std::to_string(v);
    s += "\n";
  }
  s += " " + d.control.effect + ": shrink " + std::to_string(d.control.heldout_shrink);
  for (const auto& [k, v] : d.control.params) s += " " + k + "=" + std::to_string(v);
  s += "\n";
  for (const auto& f : d.forces)
    s +=
        " force " + f.coordinate + "@" + f.phase + " " + std::to_string(f.force) + " +- " + std::to_string(f.se) + "\n";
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
  ASSERT_FALSE(d.localization.empty());
  EXPECT_EQ(d.localization.front().channel, "s");
  EXPECT_EQ(d.localization.front().phase, "counter_recoil");
  EXPECT_EQ(d.verdict.status, VerdictStatus::Attributed) << dump(d);
  ASSERT_TRUE(d.verdict.effect.has_value());
  EXPECT_EQ(*d.verdict.effect, "feed_resistance");
  EXPECT_GT(*d.verdict.heldout_shrink, 0.7);
  // The reconstructed force on s in counter-recoil is forward... the truth resists the
  // forward stroke (+s): positive, of the order of the truth's level.
  for (const auto& f : d.forces)
    if (f.coordinate == "s" && f.phase == "counter_recoil") {
      EXPECT_GT(f.force, 5.0);
    }
}

TEST(Diagnose, NoEffectGivesNoGap) {
  const auto fit = experiment({}, {}, 21, 1, 5e-6);
  const auto held = experiment({}, {"breech.P_max=9000"}, 21, 2, -15e-6);
  const Diagnosis d = diagnose({fit}, {held}, options());
  EXPECT_EQ(d.verdict.status, VerdictStatus::NoGap) << dump(d);
  EXPECT_FALSE(d.verdict.effect.has_value());
}

}  // namespace
}  // namespace recoil::analysis
