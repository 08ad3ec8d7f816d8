#include "app/analysis_json.h"

#include <algorithm>
#include <cmath>

#include "app/pipeline.h"
#include "report/diagnosis.h"
#include "results/output.h"

namespace recoil::app {
namespace {

Json num(double v) { return results::number_or_null(v); }

Json interval(const std::optional<std::pair<double, double>>& ci) {
  return ci ? Json::array({num(ci->first), num(ci->second)}) : Json(nullptr);
}

Json params_json(const std::map<std::string, double>& params) {
  Json j = Json::object();
  for (const auto& [k, v] : params) j[k] = num(v);
  return j;
}

// Every parameter of `params` with its interval, null where the data do not bound it.
Json ci_json(const std::map<std::string, double>& params, const std::map<std::string, std::pair<double, double>>& ci) {
  Json j = Json::object();
  for (const auto& [k, v] : params) {
    const auto it = ci.find(k);
    j[k] = interval(it == ci.end() ? std::nullopt : std::optional(it->second));
  }
  return j;
}

// A candidate (or the control). Scores exist only for refitted candidates; a screened one
// has null there rather than a number that was never computed.
Json failure_json(const analysis::Failure& f) {
  return {{"step", f.step}, {"subject", f.subject}, {"message", f.message}};
}

// A cause's id, as diagnosis.json spells it ("m_s", "delay:s", "control:s@counter_recoil", "a+b").
Json names_json(const std::vector<analysis::CauseId>& ids) {
  Json j = Json::array();
  for (const auto& id : ids) j.push_back(analysis::to_string(id));
  return j;
}

// A cause's subject: a parameter's key path, a sensor's channel; null for the others.
Json subject_json(const analysis::CauseId& id) {
  const std::string s = id.subject();
  return s.empty() ? Json(nullptr) : Json(s);
}

Json candidate_json(const analysis::CandidateFit& c) {
  const auto scored = [&](double v) { return c.refitted ? num(v) : Json(nullptr); };
  Json j = {{"effect", analysis::to_string(c.cause)},
            {"kind", analysis::to_string(c.cause.json_kind())},
            {"subject", subject_json(c.cause)},
            {"params", params_json(c.params)},
            {"heldout_shrink", scored(c.heldout_shrink)},
            {"delta_bic", scored(c.delta_bic)},
            {"ci95", ci_json(c.params, c.ci95)},
            {"at_bound", c.at_bound},
            {"screen_reduction", num(c.screen_reduction)},
            {"refitted", c.refitted},
            {"fit_gap", scored(c.fit_gap)},
            {"heldout_gap", scored(c.heldout_gap)}};
  if (c.failure) j["failure"] = failure_json(*c.failure);  // only where something failed
  return j;
}

Json cell_json(const analysis::GapCell& c) {
  return {{"channel", c.channel},  {"phase", std::string(model::name(c.phase))},
          {"share", num(c.share)}, {"z", num(c.z)},
          {"nrmse", num(c.nrmse)}, {"n", c.n}};
}

Json cells_json(const std::vector<analysis::GapCell>& cells) {
  Json j = Json::array();
  for (const auto& c : cells) j.push_back(cell_json(c));
  return j;
}

}  // namespace

Json calibration_json(const analysis::CalibrationResult& r, const Json& meta) {
  Json j;
  j["run"] = meta;
  Json params = Json::object(), ci = Json::object(), start = Json::object(), bounds = Json::object();
  for (const auto& p : r.params) {
    params[p.key] = p.value;
    ci[p.key] = p.lo95 || p.hi95 ? Json::array({num(p.lo95.value_or(NAN)), num(p.hi95.value_or(NAN))}) : Json(nullptr);
    start[p.key] = p.start;
    bounds[p.key] = {{"lower", p.lower}, {"upper", p.upper}, {"log_space", p.log_space}, {"at_bound", p.at_bound}};
  }
  j["params"] = params;
  j["ci95"] = ci;
  j["start"] = start;
  j["bounds"] = bounds;
  Json nrmse = Json::object();
  for (const auto& c : r.channels) nrmse[c.channel] = results::number_or_null(c.nrmse);
  j["nrmse"] = nrmse;
  j["nrmse_total"] = results::number_or_null(r.nrmse);
  Json files = Json::array();
  for (const auto& f : r.files) {
    Json ch = Json::object(), sigma = Json::object();
    for (const auto& c : f.channels) {
      ch[c.channel] = results::number_or_null(c.nrmse);
      sigma[c.channel] = {{"value", c.sigma},
                          {"source", c.sigma_given ? "file" : "default: 1 % of the channel's range"}};
    }
    Json file{
        {"name", f.name}, {"nrmse", results::number_or_null(f.nrmse)}, {"nrmse_per_channel", ch}, {"sigma", sigma}};
    file["time_offset"] = results::number_or_null(f.time_offset);
    file["time_offset_ci95"] = results::number_or_null(f.time_offset_ci95);
    file["shots"] = f.shots;
    file["time_offset_at_bound"] = f.offset_at_bound;
    file["configured_shots"] = f.configured_shots;
    if (!f.model_error.empty()) file["model_error"] = f.model_error;  // only where it failed
    files.push_back(file);
  }
  j["files"] = files;
  j["singular_values"] = r.singular_values;
  Json dirs = Json::array();
  for (const auto& d : r.unidentifiable) {
    Json comp = Json::object();
    for (const auto& [k, w] : d.components) comp[k] = w;
    dirs.push_back({{"singular_value", d.singular_value}, {"components", comp}});
  }
  j["unidentifiable"] = dirs;
  j["iterations"] = r.iterations;
  j["evaluations"] = r.evaluations;
  j["jacobians"] = r.jacobians;
  j["cost"] = r.cost;
  j["start_cost"] = r.start_cost;
  j["residuals"] = r.residuals;
  j["converged"] = r.converged;
  j["reason"] = r.reason;
  j["solver"] = r.solver;
  // The global search: its starts, and how many reached the best basin.
  Json starts = Json::array();
  for (const auto& st : r.starts) {
    Json fit{{"kind", st.kind},
             {"cost", results::number_or_null(st.cost)},
             {"iterations", st.iterations},
             {"converged", st.converged},
             {"reason", st.reason}};
    if (!st.stages.empty()) {
      Json stages = Json::array();
      for (const auto& sg : st.stages)
        stages.push_back({{"stage", sg.name}, {"detail", sg.detail}, {"cost", results::number_or_null(sg.cost)}});
      fit["stages"] = stages;
    }
    starts.push_back(fit);
  }
  const std::string best_kind =
      r.best_start < static_cast<int>(r.starts.size()) ? r.starts[static_cast<size_t>(r.best_start)].kind : "";
  j["starts"] = {{"planned", r.starts_planned},
                 {"run", r.starts.size()},
                 {"best", r.best_start},
                 {"best_kind", best_kind},
                 {"in_best_basin", r.starts_in_best_basin},
                 {"fits", starts}};
  j["budget_exhausted"] = r.budget_exhausted;
  j["valley_profiled"] = r.valley_profiled;
  j["valley_moves"] = r.valley_moves;
  j["profiled"] = r.profiled;  // intervals from the profile likelihood (loose parameters)
  // Whether the fit is at the noise level, and where it is not (chi-square per channel x phase).
  Json cells = Json::array();
  for (const auto& c : r.cells)
    cells.push_back({{"channel", c.channel},
                     {"phase", std::string(model::name(c.phase))},
                     {"n", c.n},
                     {"chi2", results::number_or_null(c.chi2)},
                     {"nrmse", results::number_or_null(c.nrmse)},
                     {"z", results::number_or_null(c.z)},
                     {"misfit", c.misfit}});
  j["misfit"] = r.misfit;
  j["noise_known"] = r.noise_known;
  j["intervals_valid"] = r.intervals_valid;
  j["chi2_cells"] = cells;
  j["status"] = !r.converged ? (r.budget_exhausted ? "stopped" : "not_converged") : r.misfit ? "misfit" : "converged";
  j["wall_time_s"] = source_date_epoch() ? 0.0 : r.wall_time_s;  // reproducible output: no clock
  return j;
}

namespace {

// diagnosis.json's "verdict": the decision, its causes and its sentence.
Json verdict_json(const analysis::Diagnosis& d) {
  const auto& v = d.verdict;
  Json j = {{"status", analysis::to_string(v.status)},
            {"effect", v.cause ? Json(analysis::to_string(*v.cause)) : Json(nullptr)},
            {"kind", v.cause ? Json(analysis::to_string(v.cause->json_kind())) : Json(nullptr)},
            {"subject", v.cause ? subject_json(*v.cause) : Json(nullptr)},
            {"alternatives", names_json(v.alternatives)},
            {"params", params_json(v.params)},
            {"heldout_shrink", v.heldout_shrink ? num(*v.heldout_shrink) : Json(nullptr)},
            {"ci95", ci_json(v.params, v.ci95)},
            {"where", report::verdict_where(v)},
            {"sentence", report::verdict_sentence(d)},
            {"separating_experiment",
             v.separate ? Json(report::separating_experiment(v.separate->first, v.separate->second)) : Json(nullptr)}};

  Json causes = Json::array();
  for (const auto& c : v.effects)
    causes.push_back({{"effect", analysis::to_string(c.cause)},
                      {"kind", analysis::to_string(c.cause.json_kind())},
                      {"subject", subject_json(c.cause)},
                      {"params", params_json(c.params)},
                      {"ci95", ci_json(c.params, c.ci95)},
                      {"heldout_shrink", num(c.heldout_shrink)}});
  j["effects"] = causes;
  j["second_alternatives"] = names_json(v.second_alternatives);
  j["first_alternatives"] = names_json(v.first_alternatives);
  j["provisional"] = d.budget.stopped;
  return j;
}

// "budget": what the time budget left out.
Json budget_json(const analysis::TimeBudget& b) {
  Json not_tried = Json::array();
  for (const auto& n : b.not_tried) not_tried.push_back({{"step", n.step}, {"subject", n.subject}});
  return {
      {"limit_s", b.limit_s > 0.0 ? Json(b.limit_s) : Json(nullptr)}, {"stopped", b.stopped}, {"not_tried", not_tried}};
}

// "recalibration": the global search and the keys held.
Json recalibration_json(const analysis::Diagnosis& d) {
  const auto& gr = d.global_recalibration;
  Json j = {{"starts", gr.starts},
            {"starts_run", gr.starts_run},
            {"global_search", gr.tried},
            {"changed_by_global_search", gr.changed},
            {"one_start_cost", num(gr.one_start_cost)},
            {"global_cost", gr.tried ? num(gr.global_cost) : Json(nullptr)}};
  Json held = Json::array();
  for (const auto& h : d.held) held.push_back({{"key", h.key}, {"value", num(h.value)}, {"why", h.why}});
  j["held"] = held;
  return j;
}

// "features", "forces" and "phases": what localisation and reconstruction measured.
void measured_json(const analysis::Diagnosis& d, Json& j) {
  Json features = Json::array();
  for (const auto& f : d.features)
    features.push_back({{"name", f.name},
                        {"file", f.file},
                        {"dim", f.dim},
                        {"data", num(f.data)},
                        {"model", num(f.model)},
                        {"residual", num(f.residual)},
                        {"sigma", num(f.sigma)}});
  j["features"] = features;

  Json forces = Json::array();
  for (const auto& f : d.forces)
    forces.push_back({{"coordinate", std::string(model::name(f.coordinate))},
                      {"phase", std::string(model::name(f.phase))},
                      {"force", num(f.force)},
                      {"se", num(f.se)},
                      {"duration", num(f.duration)},
                      {"impulse", num(f.impulse)},
                      {"t0", num(f.t0)},
                      {"t1", num(f.t1)}});
  j["forces"] = forces;

  Json phases = Json::array();
  for (const auto& span : d.phase_spans)
    phases.push_back({{"phase", std::string(model::name(span.phase))}, {"t0", num(span.t0)}, {"t1", num(span.t1)}});
  j["phases"] = phases;
}

// "timing": wall times (zero without a clock: SOURCE_DATE_EPOCH), of the whole and each step.
Json timing_json(const analysis::Diagnosis& d) {
  Json t = {{"wall_time_s", d.wall_time_s},
            {"calibration_wall_time_s", d.calibration.wall_time_s},
            {"global_recalibration_wall_time_s", d.global_recalibration.wall_time_s}};
  if (d.budget.stopped) t["budget_spent_after_s"] = d.budget.stopped_after_s;
  const bool no_clock = static_cast<bool>(source_date_epoch());  // reproducible output
  if (no_clock)
    for (auto& [key, value] : t.items()) value = 0.0;
  Json steps = Json::array();  // in the order run
  for (const auto& [step, seconds] : d.step_times)
    steps.push_back({{"step", step}, {"wall_time_s", no_clock ? 0.0 : seconds}});
  t["steps"] = steps;
  return t;
}

}  // namespace

Json diagnosis_json(const analysis::Diagnosis& d, const analysis::Thresholds& th, const Json& meta) {
  Json j;
  j["verdict"] = verdict_json(d);
  j["budget"] = budget_json(d.budget);
  j["second_tried"] = Json::array();
  for (const auto& c : d.second_tried) j["second_tried"].push_back(candidate_json(c));

  // Sorted by share (descending) here too, whatever order the diagnosis gave.
  std::vector<analysis::GapCell> loc = d.localization;
  std::stable_sort(loc.begin(), loc.end(), [](const auto& a, const auto& b) { return a.share > b.share; });
  j["localization"] = cells_json(loc);

  Json candidates = Json::array();
  for (const auto& c : d.candidates) candidates.push_back(candidate_json(c));
  j["candidates"] = candidates;
  j["control"] = d.control.cause.window ? candidate_json(d.control) : Json(nullptr);
  if (!d.failures.empty()) {
    Json failures = Json::array();
    for (const auto& f : d.failures) failures.push_back(failure_json(f));
    j["failures"] = failures;
  }

  Json gaps{{"start", num(d.start_gap)},
            {"recalibrated", num(d.recalibrated_gap)},
            {"nominal_heldout", num(d.nominal_heldout_gap)},
            {"recalibrated_heldout", num(d.recalibrated_heldout_gap)},
            {"definition", "sqrt(max(0, mean(r^2) - 1)) over residuals r in noise units"}};
  j["gaps"] = gaps;
  if (d.joint.tried) {
    Json params = Json::object();
    for (const auto& [k, v] : d.joint.params) params[k] = num(v);
    j["joint_check"] = {{"explains", d.joint.explains},
                        {"fit_gap", num(d.joint.fit_gap)},
                        {"heldout_gap", num(d.joint.heldout_gap)},
                        {"max_z", num(d.joint.max_z)},
                        {"params", params},
                        {"wall_time_s", num(d.joint.wall_time_s)}};
  }
  j["scoring"] = {{"method", d.scoring}, {"fit_files", d.fit_files}, {"scoring_files", d.scoring_files}};

  Json cal = calibration_json(d.calibration, Json::object());
  cal.erase("run");
  cal.erase("wall_time_s");
  j["calibration"] = cal;
  j["recalibration"] = recalibration_json(d);
  j["gap_map"] = {{"channels", d.channels},
                  {"max_z", num(d.max_z)},
                  {"before", cells_json(d.gap_before)},
                  {"after", cells_json(d.gap_after)}};

  measured_json(d, j);
  j["thresholds"] = {{"no_gap", th.no_gap},
                     {"no_gap_z", th.no_gap_z},
                     {"attributed_shrink", th.attributed_shrink},
                     {"partial_shrink", th.partial_shrink},
                     {"control_margin", th.control_margin},
                     {"ambiguous_margin", th.ambiguous_margin}};
  j["run"] = meta;
  j["timing"] = timing_json(d);
  return j;
}

Json sensitivity_json(const analysis::SensitivityResult& s) {
  Json j;
  j["rel_step"] = s.rel_step;
  j["shots"] = s.shots;
  j["definition"] = "S = d ln(metric) / d ln(param) = (M(p (1+h)) - M(p (1-h))) / (M(p) (ln(1+h) - ln(1-h)))";
  j["metrics"] = s.metrics;
  Json nominal = Json::object();
  for (size_t q = 0; q < s.metrics.size(); ++q) nominal[s.metrics[q]] = results::number_or_null(s.nominal[q]);
  j["nominal"] = nominal;
  Json rows = Json::array();
  for (const auto& r : s.rows) {
    Json sj = Json::object();
    for (size_t q = 0; q < s.metrics.size(); ++q) sj[s.metrics[q]] = results::number_or_null(r.s[q]);
    Json row{{"key", r.key}, {"value", r.value}, {"s", sj}};
    if (!r.note.empty()) row["note"] = r.note;
    rows.push_back(row);
  }
  j["params"] = rows;
  j["wall_time_s"] = source_date_epoch() ? 0.0 : s.wall_time_s;  // reproducible output: no clock
  return j;
}

}  // namespace recoil::app
