// The report's building blocks (report/build.h): a channel's panel and series by name; the
// action section of a locked breech.
#include "report/build.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "common/error.h"
#include "model/locked.h"
#include "report/format.h"
#include "results/metrics.h"
#include "results/phases.h"
#include "tests/g17_class.h"

namespace recoil::report {
namespace {

TEST(ReportBuild, AChannelPanelTakesTheChannelsDimension) {
  EXPECT_EQ(channel_panel("climb", "phi", 0.0, 0.1).y.dim, units::Dim::Angle);
  EXPECT_EQ(channel_panel("travel", "x_r", 0.0, 0.1).y.dim, units::Dim::Length);
  EXPECT_EQ(channel_panel("breech", "P_s", 0.0, 0.1).y.dim, units::Dim::Force);
}

TEST(ReportBuild, AnUnknownChannelIsAnErrorNamingTheKnownOnes) {
  try {
    channel_panel("nothing", "no_such_channel", 0.0, 0.1);
    FAIL() << "an unknown channel must not draw another one";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("no_such_channel"), std::string::npos) << what;
    EXPECT_NE(what.find("phi"), std::string::npos) << what;
  }
  const sim::Result empty;
  EXPECT_THROW(channel_series(model::Params{}, empty, "no_such_channel", 0.0, 0.1, "x"), InputError);
}

// The action section of a run of `p` (config limits: lock_load 6 kN).
struct ActionRun {
  config::Config c;
  sim::Result r;
  std::optional<Section> section;
  explicit ActionRun(const model::Params& p) {
    c.params = p;
    c.params.shots = 1;
    c.limits = {{"lock_load", 6000.0}};
    r = sim::simulate(c.params);
    Inputs in;
    in.config = &c;
    in.main = &r;
    section = action_section(in);
  }
  template <class T>
  const T* block(const std::string& name) const {
    for (const auto& b : section->blocks)
      if (const auto* x = std::get_if<T>(&b)) {
        if constexpr (std::is_same_v<T, Table>) {
          if (x->caption == name) return x;
        } else if (x->png.find(name) != std::string::npos) {
          return x;
        }
      }
    return nullptr;
  }
};

const plot::XYPanel& panel(const Figure& f, size_t i) { return std::get<plot::XYPanel>(f.spec.panels.at(i)); }

TEST(ReportAction, ABlowbackPistolHasNoActionSection) {
  model::Params p;
  p.shots = 1;
  config::Config c;
  c.params = p;
  const auto r = sim::simulate(p);
  Inputs in;
  in.config = &c;
  in.main = &r;
  EXPECT_FALSE(action_section(in).has_value());
}

TEST(ReportAction, TheBarrelFollowsTheSlideUntilUnlockAndTiltsByTheCamProfile) {
  const ActionRun run(test_g17::g17_class());
  ASSERT_TRUE(run.section.has_value());
  const auto* fig = run.block<Figure>("action");
  ASSERT_NE(fig, nullptr);
  ASSERT_EQ(fig->spec.panels.size(), 4u);
  const auto& b = *run.r.shots.front().barrel;
  ASSERT_TRUE(b.t_unlock && b.t_stop);
  // Travel: the slide's s and the barrel's s_b are one while coupled, and part after the unlock.
  const auto& travel = panel(*fig, 0);
  ASSERT_EQ(travel.series.size(), 2u);
  const auto &s = travel.series[0], &sb = travel.series[1];
  ASSERT_EQ(s.x, sb.x);
  bool parted = false;
  for (size_t i = 0; i < s.x.size(); ++i) {
    if (s.x[i] < *b.t_unlock) {
      EXPECT_NEAR(sb.y[i], s.y[i], 1e-12) << "t = " << s.x[i];
    }
    if (s.x[i] > *b.t_stop) parted |= s.y[i] - sb.y[i] > 1e-3;
    EXPECT_LE(sb.y[i], run.c.params.barrel.d_stop + 2e-4);  // the stop element yields a little
  }
  EXPECT_TRUE(parted) << "the slide must run on alone after the barrel stop";
  // Tilt: theta_b(s_b) of the cam, 0 in battery, th_max with the barrel parked on its stop.
  const auto& tilt = panel(*fig, 1);
  const auto& th = tilt.series.front();
  EXPECT_NEAR(th.y.front(), 0.0, 1e-12);
  EXPECT_NEAR(*std::max_element(th.y.begin(), th.y.end()), run.c.params.barrel.th_max, 1e-9);
  // The lock load's peak is the metric's, and the limit line is drawn.
  const auto& lock = panel(*fig, 2);
  ASSERT_EQ(lock.callouts.size(), 1u);
  const auto metrics = results::compute_metrics(run.c.params, run.r);
  ASSERT_TRUE(metrics.run.lock_load.has_value());
  // The dot sits on the plotted sample nearest the peak (a 10 us grid); its label is the metric.
  EXPECT_NEAR(lock.callouts.front().y, *metrics.run.lock_load, 1e-3 * *metrics.run.lock_load);
  EXPECT_EQ(lock.callouts.front().label, format_display(*metrics.run.lock_load, units::Dim::Force, 4) + " N");
  ASSERT_EQ(lock.ref_lines.size(), 1u);
  EXPECT_EQ(lock.ref_lines.front().y, 6000.0);
  // The timeline lists the barrel's events in time order.
  const auto* timeline = run.block<Table>("Lock-up timeline of the first shot");
  ASSERT_NE(timeline, nullptr);
  std::vector<std::string> names;
  for (const auto& row : timeline->rows) names.push_back(row.front().text);
  for (const char* e : {"barrel unlock", "separation", "barrel stop", "pickup", "relock", "battery"})
    EXPECT_NE(std::find(names.begin(), names.end(), e), names.end()) << e;
  double last = -1;
  for (const auto& row : timeline->rows) {
    const double t = std::stod(row[1].text);
    EXPECT_GE(t, last) << row.front().text;
    last = t;
  }
}

TEST(ReportAction, LugsThatDisengageWithTheBulletInTheBoreFailTheCheckAndSkipTheLockedPhase) {
  auto check = [](const ActionRun& run) {
    const auto* t = run.block<Table>("Checks of the locked breech (first shot)");
    EXPECT_NE(t, nullptr);
    return t ? t->rows.front().back().text : std::string();
  };
  const ActionRun nominal(test_g17::g17_class());
  EXPECT_EQ(check(nominal), "holds");  // exit at 0.43 ms with 1.8 mm of the 3 mm locked travel
  auto p = test_g17::g17_class();
  p.barrel.d_free = 0.001;  // the lugs let go after 1 mm, before the bullet is out
  const ActionRun early(p);
  EXPECT_EQ(check(early), "does not hold");
  // The phases: breech until the bullet is out, then straight into unlocking.
  std::vector<model::Phase> order;
  for (const auto& span : results::phases(early.r, early.c.params.interval)) order.push_back(span.phase);
  ASSERT_GE(order.size(), 3u);
  EXPECT_EQ(order[0], model::Phase::breech);
  EXPECT_EQ(order[1], model::Phase::unlocking);
  std::vector<model::Phase> nominal_order;
  for (const auto& span : results::phases(nominal.r, nominal.c.params.interval)) nominal_order.push_back(span.phase);
  ASSERT_GE(nominal_order.size(), 4u);
  EXPECT_EQ(nominal_order[1], model::Phase::locked_recoil);
  EXPECT_EQ(nominal_order[2], model::Phase::unlocking);
  EXPECT_EQ(nominal_order[3], model::Phase::free_recoil);
}

}  // namespace
}  // namespace recoil::report
