// The diagnosis' nominal recalibration from several starts: where the one-start
// recalibration is a misfit, the global search (with the staged start) is run and the better kept.
#include <gtest/gtest.h>

#include <cstdio>

#include "analysis/diagnose.h"
#include "analysis/synth.h"
#include "config/loader.h"

namespace recoil::analysis {
namespace {

// One experiment (0.3 s at 10 kHz) of a truth with `truth_sets` and `effects`, its own noise.
SynthSpec spec(const std::vector<TruthSetting>& effects, const std::vector<std::string>& truth_sets, double perturb,
               std::uint64_t seed, std::uint64_t noise_seed) {
  SynthSpec s;
  s.params = config::load_default(truth_sets).params;
  s.effects = effects;
  s.sensor.rate = 10000.0;
  s.sensor.duration = 0.3;
  s.sensor.time_offset = 10e-6;
  s.perturb = perturb;
  s.seed = seed;
  s.noise_seed = noise_seed;
  s.name = "seed" + std::to_string(seed) + "-" + std::to_string(noise_seed) + ".csv";
  return s;
}

Experiment experiment(const SynthSpec& s) { return {config::load_default({}), synthesize(s).measurement}; }

DiagnoseOptions options(int starts) {
  DiagnoseOptions o;
  o.build_model = config::build_model;
  o.parameters = o.sensors = false;
  o.recalibration_starts = starts;
  return o;
}

// The case: a firm grip (b_hx 600, the other coefficients perturbed by up to 30 %) and a
// gas after-effect. From one start the recalibration absorbs the effect into a soft backstop
// (k_c1 3.4e6) and the verdict is "partial" (measured: 19 s); the global search leaves that
// basin, the backstop is recovered and the gas after-effect is attributed.
TEST(GlobalRecalibration, AFirmGripWithAGasAfterEffectIsNotAbsorbedIntoASoftBackstop) {
  const std::vector<TruthSetting> gas{{"gas_aftereffect", {{"P_r", 800.0}, {"tau_g", 2e-4}, {"n", 2.5}}}};
  const std::vector<std::string> firm{"hand.b_hx=600"};
  const SynthSpec a = spec(gas, firm, 0.3, 11, 1), b = spec(gas, firm, 0.3, 11, 2);
  const SynthOutput truth = synthesize(a);
  const Experiment fit{config::load_default({}), truth.measurement}, held = experiment(b);
  const Diagnosis d = diagnose({fit}, {held}, options(2));
  const auto& g = d.global_recalibration;
  ASSERT_TRUE(g.tried);
  EXPECT_TRUE(g.changed);
  EXPECT_EQ(g.starts, 2);
  EXPECT_EQ(g.starts_run, 2);
  // The one-start fit was in another basin: a cost far above the global search's.
  EXPECT_GT(g.one_start_cost, 1.2 * g.global_cost);
  EXPECT_EQ(d.calibration.cost, g.global_cost);
  // The backstop is the truth's, not a soft one.
  const double k_true = truth.truth.k_c1;
  ASSERT_EQ(d.calibration.params[0].key, "slide.k_c1");
  EXPECT_NEAR(d.calibration.params[0].value / k_true, 1.0, 0.25) << k_true;
  EXPECT_EQ(d.verdict.status, VerdictStatus::Attributed);
  ASSERT_TRUE(d.verdict.cause.has_value());
  EXPECT_EQ(to_string(*d.verdict.cause), "gas_aftereffect");
}

}  // namespace
}  // namespace recoil::analysis
