// Calibration by output error (the paper's sec. 6; docs/diagnosis.md step 2): one shared parameter set,
// several experiments (measurement files, each with its own "# set:" overrides), whole
// simulated trajectories sampled at the data's times against the data.
//
//   minimise 0.5 sum_f sum_c sum_i ((y_model_fc(t_i + delta_f) - y_fci) / sigma_fc)^2
//
// over the fitted keys (any numeric model key of the configuration schema; positive ones in
// log space, bounded to a factor around the start) and, optionally, one time offset delta_f
// per file (a nuisance parameter of the measurement chain, bounded to +-50 us).
// sigma_fc is the file's "# sigma.<channel>" or, when absent, 1 % of the channel's range in
// that file (CalibrationResult says which). Residuals are therefore in noise units: a model
// that explains the data to its noise has nrmse ~ 1.
//
// Pure: no file I/O. Throws InputError (bad fit keys, unusable data) and SimulationError
// (the model fails at the start point).
#pragma once
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "analysis/least_squares.h"
#include "analysis/observe.h"
#include "config/config.h"
#include "config/measurement.h"
#include "model/cycle.h"
#include "model/effects.h"

namespace recoil::analysis {

/// The two-sided 95 % quantile of the standard normal distribution (intervals are +- kZ95 se).
inline constexpr double kZ95 = 1.959963984540054;

/// One experiment: its configuration (the base with the file's "# set:" overrides applied)
/// and its data.
struct Experiment {
  config::Config config;
  config::Measurement data;
};

/// Noise level of each channel of `d` (SI, in d.channels order): its "# sigma.<channel>" or,
/// when absent, 1 % of the channel's range. Throws InputError for a constant channel without sigma.
std::vector<double> noise_sigma(const config::Measurement& d);

/// The paper's calibrated set: contact and hand coefficients.
const std::vector<std::string>& default_fit_keys();

/// Full key paths ("slide.k_c1") for names given as paths or as unique bare names ("k_c1").
/// Throws InputError for an unknown, ambiguous or non-fittable key (not a real number of the
/// model, e.g. series.shots or report.frames).
std::vector<std::string> resolve_fit_keys(const std::vector<std::string>& names);

/// A fit variable that is not a configuration key (e.g. the diagnosis' window forces):
/// linear, within [lower, upper], fitted as value / scale.
struct ExtraVariable {
  std::string name;
  double start = 0, lower = 0, upper = 0, scale = 1;
};

struct CalibrationOptions {
  /// Key paths (see resolve_fit_keys); may be empty when extra variables or time offsets are fitted.
  std::vector<std::string> fit = default_fit_keys();
  std::vector<ExtraVariable> extra;  ///< fitted after the keys
  /// Adds the extra variables' forces to a model (values in `extra` order). Needed with `extra`
  /// unless observe_extra is given.
  std::function<void(model::Model&, const std::vector<double>&)> add_extra;
  /// The observation of a file with the extra variables' values (e.g. a sensor fault on a
  /// channel: the measurement chain, not the physics); unset: observe(). Called also without
  /// extra variables (empty values), so it may carry fixed ones of its own.
  std::function<Observation(const model::Model&, const config::Measurement&, double offset, const ObserveOptions&,
                            const std::vector<double>& extra)>
      observe_extra;
  bool fit_time_offset = false;    ///< one time offset per file
  double max_time_offset = 50e-6;  ///< its bound (s)
  /// Where each file's offset search starts (s, one per experiment, inside the bound); empty:
  /// the best of a scan over the bound at the configuration's values (scan_time_offsets), else 0.
  std::vector<double> time_offset_start;
  bool scan_time_offsets = true;
  double bound_factor = 100.0;  ///< positive keys: bounds [start / f, start * f]
  /// Simulation tolerances during the fit: far tighter than the difference step, so the
  /// finite differences see the parameters' effect and not the integrator's noise.
  double rtol = 1e-10, atol = 1e-10;
  double fd_step = 1e-3;       ///< forward-difference step in the fit variables (log units)
  int threads = 0;             ///< <= 0: all cores
  LeastSquaresOptions solver;  ///< LM settings (iterations, tolerances, progress)
  /// The model of a configuration (the nominal model by default; diagnose adds effects).
  std::function<model::Model(const config::Config&)> build_model;
  /// Global search: how many start points (1: the configuration's values only). Start 0 is
  /// the configuration's values; the others a Halton design in the fitted keys' log-scaled
  /// box of a factor start_spread either way (inside their bounds). The lowest cost is kept.
  int starts = 1;
  double start_spread = 10.0;
  /// With starts >= 2 and both hand and contact coefficients fitted, start 1 is the staged
  /// search (hand on the contact-free phases, a profile of stiffness_profile points over the
  /// contact stiffness with the damping fitted on the impact windows, then all jointly; see
  /// calibration_staged.cc) and the Halton points follow it.
  bool staged = true;
  /// The starts before this one are not run (a caller that has run them already, e.g. the
  /// diagnosis' one-start recalibration): starts = 2, first_start = 1 runs the staged start alone.
  int first_start = 0;
  /// Where the staged start wins (and the fit is at the noise), the intervals of k_c1 and b_c1
  /// also cover their profile likelihood along the restitution valley (calibration_staged.cc).
  bool valley_profile = true;
  /// The valley is also walked (the search going on from a lower point it meets) after a start
  /// other than the staged one, and after a misfit: for a fit begun next to its answer (the
  /// diagnosis' joint check) that has no staged start to find the valley's lowest ripple.
  bool valley_from_any_start = false;
  /// The parameters (log-space ones) of a direction the data leave loose (unidentifiable: a
  /// linearised 95 % half-width above 1 in log units) get their interval from the profile
  /// likelihood instead: the parameter held at steps away from the fit, the others refitted, the
  /// interval ending where the cost rises by chi2(1, 95 %) / 2. A loose direction's cost is far from
  /// quadratic (a barrel stop seen by five samples: b_bs anywhere over three decades within a cost
  /// of 2), so the linearised interval claims a precision the data do not have. The command sets
  /// it; the diagnosis' many fits leave it off.
  bool profile_loose = false;
  /// Converged when the cost (noise units) fell by less than this over 10 steps: a chi-square
  /// change of 1, below what the data tell apart (LeastSquaresOptions::stall_cost; 0: off).
  double stall_cost = 0.5;
  int stiffness_profile = 9;
  /// Wall budget of the whole calibration (s; 0: none). Starts not begun are skipped and a
  /// running fit stops at its best point; the result says so (budget_exhausted).
  double wall_budget_s = 0;
  /// Misfit: the fit is not at the noise level where a channel x phase cell has both
  /// z = (chi2 - n) / sqrt(2 n) above misfit_z and an RMS above misfit_nrmse (noise units).
  double misfit_z = 6.0, misfit_nrmse = 1.1;
};

struct FittedParam {
  std::string key;   ///< "slide.k_c1", or an extra variable's name
  double start = 0;  ///< start value (SI)
  double value = 0;  ///< fitted value (SI)
  /// 95 % interval, within the search bounds: an end is empty where the data do not bound that
  /// side inside them (only hi95: "< hi95"; only lo95: "> lo95"; neither: not bounded)
  std::optional<double> lo95, hi95;
  double lower = 0, upper = 0;  ///< search bounds (SI)
  bool log_space = true;        ///< fitted as ln(value)
  bool at_bound = false;        ///< ended on a search bound
};

struct ChannelFit {
  std::string channel;
  double nrmse = 0;  ///< RMS of the residuals in sigma units
  std::size_t samples = 0;
  double sigma = 0;         ///< SI (for a pooled entry: 0)
  bool sigma_given = true;  ///< false: 1 % of the channel's range (default)
};

struct FileFit {
  std::string name;
  double nrmse = 0;                                     ///< over all its channels
  std::vector<ChannelFit> channels;                     ///< in the file's column order
  std::optional<double> time_offset, time_offset_ci95;  ///< s, when fitted (half width)
  int shots = 1;                                        ///< shots of the series it spans (shots_spanned)
  /// Its fitted time offset ended on its bound (+-max_time_offset): the clock or the model is
  /// off by more than the search allows, so the fit is a misfit (CalibrationResult::misfit).
  bool offset_at_bound = false;
  int configured_shots = 1;  ///< series.shots of its configuration
  /// The fitted model on a fine grid, for plots: t and one series per file channel.
  std::vector<double> model_t;
  std::vector<std::vector<double>> model_values;
  std::vector<double> bullet_exits;  ///< bullet-exit times of the fitted run (s)
  /// Why the fitted model could not be simulated for the plot (empty: it was): the fit's
  /// numbers stand, its plot has no model line for this file.
  std::string model_error;
};

/// A combination of fit variables the data cannot pin down: its 95 % half width (in fit
/// variables, i.e. log units for positive keys) exceeds 1 (a factor e).
struct Direction {
  double singular_value = 0;
  std::vector<std::pair<std::string, double>> components;  ///< (key or "offset:<file>", weight) with |weight| >= 0.1
};

/// The chi-square of one channel in one phase of the firing cycle (all files pooled).
struct PhaseCell {
  std::string channel;
  model::Phase phase = model::Phase::breech;
  std::size_t n = 0;
  double chi2 = 0;   ///< sum of squared residuals in noise units
  double nrmse = 0;  ///< sqrt(chi2 / n)
  double z = 0;      ///< (chi2 - n) / sqrt(2 n): 0 +- 1 at the noise level
  bool misfit = false;
};

/// One stage of the staged start.
struct StartStage {
  std::string name;    ///< "hand", "contact", "joint"
  std::string detail;  ///< what it fitted, on which samples
  double cost = 0;     ///< its final cost on its own samples
};

/// One start of the global search.
struct StartFit {
  /// "configuration" (start 0), "staged" or "halton"
  std::string kind = "configuration";
  std::vector<StartStage> stages;  ///< the staged start's stages, in order
  double cost = 0;                 ///< final cost (infinite: the model failed there)
  int iterations = 0;
  bool converged = false;
  std::string reason;
};

struct CalibrationResult {
  std::vector<FittedParam> params;
  std::vector<FileFit> files;
  std::vector<ChannelFit> channels;     ///< pooled over files, in canonical channel order
  double nrmse = 0;                     ///< over everything
  std::vector<double> singular_values;  ///< of the scaled Jacobian, descending
  std::vector<Direction> unidentifiable;
  int iterations = 0, evaluations = 0, jacobians = 0;
  double cost = 0, start_cost = 0;  ///< 0.5 sum r^2 in sigma units
  std::size_t residuals = 0;
  bool converged = false;
  std::string reason;
  std::string solver;  ///< "own" or "eigen"
  double wall_time_s = 0;
  std::vector<StartFit> starts;  ///< every start run, in order (start 0: the configuration's values)
  int starts_planned = 1;        ///< how many were asked for
  int best_start = 0;            ///< index into starts (its kind says which start won)
  /// Starts whose cost is within max(1, 1e-3 cost) of the best: they reached its basin.
  int starts_in_best_basin = 1;
  bool budget_exhausted = false;  ///< the wall budget or an evaluation cap stopped it
  /// Chi-square per channel x phase (channel-major, phases in cycle order, empty cells left out).
  std::vector<PhaseCell> cells;
  /// The fit is not at the noise level (some cell is a misfit), or a file's time offset ended
  /// on its bound: its intervals are not valid, since they assume the model explains the data
  /// to the noise. The cells are judged only where every file gives its noise ("# sigma.<channel>");
  /// noise_known says whether they could be.
  bool misfit = false;
  bool noise_known = true;
  bool intervals_valid = true;
  /// The intervals of k_c1 and b_c1 were widened to their profile along the restitution valley.
  bool valley_profiled = false;
  /// How often the search went on from a lower point its valley profile met (calibrate()).
  int valley_moves = 0;
  /// The parameters whose interval is their profile likelihood's (CalibrationOptions::profile_loose).
  std::vector<std::string> profiled;
};

/// The memory model of a fit (docs/limits.md): the bytes held at its peak with `data_samples`
/// samples (rows x channels of every file), `unknowns` fitted values and observation grids of
/// `grid_samples` on `threads` threads. calibrate() checks it against max_memory before it starts.
double fit_memory(double data_samples, double unknowns, double grid_samples, int threads);

/// Fits o.fit (and the offsets) to every experiment jointly, starting from the values in the
/// first experiment's configuration.
CalibrationResult calibrate(const std::vector<Experiment>& experiments, const CalibrationOptions& o = {});

/// p's 95 % interval as a pair, -inf / +inf on a side the data do not bound.
std::pair<double, double> interval_of(const FittedParam& p);

/// `c` with the fitted values set (provenance: "set", where "calibrate").
config::Config apply_fit(const config::Config& c, const CalibrationResult& r);

}  // namespace recoil::analysis
