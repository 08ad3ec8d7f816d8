#include "report/build.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <tuple>

#include "common/error.h"
#include "config/schema.h"
#include "model/channels.h"
#include "model/dynamics.h"
#include "render/plot/writers.h"
#include "report/figures.h"
#include "report/format.h"
#include "results/phases.h"
#include "sim/ballistics.h"

namespace recoil::report {
namespace {

using units::Dim;

Cell verdict(bool ok, const char* yes = "holds", const char* no = "does not hold") {
  return {ok ? yes : no, ok ? Tone::Pass : Tone::Fail};
}

// A channel of a sample, SI.
using Channel = std::function<double(const model::Params&, const sim::Sample&)>;
struct ChannelDef {
  std::string name;
  Dim dim;
  Channel get;
};
const std::vector<ChannelDef>& channels() {
  // The whole-body channels of the channel table (one instant of the state), and the breech load.
  static const std::vector<ChannelDef> c = [] {
    std::vector<ChannelDef> out;
    for (const auto& row : model::channel_table()) {
      if (row.needs != model::Needs::Nothing) continue;
      out.push_back({std::string(row.name), row.dim, [get = row.get](const model::Params& p, const sim::Sample& s) {
                       model::Kinematics k;
                       k.q = {s.x[0], s.x[1], s.x[2], s.x[3]};
                       k.qd = {s.x[4], s.x[5], s.x[6], s.x[7]};
                       return get(p, k, {});
                     }});
    }
    out.push_back({"P_s", Dim::Force, [](const model::Params&, const sim::Sample& s) { return s.load.P_s; }});
    out.push_back({"Q", Dim::Force, [](const model::Params&, const sim::Sample& s) { return s.load.Q; }});
    return out;
  }();
  return c;
}
// An unknown channel is a programming or input error, never a silent stand-in.
const ChannelDef& channel(const std::string& name) {
  for (const auto& c : channels())
    if (c.name == name) return c;
  std::string known;
  for (const auto& c : channels()) known += (known.empty() ? "" : ", ") + c.name;
  throw InputError("report: unknown channel \"" + name + "\" (known: " + known + ")");
}

// Channel `ch` of the samples of [t0, t1], thinned (thinned_series).
plot::Series series_of(const model::Params& p, const sim::Result& r, const std::string& ch, double t0, double t1,
                       const std::string& label, size_t n = 3000) {
  const auto& get = channel(ch).get;
  return thinned_series(
      r, t0, t1, label, [&](size_t i) { return get(p, r.samples[i]); }, n);
}

const sim::Event* first_event(const sim::Result& r, model::EventType type, int shot = 0) {
  for (const auto& e : r.events)
    if (e.type == type && e.shot == shot) return &e;
  return nullptr;
}

std::vector<plot::EventMarker> cycle_markers(const sim::Result& r, double t1) {
  std::vector<plot::EventMarker> m;
  using model::EventType;
  const std::pair<EventType, const char*> kinds[] = {{EventType::bullet_exit, "bullet exit"},
                                                     {EventType::backstop_contact, "backstop"},
                                                     {EventType::battery, "in battery"}};
  for (const auto& [type, label] : kinds)
    if (const auto* e = first_event(r, type); e && e->t <= t1) m.push_back({e->t, label});
  return m;
}

std::vector<plot::Span> phase_spans(const sim::Result& r, double t_end, double t1) {
  std::vector<plot::Span> out;
  for (const auto& ph : results::phases(r, t_end))
    if (ph.shot == 0 && ph.t0 < t1) out.push_back({ph.t0, std::min(ph.t1, t1), results::phase_label(ph.phase), -1});
  return out;
}

// A time panel whose y axis is `label` in dimension `dim` (a quantity that is no channel).
plot::XYPanel time_panel(const std::string& title, const std::string& label, Dim dim, double t0, double t1) {
  plot::XYPanel p;
  p.title = title;
  p.x = {"t", Dim::Time, t0, t1};
  p.y = {label, dim, {}, {}};
  return p;
}

// A time panel of channel `ch` (its dimension from the channel table).
plot::XYPanel time_panel(const std::string& title, const std::string& ch, double t0, double t1) {
  return time_panel(title, ch, channel(ch).dim, t0, t1);
}

// The first shot's cycle: from the shot to well after the return to battery.
double cycle_window(const sim::Result& r, double t_end) {
  double w = 0.03;
  if (const auto* b = first_event(r, model::EventType::battery)) w = std::max(w, 1.6 * b->t);
  return std::min(w, t_end);
}

double run_end(const config::Config& c) { return c.params.shots * c.params.interval; }

// --- 1. Title block and 2. Summary -------------------------------------------------------

Section summary_section(const Inputs& in) {
  const auto& c = *in.config;
  const auto& m = in.main_metrics->run;
  Section s{"summary", "Summary", {}};
  s.blocks.push_back(
      Paragraph{"Metrics of the configuration as given (" + std::to_string(c.params.shots) +
                (c.params.shots == 1 ? " shot" : " shots") +
                "), in display units. Peak values are measured from the pre-shot state; hand loads are the "
                "largest magnitudes. Design limits come from the [limits] section of the configuration."});
  s.blocks.push_back(metrics_table(m, in.assessment));
  if (in.assessment && in.assessment->status == results::Status::FailedRun)
    s.blocks.push_back(
        Paragraph{"The run failed (see the first section): the metrics are those of the trajectory "
                  "up to the failure, and the design does not pass."});
  else if (in.assessment && !in.assessment->limits.empty())
    s.blocks.push_back(Paragraph{in.assessment->status == results::Status::Fail
                                     ? "At least one design limit is exceeded (marked fail)."
                                     : "Every design limit of the configuration is met."});
  return s;
}

// --- 3. Configuration --------------------------------------------------------------------

std::string value_text(const config::Value& v, Dim d) {
  if (const auto* s = std::get_if<std::string>(&v)) return *s;
  if (const auto* x = std::get_if<double>(&v)) return format_display(*x, d, 6);
  const auto& list = std::get<std::vector<double>>(v);
  std::string out;
  for (size_t i = 0; i < list.size(); ++i) out += (i ? ", " : "") + format_display(list[i], d, 6);
  return out;
}

Section config_section(const Inputs& in) {
  const auto& c = *in.config;
  Section s{"configuration", "Configuration", {}};
  s.blocks.push_back(
      Paragraph{"Every parameter of the model with its value in display units. \"origin\" says where a value "
                "comes from: the estimate or source of the embedded P-64 default (docs/parameters.md), or \"user\" "
                "with the place it was given (file and line, or a --set override)."});
  Table t;
  t.header = {"key", "meaning", "value", "unit", "origin"};
  t.widths = {1.3, 2.6, 1.1, 0.9, 3.3};
  for (const auto& key : config::schema()) {
    if (key.section.rfind("limits", 0) == 0 || key.section == "report" || key.section == "study" ||
        key.section == "montecarlo")
      continue;
    const auto v = key.get ? key.get(c) : std::nullopt;
    if (!v) continue;
    const std::string path = key.path();
    std::string origin = key.default_origin;
    Tone tone = Tone::Muted;
    if (auto it = c.provenance.find(path); it != c.provenance.end() && it->second.origin != config::Origin::Default) {
      origin = "user (" + it->second.where + ")";
      tone = Tone::Plain;
    }
    const bool numeric =
        key.kind == config::Kind::Number || key.kind == config::Kind::Integer || key.kind == config::Kind::NumberList;
    t.rows.push_back({text_cell(path),
                      text_cell(key.meaning),
                      numeric ? num_cell(value_text(*v, key.dim)) : text_cell(value_text(*v, key.dim)),
                      text_cell(numeric ? unit_of(key.dim) : ""),
                      {origin, tone}});
  }
  s.blocks.push_back(t);
  return s;
}

// --- 4. Time histories -------------------------------------------------------------------

// The design limit of `metric` in [limits], if any.
std::optional<double> limit_of(const config::Config& c, const std::string& metric) {
  for (const auto& l : c.limits)
    if (l.metric == metric) return l.value;
  return std::nullopt;
}

// When [limits] has "<ch>_max": the limit line and the metric's peak marked with its value. The
// metric is the peak of |ch| (forces, torque) or of ch above its value before the shot (phi, x_r;
// results/metrics), so the line sits at that offset from the panel's first sample.
void mark_limit(const config::Config& c, const std::string& ch, plot::XYPanel& panel) {
  const std::string metric = ch + "_max";
  const auto limit = limit_of(c, metric);
  if (!limit || panel.series.empty() || panel.series.front().y.empty()) return;
  const plot::Series& s = panel.series.front();
  const bool relative = ch == "phi" || ch == "x_r";
  const double base = relative ? s.y.front() : 0.0;
  size_t peak = 0;
  double value = -1e300;
  for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
    const double v = relative ? s.y[i] - base : std::abs(s.y[i]);
    if (std::isfinite(v) && v > value) value = v, peak = i;
  }
  if (!(value > -1e300)) return;
  const Dim d = channel(ch).dim;
  const double sign = !relative && s.y[peak] < 0 ? -1.0 : 1.0;
  panel.ref_lines.push_back(
      {base + sign * *limit, "limit " + metric + " " + format_display(*limit, d) + " " + unit_of(d)});
  panel.callouts.push_back({s.x[peak], s.y[peak], format_display(value, d) + " " + unit_of(d)});
}

// breech.model = "ballistics": the first shot's chamber pressure against the fixed breech's, and
// the proof-barrel figures of both (docs/model.md, "Interior ballistics").
void add_ballistics(const config::Config& c, const sim::Result& r, Section& s) {
  const model::Params& p = c.params;
  const sim::GasStats& g = *r.shots.front().gas;
  const auto f = sim::solve_fixed_breech(p.ballistics);
  const double t_shot = r.shots.front().t_shot;
  const double tb = std::max(1.2 * f.t_e, *r.shots.front().t_exit - t_shot);
  plot::Figure fig;
  fig.columns = 1;
  auto panel = time_panel("breech pressure p_b", "p_b", Dim::Pressure, 0.0, tb);
  plot::Series fixed{"fixed breech", {}, {}};
  for (const auto& smp : f.samples) {
    fixed.x.push_back(smp.t);
    fixed.y.push_back(smp.p_b);
  }
  plot::Series coupled{"with the slide (P_s / A_h)", {}, {}};
  for (const auto& smp : r.samples)
    if (smp.t > t_shot && smp.t - t_shot <= tb) {  // the sample at the shot is the state before it
      coupled.x.push_back(smp.t - t_shot);
      coupled.y.push_back(smp.load.P_s / p.ballistics.A_h);
    }
  panel.series = {fixed, coupled};
  panel.markers = cycle_markers(r, tb);
  // The cartridge's maximum pressure ([limits] p_b_max) and the coupled peak against it.
  if (const auto limit = limit_of(c, "p_b_max")) {
    panel.ref_lines.push_back(
        {*limit, "limit p_b_max " + format_display(*limit, Dim::Pressure) + " " + unit_of(Dim::Pressure)});
    panel.callouts.push_back(
        {g.t_m - t_shot, g.peak.p_b, format_display(g.peak.p_b, Dim::Pressure) + " " + unit_of(Dim::Pressure)});
  }
  fig.panels.push_back(panel);
  s.blocks.push_back(make_figure("ballistics", "Figure 3a. Breech pressure of the cartridge",
                                 "The interior ballistics of [ballistics] in a fixed breech (a proof barrel) and "
                                 "coupled to the opening slide; after bullet exit the coupled pressure follows the "
                                 "gas after-effect.",
                                 fig, 0.45));
  Table t;
  t.caption = "Interior ballistics of the first shot";
  t.header = {"figure", "with the slide", "fixed breech"};
  const auto row = [&](const char* name, double a, double b, Dim d) {
    t.rows.push_back({text_cell(name), num_cell(format_display(a, d, 5)), num_cell(format_display(b, d, 5))});
  };
  row("muzzle velocity v_e (m/s)", g.v_e, f.v_e, Dim::Velocity);
  row("bullet exit t_e (ms)", *r.shots.front().t_exit - t_shot, f.t_e, Dim::Time);
  row("peak mean pressure p_max (MPa)", g.peak.p, f.peak.p, Dim::Pressure);
  row("peak breech pressure p_b,max (MPa)", g.peak.p_b, f.peak.p_b, Dim::Pressure);
  row("time of the peak t_m (ms)", g.t_m - t_shot, f.t_m, Dim::Time);
  row("burnt fraction at exit psi_e (-)", g.psi_e, f.psi_e, Dim::None);
  row("breech pressure at exit (MPa)", g.at_exit.p_b, f.at_exit.p_b, Dim::Pressure);
  row("slide travel at exit (mm)", g.s_e, 0.0, Dim::Length);
  row("work of the gas on the slide (J)", g.W_s_e, 0.0, Dim::Energy);
  s.blocks.push_back(t);
}

Section time_section(const Inputs& in) {
  const auto& c = *in.config;
  const auto& p = c.params;
  const auto& r = *in.main;
  const double t_end = run_end(c);
  const double w = cycle_window(r, t_end);
  Section s{"time-histories", "Time histories of the first shot", {}};

  // The paper's Fig. 7: receiver and slide coordinates.
  plot::Figure f1;
  f1.columns = 2;
  for (const char* ch : {"phi", "x_r", "y_r", "s", "x_s", "F_h"}) {
    const std::string title = model::channel_title(ch);
    auto panel = time_panel(title, ch, 0.0, w);
    panel.series.push_back(series_of(p, r, ch, 0.0, w, ""));
    panel.markers = cycle_markers(r, w);
    panel.spans = phase_spans(r, t_end, w);
    mark_limit(c, ch, panel);
    f1.panels.push_back(panel);
  }
  s.blocks.push_back(make_figure(
      "time_histories", "Figure 1. Receiver and slide motion over the firing cycle",
      "Coordinates of docs/model.md (x rearward, y up, phi > 0 muzzle up) against time, with the firing-cycle "
      "phases shaded and the bullet exit, first backstop contact and return to battery marked (the paper's Fig. 7).",
      f1, 0.95));

  // The paper's Fig. 8: loads on the hand.
  plot::Figure f2;
  f2.columns = 1;
  const std::pair<const char*, const char*> loads[] = {
      {"F_h", "horizontal force F_h"}, {"F_v", "vertical force F_v (includes the weight)"}, {"M_h", "torque M_h"}};
  for (const auto& [ch, title] : loads) {
    auto panel = time_panel(title, ch, 0.0, w);
    panel.series.push_back(series_of(p, r, ch, 0.0, w, ""));
    panel.markers = cycle_markers(r, w);
    mark_limit(c, ch, panel);
    f2.panels.push_back(panel);
  }
  s.blocks.push_back(
      make_figure("hand_loads", "Figure 2. Force and torque on the hand",
                  "F_h = k_hx x_r + b_hx x_r', F_v = k_hy y_r + b_hy y_r', M_h = k_hphi phi + b_hphi phi' "
                  "(the paper's Fig. 8). Jumps mark the lock-up impact.",
                  f2, 0.85));

  // Breech force and bore resistance, and the motion during the breech phase.
  const double tb = std::min(t_end, std::max(2.0 * p.t_e, 1e-3));
  plot::Figure f3;
  f3.columns = 2;
  auto pf = time_panel("breech force P_s and bore resistance Q", "P_s", 0.0, tb);
  pf.y.name = "force";
  pf.series.push_back(series_of(p, r, "P_s", 0.0, tb, "P_s"));
  pf.series.push_back(series_of(p, r, "Q", 0.0, tb, "Q"));
  pf.markers = cycle_markers(r, tb);
  auto pm = time_panel("slide travel s in the breech phase", "s", 0.0, tb);
  pm.series.push_back(series_of(p, r, "s", 0.0, tb, "s"));
  pm.markers = cycle_markers(r, tb);
  f3.panels = {pf, pm};
  f3.shared_legend = false;
  s.blocks.push_back(make_figure(
      "breech", "Figure 3. Breech force and the breech phase",
      "P_s acts on the slide, Q = kappa_Q P_s on the receiver; the nominal pulse ends at bullet exit.", f3, 0.4));

  if (r.shots.size() > 0 && r.shots.front().gas) add_ballistics(c, r, s);

  // Phase timeline and event table.
  Table ph;
  ph.caption = "Phases of the first shot";
  ph.header = {"phase", "start (ms)", "end (ms)", "duration (ms)"};
  for (const auto& span : results::phases(r, t_end))
    if (span.shot == 0)
      ph.rows.push_back({text_cell(results::phase_label(span.phase)), num_cell(format_display(span.t0, Dim::Time)),
                         num_cell(format_display(span.t1, Dim::Time)),
                         num_cell(format_display(span.t1 - span.t0, Dim::Time))});
  s.blocks.push_back(ph);

  Table ev;
  ev.caption = "Events";
  ev.header = {"event", "shot", "t (ms)", "s (mm)", "phi (deg)", "x_r (mm)"};
  for (const auto& e : r.events) {
    if (e.shot > 0 && c.params.shots > 4) continue;
    const bool peak = e.type == model::EventType::peak_climb;
    ev.rows.push_back(
        {text_cell(results::event_label(e.type)), num_cell(std::to_string(e.shot + 1)),
         num_cell(format_display(e.t, Dim::Time, 6)), num_cell(peak ? "-" : format_display(e.x[3], Dim::Length)),
         num_cell(format_display(e.x[0], Dim::Angle)), num_cell(peak ? "-" : format_display(e.x[1], Dim::Length))});
  }
  s.blocks.push_back(ev);
  return s;
}

// --- 5. Animation ------------------------------------------------------------------------

Section animation_section(const Inputs& in) {
  Section s{"animation", "Animation", {}};
  s.blocks.push_back(Paragraph{
      "Side view of the pistol over the firing cycle in slow motion: receiver with grip, slide moving by s, "
      "recoil spring, the hand as spring-damper elements, the initial pose as a ghost and the muzzle's trace. " +
      in.animation.note + "."});
  s.blocks.push_back(in.animation);
  return s;
}

// --- 6. Shot series ----------------------------------------------------------------------

Section series_section(const Inputs& in) {
  const auto& c = *in.config;
  const auto& r = *in.series;
  const auto& m = *in.series_metrics;
  const auto& st = c.study;
  model::Params p = c.params;
  p.shots = st.shots;
  p.interval = st.interval;
  const double t_end = st.shots * st.interval;
  Section s{"series", "Shot series", {}};
  s.blocks.push_back(Paragraph{std::to_string(st.shots) + " shots, " + format_display(st.interval, Dim::Time) +
                               " ms apart (the paper's series). The angular motion of each shot is damped out "
                               "before the next one; the rearward receiver displacement is not, and drifts."});
  plot::Figure f;
  f.columns = 1;
  for (const char* ch : {"phi", "x_r"}) {
    auto panel = time_panel(std::string(ch) + " over the series", ch, 0.0, t_end);
    panel.series.push_back(series_of(p, r, ch, 0.0, t_end, ""));
    for (const auto& shot : r.shots) panel.markers.push_back({shot.t_shot, "shot " + std::to_string(shot.index + 1)});
    f.panels.push_back(panel);
  }
  s.blocks.push_back(make_figure("series", "Figure 4. Shot series: recovery of phi and drift of x_r",
                                 "Muzzle climb and receiver travel over the series, shots marked.", f, 0.6));
  Table t;
  t.header = {"shot",          "x_r before (mm)", "phi before (deg)",    "peak climb (deg)",
              "peak x_r (mm)", "F_h max (N)",     "back in battery (ms)"};
  for (size_t k = 0; k < r.shots.size(); ++k) {
    const auto& ms = m.shots[k];
    t.rows.push_back(
        {num_cell(std::to_string(k + 1)), num_cell(format_display(r.shots[k].before[1], Dim::Length)),
         num_cell(format_display(r.shots[k].before[0], Dim::Angle)), num_cell(format_display(ms.phi_max, Dim::Angle)),
         num_cell(format_display(ms.x_r_max, Dim::Length)), num_cell(format_display(ms.F_h_max, Dim::Force)),
         num_cell(format_display(ms.t_battery, Dim::Time))});
  }
  s.blocks.push_back(t);
  s.blocks.push_back(
      Paragraph{"Drift of x_r from the first to the last shot: " + format_display(m.drift, Dim::Length) + " mm."});
  return s;
}

// --- 7. Parametric study -----------------------------------------------------------------

Section study_section(const Inputs& in) {
  const auto& c = *in.config;
  const auto& st = c.study;
  const double t_end = st.shots * st.interval;
  Section s{"study", "Parametric study", {}};
  s.blocks.push_back(Paragraph{
      "Shot series of the study (" + std::to_string(st.shots) + " shots, " + format_display(st.interval, Dim::Time) +
      " ms apart) with the breech force scaled and with other recoil spring rates (the paper's Fig. 9 and 10). "
      "The variants are declared in the [study] section of the configuration."});
  int fig = 5;
  for (const char* group : {"breech force", "recoil spring"}) {
    plot::Figure f;
    f.columns = 2;
    plot::XYPanel phi = time_panel("phi", "phi", 0.0, t_end), xr = time_panel("x_r", "x_r", 0.0, t_end);
    for (const auto& v : in.variants) {
      if (v.group != group || !v.result) continue;
      model::Params p = c.params;
      p.P_max = v.P_max;
      p.k = v.k;
      phi.series.push_back(series_of(p, *v.result, "phi", 0.0, t_end, v.label, 2000));
      xr.series.push_back(series_of(p, *v.result, "x_r", 0.0, t_end, v.label, 2000));
    }
    f.panels = {phi, xr};
    // The variants differ most in the first cycle, which the whole series squeezes into a few
    // points: a second row shows it at full resolution, each variant's return to battery marked.
    double w = 0.0;
    for (const auto& v : in.variants)
      if (v.group == group && v.result) w = std::max(w, cycle_window(*v.result, t_end));
    const bool zoom = w > 0.0 && w < 0.5 * t_end;
    if (zoom) {
      plot::XYPanel zphi = time_panel("phi, first cycle", "phi", 0.0, w),
                    zs = time_panel("s, first cycle", "s", 0.0, w);
      for (const auto& v : in.variants) {
        if (v.group != group || !v.result) continue;
        model::Params p = c.params;
        p.P_max = v.P_max;
        p.k = v.k;
        zphi.series.push_back(series_of(p, *v.result, "phi", 0.0, w, v.label));
        zs.series.push_back(series_of(p, *v.result, "s", 0.0, w, v.label));
        if (const auto* b = first_event(*v.result, model::EventType::battery); b && b->t <= w)
          zs.markers.push_back({b->t, v.label + ": " + format_display(b->t, Dim::Time, 3) + " " + unit_of(Dim::Time)});
      }
      f.panels.push_back(zphi);
      f.panels.push_back(zs);
    }
    const bool breech = std::string(group) == "breech force";
    const std::string zoom_note =
        zoom ? " Below, the first cycle (" + format_display(w, Dim::Time, 3) + " " + unit_of(Dim::Time) +
                   ") at full resolution; the lines on s mark each variant's return to battery."
             : "";
    s.blocks.push_back(make_figure(breech ? "study_breech" : "study_spring",
                                   "Figure " + std::to_string(fig++) + ". Varying the " + group,
                                   (breech ? "Peak breech force P_max scaled; the paper's Fig. 9."
                                           : "Recoil spring rate k varied; the paper's Fig. 10.") +
                                       zoom_note,
                                   f, zoom ? 0.84 : 0.42));
  }
  Table t;
  t.caption = "Metrics per variant";
  t.header = {
      "variant",    "P_max (N)", "k (N/m)", "peak climb (deg)", "peak x_r (mm)", "F_h max (N)", "back in battery (ms)",
      "drift (mm)", "status"};
  t.widths = {1.6, 0.9, 0.8, 0.9, 0.9, 0.9, 1.0, 0.8, 1.6};
  for (const auto& v : in.variants) {
    if (!v.result) {
      t.rows.push_back({text_cell(v.label),
                        num_cell(format_display(v.P_max, Dim::Force)),
                        num_cell(format_display(v.k, Dim::Stiffness)),
                        num_cell("-"),
                        num_cell("-"),
                        num_cell("-"),
                        num_cell("-"),
                        num_cell("-"),
                        {v.failure, Tone::Fail}});
      continue;
    }
    const auto& m = v.metrics;
    t.rows.push_back({text_cell(v.label),
                      num_cell(format_display(v.P_max, Dim::Force)),
                      num_cell(format_display(v.k, Dim::Stiffness)),
                      num_cell(format_display(m.run.phi_max, Dim::Angle)),
                      num_cell(format_display(m.run.x_r_max, Dim::Length)),
                      num_cell(format_display(m.run.F_h_max, Dim::Force)),
                      num_cell(format_display(m.run.t_battery, Dim::Time)),
                      num_cell(format_display(m.drift, Dim::Length)),
                      {"ok", Tone::Pass}});
  }
  s.blocks.push_back(t);
  return s;
}

// --- 8. Verification ---------------------------------------------------------------------

// The energy balance over the first cycle: the flows and the residual.
Figure energy_figure(const sim::Result& r, double w) {
  const double e0 = r.ledger.front().ledger.kinetic + r.ledger.front().ledger.potential;
  plot::Figure f;
  f.columns = 2;
  plot::XYPanel flows = time_panel("energy flows", "E", Dim::Energy, 0.0, w);
  plot::XYPanel res = time_panel("balance residual", "residual", Dim::Energy, 0.0, w);
  plot::Series work{"work in (P_s + Q)", {}, {}}, diss{"dissipated + lock-up", {}, {}},
      mech{"T + V - (T + V)0", {}, {}}, resid{"residual", {}, {}};
  for (const auto& pt : r.ledger) {
    if (pt.t > w) break;
    const auto& l = pt.ledger;
    work.x.push_back(pt.t);
    work.y.push_back(l.work_breech + l.work_bore + l.work_extra);
    diss.x.push_back(pt.t);
    diss.y.push_back(l.dissipated());
    mech.x.push_back(pt.t);
    mech.y.push_back(l.kinetic + l.potential - e0);
    resid.x.push_back(pt.t);
    resid.y.push_back(pt.residual);
  }
  flows.series = {work, diss, mech};
  res.series = {resid};
  f.panels = {flows, res};
  f.shared_legend = false;
  return make_figure("energy", "Figure 7. Energy balance",
                     "Work done by the breech force and bore resistance against the energy stored (T + V) "
                     "and dissipated (hand and slide dampers, lock-up impact); the residual is the "
                     "integration error of the balance.",
                     f, 0.4);
}

Section verification_section(const Inputs& in) {
  const auto& c = *in.config;
  const auto& r = *in.main;
  const auto& m = in.main_metrics->run;
  Section s{"verification", "Verification", {}};

  // Energy balance.
  const auto& L = r.ledger.back().ledger;
  double worst = 0;
  for (const auto& pt : r.ledger) worst = std::max(worst, std::abs(pt.residual));
  s.blocks.push_back(energy_figure(r, cycle_window(r, run_end(c))));
  Table et;
  et.caption = "Energy ledger over the run (J)";
  et.header = {"item", "energy (J)"};
  const auto items = ledger_items(r);
  for (const auto& [label, v] : items) et.rows.push_back({text_cell(label), num_cell(format_number(v, 5))});
  et.rows.push_back({text_cell("largest residual / work of P_s"),
                     num_cell(format_number(worst / std::max(1e-300, L.work_breech), 3))});
  s.blocks.push_back(et);

  Table sv;
  sv.caption = "Solver";
  sv.header = {"item", "value"};
  sv.rows = {{text_cell("method"), text_cell("Dormand-Prince 5(4), Boost.Odeint, dense output, events by toms748")},
             {text_cell("relative tolerance rtol"), num_cell(format_number(r.stats.rtol, 3))},
             {text_cell("absolute tolerance atol (fraction of each coordinate's scale)"),
              num_cell(format_number(r.stats.atol, 3))},
             {text_cell("accepted steps"), num_cell(std::to_string(r.stats.steps))},
             {text_cell("rejected steps"), num_cell(std::to_string(r.stats.rejected))},
             {text_cell("right-hand-side evaluations"), num_cell(std::to_string(r.stats.rhs_evaluations))},
             {text_cell("wall time of the run (ms)"), num_cell(format_number(r.stats.wall_time_s * 1e3, 3))}};
  s.blocks.push_back(sv);

  // The paper's findings (its section 8), checked with this run's numbers.
  Table ft;
  ft.caption = "The paper's findings (sec. 8) checked with this configuration";
  ft.header = {"finding", "measured", "verdict"};
  ft.widths = {3.0, 3.6, 1.0};
  const bool f1 = std::abs(m.x_r_exit) < 0.02 * m.x_r_max && std::abs(m.phi_exit) < 0.05 * m.phi_max;
  ft.rows.push_back(
      {text_cell("At bullet exit the pistol displacements are negligible."),
       text_cell("x_r " + format_display(m.x_r_exit, Dim::Length) + " mm of a peak " +
                 format_display(m.x_r_max, Dim::Length) + " mm; phi " + format_display(m.phi_exit, Dim::Angle) +
                 " deg of a peak " + format_display(m.phi_max, Dim::Angle) + " deg (limits: 2 % and 5 %)"),
       verdict(f1)});
  const auto& sr = *in.series;
  const auto& sm = *in.series_metrics;
  double worst_phi = 0;
  for (size_t k = 1; k < sr.shots.size(); ++k)
    worst_phi = std::max(worst_phi, std::abs(sr.shots[k].before[0] - sr.initial[0]));
  const bool f2 = sr.shots.size() > 1 && worst_phi < 0.05 * sm.run.phi_max;
  ft.rows.push_back({text_cell("A break of " + format_display(c.study.interval, Dim::Time) +
                               " ms almost completely damps out the angular motion."),
                     text_cell("largest phi left before a shot: " + format_display(worst_phi, Dim::Angle) + " deg, " +
                               format_number(100 * worst_phi / std::max(1e-300, sm.run.phi_max), 2) +
                               " % of the peak climb (limit 5 %)"),
                     verdict(f2)});
  bool grows = sm.x_r_before_shot.size() > 1;
  for (size_t k = 1; k < sm.x_r_before_shot.size(); ++k) grows &= sm.x_r_before_shot[k] > sm.x_r_before_shot[k - 1];
  std::string before;
  for (size_t k = 0; k < sm.x_r_before_shot.size(); ++k)
    before += (k ? ", " : "") + format_display(sm.x_r_before_shot[k], Dim::Length);
  ft.rows.push_back({text_cell("The longitudinal displacements accumulate over a series."),
                     text_cell("x_r before each shot: " + before + " mm"), verdict(grows)});
  const Variant *lo = nullptr, *hi = nullptr;
  for (const auto& v : in.variants)
    if (v.group == "breech force" && v.result) {
      if (!lo || v.P_max < lo->P_max) lo = &v;
      if (!hi || v.P_max > hi->P_max) hi = &v;
    }
  if (lo && hi && hi->P_max > lo->P_max) {
    const double el = std::log(hi->metrics.run.phi_max / lo->metrics.run.phi_max) / std::log(hi->P_max / lo->P_max);
    const double ex = std::log(hi->metrics.run.x_r_max / lo->metrics.run.x_r_max) / std::log(hi->P_max / lo->P_max);
    ft.rows.push_back({text_cell("The breech force has a strong influence on the displacements."),
                       text_cell("elasticity of peak climb to P_max: " + format_number(el, 3) +
                                 ", of peak x_r: " + format_number(ex, 3) + " (strong: above 0.5)"),
                       verdict(el > 0.5 && ex > 0.5)});
  }
  if (const auto* lock = first_event(r, model::EventType::battery)) {
    const auto& x = lock->x;
    const double v_slide =
        x[5] + x[7] * std::cos(x[0]) - (c.params.b + x[3]) * std::sin(x[0]) * x[4] + c.params.a * std::cos(x[0]) * x[4];
    const double v_rel = std::abs(x[7]);
    const bool f5 = std::abs(v_slide) < 0.5 * v_rel;
    ft.rows.push_back(
        {text_cell("The receiver hits an almost motionless slide at the end of the cycle."),
         text_cell("at lock-up: slide speed " + format_number(std::abs(v_slide), 3) + " m/s in the inertial frame, " +
                   "closing speed " + format_number(v_rel, 3) + " m/s (limit: half)"),
         verdict(f5)});
  }
  s.blocks.push_back(ft);
  return s;
}

}  // namespace

void write_figure_pngs(const ReportModel& m, const std::string& report_dir) {
  for (const auto& s : m.sections)
    for (const auto& b : s.blocks)
      if (const auto* f = std::get_if<Figure>(&b))
        plot::write_png(f->spec, report_dir + "/" + f->png, kFigureWidthPx,
                        static_cast<int>(kFigureWidthPx * f->aspect), kFigureScale);
}

ReportModel build_report(const Inputs& in) {
  const auto& c = *in.config;
  ReportModel m;
  m.name = c.name;
  m.title = c.title;
  m.title_block = {{"configuration", c.name},
                   {"title", c.title},
                   {"source", c.source_path.empty() ? "embedded default (reports/p64.toml)" : c.source_path},
                   {"configuration hash", in.config_hash},
                   {"program", "recoil " + in.version},
                   {"date", in.date},
                   {"command", in.command}};
  for (const auto& set : c.sets) m.title_block.push_back({"override", "--set " + set});
  m.downloads = {
      {"report.pdf", "PDF report"}, {"summary.json", "summary.json"}, {"timeseries.csv", "time series (CSV)"}};

  Section intro{"about", "About this report", {}};
  intro.blocks.push_back(Paragraph{
      "Simulated recoil of a semi-automatic pistol with the 4-DOF planar model of \"Modeling and numerical "
      "simulation of semi-automatic pistol dynamics\" (receiver x_r, y_r, phi; slide s; the hand as Kelvin-Voigt "
      "elements; slide impacts as stiff rheological elements; the slide locking after counter-recoil), with the "
      "paper's b3 misprint corrected and a recoil-spring preload F_0 (F_0 = 0 is the paper's model). Signs: x "
      "points rearward (the direction of recoil), y up, phi > 0 is muzzle up (climb), s > 0 is slide travel "
      "rearward from battery. The default parameters are estimates for the P-64 (see the origin column of "
      "the configuration table), not measurements."});
  if (c.params.action == model::Action::ShortRecoil)
    intro.blocks.push_back(Paragraph{
        "This configuration is a locked-breech, short-recoil pistol (pistol.action = \"short_recoil\"): the model "
        "gains a fifth coordinate, the barrel's travel s_b relative to the receiver, with its tilt theta_b(s_b) "
        "from the cam profile, and the constraint states battery, coupled, unlocked and parked with their events "
        "and impact maps (docs/model.md, \"The locked breech\"). With a massless barrel and no cam it reduces to "
        "the paper's blowback model. The action section shows the barrel."});
  if (in.assessment && in.assessment->status == results::Status::FailedRun)
    m.sections.push_back(failure_section(*in.assessment));
  m.sections.push_back(intro);
  m.sections.push_back(summary_section(in));
  m.sections.push_back(config_section(in));
  m.sections.push_back(time_section(in));
  if (auto action = action_section(in)) m.sections.push_back(std::move(*action));  // short recoil only
  if (!in.animation.frames.empty()) m.sections.push_back(animation_section(in));   // report.frames = 0: none
  m.sections.push_back(series_section(in));
  m.sections.push_back(study_section(in));
  m.sections.push_back(verification_section(in));
  number_sections(m);
  return m;
}

std::vector<std::pair<std::string, double>> ledger_items(const sim::Result& r) {
  const auto& L = r.ledger.back().ledger;
  double worst = 0;
  for (const auto& pt : r.ledger) worst = std::max(worst, std::abs(pt.residual));
  return {
      {"work of the breech force P_s", L.work_breech},
      {"work of the bore resistance Q", L.work_bore},
      {"dissipated by the hand, horizontal", L.diss_hand_x},
      {"dissipated by the hand, vertical", L.diss_hand_y},
      {"dissipated by the hand, angular", L.diss_hand_phi},
      {"dissipated by the backstop element", L.diss_backstop},
      {"dissipated by the front-zone damper", L.diss_front},
      {"lost in the lock-up impacts", L.loss_lock},
      {"kinetic energy at the end", L.kinetic},
      {"change of potential energy", L.potential - r.ledger.front().ledger.potential},
      {"largest balance residual", worst},
  };
}

plot::Series thinned_series(const sim::Result& r, double t0, double t1, const std::string& label,
                            const std::function<double(size_t)>& value, size_t n) {
  plot::Series s;
  s.label = label;
  size_t count = 0;
  for (const auto& smp : r.samples) count += smp.t >= t0 && smp.t <= t1;
  const size_t stride = std::max<size_t>(1, count / n);
  size_t k = 0;
  for (size_t i = 0; i < r.samples.size(); ++i) {
    if (r.samples[i].t < t0 || r.samples[i].t > t1 || k++ % stride) continue;
    s.x.push_back(r.samples[i].t);
    s.y.push_back(value(i));
  }
  return s;
}

plot::Series channel_series(const model::Params& p, const sim::Result& r, const std::string& ch, double t0, double t1,
                            const std::string& label, size_t n) {
  return series_of(p, r, ch, t0, t1, label, n);
}

plot::XYPanel channel_panel(const std::string& title, const std::string& ch, double t0, double t1) {
  return time_panel(title, ch, t0, t1);
}

plot::XYPanel quantity_panel(const std::string& title, const std::string& label, Dim dim, double t0, double t1) {
  return time_panel(title, label, dim, t0, t1);
}

const sim::Event* first_event_of(const sim::Result& r, model::EventType type, int shot) {
  return first_event(r, type, shot);
}

std::optional<double> design_limit(const config::Config& c, const std::string& metric) { return limit_of(c, metric); }

double first_cycle_window(const sim::Result& r, double t_end) { return cycle_window(r, t_end); }

void number_sections(ReportModel& m) {
  for (size_t i = 0; i < m.sections.size(); ++i)
    m.sections[i].title = std::to_string(i + 1) + ". " + m.sections[i].title;
}

Table metrics_table(const results::Metrics& m, const results::Assessment* a) {
  Table t;
  t.header = {"metric", "meaning", "value", "unit", "limit", "status"};
  t.widths = {1.2, 3.6, 1.0, 0.7, 0.9, 0.9};
  const bool failed = a && a->status == results::Status::FailedRun;
  for (const auto& info : results::metric_table()) {
    const auto v = results::metric_value(m, info.name);
    const results::LimitCheck* check = nullptr;
    if (a)
      for (const auto& c : a->limits)
        if (c.metric == info.name) check = &c;
    Cell status = {"", Tone::Muted};
    if (check && failed)
      status = {"failed run", Tone::Fail};
    else if (check && !check->value)
      status = {"fail (no value)", Tone::Fail};
    else if (check)
      status = verdict(check->pass, "pass", "fail");
    std::string limit = "-";
    if (check)
      limit = std::string(check->kind == results::LimitKind::Max ? "" : ">= ") + format_display(check->limit, info.dim);
    t.rows.push_back({text_cell(std::string(info.name)), text_cell(std::string(info.meaning)),
                      num_cell(format_display(v, info.dim)), text_cell(unit_of(info.dim)), num_cell(limit), status});
  }
  return t;
}

Section failure_section(const results::Assessment& a) {
  Section s{"failure", "The run failed", {}};
  std::string when;
  if (a.t_failure)
    when = " It stopped at t = " + format_display(*a.t_failure, Dim::Time, 6) + " " + unit_of(Dim::Time) + ".";
  s.blocks.push_back(Paragraph{"FAILED RUN: " + a.error + "." + when +
                                   " Every figure below shows the trajectory up to the failure; summary.json says "
                                   "status failed_run with this error.",
                               true});
  if (a.t_failure) {
    const auto& x = a.x_failure;
    Table t;
    t.caption = "State where the run stopped";
    t.header = {"quantity", "value", "unit"};
    const std::tuple<const char*, double, Dim> rows[] = {{"t", *a.t_failure, Dim::Time},
                                                         {"slide travel s", x[3], Dim::Length},
                                                         {"slide speed s'", x[7], Dim::Velocity},
                                                         {"climb phi", x[0], Dim::Angle},
                                                         {"receiver x_r", x[1], Dim::Length},
                                                         {"receiver y_r", x[2], Dim::Length},
                                                         {"receiver speed x_r'", x[5], Dim::Velocity}};
    for (const auto& [label, v, d] : rows)
      t.rows.push_back({text_cell(label), num_cell(format_display(v, d, 5)), text_cell(unit_of(d))});
    s.blocks.push_back(t);
  }
  return s;
}

std::vector<Variant> plan_study(const config::Config& c) {
  std::vector<Variant> out;
  for (double f : c.study.P_max_scale)
    out.push_back(
        {"breech force", "P_max x" + format_number(f, 3), c.params.P_max * f, c.params.k, std::nullopt, {}, ""});
  for (double k : c.study.k_values)
    out.push_back({"recoil spring",
                   "k = " + format_display(k, Dim::Stiffness, 4) + " " + unit_of(Dim::Stiffness),
                   c.params.P_max,
                   k,
                   std::nullopt,
                   {},
                   ""});
  return out;
}

}  // namespace recoil::report
