// The effect library: every effect acts in its declared coordinates and phases only, changes
// the trajectory only from where its physics says, and keeps the energy ledger closed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "model/effect_library.h"
#include "results/phases.h"
#include "sim/simulator.h"

using namespace recoil;
using model::Model;
using model::Params;

namespace {

constexpr double kTEnd = 0.08;  // one firing cycle and 55 ms of recovery

sim::Result run(const Model& m, double t_end = kTEnd) {
  sim::Options o;
  o.t_end = t_end;
  o.dt_out = 1e-5;
  return sim::simulate(m, o);
}

Model with(const std::string& name, const model::EffectParams& p = {}) {
  return Model{Params{}, {model::make_effect(name, p)}};
}

double event_time(const sim::Result& r, const std::string& type) {
  const auto wanted = model::parse<model::EventType>(type);
  EXPECT_TRUE(wanted) << "no event type is named " << type;
  for (const auto& e : r.events)
    if (e.type == wanted) return e.t;
  ADD_FAILURE() << "no event " << type;
  return 0;
}

// Largest state difference over samples with t in [t0, t1) (m, rad; rates excluded).
double max_diff(const sim::Result& a, const sim::Result& b, double t0, double t1, int component = -1) {
  double d = 0;
  const size_t n = std::min(a.samples.size(), b.samples.size());
  for (size_t i = 0; i < n; ++i) {
    if (a.samples[i].t < t0 || a.samples[i].t >= t1) continue;
    for (int c = 0; c < 4; ++c)
      if (component < 0 || component == c) d = std::max(d, std::abs(a.samples[i].x[c] - b.samples[i].x[c]));
  }
  return d;
}

const sim::Result& nominal() {
  static const sim::Result r = run(Model{Params{}, {}});
  return r;
}

}  // namespace

TEST(EffectLibrary, HasTheInterfaceVocabularyWithDocumentedFormsParametersAndSignatures) {
  // The interface's names come first and in this order (an added effect extends the list).
  const std::vector<std::string> vocabulary{"rail_friction",   "spring_preload", "hammer_cocking", "feed_resistance",
                                            "gas_aftereffect", "hand_hardening", "return_bounce",  "muscle_reaction"};
  const auto& names = model::effect_names();
  ASSERT_GE(names.size(), vocabulary.size());
  EXPECT_EQ(std::vector<std::string>(names.begin(), names.begin() + static_cast<long>(vocabulary.size())), vocabulary);
  for (const auto& spec : model::effect_specs()) {
    EXPECT_FALSE(spec.form.empty()) << spec.name << " has no documented form";
    EXPECT_FALSE(spec.params.empty()) << spec.name;
    EXPECT_LE(spec.params.size(), 3u) << spec.name;
    for (const auto& p : spec.params) {
      EXPECT_FALSE(p.meaning.empty()) << spec.name << "." << p.name;
      EXPECT_LE(p.lower, p.default_value) << spec.name << "." << p.name;
      EXPECT_GE(p.upper, p.default_value) << spec.name << "." << p.name;
      EXPECT_LT(p.lower, p.upper) << spec.name << "." << p.name;
      if (p.log) {
        EXPECT_GT(p.lower, 0.0) << spec.name << "." << p.name << " is fitted in log space";
      }
    }
    const auto& sig = spec.signature;
    EXPECT_FALSE(sig.acts_on.empty()) << spec.name;
    EXPECT_FALSE(sig.acts_in.empty()) << spec.name;
    EXPECT_FALSE(sig.state_dependence.empty()) << spec.name;
    EXPECT_FALSE(sig.description.empty()) << spec.name;
    EXPECT_NO_THROW(model::make_effect(spec.name));
    EXPECT_EQ(model::make_effect(spec.name)->name(), spec.name);
  }
  EXPECT_STREQ(model::to_string(model::effect_spec("feed_resistance").signature.stroke), "counter");
  EXPECT_STREQ(model::to_string(model::effect_spec("hammer_cocking").signature.stroke), "recoil");
  EXPECT_STREQ(model::to_string(model::effect_spec("rail_friction").signature.stroke), "both");
}

TEST(EffectLibrary, RejectsUnknownNamesAndParametersWithTheNearestOne) {
  try {
    model::make_effect("rail_frction");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_TRUE(std::string(e.what()).starts_with("unknown effect 'rail_frction', did you mean 'rail_friction'?"))
        << e.what();
  }
  try {
    model::make_effect("rail_friction", {{"F_g", 3.0}});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "effect rail_friction: unknown parameter 'F_g', did you mean 'F_f'? (parameters: F_f)");
  }
  EXPECT_THROW(model::make_effect("return_bounce", {{"e", 0.9}}), InputError);
  EXPECT_THROW(model::make_effect("hammer_cocking", std::vector<double>{1.0}), InputError);
  EXPECT_NO_THROW(model::make_effect("hammer_cocking", std::vector<double>{30.0, 0.01}));
}

// Along the nominal trajectory, each effect's force vanishes on the coordinates and in the
// phases its signature leaves out (to 1 % of its largest value over the run).
TEST(EffectLibrary, ActsOnlyOnItsDeclaredCoordinatesAndInItsDeclaredPhases) {
  const auto& r = nominal();
  const auto spans = results::phases(r, kTEnd);
  const double t_max = event_time(r, "max_slide_travel");
  for (const auto& spec : model::effect_specs()) {
    if (spec.name == "return_bounce") continue;  // no force: the lock-up restitution
    // Latency short enough that muscle_reaction reaches the counter-recoil phase too.
    const auto effect = model::make_effect(
        spec.name, spec.name == "muscle_reaction" ? model::EffectParams{{"t_lat", 0.01}} : model::EffectParams{});
    double largest = 0;
    std::vector<std::pair<std::optional<model::Phase>, model::Vec4>> forces;
    for (const auto& smp : r.samples) {
      model::EffectContext c;
      c.t = smp.t;
      c.tau = smp.t;
      c.shot = 0;
      c.slide_free = smp.free;
      c.counter_recoil = smp.free && smp.t > t_max;
      c.regions.front = smp.x[3] < Params{}.e_2;
      c.regions.backstop = smp.x[3] > Params{}.s_max - Params{}.e_1;
      const model::Vec4 q(smp.x[0], smp.x[1], smp.x[2], smp.x[3]);
      const model::Vec4 qd(smp.x[4], smp.x[5], smp.x[6], smp.x[7]);
      const model::Vec4 f = effect->force(Params{}, q, qd, c);
      largest = std::max(largest, f.cwiseAbs().maxCoeff());
      forces.emplace_back(results::phase_of(spans, smp.t), f);
    }
    ASSERT_GT(largest, 0.0) << spec.name << " never acts along the nominal cycle";
    const auto& sig = spec.signature;
    for (const auto& [phase, f] : forces)
      for (int i = 0; i < 4; ++i) {
        const auto coordinate_i = static_cast<model::Coordinate>(i);
        const bool coordinate = std::find(sig.acts_on.begin(), sig.acts_on.end(), coordinate_i) != sig.acts_on.end();
        const bool in_phase = phase && std::find(sig.acts_in.begin(), sig.acts_in.end(), *phase) != sig.acts_in.end();
        if (!coordinate) {
          ASSERT_EQ(f[i], 0.0) << spec.name << " acts on coordinate " << i;
        }
        if (!in_phase) {
          ASSERT_LT(std::abs(f[i]), 0.01 * largest)
              << spec.name << " acts in phase " << (phase ? model::name(*phase) : "(before the shot)");
        }
      }
  }
}

TEST(EffectTrajectory, FeedResistanceChangesNothingBeforeMaximumSlideTravel) {
  const auto r = run(with("feed_resistance", {{"F_fd", 40.0}}));
  const double t_max = event_time(nominal(), "max_slide_travel");
  EXPECT_NEAR(event_time(r, "max_slide_travel"), t_max, 1e-12);
  EXPECT_LT(max_diff(r, nominal(), 0, t_max), 1e-9);
  // It slows the forward stroke: back in battery later.
  EXPECT_GT(event_time(r, "battery"), event_time(nominal(), "battery") + 2e-4);
  EXPECT_GT(max_diff(r, nominal(), t_max, kTEnd, 3), 1e-4);
}

TEST(EffectTrajectory, GasAftereffectChangesNothingBeforeBulletExitThenPushesTheSlideAndThePistol) {
  const auto r = run(with("gas_aftereffect", {{"P_r", 500.0}}));
  const double t_exit = event_time(nominal(), "bullet_exit");
  EXPECT_LT(max_diff(r, nominal(), 0, t_exit), 1e-12);
  const double t_bs = event_time(nominal(), "backstop_contact");
  EXPECT_GT(max_diff(r, nominal(), t_exit, t_bs, 3), 1e-5);  // slide
  EXPECT_GT(max_diff(r, nominal(), t_exit, t_bs, 1), 1e-7);  // receiver, along the bore
  EXPECT_LT(event_time(r, "backstop_contact"), t_bs);        // a harder stroke arrives earlier
}

TEST(EffectTrajectory, MuscleReactionChangesNothingBeforeItsLatencyThenPullsTheMuzzleDown) {
  const auto r = run(with("muscle_reaction", {{"M_0", 1.0}, {"t_lat", 0.04}}));
  // No breakpoint at the latency: only the dense output of the step across it differs.
  EXPECT_LT(max_diff(r, nominal(), 0, 0.04), 1e-9);
  // Late samples: phi lower than nominal.
  const auto& a = r.samples.back().x;
  const auto& b = nominal().samples.back().x;
  EXPECT_LT(a[0], b[0] - 1e-3);
}

TEST(EffectTrajectory, HammerCockingSlowsOnlyTheRecoilStroke) {
  const auto r = run(with("hammer_cocking", {{"F_hc", 80.0}}));
  const double t_unlock = event_time(nominal(), "unlock");
  EXPECT_LT(max_diff(r, nominal(), 0, t_unlock), 1e-12);
  EXPECT_GT(event_time(r, "backstop_contact"), event_time(nominal(), "backstop_contact"));
  const auto effect = model::make_effect("hammer_cocking", {{"F_hc", 80.0}});
  model::EffectContext c;
  c.slide_free = true;
  const model::Vec4 q(0, 0, 0, 0.005);
  EXPECT_NEAR(effect->force(Params{}, q, model::Vec4(0, 0, 0, 3.0), c)[3], -80.0, 0.1);  // rearward stroke
  EXPECT_NEAR(effect->force(Params{}, q, model::Vec4(0, 0, 0, -3.0), c)[3], 0.0, 1e-6);  // forward stroke
}

TEST(EffectTrajectory, RailFrictionOpposesTheSlideInBothStrokesAndIsSmooth) {
  const auto effect = model::make_effect("rail_friction", {{"F_f", 6.0}});
  model::EffectContext c;
  c.slide_free = true;
  const model::Vec4 q(0, 0, 0, 0.01);
  EXPECT_NEAR(effect->force(Params{}, q, model::Vec4(0, 0, 0, 3.0), c)[3], -6.0, 1e-6);
  EXPECT_NEAR(effect->force(Params{}, q, model::Vec4(0, 0, 0, -3.0), c)[3], 6.0, 1e-6);
  EXPECT_EQ(effect->force(Params{}, q, model::Vec4(0, 0, 0, 0.0), c)[3], 0.0);
  c.slide_free = false;
  EXPECT_EQ(effect->force(Params{}, q, model::Vec4(0, 0, 0, 3.0), c).norm(), 0.0);
  const auto r = run(with("rail_friction", {{"F_f", 6.0}}));
  EXPECT_GT(event_time(r, "battery"), event_time(nominal(), "battery"));
}

TEST(EffectTrajectory, SpringPreloadShiftsTheSpringForceEitherWay) {
  const auto stiffer = run(with("spring_preload", {{"dF_0", 30.0}}));
  const auto weaker = run(with("spring_preload", {{"dF_0", -20.0}}));
  EXPECT_LT(event_time(stiffer, "battery"), event_time(nominal(), "battery"));
  EXPECT_GT(event_time(weaker, "battery"), event_time(nominal(), "battery"));
}

TEST(EffectTrajectory, HandHardeningGrowsWithTheCubeOfTheDeflection) {
  const auto effect = model::make_effect("hand_hardening", {{"x_0", 0.01}, {"phi_0", 0.1}});
  const Params p;
  model::EffectContext c;
  const model::Vec4 zero = model::Vec4::Zero();
  const model::Vec4 f1 = effect->force(p, model::Vec4(0.05, 0.005, 0, 0), zero, c);
  const model::Vec4 f2 = effect->force(p, model::Vec4(0.10, 0.010, 0, 0), zero, c);
  EXPECT_NEAR(f1[1], -p.k_hx * 0.25 * 0.005, 1e-12);
  EXPECT_NEAR(f2[1] / f1[1], 8.0, 1e-12);
  EXPECT_NEAR(f2[0] / f1[0], 8.0, 1e-12);
  EXPECT_EQ(f1[2], 0.0);
  EXPECT_EQ(f1[3], 0.0);
  const auto r = run(with("hand_hardening", {{"x_0", 0.01}}));
  double xmax_eff = 0, xmax_nom = 0;
  for (const auto& s : r.samples) xmax_eff = std::max(xmax_eff, s.x[1]);
  for (const auto& s : nominal().samples) xmax_nom = std::max(xmax_nom, s.x[1]);
  EXPECT_LT(xmax_eff, xmax_nom - 1e-4);
}

TEST(EffectTrajectory, ReturnBounceReversesTheSlideAtLockUp) {
  const auto r = run(with("return_bounce", {{"e", 0.4}}));
  const double t_battery = event_time(nominal(), "battery");
  EXPECT_LT(max_diff(r, nominal(), 0, t_battery - 1e-5), 1e-9);
  const double t_bounce = event_time(r, "bounce");
  EXPECT_NEAR(t_bounce, t_battery, 1e-9);
  EXPECT_GT(event_time(r, "battery"), t_bounce + 1e-3);
  double s_after = 0;
  for (const auto& s : r.samples)
    if (s.t > t_bounce) s_after = std::max(s_after, s.x[3]);
  EXPECT_GT(s_after, 5e-5);  // ~0.1 mm: the front-zone damper takes most of the rebound
}

TEST(EnergyBalance, StillClosesWithEveryEffectSwitchedOn) {
  Model m{Params{}, {}};
  for (const auto& name : model::effect_names()) m.effects.push_back(model::make_effect(name));
  const auto r = run(m, 0.3);
  const auto& L = r.ledger.back().ledger;
  double worst = 0;
  for (const auto& pt : r.ledger) worst = std::max(worst, std::abs(pt.residual));
  EXPECT_LT(worst / L.work_breech, 1e-7);
  EXPECT_GT(std::abs(L.work_extra), 0.1);
  EXPECT_GT(L.loss_lock, 0.0);
}
