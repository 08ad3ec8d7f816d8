// Steps 5-6 of the diagnosis: every candidate screened, the best refitted with the control.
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

// Step 5: every candidate's own parameters fitted on top of the recalibrated model. A
// candidate whose screen fails is recorded as failed and ranks last.
std::vector<CandidateFit> screen(const Context& x, const Recalibration& rc, const std::vector<ExtraCause>& causes) {
  // The parameter and sensor candidates first, then the library's effects: one job each.
  const std::size_t n_extra = causes.size();
  const auto id_of = [&](std::size_t i) {
    return i < n_extra ? causes[i].id : CauseId::of_effect(x.candidates[i - n_extra]);
  };
  const auto name_of = [&](std::size_t i) { return to_string(id_of(i)); };
  std::vector<std::optional<CandidateFit>> slots(n_extra + x.candidates.size());
  if (n_extra > 0) x.say("screening " + std::to_string(n_extra) + " parameter and sensor candidates");
  x.side_by_side(
      slots.size(),
      [&](std::size_t i) {
        if (x.out_of_time("screen", name_of(i))) return false;
        if (i >= n_extra) x.say("screening " + name_of(i));
        return true;
      },
      [&](std::size_t i, int threads) {
        CandidateFit c;
        c.cause = id_of(i);
        CalibrationOptions co = x.base;
        co.threads = threads;
        try {
          if (i < n_extra) {
            const ExtraCause& cause = causes[i];
            co.fit.clear();
            attach(co, cause, cause.var.start);
            // One variable (and the offsets), nearly linear near "no error": a few iterations rank it.
            co.solver.max_iterations = std::min(x.o.max_iterations, 3);
            const CalibrationResult r = calibrate(rc.recal, co);
            c.screen_reduction = rc.cal.cost > 0.0 ? 1.0 - r.cost / rc.cal.cost : 0.0;
            c.config = rc.recal.front().config;
            c.params[cause.var.name] = r.params.back().value;
          } else {
            co.fit = fitted_keys(c.cause.effect);
            co.solver.max_iterations = std::min(x.o.max_iterations, 8);
            const auto exps =
                with_config(rc.recal, [&](const config::Config& cc) { return with_effect(cc, c.cause.effect); });
            const CalibrationResult r = calibrate(exps, co);
            c.screen_reduction = rc.cal.cost > 0.0 ? 1.0 - r.cost / rc.cal.cost : 0.0;
            c.config = apply_fit(exps.front().config, r);
            for (const auto& p : r.params) c.params[p.key.substr(p.key.rfind('.') + 1)] = p.value;
          }
        } catch (const SimulationError& e) {
          c.failure = Failure{"screen", to_string(c.cause), e.what()};
        }
        slots[i] = std::move(c);
      });
  std::vector<CandidateFit> out;
  for (auto& c : slots)
    if (c) out.push_back(std::move(*c));
  std::stable_sort(out.begin(), out.end(), [](const CandidateFit& a, const CandidateFit& b) {
    if (a.failure.has_value() != b.failure.has_value()) return !a.failure;
    return a.screen_reduction > b.screen_reduction;
  });
  return out;
}

// Step 6: a joint refit with the calibration parameters from one or more starts (the lowest
// cost kept; a start where the model fails is skipped), scored on the scoring files.
Refitter::Refitter(const Context& x, const Recalibration& rc, const Reference& ref) : x_(x), rc_(rc), ref_(ref) {
  size_t n_fit = 0;
  for (const auto& e : x.fit)
    for (const auto& col : e.data.values) n_fit += col.size();
  log_n_ = std::log(static_cast<double>(n_fit));
}

CalibrationResult Refitter::operator()(
    CandidateFit& c, const std::vector<std::vector<Experiment>>& starts, const CalibrationOptions& co,
    const std::function<std::vector<Experiment>(const CalibrationResult&)>& scoring_of, const BuildFn& scoring_build,
    size_t k_extra, const ObserveFn& scoring_observe) const {
  // The starts side by side, co's threads shared among them (a fit's Jacobian keeps about 1.4
  // of 2 cores busy; two fits at once, both): the same results, since neither a fit nor the
  // pick of the lowest cost depends on the threads or their order. Each start has a thread of
  // its own even where co has one (a refit among others side by side): when the step's last
  // refit runs alone, its starts still fill both cores (3-5 % less wall time, measured).
  const int cores = thread_count(co.threads);
  const int side_by_side = static_cast<int>(starts.size());
  CalibrationOptions each = co;
  each.threads = std::max(1, cores / std::max(1, side_by_side));
  std::vector<std::optional<CalibrationResult>> fits(starts.size());
  std::vector<std::string> failures(starts.size());
  parallel_for(starts.size(), side_by_side, [&](std::size_t i) {
    try {
      fits[i] = calibrate(starts[i], each);
    } catch (const SimulationError& e) {
      failures[i] = e.what();
    }
  });
  std::optional<CalibrationResult> best_fit;
  std::string failure;
  for (std::size_t i = 0; i < starts.size(); ++i) {
    if (!fits[i])
      failure = failures[i];
    else if (!best_fit || fits[i]->cost < best_fit->cost)
      best_fit = std::move(fits[i]);
  }
  if (!best_fit) throw SimulationError(failure);
  const CalibrationResult& r = *best_fit;
  x_.unfinished(r, to_string(c.cause));
  c.refitted = true;
  c.fit_gap = gap_of(2.0 * r.cost, r.residuals);
  c.delta_bic = 2.0 * (r.cost - rc_.cal.cost) + static_cast<double>(k_extra) * log_n_;
  c.params.clear();
  for (const auto& p : r.params) {
    if (std::find(default_fit_keys().begin(), default_fit_keys().end(), p.key) != default_fit_keys().end()) continue;
    const std::string pname = p.key.substr(p.key.rfind('.') + 1);
    c.params[pname] = p.value;
    if ((p.lo95 || p.hi95) && !r.budget_exhausted) c.ci95[pname] = interval_of(p);  // none before convergence
    if (p.at_bound) c.at_bound.push_back(pname);
  }
  // The held-out offsets start where the recalibrated model's scan and fit put them; a sensor
  // candidate, which moves a channel in time itself, scans them anew through its own chain.
  const Score s = score(scoring_of(r), scoring_build, x_.o, scoring_observe, co.threads,
                        scoring_observe ? nullptr : &ref_.recalibrated.offsets);
  c.heldout_gap = s.gap;
  c.heldout_values = s.values;
  const double reference = ref_.recalibrated.gap;
  c.heldout_shrink = reference > 0.0 ? 1.0 - s.gap / reference : 0.0;
  return r;
}

// The joint refit of a parameter or sensor candidate, from the recalibrated and the nominal
// calibration parameters (its variable where the screen left it), scored with its value fixed.
void refit_extra(const Context& x, const Recalibration& rc, const Refitter& refit, const ExtraCause& cause, int threads,
                 CandidateFit& c) {
  CalibrationOptions co = x.base;
  co.fit = x.base.fit;
  co.threads = threads;
  attach(co, cause, c.params.at(cause.var.name));
  double fitted = c.params.at(cause.var.name);
  const BuildFn build = cause.id.kind != CauseKind::Parameter ? x.build : BuildFn([&](const config::Config& cc) {
    model::Model m = x.build(cc);
    apply_parameter(m, cause, fitted);
    return m;
  });
  ObserveFn obs;
  if (cause.id.kind == CauseKind::Sensor) chain_sensor(obs, {&cause, 0, &fitted});
  const auto r = refit(
      c, {rc.recal, x.fit}, co,
      [&](const CalibrationResult& rr) {
        fitted = rr.params.back().value;
        return with_config(x.scoring, [&](const config::Config& cc) { return apply_fit(apply_fit(cc, rc.cal), rr); });
      },
      build, 1, obs);
  c.config = apply_fit(rc.recal.front().config, r);
}

// The generic control: one constant force on the window of the largest reconstructed gap
// (the coordinate whose windows explain most, and in it the window of the largest z).
// Its index in `forces` (which are in all_windows() order).
size_t control_window(const std::vector<ForceWindow>& forces) {
  double best_red = -1.0;
  for (const auto& f : forces) best_red = std::max(best_red, f.reduction);
  size_t best = 0;
  double best_z = -1.0;
  for (size_t j = 0; j < forces.size(); ++j) {
    if (forces[j].reduction < best_red) continue;
    const double z = std::isfinite(forces[j].se) && forces[j].se > 0.0 ? std::abs(forces[j].force) / forces[j].se : 0.0;
    if (z > best_z) best_z = z, best = j;
  }
  return best;
}

// The control's refit on window `at` of forces (c: its effect and window set), from the
// reconstructed force there.
void refit_control(const Context& x, const Recalibration& rc, const Refitter& refit,
                   const std::vector<ForceWindow>& forces, size_t at, int threads, CandidateFit& c) {
  const Window w = all_windows()[at];
  CalibrationOptions co = x.base;
  co.fit = x.base.fit;
  co.threads = threads;
  const double sc = force_scale(w.coordinate);
  co.extra.push_back({"F", forces[at].force, -1e4 * sc, 1e4 * sc, sc});
  co.add_extra = [w](model::Model& m, const std::vector<double>& v) {
    m.effects.push_back(window_force(w.coordinate, w.phase, v[0]));
  };
  double fitted_force = 0.0;
  BuildFn control_build = [&](const config::Config& cc) {
    model::Model m = x.build(cc);
    m.effects.push_back(window_force(w.coordinate, w.phase, fitted_force));
    return m;
  };
  try {
    refit(
        c, {rc.recal}, co,
        [&](const CalibrationResult& rr) {
          fitted_force = rr.params.back().value;
          return with_config(x.scoring, [&](const config::Config& cc) { return apply_fit(apply_fit(cc, rc.cal), rr); });
        },
        control_build, 1);
  } catch (const SimulationError& e) {
    c.refitted = false;
    c.failure = Failure{"control", to_string(c.cause), e.what()};
  }
}

// The refit of effect candidate c with the calibration parameters (`threads` threads).
void refit_effect(const Context& x, const Recalibration& rc, const Refitter& refit, int threads, CandidateFit& c) {
  CalibrationOptions co = x.base;
  co.fit = x.base.fit;
  co.threads = threads;
  const std::string& effect = c.cause.effect;
  const auto keys = fitted_keys(effect);
  co.fit.insert(co.fit.end(), keys.begin(), keys.end());
  // Two starts, the effect where the screen left it in both: the calibration parameters
  // where the nominal fit left them, and at their nominal values (the nominal fit may have
  // bent them to mimic the effect, e.g. a stiffer, more damped backstop for a rail
  // friction: a basin the joint fit should also be tried outside of).
  const std::map<std::string, double> start = c.params;
  const auto from_recal =
      with_config(rc.recal, [&](const config::Config& cc) { return with_effect(cc, effect, start); });
  const auto from_nominal =
      with_config(x.fit, [&](const config::Config& cc) { return with_effect(cc, effect, start); });
  try {
    const auto r = refit(
        c, {from_recal, from_nominal}, co,
        [&](const CalibrationResult& rr) {
          return with_config(x.scoring, [&](const config::Config& cc) {
            return apply_fit(with_effect(apply_fit(cc, rc.cal), effect, start), rr);
          });
        },
        x.build, keys.size());
    c.config = apply_fit(from_recal.front().config, r);
  } catch (const SimulationError& e) {
    c.refitted = false;
    c.failure = Failure{"refit", effect, e.what()};
    x.say("  " + effect + ": the refit failed (" + std::string(e.what()) + ")");
  }
}

// Step 6: the best screened candidates refitted, and the generic control, side by side.
void refit_candidates(const Context& x, const Recalibration& rc, const Refitter& refit,
                      const std::vector<ExtraCause>& causes, const std::vector<ForceWindow>& forces,
                      std::vector<CandidateFit>& candidates, CandidateFit& control) {
  const auto start_one = [&](const CandidateFit& c) {
    if (c.failure) return false;                                   // its screen failed: nothing to start from
    if (x.out_of_time("refit", to_string(c.cause))) return false;  // stays screened only
    x.say("refitting " + to_string(c.cause) + " with the calibration parameters");
    return true;
  };
  const auto refit_one = [&](CandidateFit& c, int threads) {
    if (c.cause.kind == CauseKind::Effect) return refit_effect(x, rc, refit, threads, c);
    try {
      refit_extra(x, rc, refit, *extra_named(causes, c.cause), threads, c);
    } catch (const SimulationError& e) {
      c.refitted = false;
      c.failure = Failure{"refit", to_string(c.cause), e.what()};
    }
  };
  // The best n_refit, then the control (last, so that a spent budget lists it after them).
  control = CandidateFit{};
  control.cause = CauseId::of_control(std::nullopt);
  const size_t n_refit = std::min<size_t>(static_cast<size_t>(std::max(0, x.o.refit)), candidates.size());
  const size_t window = forces.empty() ? 0 : control_window(forces);
  x.side_by_side(
      n_refit + 1,
      [&](size_t i) {
        if (i < n_refit) return start_one(candidates[i]);
        if (x.out_of_time("control", "the generic control") || forces.empty()) return false;  // not refitted
        const Window w = all_windows()[window];
        control.cause = CauseId::of_control(ControlWindow{w.coordinate, w.phase});
        x.say("refitting the generic control (" + w.name() + ")");
        return true;
      },
      [&](size_t i, int threads) {
        if (i < n_refit) return refit_one(candidates[i], threads);
        refit_control(x, rc, refit, forces, window, threads, control);
      });
  // The two lag forms of one channel (a pure delay and a first-order low-pass of the same time
  // constant) look alike on slow signals and differ only in the impacts' transients, where the
  // screen from no lag sees little: a refitted lag brings the other form of its channel, started
  // at its fitted time, so that the joint fits tell them apart.
  std::vector<CandidateFit*> siblings;
  for (size_t i = 0; i < n_refit; ++i) {
    const CandidateFit& c = candidates[i];
    if (!c.refitted || c.cause.kind != CauseKind::Sensor || !c.cause.fault->lag_sibling) continue;
    const ExtraCause* cause = extra_named(causes, c.cause);
    const SensorFaultRow* other = find_sensor_fault(c.cause.fault->lag_sibling);
    const ExtraCause* sibling =
        cause && other ? extra_named(causes, CauseId::of_sensor(*other, c.cause.channel)) : nullptr;
    if (!sibling) continue;
    const auto it = std::find_if(candidates.begin() + static_cast<std::ptrdiff_t>(n_refit), candidates.end(),
                                 [&](const CandidateFit& f) { return f.cause == sibling->id; });
    if (it == candidates.end() || it->refitted || std::find(siblings.begin(), siblings.end(), &*it) != siblings.end())
      continue;
    const double lag = c.params.at(cause->var.name);
    it->params[sibling->var.name] = std::clamp(lag, sibling->var.lower, sibling->var.upper);
    siblings.push_back(&*it);
  }
  x.side_by_side(
      siblings.size(), [&](size_t i) { return start_one(*siblings[i]); },
      [&](size_t i, int threads) { refit_one(*siblings[i], threads); });
  // Refitted first, by held-out gap; then the screened ones, by screen; failed screens last.
  std::stable_sort(candidates.begin(), candidates.end(), [](const CandidateFit& a, const CandidateFit& b) {
    if (a.refitted != b.refitted) return a.refitted;
    if (a.refitted) return a.heldout_gap < b.heldout_gap;
    const bool screened_a = !a.failure || a.failure->step != "screen";
    const bool screened_b = !b.failure || b.failure->step != "screen";
    if (screened_a != screened_b) return screened_a;
    return a.screen_reduction > b.screen_reduction;
  });
}

}  // namespace recoil::analysis::detail
