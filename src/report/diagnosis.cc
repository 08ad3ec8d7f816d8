#include "report/diagnosis.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <numbers>
#include <optional>

#include "config/measurement.h"
#include "config/schema.h"
#include "model/channels.h"
#include "model/effect_library.h"
#include "report/figures.h"
#include "report/format.h"
#include "results/phases.h"

namespace recoil::report {
namespace {

using units::Dim;
using Interval = std::pair<double, double>;

Cell muted(const std::string& s) { return {s, Tone::Muted}; }

// A number with a fixed count of decimals ("84.3"); "-" when not finite.
std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s.find_first_not_of("-0.") == std::string::npos && s[0] == '-') s.erase(0, 1);
  return s;
}

std::string percent(double fraction, int decimals = 0) { return fixed(100 * fraction, decimals) + " %"; }

// A gap (excess RMS in noise units) for tables: three significant digits.
std::string gap_text(double g) { return format_number(g, 3); }

// "22.4–34" for a positive range, "-5 to 3" when a sign makes the dash ambiguous; with more
// digits where a narrow interval would print its ends alike ("33.77–33.80", not "33.8–33.8").
// One-sided where the data bound only one end (the other infinite: "< 34", "> 22"), "not
// bounded" where they bound neither.
std::string range_text(const Interval& ci, Dim d, int sig = 3) {
  const bool has_lo = std::isfinite(ci.first), has_hi = std::isfinite(ci.second);
  if (!has_lo && !has_hi) return "not bounded";
  if (!has_lo) return "< " + format_display(ci.second, d, sig);
  if (!has_hi) return "> " + format_display(ci.first, d, sig);
  std::string lo = format_display(ci.first, d, sig), hi = format_display(ci.second, d, sig);
  for (int more = sig + 1; lo == hi && ci.first != ci.second && more <= 8; ++more)
    lo = format_display(ci.first, d, more), hi = format_display(ci.second, d, more);
  return ci.first >= 0 && ci.second >= 0 ? lo + "\u2013" + hi : lo + " to " + hi;
}

// `sig` significant digits, but never an exponent for a large number ("1536", not "1.5e+03").
std::string compact(double v, int sig) {
  return std::abs(v) >= std::pow(10.0, sig) ? fixed(v, 0) : format_number(v, sig);
}

// A z-score or a ratio: one decimal, none from 100 on.
std::string z_text(double z) { return fixed(z, std::abs(z) >= 100 ? 0 : 1); }

std::string capitalised(std::string s) {
  if (!s.empty() && s[0] >= 'a' && s[0] <= 'z') s[0] = static_cast<char>(s[0] - 'a' + 'A');
  return s;
}

// "F_fd = 28.1 N (22.4–34)": a value in display units, with its 95 % interval when bounded.
std::string param_text(const std::string& name, double v, const std::optional<Interval>& ci, Dim d) {
  const std::string unit = d == Dim::None ? "" : " " + unit_of(d);
  std::string s = name + " = " + format_display(v, d, 3) + unit;
  if (ci) s += " (" + range_text(*ci, d) + ")";
  return s;
}

std::optional<Interval> find_ci(const std::map<std::string, Interval>& ci, const std::string& name) {
  const auto it = ci.find(name);
  return it == ci.end() ? std::nullopt : std::optional<Interval>(it->second);
}

std::string params_text(const analysis::CandidateFit& c);

// A cause's parameters (the verdict's), in the display units of its kind.
std::string params_text(const analysis::CauseId& cause, const std::map<std::string, double>& params,
                        const std::map<std::string, Interval>& ci) {
  analysis::CandidateFit c;
  c.cause = cause;
  c.params = params;
  c.ci95 = ci;
  return params_text(c);
}

std::string params_text(const analysis::CandidateFit& c) {
  std::string out;
  for (const auto& [name, v] : c.params)
    out += (out.empty() ? "" : "; ") + param_text(name, v, find_ci(c.ci95, name), candidate_param_dim(c, name));
  return out.empty() ? "-" : out;
}

std::string joined(const std::vector<std::string>& v, const std::string& sep = ", ") {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

// "constant force on s in counter recoil"
std::string control_words(const analysis::ControlWindow& w) {
  return "constant " + std::string(w.coordinate == model::Coordinate::phi ? "torque" : "force") + " on " +
         std::string(model::name(w.coordinate)) + " in " + results::phase_label(w.phase);
}

std::string control_words(const analysis::CandidateFit& c) {
  return c.cause.window ? control_words(*c.cause.window) : std::string("constant force");
}

Dim force_dim(model::Coordinate coordinate) { return coordinate == model::Coordinate::phi ? Dim::Torque : Dim::Force; }

std::string channel_title(const std::string& c) { return model::channel_title(c); }

Dim channel_dim(const std::string& c) {
  const auto ch = model::find_channel(c);
  return ch ? ch->row->dim : Dim::None;
}

Dim feature_dim(const std::string& dim) {
  if (dim == "length") return Dim::Length;
  if (dim == "time") return Dim::Time;
  if (dim == "angle") return Dim::Angle;
  return Dim::None;
}

// Every k-th point, so that a long record stays legible (markers) and light (lines).
std::vector<double> thin(const std::vector<double>& v, size_t most) {
  const size_t k = std::max<size_t>(1, (v.size() + most - 1) / most);
  std::vector<double> out;
  for (size_t i = 0; i < v.size(); i += k) out.push_back(v[i]);
  return out;
}

// Phase spans of the first shot as plot spans, clipped to [0, t1].
std::vector<plot::Span> spans_of(const analysis::Diagnosis& d, double t1) {
  std::vector<plot::Span> out;
  for (const auto& span : d.phase_spans)
    if (span.t0 < t1) out.push_back({span.t0, std::min(span.t1, t1), results::phase_label(span.phase), -1});
  return out;
}

// The first shot's cycle: from the shot to well after the return to battery (as the
// engineering report's time histories).
double cycle_window(const analysis::Diagnosis& d) {
  double battery = 0;
  for (const auto& span : d.phase_spans)
    if (span.phase == model::Phase::battery || span.phase == model::Phase::counter_recoil)
      battery = std::max(battery, span.t1);
  return std::max(0.03, 1.6 * battery);
}

// The best model of the overlays: the attributed effect, else the top refitted candidate.
const analysis::CandidateFit* best_candidate(const analysis::Diagnosis& d) {
  if (d.verdict.cause)
    for (const auto& c : d.candidates)
      if (c.cause == *d.verdict.cause) return &c;
  for (const auto& c : d.candidates)
    if (c.refitted) return &c;
  return nullptr;
}

bool in_sample(const analysis::Diagnosis& d) { return d.scoring.rfind("holdout", 0) != 0; }

std::string scoring_words(const analysis::Diagnosis& d) {
  return in_sample(d) ? "the fitting files themselves (no held-out files were given, so the scores are in-sample "
                        "and flatter every candidate)"
                      : "the held-out files, which no fit has seen";
}

// --- 1. Verdict ----------------------------------------------------------------------------

// The gap at each stage, the numbers behind the verdict.
Table gap_table(const analysis::Diagnosis& d) {
  Table g;
  g.caption = "The gap at each stage (excess RMS in noise units; 0 = at the noise level)";
  g.header = {"model", "scored on", "gap", "shrink vs. recalibrated"};
  g.widths = {3.0, 1.6, 0.8, 1.3};
  const std::string scoring = in_sample(d) ? "fitting files, as scored" : "held-out files";
  g.rows.push_back({text_cell("nominal model, before calibration"), text_cell("fitting files"),
                    num_cell(gap_text(d.start_gap)), muted("")});
  g.rows.push_back({text_cell("nominal model, recalibrated"), text_cell("fitting files"),
                    num_cell(gap_text(d.recalibrated_gap)), muted("")});
  g.rows.push_back({text_cell("nominal model, before calibration"), text_cell(scoring),
                    num_cell(gap_text(d.nominal_heldout_gap)), muted("")});
  g.rows.push_back({text_cell("nominal model, recalibrated (the reference)"), text_cell(scoring),
                    num_cell(gap_text(d.recalibrated_heldout_gap)), num_cell("0 %")});
  if (d.joint.tried) {  // step 3b: the nominal model fitted on both sets together
    const std::string verdict = d.joint.explains ? " (explains both: no gap)" : " (does not explain both)";
    g.rows.push_back({text_cell("nominal model, fitted on both sets together" + verdict), text_cell("fitting files"),
                      num_cell(gap_text(d.joint.fit_gap)), muted("")});
    g.rows.push_back({text_cell("nominal model, fitted on both sets together"), text_cell(scoring),
                      num_cell(gap_text(d.joint.heldout_gap)), muted("")});
  }
  const auto* b = best_candidate(d);
  if (b)
    g.rows.push_back({text_cell("with the best candidate, " + candidate_label(b->cause)), text_cell(scoring),
                      num_cell(gap_text(b->heldout_gap)), num_cell(percent(b->heldout_shrink, 1))});
  if (b && d.second && d.recalibrated_heldout_gap > 0.0)
    g.rows.push_back(
        {text_cell("with both causes, " + candidate_label(b->cause) + " and " + candidate_label(d.second->cause)),
         text_cell(scoring), num_cell(gap_text(d.second->heldout_gap)),
         num_cell(percent(1.0 - d.second->heldout_gap / d.recalibrated_heldout_gap, 1))});
  if (d.control.refitted)
    g.rows.push_back({text_cell("with the generic control (" + control_words(d.control) + ")"), text_cell(scoring),
                      num_cell(gap_text(d.control.heldout_gap)), num_cell(percent(d.control.heldout_shrink, 1))});
  return g;
}

Section verdict_section(const analysis::Diagnosis& d, const DiagnosisInfo& info) {
  const auto& v = d.verdict;
  const std::string status = analysis::to_string(v.status);
  const bool no_gap = v.status == analysis::VerdictStatus::NoGap;
  const std::string where = verdict_where(v);
  Section s{"verdict", "1. Verdict", {}};
  s.blocks.push_back(Paragraph{verdict_sentence(d), true});
  if (d.budget.stopped) s.blocks.push_back(Paragraph{budget_sentence(d), true});
  s.blocks.push_back(Paragraph{
      "The diagnosis compares the simulated recoil with measured records, first with the nominal model after "
      "calibrating its own parameters, then with each unmodelled effect of the candidate library added. \"Gap\" "
      "below is the excess RMS residual in noise units, g = sqrt(max(0, mean(r^2) - 1)) with r = (model - data) / "
      "noise: g = 0 means the model explains the data down to the measurement noise, g = 1 a systematic error as "
      "large as the noise. The held-out shrink is 1 - g(with the effect) / g(recalibrated nominal model), scored on " +
      scoring_words(d) + "."});

  Table t;
  t.caption = "The verdict";
  t.header = {"item", "value"};
  t.widths = {1.3, 4.0};
  t.rows.push_back(
      {text_cell("status"),
       {status + ": " + status_meaning(v.status),
        (v.status == analysis::VerdictStatus::Attributed || no_gap) && !d.budget.stopped ? Tone::Pass : Tone::Plain}});
  if (d.budget.stopped)
    t.rows.push_back(
        {text_cell("time budget"),
         {"spent after " + format_number(d.budget.stopped_after_s, 3) + " s of " + format_number(d.budget.limit_s, 3) +
              " s: " + std::to_string(d.budget.not_tried.size()) + " step(s) not tried, the verdict is provisional",
          Tone::Fail}});
  // With no gap there is no place of a gap, only the largest cell of what is left (noise).
  t.rows.push_back({text_cell(no_gap ? "largest remaining residual" : "where the gap lies"),
                    text_cell(where.empty() ? "-" : where + (no_gap ? " (at the noise level)" : ""))});
  // "feed resistance (feed_resistance)"
  const auto named = [](const analysis::CauseId& c) { return candidate_label(c) + " (" + to_string(c) + ")"; };
  t.rows.push_back({text_cell("effect"), text_cell(v.cause ? named(*v.cause) : "none")});
  if (v.cause)
    t.rows.push_back({text_cell("its parameters (95 % interval)"), text_cell(params_text(*v.cause, v.params, v.ci95))});
  t.rows.push_back({text_cell("held-out shrink"), text_cell(v.heldout_shrink ? percent(*v.heldout_shrink, 1) : "-")});
  // A compound gap: the second cause, fitted jointly with the first, and the look-alikes of each.
  const auto labels = [&](const std::vector<analysis::CauseId>& names) {
    std::vector<std::string> out;
    for (const auto& n : names) out.push_back(named(n));
    return joined(out);
  };
  if (v.effects.size() > 1) {
    const auto& c2 = v.effects[1];
    t.rows.push_back({text_cell("second cause"), text_cell(named(c2.cause))});
    t.rows.push_back(
        {text_cell("its parameters, fitted jointly (95 %)"), text_cell(params_text(c2.cause, c2.params, c2.ci95))});
    t.rows.push_back(
        {text_cell("what it removes of the gap the first leaves"), text_cell(percent(c2.heldout_shrink, 1))});
    if (!v.first_alternatives.empty())
      t.rows.push_back({text_cell("look-alikes of the first"), text_cell(labels(v.first_alternatives))});
    if (!v.second_alternatives.empty())
      t.rows.push_back({text_cell("look-alikes of the second"), text_cell(labels(v.second_alternatives))});
  }
  if (!v.alternatives.empty())
    t.rows.push_back({text_cell("alternatives within the scatter"), text_cell(labels(v.alternatives))});
  if (v.separate)
    t.rows.push_back({text_cell("experiment that would separate them"),
                      text_cell(separating_experiment(v.separate->first, v.separate->second))});
  t.rows.push_back({text_cell("scored on"),
                    text_cell(d.scoring + ": " + (d.scoring_files.empty() ? "-" : joined(d.scoring_files)))});
  s.blocks.push_back(t);

  s.blocks.push_back(gap_table(d));

  const auto& th = info.thresholds;
  s.blocks.push_back(Paragraph{
      "How the status is decided: \"no_gap\" when the recalibrated nominal model's gap is below " +
      format_number(th.no_gap, 3) +
      " (or within four standard deviations of pure noise) on the fitting and the "
      "scoring files and no channel x phase cell has z above " +
      format_number(th.no_gap_z, 3) +
      ", or, where only the held-out files keep a gap, when one set of the calibration parameters fitted on both "
      "sets together explains both by the same rule (the joint check: the held-out gap was then the fit's own "
      "parameter uncertainty); \"attributed\" when the best candidate shrinks the held-out gap by at least " +
      percent(th.attributed_shrink) +
      ", beats the generic control (a constant force on the coordinate and phase "
      "the reconstructed force points to) by " +
      percent(th.control_margin) +
      " of shrink unless that window lies inside the candidate's own signature (then the "
      "control is the effect's generic form, not a rival), and no other candidate comes within " +
      percent(th.ambiguous_margin) +
      " or fits the fitting files better while explaining part of the held-out gap "
      "(else \"ambiguous\"); \"partial\" when it removes part of the gap; \"not_explained\" when the best shrink is "
      "below " +
      percent(th.partial_shrink) + " or a control outside its signature does as well."});
  return s;
}

// --- 2. Data and method ------------------------------------------------------------------

Section data_section(const analysis::Diagnosis& d, const DiagnosisInfo& info) {
  Section s{"data", "2. Data and method", {}};
  s.blocks.push_back(Paragraph{
      "Steps: (1) align each record with the simulation by a small time offset (a nuisance parameter); (2) "
      "calibrate the nominal model's contact and hand coefficients on all fitting files jointly; (3) localise the "
      "remaining residual by channel and phase of the firing cycle, and compare scalar features; (4) reconstruct "
      "the missing generalized force as a constant extra force per coordinate and phase, by a linear fit on the "
      "model's sensitivities (no derivative of the data is taken); (5) screen every library effect, its own "
      "parameters fitted on top of the recalibrated model; (6) refit each candidate together with the calibration "
      "parameters, and a generic control the same way, and score them on " +
      scoring_words(d) + "; (7) decide, abstaining when the evidence does not single out one effect."});

  Table t;
  t.caption = "Measurement files (each is one experiment: the configuration with the file's '# set:' lines)";
  t.header = {"file",
              "role",
              "channels",
              "samples",
              "span (ms)",
              "shots",
              "set in the file",
              "RMS after fit",
              "time offset (ms)"};
  t.widths = {1.6, 0.8, 1.3, 0.9, 0.8, 0.5, 1.5, 1.0, 1.0};
  auto fit_of = [&](const std::string& name) -> const analysis::FileFit* {
    for (const auto& f : d.calibration.files)
      if (f.name == name) return &f;
    return nullptr;
  };
  for (const auto& f : info.files) {
    const auto* ff = f.held_out ? nullptr : fit_of(f.name);
    t.rows.push_back({text_cell(f.name), text_cell(f.held_out ? "held out" : "fitting"), text_cell(joined(f.channels)),
                      num_cell(std::to_string(f.samples)), num_cell(format_display(f.t1 - f.t0, Dim::Time)),
                      num_cell(std::to_string(f.shots)), f.sets.empty() ? muted("-") : text_cell(joined(f.sets, "; ")),
                      ff ? num_cell(format_number(ff->nrmse, 3)) : num_cell("-"),
                      ff ? num_cell(format_display(ff->time_offset, Dim::Time, 3)) : muted("refitted per model")});
  }
  if (info.files.empty())
    for (const auto& f : d.calibration.files)
      t.rows.push_back({text_cell(f.name), text_cell("fitting"), muted("-"), muted("-"), muted("-"),
                        num_cell(std::to_string(f.shots)), muted("-"), num_cell(format_number(f.nrmse, 3)),
                        num_cell(format_display(f.time_offset, Dim::Time, 3))});
  s.blocks.push_back(t);

  // Noise levels: what "noise units" means per file and channel.
  Table n;
  n.caption = "Noise level of each channel (the unit of every residual in this report)";
  n.header = {"file", "channel", "noise sigma", "unit", "source"};
  n.widths = {2.4, 0.8, 1.0, 0.6, 2.6};
  for (const auto& f : d.calibration.files)
    for (const auto& c : f.channels) {
      const Dim dim = channel_dim(c.channel);
      n.rows.push_back({text_cell(f.name), text_cell(c.channel), num_cell(format_display(c.sigma, dim, 3)),
                        text_cell(unit_of(dim)),
                        c.sigma_given ? text_cell("the file's '# sigma." + c.channel + "' line")
                                      : muted("not given: 1 % of the channel's range")});
    }
  s.blocks.push_back(n);
  return s;
}

// --- 3. Gap map ----------------------------------------------------------------------------

std::vector<model::Phase> phases_present(const analysis::Diagnosis& d) {
  std::vector<model::Phase> out;
  for (const auto ph : model::all<model::Phase>()) {
    const bool any =
        std::any_of(d.gap_before.begin(), d.gap_before.end(), [&](const auto& c) { return c.phase == ph; }) ||
        std::any_of(d.gap_after.begin(), d.gap_after.end(), [&](const auto& c) { return c.phase == ph; });
    if (any) out.push_back(ph);
  }
  return out;
}

double largest_nrmse(const analysis::Diagnosis& d) {
  double hi = 1.0;
  for (const auto* cells : {&d.gap_before, &d.gap_after})
    for (const auto& c : *cells)
      if (c.n > 0 && std::isfinite(c.nrmse)) hi = std::max(hi, c.nrmse);
  return hi;
}

plot::HeatMapPanel gap_panel(const analysis::Diagnosis& d, const std::vector<analysis::GapCell>& cells,
                             const std::vector<model::Phase>& phases, const std::string& title, bool share) {
  std::vector<std::string> labels;
  for (const auto ph : phases) labels.push_back(results::phase_label(ph));
  // Colour from the noise level (1) up; before and after calibration on one scale.
  auto h = heat_map(title, d.channels, labels,
                    share ? HeatMapScale{plot::ColorScale::Sequential, 0.0, 100.0, 0}
                          : HeatMapScale{plot::ColorScale::Sequential, 1.0, std::max(1.5, largest_nrmse(d)), 2});
  for (const auto& c : cells)
    if (c.n > 0)
      set_cell(h, d.channels, model::names<model::Phase>(phases), c.channel, std::string(model::name(c.phase)),
               share ? 100 * c.share : c.nrmse);
  return h;
}

Section gap_section(const analysis::Diagnosis& d, int& fig) {
  Section s{"where", "3. Where the gap lies", {}};
  s.blocks.push_back(Paragraph{
      "The residual of each measured channel in each phase of the firing cycle (phases from the calibrated model's "
      "own events: breech = shot to bullet exit, free recoil = to backstop contact, backstop = in contact, counter "
      "recoil = to the front zone, battery = front zone to lock, recovery = locked until the next shot). Cells "
      "show the RMS residual in noise units (1 = the measurement noise): before calibration the nominal model's "
      "parameters may be off everywhere; after calibration what remains is what the nominal model cannot "
      "represent. The share is each cell's part of the excess sum of squares that remains."});
  Table t;
  t.caption = "Localisation: the cells with the largest share of the remaining gap";
  t.header = {"#", "channel", "phase", "share", "z", "RMS (noise units)", "samples", "beyond noise"};
  t.widths = {0.5, 0.8, 1.2, 0.8, 0.9, 1.2, 0.8, 0.9};
  int rank = 0;
  for (const auto& c : d.localization) {
    if (rank >= 12 || (rank >= 3 && c.share < 0.01)) break;
    ++rank;
    t.rows.push_back({num_cell(std::to_string(rank)), text_cell(c.channel), text_cell(results::phase_label(c.phase)),
                      num_cell(percent(c.share, 1)), num_cell(z_text(c.z)), num_cell(format_number(c.nrmse, 3)),
                      num_cell(std::to_string(c.n)), c.z > 3 ? Cell{"yes", Tone::Fail} : muted("no")});
  }
  if (t.rows.empty())
    t.rows.push_back(
        {muted("-"), muted("no cell has a gap"), muted(""), muted(""), muted(""), muted(""), muted(""), muted("")});
  s.blocks.push_back(t);
  s.blocks.push_back(Paragraph{
      "z = (sum r^2 - n) / sqrt(2 n) over the n residuals r of a cell (in noise units) is the excess over pure "
      "noise in standard deviations of that excess: z below about 3 is noise, a larger z marks a systematic "
      "error. Largest z after calibration: " +
      z_text(d.max_z) + "."});
  const auto phases = phases_present(d);
  plot::Figure f;
  f.columns = 1;
  f.panels.push_back(gap_panel(d, d.gap_before, phases, "Before calibration: RMS residual in noise units", false));
  f.panels.push_back(gap_panel(d, d.gap_after, phases, "After calibration: RMS residual in noise units", false));
  s.blocks.push_back(make_figure(
      "gap_map", "Figure " + std::to_string(fig++) + ". Gap map: channel x phase, before and after calibration",
      "Rows: measured channels; columns: phases of the firing cycle. A dash: no samples of that channel in that "
      "phase. Colours start at the noise level (RMS 1); before and after share one colour scale.",
      f, heat_map_aspect(d.channels.size(), 2)));
  plot::Figure share;
  share.panels.push_back(
      gap_panel(d, d.gap_after, phases, "After calibration: share of the remaining excess (%)", true));
  s.blocks.push_back(make_figure("gap_share",
                                 "Figure " + std::to_string(fig++) + ". Where the remaining gap lies: share per cell",
                                 "Each cell's part of the excess sum of squares left after calibration; the cells add "
                                 "up to 100 %.",
                                 share, heat_map_aspect(d.channels.size())));

  return s;
}

// --- 4. Features ---------------------------------------------------------------------------

Section feature_section(const analysis::Diagnosis& d) {
  Section s{"features", "4. Feature residuals", {}};
  s.blocks.push_back(Paragraph{
      "Scalar features measured the same way on the data and on the recalibrated nominal model. The resolution is "
      "what the data can tell apart (the channel's noise for a value, the sampling interval for a time); "
      "\"beyond\": the residual exceeds three resolutions."});
  Table t;
  t.header = {"feature", "file", "data", "model", "model - data", "unit", "resolution", "residual / resolution",
              "beyond"};
  t.widths = {1.9, 1.1, 0.8, 0.8, 0.9, 0.6, 1.2, 1.2, 0.9};
  for (const auto& f : d.features) {
    const Dim dim = feature_dim(f.dim);
    const double ratio = f.sigma > 0 ? f.residual / f.sigma : NAN;
    t.rows.push_back({text_cell(feature_label(f.name)), text_cell(f.file), num_cell(format_display(f.data, dim)),
                      num_cell(format_display(f.model, dim)), num_cell(format_display(f.residual, dim, 3)),
                      text_cell(unit_of(dim)), num_cell(format_display(f.sigma, dim, 2)), num_cell(z_text(ratio)),
                      std::abs(ratio) > 3 ? Cell{"yes", Tone::Fail} : muted("no")});
  }
  if (t.rows.empty())
    t.rows.push_back({muted("no feature could be measured"), muted(""), muted(""), muted(""), muted(""), muted(""),
                      muted(""), muted(""), muted("")});
  s.blocks.push_back(t);
  return s;
}

// --- 5. Reconstructed force ----------------------------------------------------------------

// Coordinates of the reconstructed force, in the order of d.forces.
std::vector<model::Coordinate> force_coordinates(const analysis::Diagnosis& d) {
  std::vector<model::Coordinate> out;
  for (const auto& fw : d.forces)
    if (std::find(out.begin(), out.end(), fw.coordinate) == out.end()) out.push_back(fw.coordinate);
  return out;
}

// Signed significance of the force per coordinate x phase: force / standard error.
plot::HeatMapPanel force_map(const analysis::Diagnosis& d, const std::vector<model::Coordinate>& coords) {
  std::vector<std::string> phases, labels;
  for (const auto ph : model::all<model::Phase>())
    if (std::any_of(d.forces.begin(), d.forces.end(), [&](const auto& f) { return f.phase == ph; }))
      phases.emplace_back(model::name(ph)), labels.push_back(results::phase_label(ph));
  const std::vector<std::string> rows = model::names<model::Coordinate>(coords);
  // Beyond ten standard errors the colour saturates; the cell prints the value.
  auto h = heat_map("Reconstructed force in standard errors (force / error; + along the coordinate)", rows, labels,
                    {plot::ColorScale::Diverging, -10.0, 10.0, 1});
  for (const auto& f : d.forces)
    if (f.se > 0)
      set_cell(h, rows, phases, std::string(model::name(f.coordinate)), std::string(model::name(f.phase)),
               f.force / f.se);
  return h;
}

// The step plot's y range: the forces (with their intervals) of the phases that last at least
// `share` of the window; a short phase's large force would otherwise flatten the rest.
std::optional<Interval> force_range(const analysis::Diagnosis& d, model::Coordinate c, double w, double share) {
  double lo = 0, hi = 0;
  bool any = false;
  for (const auto& fw : d.forces) {
    if (fw.coordinate != c || std::min(fw.t1, w) - fw.t0 < share * w) continue;
    lo = std::min(lo, fw.force - 1.96 * fw.se), hi = std::max(hi, fw.force + 1.96 * fw.se), any = true;
  }
  if (!any || !(hi > lo)) return std::nullopt;
  const double pad = 0.1 * (hi - lo);
  return Interval{lo - pad, hi + pad};
}

Section force_section(const analysis::Diagnosis& d, int& fig) {
  Section s{"force", "5. The reconstructed missing force", {}};
  s.blocks.push_back(Paragraph{
      "The extra generalized force that, added to the recalibrated nominal model as a constant in each phase and on "
      "each coordinate, best explains the remaining residual (a linear least-squares fit on the model's output "
      "sensitivities, together with the calibration directions; no derivative of the data is taken). It is "
      "model-free: it shows where and in which direction a force is missing, whatever its cause. Positive is "
      "along the coordinate: rearward on x_r and s, up on y_r, muzzle up on phi (a torque, N m)."});
  const auto coords = force_coordinates(d);
  if (coords.empty()) {
    s.blocks.push_back(Paragraph{"No force was reconstructed."});
    return s;
  }
  plot::Figure map;
  map.panels.push_back(force_map(d, coords));
  s.blocks.push_back(make_figure(
      "force_map", "Figure " + std::to_string(fig++) + ". Where a force is missing: coordinate x phase",
      "Each cell: the reconstructed force divided by its standard error. Beyond about 3 (either sign) the force is "
      "distinguishable from zero; red pushes along the coordinate, blue against it.",
      map, heat_map_aspect(coords.size())));

  const double w = cycle_window(d);
  plot::Figure f;
  f.columns = coords.size() > 1 ? 2 : 1;
  std::vector<std::string> off_scale;
  for (const auto c : coords) {
    const std::string name(model::name(c));
    plot::XYPanel p;
    p.title = "extra " + std::string(c == model::Coordinate::phi ? "torque" : "force") + " on " + name;
    p.x = {"t", Dim::Time, 0.0, w};
    p.y = {c == model::Coordinate::phi ? "M" : "F", force_dim(c), {}, {}};
    const auto range = force_range(d, c, w, 0.05);
    if (range) p.y.min = range->first, p.y.max = range->second;
    plot::Series force{"reconstructed force", {}, {}, plot::SeriesStyle::Line, 1, 1.6, false};
    plot::Series lo{"95 % interval", {}, {}, plot::SeriesStyle::Line, 0, 0.8, true};
    plot::Series hi = lo;
    for (const auto& fw : d.forces) {
      if (fw.coordinate != c || fw.t0 >= w) continue;
      const double t1 = std::min(fw.t1, w);
      for (double t : {fw.t0, t1}) {
        force.x.push_back(t), force.y.push_back(fw.force);
        lo.x.push_back(t), lo.y.push_back(fw.force - 1.96 * fw.se);
        hi.x.push_back(t), hi.y.push_back(fw.force + 1.96 * fw.se);
      }
      if (range && (fw.force < range->first || fw.force > range->second))
        off_scale.push_back(name + " in " + results::phase_label(fw.phase));
    }
    p.series = {force, lo, hi};
    p.spans = spans_of(d, w);
    p.ref_lines.push_back({0.0, ""});
    f.panels.push_back(p);
  }
  const double rows = static_cast<double>(grid_rows(f));
  s.blocks.push_back(make_figure(
      "force", "Figure " + std::to_string(fig++) + ". Reconstructed extra force over the first cycle",
      "A step per phase of the first shot of the first fitting file, phases shaded; dashed: its 95 % interval "
      "(1.96 standard errors). The recovery phase is cut at " +
          format_display(w, Dim::Time, 3) + " ms." +
          (off_scale.empty() ? std::string()
                             : " Off the scale (short phases, see the table): " + joined(off_scale) + "."),
      f, std::min(1.2, 0.12 + 0.36 * rows * (f.columns == 1 ? 1.4 : 1.0))));

  Table t;
  t.caption = "Reconstructed force per coordinate and phase";
  t.header = {"coordinate",    "phase",       "start (ms)", "duration (ms)",
              "force",         "95 % +-",     "unit",       "impulse (N s; N m s on phi)",
              "force / error", "beyond noise"};
  t.widths = {1.15, 1.3, 0.75, 1.0, 0.8, 0.75, 0.6, 1.05, 0.8, 0.85};
  for (const auto& fw : d.forces) {
    const Dim dim = force_dim(fw.coordinate);
    const double ratio = fw.se > 0 ? fw.force / fw.se : NAN;
    const bool significant = std::abs(ratio) >= 3;
    t.rows.push_back({text_cell(std::string(model::name(fw.coordinate))), text_cell(results::phase_label(fw.phase)),
                      num_cell(format_display(fw.t0, Dim::Time)), num_cell(format_display(fw.duration, Dim::Time, 3)),
                      num_cell(compact(units::to_display(fw.force, dim), 3)),
                      num_cell(compact(units::to_display(1.96 * fw.se, dim), 2)), text_cell(unit_of(dim)),
                      num_cell(format_number(fw.impulse, 3)), num_cell(z_text(ratio)),
                      significant ? Cell{"yes", Tone::Fail} : muted("no")});
  }
  s.blocks.push_back(t);
  s.blocks.push_back(Paragraph{
      "\"Beyond noise\": more than three standard errors from zero; the others are indistinguishable from zero at "
      "this noise level. The impulse is the force times the phase's duration. A large force in a very short phase "
      "(backstop contact lasts tens of microseconds) carries little impulse and is poorly determined."});
  return s;
}

// --- 6. Candidates -------------------------------------------------------------------------

std::vector<Cell> candidate_row(const std::string& rank, const analysis::CandidateFit& c) {
  std::string note;
  if (!c.at_bound.empty()) note = "at a search bound: " + joined(c.at_bound);
  if (!c.refitted) note = note.empty() ? "screened only" : "screened only; " + note;
  if (c.failure) note = c.failure->step + " failed: " + c.failure->message;
  auto refit_num = [&](const std::string& s) { return c.refitted ? num_cell(s) : muted("-"); };
  return {num_cell(rank),
          text_cell(candidate_label(c.cause)),
          text_cell(params_text(c)),
          num_cell(percent(c.screen_reduction)),
          refit_num(gap_text(c.fit_gap)),
          refit_num(gap_text(c.heldout_gap)),
          refit_num(percent(c.heldout_shrink, 1)),
          refit_num(fixed(c.delta_bic, 0)),
          {note, Tone::Muted}};
}

Section candidate_section(const analysis::Diagnosis& d) {
  Section s{"candidates", "6. Candidate effects", {}};
  s.blocks.push_back(Paragraph{
      "Every effect of the library was screened with its own parameters fitted on top of the recalibrated model "
      "(\"screen\": the share of the recalibrated model's cost it removes alone). The candidates were then refitted "
      "jointly with the calibration parameters, so that each competes against the best the nominal model can do, and "
      "scored on " +
      scoring_words(d) +
      ". Ranked by the gap they leave there; delta BIC (chi^2 + k ln n, against the recalibrated "
      "nominal model on the fitting files) below -10 is strong evidence for the effect. The generic control, a "
      "constant force on the coordinate and phase of the largest reconstructed force, shows how much any extra "
      "force of that size would explain; an effect must beat it to be attributed."});
  Table t;
  t.caption = "Candidate ranking";
  t.header = {"#",         "candidate", "parameters (95 % interval)", "screen", "fit gap", "held-out gap", "shrink",
              "delta BIC", "note"};
  t.widths = {0.35, 1.35, 2.2, 0.8, 0.6, 0.8, 0.75, 1.0, 1.1};
  int rank = 0;
  for (const auto& c : d.candidates) t.rows.push_back(candidate_row(std::to_string(++rank), c));
  if (d.control.cause.window) {
    auto row = candidate_row("-", d.control);
    row[1].text = "control: " + control_words(d.control);
    t.rows.push_back(row);
  }
  if (t.rows.empty())
    t.rows.push_back({muted("-"), muted("no candidate was considered"), muted(""), muted(""), muted(""), muted(""),
                      muted(""), muted(""), muted("")});
  s.blocks.push_back(t);
  if (!d.failures.empty()) {
    Table f;
    f.caption = "What could not be computed (kept out of the ranking, never scored as 0)";
    f.header = {"step", "of", "error"};
    f.widths = {0.8, 1.6, 4.0};
    for (const auto& x : d.failures) f.rows.push_back({text_cell(x.step), text_cell(x.subject), text_cell(x.message)});
    s.blocks.push_back(f);
  }
  if (in_sample(d))
    s.blocks.push_back(
        Paragraph{"No --holdout files were given: \"held-out gap\" and \"shrink\" are in-sample, on "
                  "the fitting files. Add a record of another load or spring to check the attribution."});

  // The library: what each candidate is.
  Table lib;
  lib.caption = "The candidate library";
  lib.header = {"effect", "what it models", "acts on", "phases", "stroke"};
  lib.widths = {1.5, 3.4, 0.8, 1.9, 0.7};
  for (const auto& spec : model::effect_specs()) {
    std::vector<std::string> ph;
    for (const auto p : spec.signature.acts_in) ph.push_back(results::phase_label(p));
    lib.rows.push_back({text_cell(spec.name),
                        text_cell(spec.signature.description + " (" + spec.signature.state_dependence + ")"),
                        text_cell(joined(model::names<model::Coordinate>(spec.signature.acts_on))),
                        text_cell(joined(ph)), text_cell(model::to_string(spec.signature.stroke))});
  }
  s.blocks.push_back(lib);
  return s;
}

// --- 7. Calibration ------------------------------------------------------------------------

const config::Key* key_of(const std::string& path) {
  const size_t dot = path.rfind('.');
  if (dot == std::string::npos) return config::find_key("", path);
  return config::find_key(path.substr(0, dot), path.substr(dot + 1));
}

Section calibration_section(const analysis::Diagnosis& d) {
  const auto& r = d.calibration;
  Section s{"calibration", "7. Calibration of the nominal model", {}};
  s.blocks.push_back(Paragraph{
      "The nominal model's parameters (the paper's calibrated set: contact and hand coefficients, never an effect's "
      "parameter) fitted to all fitting files jointly by output error: whole simulated records against the data, "
      "Levenberg-Marquardt within bounds. " +
      capitalised(r.reason) + " after " + std::to_string(r.iterations) +
      " iterations; "
      "RMS residual " +
      format_number(r.nrmse, 3) + " noise units over " + std::to_string(r.residuals) +
      " residuals. A missing interval means the data do not bound that parameter."});
  Table t;
  t.caption = "Calibrated parameters";
  t.header = {"key", "meaning", "start", "fitted", "95 % interval", "unit", "fitted / start", "note"};
  t.widths = {1.1, 2.0, 0.9, 0.9, 1.6, 0.8, 0.8, 1.0};
  for (const auto& p : r.params) {
    const auto* key = key_of(p.key);
    const Dim dim = key ? key->dim : Dim::None;
    const std::string ci = range_text(analysis::interval_of(p), dim, 4);
    t.rows.push_back({text_cell(p.key), text_cell(key ? key->meaning : ""), num_cell(format_display(p.start, dim)),
                      num_cell(format_display(p.value, dim)), p.lo95 || p.hi95 ? num_cell(ci) : muted(ci),
                      text_cell(unit_of(dim)), num_cell(p.start != 0 ? format_number(p.value / p.start, 3) : "-"),
                      p.at_bound ? Cell{"at a search bound", Tone::Fail} : muted("")});
  }
  s.blocks.push_back(t);
  if (!d.held.empty()) {
    Table h;
    h.caption = "Held at their configured values (not fitted; the gap they would absorb is left to the candidates)";
    h.header = {"key", "meaning", "held at", "unit", "why"};
    h.widths = {1.1, 2.0, 0.9, 0.8, 3.2};
    for (const auto& k : d.held) {
      const auto* key = key_of(k.key);
      const Dim dim = key ? key->dim : Dim::None;
      h.rows.push_back({text_cell(k.key), text_cell(key ? key->meaning : ""), num_cell(format_display(k.value, dim)),
                        text_cell(unit_of(dim)), text_cell(k.why)});
    }
    s.blocks.push_back(h);
  }

  Table c;
  c.caption = "RMS residual per channel after calibration (noise units; 1 = at the noise)";
  c.header = {"channel", "samples", "RMS"};
  for (const auto& ch : r.channels)
    c.rows.push_back(
        {text_cell(ch.channel), num_cell(std::to_string(ch.samples)), num_cell(format_number(ch.nrmse, 3))});
  s.blocks.push_back(c);

  if (!r.unidentifiable.empty()) {
    Table u;
    u.caption = "Parameter combinations the data cannot pin down (95 % half width above a factor e)";
    u.header = {"singular value", "combination (weights)"};
    u.widths = {1.0, 5.0};
    for (const auto& dir : r.unidentifiable) {
      std::string comp;
      for (const auto& [k, w] : dir.components) comp += (comp.empty() ? "" : ", ") + k + " " + format_number(w, 2);
      u.rows.push_back({num_cell(format_number(dir.singular_value, 3)), text_cell(comp)});
    }
    s.blocks.push_back(u);
  } else {
    s.blocks.push_back(Paragraph{"Every calibrated parameter is identifiable from these data."});
  }
  return s;
}

// --- 8. Overlays ---------------------------------------------------------------------------

plot::XYPanel overlay_panel(const analysis::Overlay& o, size_t c, double t0, double t1, const std::string& best) {
  plot::XYPanel p;
  const std::string& ch = o.channels[c];
  p.title = channel_title(ch);
  p.x = {"t", Dim::Time, t0, t1};
  p.y = {ch, channel_dim(ch), {}, {}};
  auto window = [&](const std::vector<double>& v, size_t most) {
    std::vector<double> t, y;
    for (size_t i = 0; i < o.t.size() && i < v.size(); ++i)
      if (o.t[i] >= t0 && o.t[i] <= t1) t.push_back(o.t[i]), y.push_back(v[i]);
    return std::pair{thin(t, most), thin(y, most)};
  };
  auto add = [&](const std::vector<std::vector<double>>& v, const std::string& label, plot::SeriesStyle style,
                 int color, double width, bool dashed, size_t most) {
    if (c >= v.size() || v[c].empty()) return;
    auto [t, y] = window(v[c], most);
    p.series.push_back({label, std::move(t), std::move(y), style, color, width, dashed});
  };
  add(o.nominal, "nominal model", plot::SeriesStyle::Line, 4, 1.1, true, 3000);
  add(o.recalibrated, "recalibrated nominal", plot::SeriesStyle::Line, 0, 1.3, false, 3000);
  add(o.best, best, plot::SeriesStyle::Line, 1, 1.3, false, 3000);
  add(o.data, "measured", plot::SeriesStyle::Markers, 6, 0.1, false, 160);  // on top, sparse enough to see the lines
  return p;
}

// Model minus data, averaged in `bins` bins over the record (the noise averages out, a
// systematic error stays).
plot::Series binned_residual(const analysis::Overlay& o, const std::vector<std::vector<double>>& model, size_t c,
                             const std::string& label, int color, size_t bins) {
  plot::Series s{label, {}, {}, plot::SeriesStyle::Line, color, 1.2, false};
  if (c >= model.size() || c >= o.data.size() || model[c].empty() || o.t.size() < 2) return s;
  const double t0 = o.t.front(), t1 = o.t.back(), w = (t1 - t0) / static_cast<double>(bins);
  std::vector<double> sum(bins, 0.0);
  std::vector<size_t> n(bins, 0);
  for (size_t i = 0; i < o.t.size() && i < model[c].size() && i < o.data[c].size(); ++i) {
    const size_t b = std::min(bins - 1, static_cast<size_t>((o.t[i] - t0) / w));
    sum[b] += model[c][i] - o.data[c][i];
    ++n[b];
  }
  for (size_t b = 0; b < bins; ++b)
    if (n[b]) s.x.push_back(t0 + (b + 0.5) * w), s.y.push_back(sum[b] / static_cast<double>(n[b]));
  return s;
}

Section overlay_section(const analysis::Diagnosis& d, int& fig) {
  Section s{"overlays",
            in_sample(d) ? "8. Models against the data (fitting files)" : "8. Models against the held-out data",
            {}};
  const auto* best = best_candidate(d);
  const std::string best_label = best ? "with " + candidate_label(best->cause) : "best candidate";
  s.blocks.push_back(Paragraph{
      "Each scoring file with the models' predictions at its sample times (time offsets refitted per model): the "
      "nominal model as configured, the recalibrated nominal model and the nominal model " +
      (best ? "with its best candidate, " + candidate_label(best->cause) : std::string("with the best candidate")) +
      ". The measured samples are markers (thinned for legibility), the models lines. Below each, the residual "
      "(model - data) averaged in short bins over the whole record: the noise averages out and what stays is the "
      "systematic gap."});
  const double w = cycle_window(d);
  int file_no = 0;
  for (const auto& o : d.overlays) {
    ++file_no;
    if (o.t.empty() || o.channels.empty()) continue;
    const double t0 = o.t.front(), t1 = std::min(o.t.back(), t0 + w);
    plot::Figure f;
    f.columns = o.channels.size() > 1 ? 2 : 1;
    for (size_t c = 0; c < o.channels.size(); ++c) f.panels.push_back(overlay_panel(o, c, t0, t1, best_label));
    const double rows = static_cast<double>(grid_rows(f));
    const std::string id = "overlay_" + std::to_string(file_no);
    s.blocks.push_back(make_figure(id, "Figure " + std::to_string(fig++) + ". " + o.file + ": the first cycle",
                                   "Measured (markers) and models (lines) from " + format_display(t0, Dim::Time, 3) +
                                       " to " + format_display(t1, Dim::Time, 3) + " ms.",
                                   f, std::min(1.25, 0.1 + 0.33 * rows * (f.columns == 1 ? 1.5 : 1.0))));

    plot::Figure r;
    r.columns = f.columns;
    const size_t bins = std::clamp<size_t>(o.t.size() / 20, 20, 400);
    for (size_t c = 0; c < o.channels.size(); ++c) {
      plot::XYPanel p;
      p.title = "residual of " + o.channels[c];
      p.x = {"t", Dim::Time, o.t.front(), o.t.back()};
      p.y = {"model - data", channel_dim(o.channels[c]), {}, {}};
      p.series.push_back(binned_residual(o, o.recalibrated, c, "recalibrated nominal", 0, bins));
      if (!o.best.empty()) p.series.push_back(binned_residual(o, o.best, c, best_label, 1, bins));
      p.ref_lines.push_back({0.0, ""});
      r.panels.push_back(p);
    }
    const double span = (o.t.back() - o.t.front()) / static_cast<double>(bins);
    s.blocks.push_back(make_figure("residual_" + std::to_string(file_no),
                                   "Figure " + std::to_string(fig++) + ". " + o.file + ": residual over the record",
                                   "Model minus data, each point the mean over " + format_display(span, Dim::Time, 2) +
                                       " ms; 0 = no systematic error.",
                                   r, std::min(1.2, 0.1 + 0.3 * rows * (r.columns == 1 ? 1.5 : 1.0))));
  }
  if (d.overlays.empty()) s.blocks.push_back(Paragraph{"No scoring file has overlays."});
  return s;
}

}  // namespace

std::string status_meaning(analysis::VerdictStatus status) {
  switch (status) {
    case analysis::VerdictStatus::Attributed:
      return "one cause (a library effect, a wrong fixed parameter or a sensor fault), or two together, explains the "
             "gap, clearly better than the other candidates and than a generic force";
    case analysis::VerdictStatus::Ambiguous:
      return "two or more effects explain the gap about equally well; the data cannot tell them apart";
    case analysis::VerdictStatus::Partial:
      return "the best cause (or pair) removes part of the gap, but a clear gap remains";
    case analysis::VerdictStatus::NotExplained:
      return "no library effect explains the gap better than a generic force: its cause is not in the library";
    case analysis::VerdictStatus::NoGap:
      return "after calibration the nominal model matches the data to the measurement noise";
  }
  return "unknown status";
}

std::string feature_label(const std::string& name) {
  static const std::map<std::string, std::string> labels{{"s_peak", "peak slide travel"},
                                                         {"t_s_peak", "time of peak slide travel"},
                                                         {"t_backstop", "time to backstop contact"},
                                                         {"t_battery", "time back in battery"},
                                                         {"phi_max", "peak climb"},
                                                         {"x_r_before_shot", "x_r before the next shot"}};
  const auto it = labels.find(name);
  return it == labels.end() ? name : it->second + " (" + name + ")";
}

std::string candidate_label(const analysis::CauseId& c) {
  using analysis::CauseKind;
  switch (c.kind) {
    case CauseKind::Effect:
      return results::phase_label(c.effect);  // "feed_resistance" -> "feed resistance"
    case CauseKind::Parameter:
      if (const auto* k = config::find_key_path(c.key)) return to_string(c) + " (" + k->meaning + ")";
      return results::phase_label(to_string(c));
    case CauseKind::Sensor:
      return std::string(c.fault ? c.fault->label : "fault") + " on " + c.channel;  // "delay on s"
    case CauseKind::Control:
      return c.window ? "control: " + control_words(*c.window) : std::string("control");
    case CauseKind::Compound: {
      std::string s;
      for (const auto& p : c.parts) s += (s.empty() ? "" : " and ") + candidate_label(p);
      return s;
    }
  }
  return to_string(c);
}

units::Dim candidate_param_dim(const analysis::CandidateFit& c, const std::string& param) {
  const auto& id = c.cause;
  if (id.window) return force_dim(id.window->coordinate);
  if (id.kind == analysis::CauseKind::Parameter) {
    const auto* k = config::find_key_path(id.key);
    return param == "delta" && k ? k->dim : Dim::None;  // "factor": a ratio
  }
  if (id.kind == analysis::CauseKind::Sensor) {
    if (!id.fault || param != id.fault->param) return Dim::None;
    if (!id.fault->channel_dim) return id.fault->dim;
    const auto ref = model::find_channel(id.channel);
    return ref ? ref->row->dim : Dim::None;  // the channel's own (an offset)
  }
  if (const auto* spec = model::find_effect_spec(id.effect))
    if (const auto* p = spec->param(param)) return p->dim;
  return Dim::None;
}

// What would tell two causes apart (docs/diagnosis.md, "ambiguous"): a sensor candidate, a check
// of that sensor alone (two of one channel: the step response that tells the lags apart); else
// the experiment of the best's signature, else the rival's; a parameter, a direct measurement.
std::string separating_experiment(const analysis::CauseId& best, const analysis::CauseId& rival) {
  using analysis::CauseKind;
  for (const auto* c : {&best, &rival})
    if (c->kind == CauseKind::Sensor) {
      const bool lags =
          best.kind == CauseKind::Sensor && rival.kind == CauseKind::Sensor && best.channel == rival.channel;
      return "a check of the " + c->channel + " sensor alone against a reference (" +
             (lags ? std::string("its response to a fast step: a delay shifts it, a low-pass rounds it off")
                   : std::string(c->fault->check)) +
             ")";
    }
  for (const auto* c : {&best, &rival})
    if (const auto* spec = model::find_effect_spec(c->effect); spec && !spec->signature.separating_experiment.empty())
      return spec->signature.separating_experiment;
  std::string keys;
  for (const auto* c : {&best, &rival})
    if (c->kind == CauseKind::Parameter) keys += (keys.empty() ? "" : " and ") + c->key;
  if (!keys.empty()) return "a direct measurement of " + keys + " (a weighing or a swing test of the parts)";
  return "an experiment that changes one of them alone";
}

std::string verdict_where(const analysis::Verdict& v) {
  return v.where ? results::phase_label(v.where->phase) + ", in " + v.where->channel : "";
}

namespace {

// The verdict's sentences print numbers as %.3g with the display unit (as the first
// versions of diagnosis.json did: the sentence is part of its contract).
std::string g3(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string human(const std::string& effect) {
  std::string s = effect;
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}

std::string quantity(double si, units::Dim dim) {
  const auto& d = units::display(dim);
  std::string s = g3(si * d.scale);
  if (!d.symbol.empty() && d.symbol != "-") s += " " + std::string(d.symbol);
  return s;
}

// "m_s 8 % higher than configured (95 %: 6 to 10 %)", "a 100 us delay on s (95 %: ...)"
std::string cause_phrase(const analysis::CandidateFit& c) {
  const std::string param = c.params.empty() ? "" : c.params.begin()->first;
  const double v = c.params.empty() ? 0.0 : c.params.begin()->second;
  const auto it = c.ci95.find(param);
  const std::optional<Interval> ci = it == c.ci95.end() ? std::nullopt : std::optional<Interval>(it->second);
  const auto ci_text = [&](const std::function<double(double)>& f, Dim d, const std::string& unit) {
    if (!ci) return std::string();
    const double lo = std::isfinite(ci->first) ? f(ci->first) : ci->first;
    const double hi = std::isfinite(ci->second) ? f(ci->second) : ci->second;
    return " (95 %: " + range_text({std::min(lo, hi), std::max(lo, hi)}, d) + unit + ")";
  };
  const std::string name = to_string(c.cause);
  if (c.cause.kind == analysis::CauseKind::Parameter) {
    if (param == "factor") {
      const auto pct = [](double f) { return 100.0 * (f - 1.0); };
      return name + " " + g3(std::abs(pct(v)), 2) + " % " + (v >= 1.0 ? "higher" : "lower") + " than configured" +
             ci_text(pct, Dim::None, " %");
    }
    const Dim d = candidate_param_dim(c, param);
    return name + " " + quantity(std::abs(v), d) + (v >= 0.0 ? " more" : " less") + " than configured" +
           ci_text([](double x) { return x; }, d, "");
  }
  const Dim d = candidate_param_dim(c, param);
  const auto same = [](double x) { return x; };
  const auto* fault = c.cause.fault;
  const std::string& channel = c.cause.channel;
  if (fault && std::string(fault->param) == "tau")  // a lag: its cutoff too
    return "a sensor " + std::string(fault->label) + " on " + channel + " (time constant " + quantity(v, d) +
           ", cutoff " + g3(v > 0.0 ? 1.0 / (2.0 * std::numbers::pi * v) : 0.0) + " Hz)" + ci_text(same, d, "");
  // "a sensor delay of 100 us on s"; a ratio (a gain) to 4 digits
  const std::string value = d == Dim::None ? g3(v, 4) : quantity(v, d);
  return "a sensor " + std::string(fault ? fault->label : "fault") + " of " + value + " on " + channel +
         ci_text(same, d, "");
}

// "feed resistance with F_fd = 28 N (95 %: 22 to 34)"
std::string effect_phrase(const analysis::CandidateFit& c) {
  if (c.cause.kind == analysis::CauseKind::Parameter || c.cause.kind == analysis::CauseKind::Sensor)
    return cause_phrase(c);
  const auto& spec = model::effect_spec(c.cause.effect);
  std::string s = human(c.cause.effect);
  std::string parts;
  for (const auto& p : spec.params) {
    if (!p.fitted || !c.params.count(p.name)) continue;
    const double v = c.params.at(p.name);
    std::string part = p.name + " = " + quantity(v, p.dim);
    if (const auto it = c.ci95.find(p.name); it != c.ci95.end()) {
      const double lo = it->second.first, hi = it->second.second;
      if (!std::isfinite(lo) || !std::isfinite(hi)) {
        part += " (95 %: " + range_text(it->second, p.dim) + ")";  // one-sided
      } else {
        // As many digits as it takes for the interval's ends to differ (at most 6).
        const auto& d = units::display(p.dim);
        int digits = 3;
        while (digits < 6 && g3(lo * d.scale, digits) == g3(hi * d.scale, digits)) ++digits;
        part += " (95 %: " + g3(lo * d.scale, digits) + " to " + g3(hi * d.scale, digits) + ")";
      }
    }
    parts += (parts.empty() ? "" : ", ") + part;
  }
  return parts.empty() ? s : s + " with " + parts;
}

const analysis::CandidateFit* candidate_named(const analysis::Diagnosis& d, const analysis::CauseId& cause) {
  for (const auto& c : d.candidates)
    if (c.cause == cause) return &c;
  return nullptr;
}

}  // namespace

namespace {

std::string complete_verdict_sentence(const analysis::Diagnosis& d) {
  using analysis::VerdictStatus;
  const auto& v = d.verdict;
  const bool has_holdout = !in_sample(d);
  const std::string where = verdict_where(v);
  const analysis::CandidateFit* best = best_candidate(d);
  const std::string shrink_text = g3(100.0 * (best ? best->heldout_shrink : 0.0)) + " %";
  // With a second cause, the first as fitted jointly with it.
  const analysis::CandidateFit* first_of_pair = d.second && d.first_in_pair ? &*d.first_in_pair : best;
  // Look-alikes of either cause of a pair that the data cannot tell from it.
  const auto in_place_of = [](const std::vector<analysis::CauseId>& names, const char* which) {
    std::string list;
    for (size_t i = 0; i < names.size(); ++i)
      list += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + candidate_label(names[i]);
    return list.empty() ? list
                        : "; " + list + " in place of the " + which + " explain" + (names.size() == 1 ? "s" : "") +
                              " the data about as well";
  };
  std::string pair_alternatives =
      in_place_of(v.first_alternatives, "first") + in_place_of(v.second_alternatives, "second");
  if (!pair_alternatives.empty()) pair_alternatives = " (" + pair_alternatives.substr(2) + ")";
  switch (v.status) {
    case VerdictStatus::NoGap:
      if (d.joint.explains)
        return "No gap: one set of the calibration parameters explains the fitting and the held-out data to their "
               "noise (a joint fit of both: gaps " +
               g3(d.joint.fit_gap) + " and " + g3(d.joint.heldout_gap) +
               " noise RMS); the held-out gap of the fit on the fitting files alone (" +
               g3(d.recalibrated_heldout_gap) + ") is its own parameter uncertainty, not an unmodelled effect.";
      return "No gap: the recalibrated nominal model explains the " +
             std::string(has_holdout ? "fitting and the held-out data" : "data") + " to their noise (gap " +
             g3(std::max(d.recalibrated_gap, d.recalibrated_heldout_gap)) +
             " noise RMS); no unmodelled effect is needed.";
    case VerdictStatus::NotExplained: {
      const auto& cw = d.control.cause.window;
      const std::string window =
          cw ? std::string(model::name(cw->coordinate)) + "@" + std::string(model::name(cw->phase)) : "";
      if (!d.control.refitted)
        return "The gap lies in " + where + "; no candidate (effect, parameter or sensor) explains it (best: " +
               (best ? candidate_label(best->cause) : std::string("none")) + ", held-out shrink " + shrink_text +
               "; the generic control was not refitted).";
      return "The gap lies in " + where +
             "; no candidate (effect, parameter or sensor) explains it better than a generic " + window +
             " force (best: " + (best ? candidate_label(best->cause) : std::string("none")) + ", held-out shrink " +
             shrink_text + "; control " + g3(100.0 * d.control.heldout_shrink) + " %); see the reconstructed force.";
    }
    case VerdictStatus::Ambiguous: {
      const auto* rival = v.alternatives.empty() ? nullptr : candidate_named(d, v.alternatives.front());
      if (!best || !rival) break;
      return "The gap lies in " + where + "; " + candidate_label(best->cause) + " and " +
             candidate_label(rival->cause) +
             (v.ranking_reversed
                  ? " rank differently in and out of sample (held-out shrink " + shrink_text + " and " +
                        g3(100.0 * rival->heldout_shrink) + " %, the second fitting the fitting files better)"
                  : " explain it about equally well (held-out shrink " + shrink_text + " and " +
                        g3(100.0 * rival->heldout_shrink) + " %)") +
             "; " + (v.separate ? separating_experiment(v.separate->first, v.separate->second) : std::string()) +
             " would tell them apart.";
    }
    case VerdictStatus::Attributed:
      if (!best) break;
      if (d.second)
        return "The gap lies in " + where + "; " + effect_phrase(*first_of_pair) + " and " + effect_phrase(*d.second) +
               " explain it together: the first shrinks the " + (has_holdout ? "held-out" : "in-sample") + " gap by " +
               shrink_text + ", the second what remains by " + g3(100.0 * d.second->heldout_shrink) + " %" +
               pair_alternatives + ".";
      return "The gap lies in " + where + "; " + effect_phrase(*best) + " explains it; adding it shrinks the " +
             (has_holdout ? "held-out" : "in-sample") + " gap by " + shrink_text + ".";
    case VerdictStatus::Partial:
      if (!best) break;
      return "The gap lies in " + where + "; " + effect_phrase(*first_of_pair) +
             (d.second ? " and " + effect_phrase(*d.second) + " explain" : " explains") + " part of it: adding " +
             (d.second ? "both" : "it") + " shrinks the " + (has_holdout ? "held-out" : "in-sample") + " gap by " +
             (d.second && d.recalibrated_heldout_gap > 0.0
                  ? g3(100.0 * (1.0 - d.second->heldout_gap / d.recalibrated_heldout_gap)) + " %"
                  : shrink_text) +
             ", and " + g3(d.second ? d.second->heldout_gap : best->heldout_gap) + " noise RMS remain" +
             (first_of_pair->at_bound.empty() ? "" : " (a parameter ends on its bound)") + pair_alternatives + ".";
  }
  // A verdict without the candidate it names (a hand-made Diagnosis): the facts only.
  std::string s = "Verdict: " + std::string(analysis::to_string(v.status));
  if (!where.empty()) s += "; the gap lies in " + where;
  if (v.cause) s += "; best candidate " + candidate_label(*v.cause);
  if (v.heldout_shrink) s += "; held-out shrink " + percent(*v.heldout_shrink);
  return s + ".";
}

}  // namespace

std::string verdict_sentence(const analysis::Diagnosis& d) {
  return (d.budget.stopped ? "Provisional (the time budget was spent before every step ran): " : "") +
         complete_verdict_sentence(d);
}

std::string budget_sentence(const analysis::Diagnosis& d) {
  const auto& b = d.budget;
  if (!b.stopped) return "";
  // Grouped by step, in the order met: "refit: a, b; control".
  std::vector<std::pair<std::string, std::vector<std::string>>> steps;
  for (const auto& n : b.not_tried) {
    if (steps.empty() || steps.back().first != n.step) steps.push_back({n.step, {}});
    steps.back().second.push_back(n.subject);
  }
  std::string left, unfinished;
  for (const auto& [step, subjects] : steps) {
    std::string names;
    const size_t shown = std::min<size_t>(subjects.size(), 6);
    for (size_t i = 0; i < shown; ++i) names += (i ? ", " : "") + subjects[i];
    if (subjects.size() > shown) names += " and " + std::to_string(subjects.size() - shown) + " more";
    if (step == "unfinished") {
      unfinished += (unfinished.empty() ? "" : ", ") + names;
      continue;
    }
    const std::string what = step == "reconstruct"                          ? "the reconstruction of " + names
                             : step == "screen"                             ? "screening " + names
                             : step == "refit"                              ? "refitting " + names
                             : step == "control" || step == "recalibration" ? names
                             : step == "second"                             ? "the search for a second cause " + names
                                                                            : step + " " + names;
    left += (left.empty() ? "" : "; ") + what;
  }
  std::string s = "The diagnosis stopped after " + g3(b.stopped_after_s) + " s, its time budget of " + g3(b.limit_s) +
                  " s (--budget) spent.";
  if (!unfinished.empty())
    s += " Stopped before converging, at their best point so far (no intervals): " + unfinished + ".";
  if (!left.empty()) s += " Not tried: " + left + ".";
  return s + " The verdict is decided from what was done: raise --budget for a complete diagnosis.";
}

ReportModel build_diagnosis_report(const analysis::Diagnosis& d, const DiagnosisInfo& info) {
  ReportModel m;
  m.name = info.name;
  m.title = info.title.empty() ? info.name : info.title;
  m.kind = "sim-to-real gap diagnosis";
  m.title_block = {{"configuration", info.name},
                   {"title", info.title},
                   {"source", info.source},
                   {"configuration hash", info.config_hash}};
  m.title_block.push_back({"fitting files", joined(d.fit_files)});
  m.title_block.push_back({"scoring", d.scoring + (in_sample(d) ? "" : ": " + joined(d.scoring_files))});
  std::string causes = d.verdict.cause ? to_string(*d.verdict.cause) : "";
  for (size_t i = 1; i < d.verdict.effects.size(); ++i) causes += " + " + to_string(d.verdict.effects[i].cause);
  m.title_block.push_back({"verdict", std::string(analysis::to_string(d.verdict.status)) +
                                          (causes.empty() ? "" : ": " + causes) +
                                          (d.budget.stopped ? " (provisional: the time budget was spent)" : "")});
  m.title_block.push_back({"program", "recoil " + info.version});
  if (!info.date.empty()) m.title_block.push_back({"date", info.date});
  m.title_block.push_back({"command", info.command});
  for (const auto& set : info.sets) m.title_block.push_back({"override", "--set " + set});
  m.downloads = {{"report.pdf", "PDF report"}, {"diagnosis.json", "diagnosis.json"}};

  int fig = 1;
  m.sections.push_back(verdict_section(d, info));
  m.sections.push_back(data_section(d, info));
  m.sections.push_back(gap_section(d, fig));
  m.sections.push_back(feature_section(d));
  m.sections.push_back(force_section(d, fig));
  m.sections.push_back(candidate_section(d));
  m.sections.push_back(calibration_section(d));
  m.sections.push_back(overlay_section(d, fig));
  return m;
}

}  // namespace recoil::report
