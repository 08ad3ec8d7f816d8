#include "config/schema.h"
#include "common/text.h"
#include "model/effect_library.h"

#include <gtest/gtest.h>

namespace recoil::config {
namespace {

TEST(ConfigSchema, RuleTextReadsAsARequirement) {
  EXPECT_EQ(positive().text(), "must be > 0");
  EXPECT_EQ(non_negative().text(), "must be >= 0");
  EXPECT_EQ(half_open(0, 1).text(), "must be in [0, 1)");
  EXPECT_EQ(closed(1e-14, 1e-2).text(), "must be in [1e-14, 0.01]");
  EXPECT_EQ(integer(1, 1000).text(), "must be an integer in [1, 1000]");
  EXPECT_EQ(finite().text(), "must be finite");
}

TEST(ConfigSchema, RulesAdmitOnlyFiniteValuesInsideTheirBounds) {
  EXPECT_TRUE(positive().admits(1e-300));
  EXPECT_FALSE(positive().admits(0.0));
  EXPECT_TRUE(half_open(0, 1).admits(0.0));
  EXPECT_FALSE(half_open(0, 1).admits(1.0));
  EXPECT_FALSE(integer(1, 10).admits(2.5));
  EXPECT_TRUE(integer(1, 10).admits(10.0));
  EXPECT_FALSE(finite().admits(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(finite().admits(std::numeric_limits<double>::infinity()));
}

TEST(ConfigSchema, EveryKeyIsDocumentedAndUnique) {
  for (const auto& k : schema()) {
    EXPECT_FALSE(k.meaning.empty()) << k.path();
    EXPECT_FALSE(k.default_origin.empty()) << k.path();
    EXPECT_FALSE(k.symbol.empty()) << k.path();
    EXPECT_TRUE(k.set && k.get) << k.path();
    EXPECT_EQ(find_key(k.section, k.name), &k) << k.path() << " is listed twice";
  }
}

TEST(ConfigSchema, HasTheSectionsOfTheInterfaceInFileOrder) {
  std::vector<std::string> expected{"pistol", "spring", "slide",  "hand",       "breech", "ballistics", "barrel",
                                    "series", "solver", "limits", "limits.run", "study",  "report",     "montecarlo"};
  for (const auto& name : model::effect_names()) expected.push_back("effects." + name);  // one per library effect
  EXPECT_EQ(sections(), expected);
  EXPECT_TRUE(is_section_or_prefix("pistol"));
  EXPECT_FALSE(is_section_or_prefix("pist"));
  EXPECT_TRUE(is_section_or_prefix("effects"));
}

TEST(Text, TypoDistancePrefersNeighbouringKeysAndCaseSlips) {
  EXPECT_EQ(text::typo_distance("m_s", "m_s"), 0);
  EXPECT_LT(text::typo_distance("m_x", "m_s"), text::typo_distance("m_x", "m_r"));  // x sits next to s
  EXPECT_EQ(text::typo_distance("K_hphi", "k_hphi"), 1);
  EXPECT_EQ(text::typo_distance("k_hpi", "k_hphi"), 2);
}

TEST(Text, FormatsNumbersShortestRoundTrip) {
  EXPECT_EQ(text::shortest(0.03), "0.03");
  EXPECT_EQ(text::shortest(-0.2), "-0.2");
  EXPECT_EQ(text::shortest(8600.0), "8600");
  EXPECT_EQ(text::shortest(1e-14), "1e-14");
}

// The roles reproduce the lists they replaced: calibrate's default fit keys, the diagnosis'
// candidates (in its screening order), the contact and hand groups of the staged search, and the
// real numbers of pistol, spring, slide, hand, breech and effects.* that sweep and montecarlo took.
TEST(ConfigSchema, RolesReproduceTheListsTheyReplaced) {
  EXPECT_EQ(paths_with(Role::Calibrated),
            (std::vector<std::string>{"slide.k_c1", "slide.b_c1", "slide.b_c2", "hand.k_hx", "hand.k_hy", "hand.k_hphi",
                                      "hand.b_hx", "hand.b_hy", "hand.b_hphi"}));
  EXPECT_EQ(paths_with(Role::Candidate),
            (std::vector<std::string>{"pistol.m_s", "pistol.m_r", "pistol.J_r", "pistol.J_s", "pistol.a", "pistol.b",
                                      "pistol.c", "spring.k", "slide.s_max", "breech.P_max", "breech.t_m",
                                      "breech.kappa_Q"}));
  const auto paths = [](const std::vector<const Key*>& keys) {
    std::vector<std::string> out;
    for (const Key* k : keys) out.push_back(k->path());
    return out;
  };
  EXPECT_EQ(paths(keys_with(Group::Contact)), (std::vector<std::string>{"slide.k_c1", "slide.b_c1", "slide.b_c2"}));
  for (const Key* k : keys_with(Group::Hand)) EXPECT_TRUE(k->path().starts_with("hand.")) << k->path();
  EXPECT_EQ(keys_with(Group::Hand).size(), 6u);
  for (const auto& k : schema()) {
    const bool model_section = k.section == "pistol" || k.section == "spring" || k.section == "slide" ||
                               k.section == "hand" || k.section == "breech" || k.section == "ballistics" ||
                               k.section == "barrel" || k.section.starts_with("effects.");
    EXPECT_EQ(k.role != Role::Setting, model_section) << k.path();
    EXPECT_EQ(k.group == Group::None, k.role == Role::Setting) << k.path();
    EXPECT_EQ(setting_refused(k, "fitted").has_value(), k.role == Role::Setting) << k.path();
  }
}

}  // namespace
}  // namespace recoil::config
