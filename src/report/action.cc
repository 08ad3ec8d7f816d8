// The report's action section for pistol.action = "short_recoil" (docs/model.md, "The locked
// breech"): the lock-up timeline of the first shot, the barrel's travel, tilt and speed against
// the slide's, the load in the lock, and whether the bullet leaves the bore before the lugs
// disengage.
#include <algorithm>
#include <cmath>
#include <functional>

#include "model/locked.h"
#include "report/build.h"
#include "report/figures.h"
#include "report/format.h"
#include "results/phases.h"

namespace recoil::report {
namespace {

using model::EventType;
using units::Dim;

// What each event of the locked breech means to its designer, in cycle order.
const std::vector<std::pair<EventType, const char*>>& timeline_events() {
  static const std::vector<std::pair<EventType, const char*>> e{
      {EventType::shot, "the cartridge fires"},
      {EventType::unlock, "barrel and slide leave battery together, locked"},
      {EventType::bullet_exit, "the bullet leaves the muzzle: the bore is open to the air"},
      {EventType::barrel_unlock, "the barrel reaches the end of its locked travel d_free: the lugs disengage"},
      {EventType::separation, "barrel and slide part: the slide runs on alone"},
      {EventType::barrel_stop, "the barrel meets its stop at the end of the cam ramp"},
      {EventType::barrel_catch, "the barrel comes to rest against the stop (parked)"},
      {EventType::catch_up, "the slide meets the barrel again before its full travel"},
      {EventType::backstop_contact, "the slide reaches the backstop"},
      {EventType::max_slide_travel, "the slide's largest travel"},
      {EventType::backstop_release, "the slide leaves the backstop"},
      {EventType::pickup, "the returning slide picks the barrel up"},
      {EventType::relock, "the cam lifts the barrel: the lugs engage again"},
      {EventType::front_zone, "the slide enters the front damper zone"},
      {EventType::battery, "barrel and slide back in battery"},
  };
  return e;
}

// A barrel quantity of the samples of [t0, t1], thinned (one barrel sample per sample).
plot::Series barrel_series(const sim::Result& r, double t0, double t1, const std::string& label,
                           const std::function<double(const sim::BarrelSample&)>& get) {
  return thinned_series(r, t0, t1, label, [&](size_t i) { return get(r.barrel.at(i)); });
}

std::vector<plot::EventMarker> markers(const sim::Result& r, std::initializer_list<EventType> types, double t1) {
  std::vector<plot::EventMarker> m;
  for (auto type : types)
    if (const auto* e = first_event_of(r, type); e && e->t <= t1) m.push_back({e->t, results::event_label(type)});
  return m;
}

std::string display(double v, Dim d, int digits = 4) { return format_display(v, d, digits) + " " + unit_of(d); }

// Figure: the slide and the barrel while they unlock, the tilt over the cycle, the lock load and
// the barrel's speed, each design limit drawn where [limits] has one.
Figure action_figure(const config::Config& c, const sim::Result& r, const sim::BarrelStats& b, double w) {
  const model::Params& p = c.params;
  const double t_shot = r.shots.front().t_shot;
  // The unlocking window: the barrel's stroke and its stop, with room after it.
  double tu = t_shot + 2e-3;
  for (auto t : {b.t_stop, b.t_catch, b.t_unlock})
    if (t) tu = std::max(tu, t_shot + 1.6 * (*t - t_shot));
  tu = std::min(tu, w);
  const double tl = std::min(w, b.t_unlock ? t_shot + 1.5 * (*b.t_unlock - t_shot) : tu);

  plot::Figure f;
  f.columns = 2;
  auto travel = channel_panel("slide s and barrel s_b while unlocking", "s", t_shot, tu);
  travel.y.name = "travel";
  travel.series.push_back(channel_series(p, r, "s", t_shot, tu, "slide s"));
  travel.series.push_back(barrel_series(r, t_shot, tu, "barrel s_b", [](const auto& x) { return x.s_b; }));
  travel.ref_lines.push_back({p.barrel.d_free, "d_free " + display(p.barrel.d_free, Dim::Length, 3)});
  travel.ref_lines.push_back({p.barrel.d_stop, "d_stop " + display(p.barrel.d_stop, Dim::Length, 3)});
  travel.markers = markers(r, {EventType::bullet_exit, EventType::barrel_unlock, EventType::barrel_stop}, tu);

  auto tilt = quantity_panel("barrel tilt theta_b (breech end down)", "theta_b", Dim::Angle, t_shot, w);
  tilt.series.push_back(barrel_series(r, t_shot, w, "", [&](const auto& x) { return model::cam(p.barrel, x.s_b).th; }));
  tilt.markers = markers(r, {EventType::barrel_unlock, EventType::pickup, EventType::battery}, w);

  auto lock = quantity_panel("lock load: tension between barrel and slide", "-lambda", Dim::Force, t_shot, tl);
  lock.series.push_back(barrel_series(r, t_shot, tl, "", [](const auto& x) { return -x.lambda; }));
  lock.markers = markers(r, {EventType::bullet_exit, EventType::barrel_unlock}, tl);
  if (const auto limit = design_limit(c, "lock_load")) {
    lock.ref_lines.push_back({*limit, "limit lock_load"});
    // Room above the line, which would otherwise sit on the frame when it is the largest value.
    lock.y.max = 1.15 * std::max(*limit, std::max(0.0, -b.lambda_min));
  }
  if (const auto& s = lock.series.front(); !s.x.empty()) {  // the largest tension, at its sample
    const auto i = std::max_element(s.y.begin(), s.y.end()) - s.y.begin();
    lock.callouts.push_back({s.x[i], s.y[i], display(std::max(0.0, -b.lambda_min), Dim::Force)});
  }

  auto speed = quantity_panel("barrel speed relative to the receiver", "ds_b", Dim::Velocity, t_shot, tu);
  speed.series.push_back(barrel_series(r, t_shot, tu, "", [](const auto& x) { return x.ds_b; }));
  speed.markers = markers(r, {EventType::barrel_unlock, EventType::barrel_stop}, tu);
  if (const auto limit = design_limit(c, "v_barrel_stop")) {
    speed.ref_lines.push_back({*limit, "limit v_barrel_stop (at the stop)"});
    const auto& v = speed.series.front().y;
    speed.y.max = 1.15 * std::max(*limit, v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()));
  }
  if (b.t_stop) speed.callouts.push_back({*b.t_stop, b.v_stop, "at the stop " + display(b.v_stop, Dim::Velocity)});

  f.panels = {travel, tilt, lock, speed};
  f.shared_legend = false;
  return make_figure("action", "Figure 3b. The locked breech over the first shot",
                     "Left: the slide's and the barrel's travel relative to the receiver (they move as one until the "
                     "lugs disengage at d_free; the cam ramp ends at d_stop) and the tension in the lock (the coupling "
                     "force lambda with its sign changed; 0 once unlocked). Right: the barrel's tilt from the cam "
                     "profile, true to scale, and its speed, which the barrel stop takes up.",
                     f, 0.75);
}

Table timeline_table(const sim::Result& r) {
  Table t;
  t.caption = "Lock-up timeline of the first shot";
  t.header = {"event", "t (ms)", "slide s (mm)", "what happens"};
  t.widths = {1.4, 0.9, 0.9, 4.2};
  std::vector<const sim::Event*> rows;
  for (const auto& [type, meaning] : timeline_events())
    for (const auto& e : r.events)
      if (e.shot == 0 && e.type == type) rows.push_back(&e);
  std::stable_sort(rows.begin(), rows.end(), [](const auto* a, const auto* b) { return a->t < b->t; });
  for (const auto* e : rows) {
    const auto& list = timeline_events();
    const auto it = std::find_if(list.begin(), list.end(), [&](const auto& x) { return x.first == e->type; });
    t.rows.push_back({text_cell(results::event_label(e->type)), num_cell(format_display(e->t, Dim::Time, 5)),
                      num_cell(format_display(e->x[3], Dim::Length, 4)), text_cell(it->second)});
  }
  return t;
}

// The designer's checks: the bullet out before the lugs disengage, the barrel stopped, the
// group back in battery; with the figures they rest on.
Table checks_table(const config::Config& c, const sim::Result& r, const sim::BarrelStats& b) {
  const auto& shot = r.shots.front();
  Table t;
  t.caption = "Checks of the locked breech (first shot)";
  t.header = {"check", "figures", "result"};
  t.widths = {2.6, 3.6, 1.0};
  const auto verdict = [](bool ok) { return Cell{ok ? "holds" : "does not hold", ok ? Tone::Pass : Tone::Fail}; };
  if (shot.t_exit && b.t_unlock) {
    const double margin = *b.t_unlock - *shot.t_exit;
    t.rows.push_back({text_cell("the bullet leaves the bore before the lugs disengage"),
                      text_cell("exit at " + display(*shot.t_exit - shot.t_shot, Dim::Time) +
                                ", s = " + display(shot.at_exit[3], Dim::Length, 3) + " of d_free " +
                                display(c.params.barrel.d_free, Dim::Length, 3) + "; unlock " +
                                display(std::abs(margin), Dim::Time) + (margin >= 0 ? " later" : " earlier")),
                      verdict(margin >= 0)});
  }
  t.rows.push_back({text_cell("the barrel unlocks"),
                    text_cell(b.t_unlock ? "at " + display(*b.t_unlock - shot.t_shot, Dim::Time) + ", the slide at " +
                                               display(b.v_unlock, Dim::Velocity) + " relative to the receiver"
                                         : "never: the locked group does not reach d_free"),
                    verdict(b.t_unlock.has_value())});
  t.rows.push_back({text_cell("the barrel stop takes up the barrel"),
                    text_cell(b.t_stop ? "at " + display(*b.t_stop - shot.t_shot, Dim::Time) + ", " +
                                             display(b.v_stop, Dim::Velocity)
                                       : "the barrel does not reach its stop"),
                    {b.t_stop ? "reached" : "not reached", Tone::Muted}});
  t.rows.push_back({text_cell("largest tension in the lock while coupled"),
                    text_cell(display(std::max(0.0, -b.lambda_min), Dim::Force) + " (largest compression " +
                              display(std::max(0.0, b.lambda_max), Dim::Force) + ")"),
                    {design_limit(c, "lock_load") ? "see the limits" : "no limit set", Tone::Muted}});
  t.rows.push_back(
      {text_cell("the lugs engage again and the group returns to battery"),
       text_cell(b.t_relock && shot.t_battery ? "relock at " + display(*b.t_relock - shot.t_shot, Dim::Time) +
                                                    ", battery at " + display(*shot.t_battery - shot.t_shot, Dim::Time)
                                              : "not within the shot interval"),
       verdict(b.t_relock && shot.t_battery)});
  return t;
}

}  // namespace

std::optional<Section> action_section(const Inputs& in) {
  const auto& c = *in.config;
  const auto& r = *in.main;
  if (c.params.action != model::Action::ShortRecoil || r.shots.empty() || !r.shots.front().barrel) return std::nullopt;
  const auto& b = *r.shots.front().barrel;
  Section s{"action", "The action: locked breech, tilting barrel", {}};
  s.blocks.push_back(Paragraph{
      "A short-recoil, tilting-barrel action (docs/model.md, \"The locked breech\"): barrel and slide recoil locked "
      "together while the bullet is in the bore; after the locked travel d_free the cam pulls the barrel's breech "
      "end down, the lugs disengage, the barrel stops at the end of the cam ramp and the slide runs on alone. In "
      "counter-recoil the slide picks the barrel up and the cam lifts it back into lock. The barrel's travel s_b "
      "and tilt theta_b, and the coupling force lambda, are columns of timeseries.csv."});
  s.blocks.push_back(checks_table(c, r, b));
  s.blocks.push_back(action_figure(c, r, b, first_cycle_window(r, c.params.shots * c.params.interval)));
  s.blocks.push_back(timeline_table(r));
  return s;
}

}  // namespace recoil::report
