// [effects.<name>] in a configuration: units, bounds, unknown names with file:line, --set, and
// the model the pipeline builds from it.
#include <gtest/gtest.h>

#include "app/pipeline.h"
#include "common/error.h"
#include "config/loader.h"
#include "config/schema.h"
#include "config/toml_writer.h"
#include "model/effect_library.h"

using namespace recoil;

namespace {

std::string load_error(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    config::load_from_string(text, "t.toml", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(EffectConfig, ReadsParametersWithUnitsAndSwitchesTheEffectsOnInOrder) {
  const auto c = config::load_from_string(
      "[effects.rail_friction]\nF_f = \"4 N\"\n\n[effects.hammer_cocking]\ns_hc = \"10 mm\"\nF_hc = 0.05e3\n",
      "t.toml");
  ASSERT_EQ(c.effects.size(), 2u);
  EXPECT_EQ(c.effects[0].name, "rail_friction");
  EXPECT_EQ(c.effects[0].params.at("F_f"), 4.0);
  EXPECT_EQ(c.effects[1].name, "hammer_cocking");
  EXPECT_DOUBLE_EQ(c.effects[1].params.at("s_hc"), 0.01);
  EXPECT_EQ(c.effects[1].params.at("F_hc"), 50.0);
  EXPECT_EQ(c.provenance.at("effects.rail_friction.F_f").where, "t.toml:2");

  const model::Model m = app::build_model(c);
  ASSERT_EQ(m.effects.size(), 2u);
  EXPECT_EQ(m.effects[0]->name(), "rail_friction");
  EXPECT_EQ(m.effects[1]->name(), "hammer_cocking");
}

TEST(EffectConfig, IsOffByDefaultAndTheNominalModelHasNoEffects) {
  const auto c = config::load_default();
  EXPECT_TRUE(c.effects.empty());
  EXPECT_TRUE(app::build_model(c).effects.empty());
  EXPECT_FALSE(config::find_key("effects.rail_friction", "F_f")->get(c).has_value());
  EXPECT_EQ(config::to_toml(c).find("[effects."), std::string::npos);
}

TEST(EffectConfig, SetSwitchesAnEffectOnAndDefaultsTheOtherParameters) {
  const auto c = config::load_default({"effects.gas_aftereffect.P_r=0.4 kN"});
  ASSERT_EQ(c.effects.size(), 1u);
  EXPECT_EQ(c.effects[0].params.at("P_r"), 400.0);
  const auto* tau = config::find_key("effects.gas_aftereffect", "tau_g");
  ASSERT_NE(tau, nullptr);
  EXPECT_EQ(std::get<double>(*tau->get(c)), model::effect_spec("gas_aftereffect").param("tau_g")->default_value);
  EXPECT_EQ(app::build_model(c).effects.size(), 1u);
}

TEST(EffectConfig, RoundTripsThroughTheTomlWriter) {
  const auto c = config::load_default({"effects.feed_resistance.F_fd=25", "effects.return_bounce.e=0.35"});
  const auto again = config::load_from_string(config::to_toml(c), "again.toml");
  ASSERT_EQ(again.effects.size(), 2u);
  EXPECT_EQ(again.effects[0].name, "feed_resistance");
  EXPECT_EQ(again.effects[0].params.at("F_fd"), 25.0);
  EXPECT_EQ(again.effects[1].params.at("e"), 0.35);
}

TEST(EffectConfig, RejectsAnUnknownEffectWithTheNearestName) {
  EXPECT_EQ(load_error("[effects.rail_frction]\nF_f = 4\n"),
            "t.toml:1: unknown section [effects.rail_frction], did you mean [effects.rail_friction]?");
}

TEST(EffectConfig, RejectsAnUnknownParameterWithTheNearestName) {
  EXPECT_EQ(load_error("[effects.rail_friction]\nF_g = 4\n"),
            "t.toml:2: unknown key 'F_g' in [effects.rail_friction], did you mean 'F_f'?");
  EXPECT_EQ(load_error("", {"effects.hammer_cocking.s_hk=10 mm"}),
            // the --set quoted by its first 24 characters, as every input (docs/limits.md, "Echoes")
            "--set effects.hammer_cocking.s... (33 characters): unknown key 's_hk' in [effects.hammer_cocking], "
            "did you mean 's_hc'?");
}

TEST(EffectConfig, RejectsOutOfBoundsAndWrongUnitsWithFileAndLine) {
  EXPECT_EQ(load_error("\n[effects.rail_friction]\nF_f = \"1 kN\"\n"),
            "t.toml:3: effects.rail_friction.F_f: must be in [0.1, 200], got \"1 kN\" (1000 N)");
  EXPECT_EQ(load_error("[effects.return_bounce]\ne = 0.7\n"),
            "t.toml:2: effects.return_bounce.e: must be in [0.02, 0.6], got 0.7");
  EXPECT_EQ(load_error("[effects.spring_preload]\ndF_0 = \"5 mm\"\n"),
            "t.toml:2: effects.spring_preload.dF_0: unit of the wrong dimension: expected N (or a unit of "
            "the same dimension), got \"5 mm\"");
}
