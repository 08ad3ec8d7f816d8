#include "analysis/diagnose.h"

#include <algorithm>
#include <chrono>

#include "analysis/diagnose_steps.h"
#include "common/budget_clock.h"
#include "common/error.h"
#include "config/schema.h"
#include "model/channels.h"
#include "model/effect_library.h"

namespace recoil::analysis {
using namespace detail;

Diagnosis diagnose(const std::vector<Experiment>& fit, const std::vector<Experiment>& holdout,
                   const DiagnoseOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  if (fit.empty()) throw InputError("diagnose: no --data file given");
  for (const auto& c : o.candidates) model::effect_spec(c);  // unknown names: InputError
  const bool has_holdout = !holdout.empty();
  // Every file's grid within the limits before any fit (the fits check theirs again).
  for (const auto* files : {&fit, &holdout})
    for (const auto& e : *files)
      check_observation_size(e.config.run_limits, e.data, scoring_observation(o.max_time_offset));
  Context x{fit, has_holdout ? holdout : fit, has_holdout, o, {}, {}, {}};
  // The candidates are switched on in the configuration, so the model must honour its effects.
  x.build = o.build_model ? o.build_model : BuildFn(config::build_model);
  x.candidates = !o.effects ? std::vector<std::string>{} : o.candidates.empty() ? model::effect_names() : o.candidates;
  x.base.fit_time_offset = true;
  x.base.max_time_offset = o.max_time_offset;
  x.base.threads = o.threads;
  x.base.build_model = x.build;
  x.base.solver.max_iterations = o.max_iterations;
  if (o.wall_budget_s > 0.0)  // every fit stops at its best point when the budget is spent
    x.base.solver.deadline = budget::after(x.started, o.wall_budget_s);

  Diagnosis out;
  out.budget.limit_s = o.wall_budget_s > 0.0 ? o.wall_budget_s : 0.0;
  x.budget = &out.budget;
  for (const auto& e : fit) out.fit_files.push_back(e.data.name);
  for (const auto& e : x.scoring) out.scoring_files.push_back(e.data.name);
  out.scoring = has_holdout ? "holdout" : "in-sample (no --holdout files)";
  {
    std::vector<std::string> all;
    for (const auto& e : fit) all.insert(all.end(), e.data.channels.begin(), e.data.channels.end());
    out.channels = model::ordered_channels(all);
  }

  auto lap0 = wall0;
  const auto lap = [&](const char* step) {
    const auto now = std::chrono::steady_clock::now();
    out.step_times.emplace_back(step, std::chrono::duration<double>(now - lap0).count());
    lap0 = now;
  };
  // 1-2: align and calibrate.
  const Recalibration rc = recalibrate(x, out);
  lap("calibration");
  // 3: localise.
  Localisation loc = localise(x, rc, out.channels);
  out.gap_after = std::move(loc.gap_after);
  out.localization = std::move(loc.ranked);
  out.max_z = loc.max_z;
  out.features = std::move(loc.features);
  out.phase_spans = std::move(loc.phase_spans);
  const Reference ref = score_reference(x, rc);
  out.nominal_heldout_gap = ref.nominal.gap;
  out.recalibrated_heldout_gap = ref.recalibrated.gap;
  lap("localise");
  // 3b: a held-out gap the fit's own parameter uncertainty explains is no gap.
  out.joint = joint_check(x, rc, ref, out.max_z);
  if (out.joint.tried) lap("joint");
  const bool no_gap = is_no_gap(o.thresholds, rc, ref, out.max_z) || out.joint.explains;
  // 4: reconstruct.
  if (!x.out_of_time("reconstruct", "the missing generalized force"))
    out.forces = reconstruct(x, rc, out.phase_spans, out.failures);
  lap("reconstruct");
  // 5: screen (library effects, then the parameter and sensor candidates).
  const std::vector<ExtraCause> causes = extra_causes(out.channels, o, fit.front().config.params);
  out.candidates = screen(x, rc, causes);
  lap("screen");
  // 6: refit the best screened candidates and the generic control; score them.
  if (!no_gap) {
    const Refitter refit(x, rc, ref);
    refit_candidates(x, rc, refit, causes, out.forces, out.candidates, out.control);
    lap("refit");
    second_cause(x, rc, refit, causes, out);
    lap("second");
  }
  for (const auto& c : out.candidates)
    if (c.failure) out.failures.push_back(*c.failure);
  if (out.control.failure) out.failures.push_back(*out.control.failure);
  out.overlays = overlays(x, ref, out.candidates);
  // 7: the verdict.
  out.verdict = decide(out, o.thresholds, no_gap, has_holdout);
  lap("verdict");
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

}  // namespace recoil::analysis
