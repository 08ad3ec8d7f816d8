// Step 7 of the diagnosis: the verdict, and the overlays the report draws.
#include "analysis/diagnose_steps.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <optional>

#include <Eigen/SVD>

#include "common/error.h"
#include "config/schema.h"
#include "model/breech.h"
#include "model/channels.h"
#include "model/effect_library.h"

namespace recoil::analysis::detail {

// Overlays of nominal, recalibrated and best candidate on the scoring files.
std::vector<Overlay> overlays(const Context& x, const Reference& ref, const std::vector<CandidateFit>& candidates) {
  const CandidateFit* best = !candidates.empty() && candidates.front().refitted ? &candidates.front() : nullptr;
  std::vector<Overlay> out;
  for (size_t f = 0; f < x.scoring.size(); ++f) {
    Overlay ov;
    ov.file = x.scoring[f].data.name;
    ov.channels = x.scoring[f].data.channels;
    ov.t = x.scoring[f].data.t;
    ov.data = x.scoring[f].data.values;
    ov.nominal = ref.nominal.values[f];
    ov.recalibrated = ref.recalibrated.values[f];
    if (best && f < best->heldout_values.size()) ov.best = best->heldout_values[f];
    out.push_back(std::move(ov));
  }
  return out;
}

}  // namespace recoil::analysis::detail

namespace recoil::analysis {
using namespace detail;

// Step 7: the verdict, from the ranked candidates and the control.
Verdict decide(const Diagnosis& d, const Thresholds& T, bool no_gap, bool has_holdout) {
  Verdict v;
  if (!d.localization.empty()) v.where = d.localization.front();
  if (no_gap) {
    v.status = VerdictStatus::NoGap;
    return v;
  }
  const CandidateFit* best = !d.candidates.empty() && d.candidates.front().refitted ? &d.candidates.front() : nullptr;
  // Both at the noise floor, the shrink (capped at 1) cannot separate the best from the
  // control: the tie goes to the named explanation, never against it.
  const auto at_noise = [&](const CandidateFit& c) { return c.refitted && c.heldout_gap <= T.attributed_gap; };
  const bool tie_at_noise = best && at_noise(*best) && at_noise(d.control);
  if (!best || best->heldout_shrink < T.partial_shrink ||
      (!covers(*best, d.control) && !tie_at_noise &&
       best->heldout_shrink < d.control.heldout_shrink + T.control_margin)) {
    v.status = VerdictStatus::NotExplained;
    return v;
  }
  v.cause = best->cause;
  v.params = best->params;
  v.ci95 = best->ci95;
  v.heldout_shrink = best->heldout_shrink;
  // Within scatter: a second effect predicts the held-out data about as well; or the two
  // rank the other way round in sample (the second fits the fitting files better) while
  // the second still explains a real part of the held-out gap.
  const CandidateFit* rival = nullptr;
  for (size_t i = 1; i < d.candidates.size() && !rival; ++i) {
    const CandidateFit& c = d.candidates[i];
    if (!c.refitted || (d.second && c.cause == d.second->cause)) continue;  // a co-cause is no rival
    if (c.heldout_shrink >= best->heldout_shrink - T.ambiguous_margin && c.heldout_shrink >= T.attributed_shrink) {
      rival = &c;
    } else if (has_holdout && c.fit_gap < best->fit_gap && c.heldout_shrink >= T.partial_shrink) {
      rival = &c;
      v.ranking_reversed = true;
    }
  }
  if (rival) {
    v.status = VerdictStatus::Ambiguous;
    v.alternatives.push_back(rival->cause);
    for (size_t i = 1; i < d.candidates.size(); ++i)
      if (&d.candidates[i] != rival && d.candidates[i].refitted &&
          d.candidates[i].heldout_shrink >= best->heldout_shrink - T.ambiguous_margin)
        v.alternatives.push_back(d.candidates[i].cause);
    v.separate = {best->cause, rival->cause};
    return v;
  }
  // The causes kept: the best, and a second where a compound gap was found.
  const auto cause_of = [](const CandidateFit& c) { return Cause{c.cause, c.params, c.ci95, c.heldout_shrink}; };
  const CandidateFit* second = d.second ? &*d.second : nullptr;
  // With a second cause, the first's parameters are those of the joint fit (alone, it also
  // absorbed some of the second's signature).
  if (second && d.first_in_pair) {
    v.params = d.first_in_pair->params;
    v.ci95 = d.first_in_pair->ci95;
    v.effects.push_back(cause_of(*d.first_in_pair));
    v.effects.back().heldout_shrink = best->heldout_shrink;
  } else {
    v.effects.push_back(cause_of(*best));
  }
  if (second) v.effects.push_back(cause_of(*second));
  if (second) v.second_alternatives = d.second_alternatives;
  if (second) v.first_alternatives = d.first_alternatives;
  // What remains after every cause kept, and whether any of them is caged.
  const double left = second ? second->heldout_gap : best->heldout_gap;
  const CandidateFit& first = second && d.first_in_pair ? *d.first_in_pair : *best;
  const bool any_caged = !caged(first).empty() || (second && !caged(*second).empty());
  const double shrink =
      second && d.recalibrated_heldout_gap > 0.0 ? 1.0 - left / d.recalibrated_heldout_gap : best->heldout_shrink;
  const bool near_noise = left <= T.attributed_gap || shrink >= T.dominant_shrink;
  v.status =
      shrink >= T.attributed_shrink && near_noise && !any_caged ? VerdictStatus::Attributed : VerdictStatus::Partial;
  return v;
}

const char* to_string(VerdictStatus s) {
  switch (s) {
    case VerdictStatus::NoGap:
      return "no_gap";
    case VerdictStatus::Attributed:
      return "attributed";
    case VerdictStatus::Ambiguous:
      return "ambiguous";
    case VerdictStatus::Partial:
      return "partial";
    case VerdictStatus::NotExplained:
      return "not_explained";
  }
  return "not_explained";
}

double gap_of(double ss, std::size_t n) {
  if (n == 0) return 0.0;
  return std::sqrt(std::max(0.0, ss / static_cast<double>(n) - 1.0));
}

}  // namespace recoil::analysis
