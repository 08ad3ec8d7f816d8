// Step 6b of the diagnosis: a compound gap.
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

// ---------------------------------------------------------------------------------------
// Step 6b: a compound gap. The gap the first cause leaves is localised again (the best other
// candidates re-screened on top of its refitted model); the best of those refitted jointly with
// it and the calibration parameters, scored on the held-out files; kept if the gap shrinks.
// ---------------------------------------------------------------------------------------
namespace {

// `to` with the calibration parameters of `from`.
config::Config with_calibration_of(const config::Config& from, config::Config to) {
  for (const auto& path : default_fit_keys()) {
    const config::Key* k = config::find_key_path(path);
    if (const auto v = k ? k->get(from) : std::nullopt) k->set(to, *v);
  }
  return to;
}

// A configuration with the library effects among `fits` switched on at their values.
config::Config with_effects(config::Config c, const std::vector<const CandidateFit*>& fits) {
  for (const auto* f : fits)
    if (f->cause.kind == CauseKind::Effect) c = with_effect(c, f->cause.effect, f->params);
  return c;
}

// The first cause fixed where its refit left it, on every fitting file: the model (and the
// measurement chain) every re-screen starts from, and its cost there. Filled in place: its
// build and observe hooks point at `value`.
struct FirstFixed {
  const CandidateFit* fit = nullptr;
  std::string name;
  const ExtraCause* extra = nullptr;
  double value = 0;
  std::vector<Experiment> exps;
  BuildFn build;
  ObserveFn observe;
  double cost = 0;
};

void fix_first(const Context& x, const std::vector<ExtraCause>& causes, const CandidateFit& first, FirstFixed& f) {
  f.fit = &first;
  f.name = to_string(first.cause);
  f.extra = extra_named(causes, first.cause);
  f.value = f.extra ? first.params.at(f.extra->var.name) : 0.0;
  f.exps = with_config(
      x.fit, [&](const config::Config& cc) { return with_effects(with_calibration_of(first.config, cc), {&first}); });
  f.build = x.build;
  if (f.extra && f.extra->id.kind == CauseKind::Parameter)
    f.build = [&x, &f](const config::Config& cc) {
      model::Model m = x.build(cc);
      apply_parameter(m, *f.extra, f.value);
      return m;
    };
  if (f.extra && f.extra->id.kind == CauseKind::Sensor) chain_sensor(f.observe, {f.extra, 0, &f.value});
  CalibrationOptions co = x.base;
  co.fit.clear();
  co.build_model = f.build;
  co.observe_extra = f.observe;
  co.solver.max_iterations = 1;
  f.cost = calibrate(f.exps, co).cost;
}

// A candidate re-screened on top of the first: its own parameters, and the share of the
// first's cost it removes.
struct Pick {
  CandidateFit fit;
  double reduction = 0;
};

// c's own parameters fitted on top of the first (the first's model fixed).
Pick rescreen_one(const Context& x, const std::vector<ExtraCause>& causes, const FirstFixed& f, const CandidateFit& c,
                  int threads) {
  const ExtraCause* extra = extra_named(causes, c.cause);
  CalibrationOptions co = x.base;
  co.fit.clear();
  co.threads = threads;
  co.build_model = f.build;
  co.observe_extra = f.observe;
  co.solver.max_iterations = std::min(x.o.max_iterations, 6);
  Pick p{c, 0.0};
  std::vector<Experiment> exps = f.exps;
  if (extra) {
    attach(co, *extra, extra->var.start);
  } else {
    co.fit = fitted_keys(c.cause.effect);
    exps = with_config(f.exps, [&](const config::Config& cc) { return with_effect(cc, c.cause.effect); });
  }
  const CalibrationResult r = calibrate(exps, co);
  p.reduction = f.cost > 0.0 ? 1.0 - r.cost / f.cost : 0.0;
  p.fit.params.clear();
  for (const auto& fp : r.params) p.fit.params[fp.key.substr(fp.key.rfind('.') + 1)] = fp.value;
  return p;
}

// Re-screen: the pool's own parameters on top of the first, side by side; by reduction.
std::vector<Pick> rescreen(const Context& x, const std::vector<ExtraCause>& causes, const FirstFixed& f,
                           Diagnosis& out) {
  std::vector<const CandidateFit*> pool;
  for (const auto& c : out.candidates) {
    if (x.o.second_pool > 0 && static_cast<int>(pool.size()) >= x.o.second_pool) break;
    if (&c == f.fit || c.failure || c.cause.kind == CauseKind::Control || c.cause == f.fit->cause) continue;
    pool.push_back(&c);
  }
  std::vector<std::optional<Pick>> screened(pool.size());
  std::vector<std::optional<Failure>> screen_failed(pool.size());
  x.side_by_side(
      pool.size(),
      [&](size_t i) {
        const std::string what = to_string(pool[i]->cause) + " on top of " + f.name;
        if (x.out_of_time("second", what)) return false;
        x.say("re-screening " + what);
        return true;
      },
      [&](size_t i, int threads) {
        try {
          screened[i] = rescreen_one(x, causes, f, *pool[i], threads);
        } catch (const SimulationError& e) {
          screen_failed[i] = Failure{"second", to_string(pool[i]->cause), e.what()};
        }
      });
  std::vector<Pick> picks;
  for (size_t i = 0; i < pool.size(); ++i) {
    if (screen_failed[i]) out.failures.push_back(*screen_failed[i]);
    if (screened[i]) picks.push_back(std::move(*screened[i]));
  }
  std::stable_sort(picks.begin(), picks.end(), [](const Pick& a, const Pick& b) { return a.reduction > b.reduction; });
  return picks;
}

// The joint refits: the second_refit best picks, and any further one that the re-screen ranks
// near the best (at least half its reduction, up to second_refit_max): look-alikes of the
// true second (a P_max scale, t_m and a gas after-effect on top of a spring preload) re-screen
// within a few percent of each other, and only the joint fit tells them apart.
int joint_count(const DiagnoseOptions& o, const std::vector<Pick>& picks) {
  int n_joint = std::min<int>(o.second_refit, static_cast<int>(picks.size()));
  while (n_joint < std::min<int>(o.second_refit_max, static_cast<int>(picks.size())) &&
         picks[static_cast<size_t>(n_joint)].reduction >= 0.5 * picks.front().reduction)
    ++n_joint;
  return n_joint;
}

// The joint fit of causes a and b with the calibration parameters, from a's refitted point:
// both as fitted jointly (their params, ci95, at_bound), b's heldout_gap that of both and its
// heldout_shrink its own (1 - gap of both / gap of a alone); `joint` the pair's own record
// (second_tried). No pair where the model fails (`failure`).
struct Pair {
  CandidateFit first, second;
};
struct Joint {
  std::optional<Pair> pair;
  CandidateFit joint;
  std::optional<Failure> failure;
};

// c's own parameters from the joint fit r (the extra variables come last, a's before b's:
// `from_end` counts from there).
CandidateFit own_params(const CandidateFit& c, const ExtraCause* extra, size_t from_end, const CalibrationResult& r) {
  CandidateFit f = c;
  f.refitted = true;
  f.params.clear();
  f.ci95.clear();
  f.at_bound.clear();
  for (size_t j = 0; j < r.params.size(); ++j) {
    const auto& fp = r.params[j];
    const bool mine = extra ? j == r.params.size() - from_end : fp.key.starts_with("effects." + c.cause.effect + ".");
    if (!mine) continue;
    const std::string pname = fp.key.substr(fp.key.rfind('.') + 1);
    f.params[pname] = fp.value;
    if ((fp.lo95 || fp.hi95) && !r.budget_exhausted) f.ci95[pname] = interval_of(fp);
    if (fp.at_bound) f.at_bound.push_back(pname);
  }
  return f;
}

// The pair's record from the joint fit r: each cause's own parameters, the second's scores.
Pair pair_of(const CandidateFit& a, const CandidateFit& b, const ExtraCause* a_extra, const ExtraCause* b_extra,
             const CalibrationResult& r, CandidateFit& joint) {
  CandidateFit s2 = own_params(b, b_extra, 1, r);
  CandidateFit s1 = own_params(a, a_extra, b_extra ? 2 : 1, r);
  s2.fit_gap = joint.fit_gap;
  s2.heldout_gap = joint.heldout_gap;
  s2.delta_bic = joint.delta_bic;
  s2.heldout_values = joint.heldout_values;
  s2.heldout_shrink = a.heldout_gap > 0.0 ? 1.0 - joint.heldout_gap / a.heldout_gap : 0.0;
  joint.heldout_shrink = s2.heldout_shrink;
  return Pair{std::move(s1), std::move(s2)};
}

Joint joint_fit(const Context& x, const Recalibration& rc, const Refitter& refit, const std::vector<ExtraCause>& causes,
                const CandidateFit& a, const CandidateFit& b, int threads) {
  const ExtraCause* a_extra = extra_named(causes, a.cause);
  const ExtraCause* b_extra = extra_named(causes, b.cause);
  Joint out_j;
  CandidateFit& joint = out_j.joint;
  joint.cause = CauseId::of_pair(a.cause, b.cause);
  CalibrationOptions co = x.base;
  co.fit = x.base.fit;
  co.threads = threads;
  size_t k_extra = 0;
  for (const auto* c : {&a, &b}) {
    if (c->cause.kind != CauseKind::Effect) continue;
    const auto keys = fitted_keys(c->cause.effect);
    co.fit.insert(co.fit.end(), keys.begin(), keys.end());
    k_extra += keys.size();
  }
  std::vector<const ExtraCause*> extras;
  std::vector<double> fitted;
  for (const auto& [c, e] : {std::pair{&a, a_extra}, std::pair{&b, b_extra}})
    if (e) {
      extras.push_back(e);
      fitted.push_back(c->params.at(e->var.name));
      attach(co, *e, fitted.back());
      ++k_extra;
    }
  const BuildFn build = [&](const config::Config& cc) {
    model::Model m = x.build(cc);
    for (size_t j = 0; j < extras.size(); ++j)
      if (extras[j]->id.kind == CauseKind::Parameter) apply_parameter(m, *extras[j], fitted[j]);
    return m;
  };
  ObserveFn obs;
  for (size_t j = 0; j < extras.size(); ++j)
    if (extras[j]->id.kind == CauseKind::Sensor) chain_sensor(obs, {extras[j], 0, &fitted[j]});
  const std::vector<const CandidateFit*> both{&a, &b};
  const auto start = with_config(
      x.fit, [&](const config::Config& cc) { return with_effects(with_calibration_of(a.config, cc), both); });
  try {
    const CalibrationResult r = refit(
        joint, {start}, co,
        [&](const CalibrationResult& rr) {
          for (size_t j = 0; j < extras.size(); ++j) fitted[j] = rr.params[rr.params.size() - extras.size() + j].value;
          return with_config(x.scoring, [&](const config::Config& cc) {
            return apply_fit(with_effects(apply_fit(cc, rc.cal), both), rr);
          });
        },
        build, k_extra, obs);
    out_j.pair = pair_of(a, b, a_extra, b_extra, r, joint);
  } catch (const SimulationError& e) {
    out_j.failure = Failure{"second", to_string(joint.cause), e.what()};
  }
  return out_j;
}

using Tries = std::vector<std::pair<const CandidateFit*, const CandidateFit*>>;

// The pairs (a, b) fitted side by side; each tried one recorded in order (second_tried, or a
// failure). None where the budget is spent.
std::vector<std::optional<Pair>> joint_fits(const Context& x, const Recalibration& rc, const Refitter& refit,
                                            const std::vector<ExtraCause>& causes, const Tries& ab, Diagnosis& out) {
  std::vector<std::optional<Joint>> done(ab.size());
  x.side_by_side(
      ab.size(),
      [&](size_t i) {
        const std::string what = to_string(ab[i].first->cause) + " and " + to_string(ab[i].second->cause);
        if (x.out_of_time("second", what + " jointly")) return false;
        x.say("refitting " + what + " jointly");
        return true;
      },
      [&](size_t i, int threads) { done[i] = joint_fit(x, rc, refit, causes, *ab[i].first, *ab[i].second, threads); });
  std::vector<std::optional<Pair>> pairs(ab.size());
  for (size_t i = 0; i < ab.size(); ++i) {
    if (!done[i]) continue;
    if (done[i]->failure) {
      out.failures.push_back(*done[i]->failure);
      continue;
    }
    out.second_tried.push_back(done[i]->joint);
    pairs[i] = std::move(done[i]->pair);
  }
  return pairs;
}

// The pair kept: the lowest held-out gap among those whose second shrinks what the first
// leaves by second_shrink (nullptr: none). Seconds that explain what remains about as well
// (within ambiguous_margin of the kept one's own shrink, none caged) are named beside it, as
// the first's rivals are.
const Pair* keep_pair(const Thresholds& T, const std::vector<Pair>& pairs, Diagnosis& out) {
  const Pair* kept_pair = nullptr;
  for (const auto& p : pairs)
    if (p.second.heldout_shrink >= T.second_shrink &&
        (!kept_pair || p.second.heldout_gap < kept_pair->second.heldout_gap))
      kept_pair = &p;
  if (!kept_pair) return nullptr;
  const CandidateFit* kept = &kept_pair->second;
  out.second = *kept;
  out.first_in_pair = kept_pair->first;
  for (const auto& p : pairs)
    if (const CandidateFit& s2 = p.second; &s2 != kept && s2.heldout_shrink >= T.second_shrink &&
                                           s2.heldout_shrink >= kept->heldout_shrink - T.ambiguous_margin &&
                                           caged(s2).empty())
      out.second_alternatives.push_back(s2.cause);
  return kept_pair;
}

// The first's look-alikes (alone within ambiguous_margin of its shrink: a rail friction beside
// a spring preload) refitted jointly with the kept second: one that explains as much with it
// is named beside the first, since the data cannot tell which of the two it is.
void first_lookalikes(const Context& x, const Recalibration& rc, const Refitter& refit,
                      const std::vector<ExtraCause>& causes, const CandidateFit& first, const CandidateFit& second_fit,
                      Diagnosis& out) {
  const Thresholds& T = x.o.thresholds;
  const double pair_gap = second_fit.heldout_gap;
  std::vector<const CandidateFit*> rivals;
  for (size_t i = 1; i < out.candidates.size() && rivals.size() < 2; ++i) {
    const CandidateFit& c = out.candidates[i];
    if (!c.refitted || c.failure || c.cause == second_fit.cause ||
        c.heldout_shrink < first.heldout_shrink - T.ambiguous_margin || c.heldout_shrink < T.partial_shrink)
      continue;
    rivals.push_back(&c);
  }
  Tries tries;
  for (const auto* c : rivals) tries.emplace_back(c, &second_fit);
  const auto with_rivals = joint_fits(x, rc, refit, causes, tries, out);
  const double reference = out.recalibrated_heldout_gap;
  for (size_t i = 0; i < rivals.size(); ++i)
    if (with_rivals[i] && reference > 0.0 &&
        with_rivals[i]->second.heldout_gap <= pair_gap + T.ambiguous_margin * reference)
      out.first_alternatives.push_back(rivals[i]->cause);
}

}  // namespace

void second_cause(const Context& x, const Recalibration& rc, const Refitter& refit,
                  const std::vector<ExtraCause>& causes, Diagnosis& out) {
  const Thresholds& T = x.o.thresholds;
  const CandidateFit* first =
      !out.candidates.empty() && out.candidates.front().refitted ? &out.candidates.front() : nullptr;
  if (!first || first->heldout_shrink < T.partial_shrink || first->heldout_gap <= T.attributed_gap) return;
  if (x.out_of_time("second", "on top of " + to_string(first->cause))) return;
  FirstFixed fixed;
  fix_first(x, causes, *first, fixed);
  const std::vector<Pick> picks = rescreen(x, causes, fixed, out);
  const int n_joint = joint_count(x.o, picks);
  Tries tries;
  for (int i = 0; i < n_joint && picks[static_cast<size_t>(i)].reduction > 0.0; ++i)
    tries.emplace_back(first, &picks[static_cast<size_t>(i)].fit);
  std::vector<Pair> pairs;  // each joint fit, as fitted
  for (auto& p : joint_fits(x, rc, refit, causes, tries, out))
    if (p) pairs.push_back(std::move(*p));
  const Pair* kept = keep_pair(T, pairs, out);
  if (!kept) return;
  const CandidateFit second_fit = kept->second;
  first_lookalikes(x, rc, refit, causes, *first, second_fit, out);
}

}  // namespace recoil::analysis::detail
