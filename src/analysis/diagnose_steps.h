// Internal to the diagnosis (src/analysis/diagnose*.cc): what its steps share. diagnose.cc is the
// spine, one call per step; each step is a file of its own, in the order run:
//   diagnose_recalibrate.cc  steps 1-2: align, the visible keys, the recalibration, the held keys
//   diagnose_localise.cc     steps 3-4: the gap map, features, reference scores, the missing force
//   diagnose_refit.cc        steps 5-6: screen, refit the candidates and the generic control
//   diagnose_second.cc       step 6b: the compound gap (a second cause on top of the first)
//   diagnose_verdict.cc      step 7: overlays and the verdict
// and diagnose_model.cc the models, residuals and scores every step evaluates.
#pragma once
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "analysis/diagnose.h"
#include "analysis/observe.h"
#include "analysis/parallel.h"
#include "common/budget_clock.h"
#include "common/text.h"
#include "config/schema.h"
#include "model/effects.h"
#include "results/phases.h"

namespace recoil::analysis::detail {

// ---------------------------------------------------------------------------------------
// Window forces: the basis of the reconstructed force and of the generic control.
// ---------------------------------------------------------------------------------------
struct Window {
  model::Coordinate coordinate;
  model::Phase phase;
  std::string name() const { return std::string(model::name(coordinate)) + "@" + std::string(model::name(phase)); }
};

/// A constant generalized force `value` on `coordinate` during `phase`.
std::shared_ptr<const model::Effect> window_force(model::Coordinate coordinate, model::Phase phase, double value);

/// Windows that can act: a force on s while the slide is locked does nothing.
std::vector<Window> all_windows();

/// Force scale of a window's coordinate (fit variable u = force / scale).
double force_scale(model::Coordinate coordinate);

// ---------------------------------------------------------------------------------------
// Residuals of one experiment in noise units, with the phase of every sample.
// ---------------------------------------------------------------------------------------
struct FileResiduals {
  std::vector<std::vector<double>> r;      // [channel][sample]
  std::vector<std::vector<double>> model;  // [channel][sample] (SI)
  std::vector<model::Phase> phase;         // [sample] (before the first shot: recovery, at rest)
  std::vector<results::PhaseSpan> spans;
};

using BuildFn = std::function<model::Model(const config::Config&)>;
using ObserveFn = decltype(CalibrationOptions::observe_extra);

ObserveOptions scoring_observation(double max_offset);
Observation observe_at(const Experiment& e, const config::Config& c, double offset, double max_offset,
                       const BuildFn& build, const std::shared_ptr<const model::Effect>& extra = nullptr);
FileResiduals residuals_of(const Experiment& e, const config::Config& c, double offset, double max_offset,
                           const BuildFn& build, const std::shared_ptr<const model::Effect>& extra = nullptr);
std::vector<GapCell> gap_map(const std::vector<Experiment>& e, const std::vector<FileResiduals>& res,
                             const std::vector<std::string>& channels);
double sum_of_squares(const std::vector<FileResiduals>& res, size_t& n);
void add_features(const Experiment& e, const std::vector<std::vector<double>>& model,
                  std::vector<FeatureResidual>& out);

// ---------------------------------------------------------------------------------------
// Configurations and scores.
// ---------------------------------------------------------------------------------------
std::vector<Experiment> with_config(const std::vector<Experiment>& e,
                                    const std::function<config::Config(const config::Config&)>& f);
config::Config with_effect(config::Config c, const std::string& name, const std::map<std::string, double>& values = {});
std::vector<std::string> fitted_keys(const std::string& effect);

struct Score {
  double gap = 0;
  std::size_t n = 0;                                     // residuals
  std::vector<std::vector<std::vector<double>>> values;  // [file][channel][sample]
  std::vector<double> offsets;
};

/// The gap of `e` (configurations as given) with only each file's time offset refitted: the
/// held-out score. The offsets start at `offsets_from` (a score of the same files), else at the
/// best of calibrate()'s scan over the offset's range (CalibrationOptions::scan_time_offsets):
/// accelerations jump at the model's events, so the cost is not smooth in the offset over a
/// sample interval and a local fit from 0 can settle in the wrong piece.
Score score(const std::vector<Experiment>& e, const BuildFn& build, const DiagnoseOptions& o, const ObserveFn& obs = {},
            int threads = 0, const std::vector<double>* offsets_from = nullptr);

// ---------------------------------------------------------------------------------------
// Parameter and sensor candidates: one extra fit variable each, acting on the model's
// parameters (a wrong fixed parameter) or on one channel's measurement chain (a sensor fault).
// ---------------------------------------------------------------------------------------
struct ExtraCause {
  CauseId id;                        // a parameter or a sensor fault
  const config::Key* key = nullptr;  // parameter
  bool relative = true;              // parameter: a factor (else a difference)
  ExtraVariable var;                 // its fit variable (start: no error)
};

const ExtraCause* extra_named(const std::vector<ExtraCause>& causes, const CauseId& id);
void apply_parameter(model::Model& m, const ExtraCause& c, double v);
SensorFault fault_of(const ExtraCause& c, double v);
std::vector<ExtraCause> extra_causes(const std::vector<std::string>& channels, const DiagnoseOptions& o,
                                     const model::Params& nominal);

// The measurement chain of one or more sensor causes (observe() with all their faults): each
// at a fit variable (`var`, an index into the fit's extra variables) or at a value held
// elsewhere (`value`, read at each call: a refit updates it before scoring).
struct SensorChain {
  struct Link {
    const ExtraCause* cause;
    size_t var;
    const double* value;  // set: the fault's value is *value, not e[var]
  };
  std::vector<Link> links;
  Observation operator()(const model::Model& m, const config::Measurement& d, double offset, const ObserveOptions& oo,
                         const std::vector<double>& e) const {
    std::vector<SensorFault> faults;
    for (const auto& l : links) faults.push_back(fault_of(*l.cause, l.value ? *l.value : e[l.var]));
    return observe(m, d, offset, oo, faults);
  }
};

void chain_sensor(ObserveFn& fn, SensorChain::Link link);
void attach(CalibrationOptions& co, const ExtraCause& c, double start);
bool covers(const CandidateFit& candidate, const CandidateFit& control);
std::vector<std::string> caged(const CandidateFit& c);
std::string short_number(double v);

// ---------------------------------------------------------------------------------------
// The steps. Context: what every step reads.
// ---------------------------------------------------------------------------------------
struct Context {
  const std::vector<Experiment>& fit;
  const std::vector<Experiment>& scoring;  // the held-out files, or the fitting files
  bool has_holdout = false;
  const DiagnoseOptions& o;
  BuildFn build;
  CalibrationOptions base;  // every fit's settings (offsets fitted, threads, iterations)
  std::vector<std::string> candidates;
  budget::Clock::time_point started = budget::now();  // on the budget clock (common/budget_clock.h)
  TimeBudget* budget = nullptr;                       // where what the budget leaves out is recorded
  // Progress lines and the budget's records come from jobs side by side (side_by_side): one
  // at a time. Recursive: out_of_time says why it stops.
  mutable std::recursive_mutex lock{};

  void say(const std::string& m) const {
    const std::lock_guard<std::recursive_mutex> hold(lock);
    if (o.progress) o.progress(m);
  }
  double elapsed() const { return budget::seconds_since(started); }
  // Records what the budget left out; the first record marks the budget spent.
  void record(NotTried n) const {
    const std::lock_guard<std::recursive_mutex> hold(lock);
    if (!budget->stopped) {
      budget->stopped = true;
      budget->stopped_after_s = elapsed();
    }
    budget->not_tried.push_back(std::move(n));
  }
  // Is the time budget spent? If so, `subject` of `step` is recorded as not tried.
  bool out_of_time(const std::string& step, const std::string& subject) const {
    const std::lock_guard<std::recursive_mutex> hold(lock);
    if (!(o.wall_budget_s > 0.0)) return false;
    if (!budget->stopped && elapsed() < o.wall_budget_s) return false;
    if (!budget->stopped)
      say("the time budget of " + text::shortest(o.wall_budget_s) + " s is spent: the remaining steps are left out");
    record({step, subject});
    return true;
  }
  // A fit the budget stopped at its best point before it converged: recorded ("unfinished").
  void unfinished(const CalibrationResult& r, const std::string& subject) const {
    const std::lock_guard<std::recursive_mutex> hold(lock);
    if (r.budget_exhausted && o.wall_budget_s > 0.0) record({"unfinished", subject});
  }
  // n independent fits side by side, the cores shared among them: a fit of few variables keeps
  // about 1.4 of 2 cores busy (its line search and its base point are serial), two at once
  // both. start(i) is job i's progress line and budget check, made in job order (so what the
  // budget leaves out is recorded in that order, whatever the threads); false leaves the job
  // out. run(i, threads) fits it with `threads` threads and writes only job i's own slot. The
  // results do not depend on the threads: a fit's do not, and each job is a fit of its own.
  void side_by_side(std::size_t n, const std::function<bool(std::size_t)>& start,
                    const std::function<void(std::size_t, int)>& run) const {
    const int cores = thread_count(o.threads);
    const int workers = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(cores), n));
    const int each = std::max(1, cores / std::max(1, workers));
    parallel_for_ordered(n, workers, start, [&](std::size_t i) { run(i, each); });
  }
};

/// Steps 1-2: the nominal model recalibrated (offsets aligned) on the fitting files.
struct Recalibration {
  CalibrationResult cal;
  GlobalRecalibration global;
  std::vector<Experiment> recal;  // the fitting files at the recalibrated point
  std::vector<double> offsets;    // fitted time offsets, per fitting file
  double gap = 0;                 // on the fitting files
};

/// Steps 1-2 (diagnose_recalibrate.cc): the visible keys, the one-start recalibration, the keys it
/// cannot pin down held (then again, with the global search where it is a misfit); out's
/// before-calibration gap, held keys and calibration. Narrows x.base.fit to the keys fitted.
Recalibration recalibrate(Context& x, Diagnosis& out);

/// Step 3: where the gap that calibration leaves lies.
struct Localisation {
  std::vector<GapCell> gap_after, ranked;  // ranked: by share, empty cells dropped
  double max_z = 0;
  std::vector<FeatureResidual> features;
  std::vector<results::PhaseSpan> phase_spans;
};

Localisation localise(const Context& x, const Recalibration& rc, const std::vector<std::string>& channels);

/// The reference scores on the scoring files: the nominal and the recalibrated nominal model.
struct Reference {
  Score nominal, recalibrated;
};

Reference score_reference(const Context& x, const Recalibration& rc);
/// A gap at the noise level over n residuals (is_no_gap's rule).
bool at_noise(const Thresholds& T, double gap, std::size_t n);
bool is_no_gap(const Thresholds& T, const Recalibration& rc, const Reference& ref, double max_z);
/// Step 3b: the joint check (JointCheck), tried where the fitting files are at the noise with
/// no cell standing out (max_z) and the held-out files are not.
JointCheck joint_check(const Context& x, const Recalibration& rc, const Reference& ref, double max_z);
std::vector<ForceWindow> reconstruct(const Context& x, const Recalibration& rc,
                                     const std::vector<results::PhaseSpan>& phase_spans,
                                     std::vector<Failure>& failures);

/// Step 5 (diagnose_refit.cc).
std::vector<CandidateFit> screen(const Context& x, const Recalibration& rc, const std::vector<ExtraCause>& causes);

// Step 6: a joint refit with the calibration parameters from one or more starts (the lowest
// cost kept; a start where the model fails is skipped), scored on the scoring files.
class Refitter {
 public:
  Refitter(const Context& x, const Recalibration& rc, const Reference& ref);

  /// c refitted from each of `starts` with co (the lowest cost kept), its scores from
  /// scoring_of(the fit) with scoring_build (and scoring_observe); k_extra: its own parameters
  /// (delta BIC). Throws SimulationError when every start fails.
  CalibrationResult operator()(CandidateFit& c, const std::vector<std::vector<Experiment>>& starts,
                               const CalibrationOptions& co,
                               const std::function<std::vector<Experiment>(const CalibrationResult&)>& scoring_of,
                               const BuildFn& scoring_build, size_t k_extra,
                               const ObserveFn& scoring_observe = {}) const;

 private:
  const Context& x_;
  const Recalibration& rc_;
  const Reference& ref_;
  double log_n_ = 0;
};

/// Step 6 (diagnose_refit.cc): the best screened candidates refitted, and the generic control.
void refit_candidates(const Context& x, const Recalibration& rc, const Refitter& refit,
                      const std::vector<ExtraCause>& causes, const std::vector<ForceWindow>& forces,
                      std::vector<CandidateFit>& candidates, CandidateFit& control);

/// Step 6b (diagnose_second.cc): a second cause on top of the first (out.second and the rest).
void second_cause(const Context& x, const Recalibration& rc, const Refitter& refit,
                  const std::vector<ExtraCause>& causes, Diagnosis& out);

/// Step 7 (diagnose_verdict.cc): overlays of nominal, recalibrated and best candidate.
std::vector<Overlay> overlays(const Context& x, const Reference& ref, const std::vector<CandidateFit>& candidates);

}  // namespace recoil::analysis::detail
