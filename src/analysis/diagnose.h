// The sim-to-real gap diagnosis (docs/diagnosis.md, "What recoil diagnose does"): where the gap lies,
// which unmodelled effect of the library causes it, and how far it shrinks once that effect
// is added, scored on held-out experiments.
//
//  1 align       one time offset per file (bounded, +-50 us), a nuisance parameter everywhere
//  2 calibrate   the nominal model on every fitting file jointly (default_fit_keys(), never
//                an effect parameter): intervals and unidentifiable directions
//  3 localise    residual per channel x phase (phases from the calibrated run's own events),
//                in noise units: z = (sum r^2 - n) / sqrt(2 n) and each cell's share of the
//                excess sum of squares; feature residuals (peak slide travel and its time,
//                time back in battery, peak climb, x_r before the next shot)
//  4 reconstruct the missing generalized force as a constant extra force per coordinate x
//                phase window, by linear least squares on the output sensitivities (finite
//                differences at the recalibrated point) together with the calibration
//                directions, one coordinate at a time: no derivative of the data is taken
//  5 screen      every library candidate: its own parameters fitted on top of the
//                recalibrated model (share of the cost removed)
//  6 refit       the best screened candidates jointly with the calibration parameters, and a
//                GENERIC CONTROL: a constant extra force on the window the reconstruction
//                points to (one parameter), refitted the same way; scored on the --holdout
//                files (per-file offset refitted); without holdout files, on the fitting
//                files (in-sample, said so)
//  7 verdict     no_gap / attributed / ambiguous / partial / not_explained (Thresholds)
//
// Pure: no file I/O. Throws InputError (unusable data), SimulationError (the nominal model
// fails on an experiment).
#pragma once
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "analysis/calibrate.h"
#include "analysis/causes.h"
#include "results/phases.h"

namespace recoil::analysis {

/// Decision thresholds of the verdict (tuned on seeds apart from the committed bench).
/// Gaps are "excess RMS in noise units": g = sqrt(max(0, mean(r^2) - 1)) over residuals r
/// in noise units (a model that explains the data to its noise has g ~ 0); the held-out
/// shrink of a candidate is 1 - g_candidate / g_recalibrated_nominal on the scoring files.
struct Thresholds {
  /// Recalibrated nominal: fitting and scoring gap below this (or mean(r^2) - 1 within 4
  /// standard deviations of pure noise, 4 sqrt(2 / n)) ...
  double no_gap = 0.12;
  double no_gap_z = 6.0;           ///< ... and no channel x phase cell with a larger z
  double attributed_shrink = 0.6;  ///< best candidate's held-out shrink for "attributed"
  /// ... and the absolute test on what remains: its held-out gap at most this (an RMS of 1.1
  /// noise units, calibration's misfit level), else "partial". Also the noise floor at which
  /// a tie with the control cannot count against a library effect (the shrink is capped at 1).
  double attributed_gap = 0.46;
  /// ... unless the cause removes at least this share of the gap: what little remains is then
  /// the library form's mismatch with the real one, not another cause (the wrong slide
  /// mass blamed on a preload, 62 % with 2.2 noise RMS left, stays partial)
  double dominant_shrink = 0.85;
  double partial_shrink = 0.2;  ///< below this the best explains nothing ("not_explained")
  /// Best must beat the control's shrink by this, unless the control's window lies inside the
  /// best's signature (then the control is that effect's own generic form, not a rival)
  double control_margin = 0.02;
  double ambiguous_margin = 0.05;  ///< a second candidate within this shrink: "ambiguous"
  /// Compound gaps: a second cause is kept when, fitted jointly with the first, it shrinks the
  /// held-out gap the first leaves by at least this (1 - gap of both / gap of the first): the
  /// first's own standard (attributed_shrink). Less is mostly the mismatch of a library form
  /// with the truth's absorbed by a look-alike (beside a feed resistance, a recoil spring 6 %
  /// softer: 0.42); the true seconds of the bench remove 0.86-1.0.
  double second_shrink = 0.6;
};

struct DiagnoseOptions {
  /// The model of a configuration (nominal plus the configuration's own effects).
  std::function<model::Model(const config::Config&)> build_model;
  std::vector<std::string> candidates;  ///< library effects to consider (empty: all)
  bool effects = true;                  ///< the library effects (candidates)
  bool parameters = true;               ///< also errors of the fixed parameters (parameter_candidates())
  bool sensors = true;                  ///< also sensor faults on every channel present (sensor_fault_table())
  /// Compound gaps: how many of the ranked candidates are re-screened on top of the first (0:
  /// every one screened; a second cause the first screen ranked low, such as a delay on s beside
  /// a hammer that dominates s, is then still found)
  int second_pool = 0;
  int second_refit = 2;      ///< ... and how many of them are refitted jointly with it (at least)
  int second_refit_max = 6;  ///< ... at most, where more re-screen near the best (look-alikes)
  int refit = 8;             ///< how many screened candidates are refitted
  int max_iterations = 25;   ///< LM iterations of each fit
  /// Where the nominal recalibration (one start) is a misfit, the global search goes on from it
  /// to this many starts in all (the one-start fit is its start 0; then the staged start, then
  /// Halton points; CalibrationOptions::starts) and the lowest cost is kept. 1: never.
  int recalibration_starts = 2;
  double max_time_offset = 50e-6;
  int threads = 0;  ///< <= 0: all cores
  /// A wall-time budget of the whole diagnosis (s; 0: none). A fit running when it is spent
  /// stops at its best point; every later step, candidate or refit is left out and recorded
  /// (Diagnosis::budget), and the verdict is decided from what was done (provisional).
  double wall_budget_s = 0;
  Thresholds thresholds;
  std::function<void(const std::string&)> progress;  ///< stage messages (may be empty)
};

/// One channel x phase cell of the gap map.
struct GapCell {
  std::string channel;
  model::Phase phase = model::Phase::breech;
  double share = 0;  ///< its share of the excess sum of squares (0..1)
  double z = 0;      ///< (sum r^2 - n) / sqrt(2 n)
  double nrmse = 0;  ///< RMS residual in noise units
  std::size_t n = 0;
};

/// A scalar feature of the record, measured the same way on the data and on the model.
struct FeatureResidual {
  std::string name;  ///< "s_peak", "t_s_peak", "t_battery", "phi_max", "x_r_before_shot"
  std::string file;
  std::string dim;                           ///< "length", "time", "angle"
  double data = 0, model = 0, residual = 0;  ///< SI; residual = model - data
  double sigma = 0;                          ///< its resolution (SI): noise or sampling interval
};

/// The reconstructed extra generalized force on one coordinate in one phase.
struct ForceWindow {
  model::Coordinate coordinate = model::Coordinate::phi;
  model::Phase phase = model::Phase::breech;
  double force = 0, se = 0;  ///< N (N m on phi), and its standard error
  double duration = 0;       ///< of the phase in the first shot of the first file (s)
  double impulse = 0;        ///< force * duration (N s or N m s)
  double reduction = 0;      ///< share of the recalibrated cost its coordinate's windows remove
  double t0 = 0, t1 = 0;     ///< the phase's span in the first shot (s)
};

/// Something the diagnosis tried that could not be computed (a simulation that failed at a
/// trial point): recorded, reported and kept out of the ranking, never scored as 0.
struct Failure {
  std::string step;     ///< "screen", "refit", "control", "reconstruct"
  std::string subject;  ///< the candidate, or the window / calibration direction
  std::string message;  ///< the error
};

/// What the time budget (DiagnoseOptions::wall_budget_s) left out.
struct NotTried {
  /// "recalibration" (its global search), "reconstruct", "screen", "refit", "control", "second"
  /// (the compound-gap search); or
  /// "unfinished": a fit the budget stopped at its best point (its intervals left out)
  std::string step;
  std::string subject;  ///< the candidate, or what the step would have computed
};

struct TimeBudget {
  double limit_s = 0;               ///< 0: none
  bool stopped = false;             ///< it was spent before the last step
  double stopped_after_s = 0;       ///< wall time when the first thing was left out
  std::vector<NotTried> not_tried;  ///< in the order met
};

struct CandidateFit {
  CauseId cause;                                          ///< which cause (the control: its window set once tried)
  std::map<std::string, double> params;                   ///< fitted (SI), by parameter name
  std::map<std::string, std::pair<double, double>> ci95;  ///< where the data bound them
  std::vector<std::string> at_bound;                      ///< parameters ending on a search bound
  double screen_reduction = 0;  ///< share of the recalibrated cost the screen (effect alone) removes
  bool refitted = false;
  double fit_gap = 0;         ///< gap on the fitting files after the joint refit
  double heldout_gap = 0;     ///< gap on the scoring files (offsets refitted)
  double heldout_shrink = 0;  ///< 1 - heldout_gap / the recalibrated nominal's
  double delta_bic = 0;       ///< (chi2 + k ln n) minus the recalibrated nominal's (fitting files)
  /// Why its screen or refit could not be computed (none: it ran). A failed screen ranks
  /// last and is never refitted; a failed refit leaves it "screened only".
  std::optional<Failure> failure;
  config::Config config;  ///< the refitted configuration (first fitting file's sets)
  std::vector<std::vector<std::vector<double>>> heldout_values;  ///< [file][channel][sample] (overlays)
};

/// One scoring file with the predictions of the compared models, for the overlay plots.
struct Overlay {
  std::string file;
  std::vector<std::string> channels;
  std::vector<double> t;                                         ///< data times
  std::vector<std::vector<double>> data;                         ///< per channel
  std::vector<std::vector<double>> nominal, recalibrated, best;  ///< per channel (best may be empty)
};

enum class VerdictStatus { NoGap, Attributed, Ambiguous, Partial, NotExplained };

/// docs/interface.md's word: "no_gap", "attributed", "ambiguous", "partial", "not_explained".
const char* to_string(VerdictStatus s);

/// One cause of the verdict (Verdict::effects), in order of selection.
struct Cause {
  CauseId cause;  ///< CandidateFit::cause
  std::map<std::string, double> params;
  std::map<std::string, std::pair<double, double>> ci95;
  /// The first: its own held-out shrink (against the recalibrated nominal model); a later
  /// one: 1 - held-out gap with it / held-out gap without it.
  double heldout_shrink = 0;
};

/// The decision and the facts behind it; the sentences that say it are report/'s.
struct Verdict {
  VerdictStatus status = VerdictStatus::NotExplained;
  std::optional<CauseId> cause;       ///< the best cause (CandidateFit::cause)
  std::vector<CauseId> alternatives;  ///< ambiguous: the rival first
  std::map<std::string, double> params;
  std::map<std::string, std::pair<double, double>> ci95;
  std::optional<double> heldout_shrink;
  std::optional<GapCell> where;  ///< the cell with the largest share of the remaining gap
  /// ambiguous: the rival ranks above the best in sample (fits the fitting files better)
  bool ranking_reversed = false;
  /// ambiguous: the two causes an experiment should tell apart (the best, the rival); its
  /// words are report/'s (report::separating_experiment)
  std::optional<std::pair<CauseId, CauseId>> separate;
  /// attributed / partial: every cause kept, in order (the first is `cause`; a second only
  /// where a compound gap was found, Diagnosis::second)
  std::vector<Cause> effects;
  /// attributed / partial with a second cause: other seconds that explain what the first leaves
  /// about as well (Diagnosis::second_alternatives)
  std::vector<CauseId> second_alternatives;
  std::vector<CauseId> first_alternatives;  ///< ... and of the first (Diagnosis::first_alternatives)
};

/// The nominal recalibration's global search (DiagnoseOptions::recalibration_starts).
struct GlobalRecalibration {
  bool tried = false;         ///< the one-start recalibration was a misfit, so it was run
  int starts = 1;             ///< starts of the recalibration kept (1: the one-start fit)
  int starts_run = 1;         ///< starts run in all (the one-start fit is the global search's start 0)
  bool changed = false;       ///< the global search found a lower cost (its result is kept)
  double one_start_cost = 0;  ///< cost of the one-start fit
  double global_cost = 0;     ///< cost of the global search's best (when tried)
  double wall_time_s = 0;     ///< of the global search
};

/// A calibration key the recalibration held at its configured value (not in calibration.params).
struct HeldKey {
  std::string key;   ///< "hand.k_hy"
  double value = 0;  ///< the configured value it was held at (SI)
  std::string why;   ///< "the channels barely see it ...", "... nearly undamped ...", "... search bound"
};

/// Step 3b (docs/diagnosis.md, "The joint check"): where the recalibrated model explains the
/// fitting files to the noise but not the held-out ones, the nominal model fitted on both
/// together. If one set of the calibration keys explains both to the noise, the held-out gap was
/// the fit's own parameter uncertainty (a direction the fitting files barely see, which the
/// held-out experiment does: an unfiltered accelerometer's samples next to the backstop's jump
/// at a 15 % heavier load), not an unmodelled effect.
struct JointCheck {
  bool tried = false;
  bool explains = false;                 ///< both gaps at the noise and no cell standing out: no gap
  double fit_gap = 0, heldout_gap = 0;   ///< at the joint point, on each set of files
  double max_z = 0;                      ///< largest channel x phase z of the joint fit
  std::map<std::string, double> params;  ///< the joint point's calibration keys
  double wall_time_s = 0;
};

struct Diagnosis {
  CalibrationResult calibration;  ///< nominal model, recalibrated on the fitting files
  JointCheck joint;               ///< step 3b
  GlobalRecalibration global_recalibration;
  std::vector<HeldKey> held;  ///< keys the recalibration held (docs/diagnosis.md, step 1b)
  std::vector<std::string> fit_files, scoring_files;
  std::string scoring;                         ///< "holdout" or "in-sample (no --holdout files)"
  double start_gap = 0;                        ///< nominal model before calibration (fitting files)
  double recalibrated_gap = 0;                 ///< after calibration (fitting files)
  double nominal_heldout_gap = 0;              ///< start model on the scoring files
  double recalibrated_heldout_gap = 0;         ///< recalibrated nominal on the scoring files
  std::vector<std::string> channels;           ///< gap-map rows (canonical order, present channels)
  std::vector<GapCell> gap_before, gap_after;  ///< every cell, channel-major, phases in cycle order
  std::vector<GapCell> localization;           ///< gap_after sorted by share, descending
  double max_z = 0;                            ///< largest z of gap_after
  std::vector<FeatureResidual> features;
  std::vector<ForceWindow> forces;       ///< coordinate-major, phases in cycle order
  std::vector<CandidateFit> candidates;  ///< ranked: refitted by held-out gap, then screened
  CandidateFit control;
  /// Step 6b: a second cause kept after the best one (a compound gap): its parameters from the
  /// joint fit with the first; heldout_gap that of both; heldout_shrink its own (1 - gap of
  /// both / gap of the first alone). Tried only where the first leaves a gap above the noise.
  std::optional<CandidateFit> second;
  /// With `second`: the first cause as fitted jointly with it (its params, ci95, at_bound; the
  /// verdict's parameters of the first); its heldout_shrink is that of the first alone.
  std::optional<CandidateFit> first_in_pair;
  std::vector<CandidateFit> second_tried;  ///< the joint fits tried (CauseKind::Compound), kept or not
  /// Other seconds whose joint fit explains what the first leaves about as well as `second`'s
  /// (own shrink within Thresholds::ambiguous_margin, none at a bound): look-alikes the data
  /// cannot tell apart, named beside it
  std::vector<CauseId> second_alternatives;
  /// With a second cause: look-alikes of the first (alone within ambiguous_margin of its shrink)
  /// whose joint fit with the second explains the held-out data about as well as the pair kept
  std::vector<CauseId> first_alternatives;
  std::vector<Failure> failures;                ///< every step that could not be computed, in the order met
  std::vector<Overlay> overlays;                ///< one per scoring file
  std::vector<results::PhaseSpan> phase_spans;  ///< first shot of fitting file 1
  Verdict verdict;                              ///< from what was done: provisional when budget.stopped
  TimeBudget budget;
  double wall_time_s = 0;
  /// Wall time of each step, in the order run: calibration (align, visibility, recalibration
  /// with its global search), localise, reconstruct, screen, refit (candidates and control),
  /// second (the compound-gap search), verdict (overlays and decision).
  std::vector<std::pair<std::string, double>> step_times;
};

/// The gap of residuals in noise units with sum of squares `ss` over `n` samples.
double gap_of(double ss, std::size_t n);

/// Step 7 alone: the verdict from d's ranked candidates and control (d.localization gives
/// `where`); `no_gap` from the recalibrated gaps, `has_holdout` whether d's scores are held out.
Verdict decide(const Diagnosis& d, const Thresholds& T, bool no_gap, bool has_holdout);

/// Runs steps 1-7. `fit` must not be empty; `holdout` may be.
Diagnosis diagnose(const std::vector<Experiment>& fit, const std::vector<Experiment>& holdout,
                   const DiagnoseOptions& o);

}  // namespace recoil::analysis
