// The fit behind calibrate() (internal to analysis/): its variables, the least-squares problem
// over every experiment, the staged start and the valley profile (calibration_staged.cc), and the
// summaries of a fitted point (calibration_summary.cc). calibrate.cc runs the starts and turns
// the best into a CalibrationResult (covariance, intervals).
#pragma once
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "analysis/calibrate.h"
#include "analysis/least_squares.h"
#include "analysis/observe.h"
#include "config/schema.h"

namespace recoil::analysis::calibration {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// How a fitted key maps to its fit variable u.
struct Variable {
  const config::Key* key = nullptr;        // null: an extra variable
  std::string name;                        // the key path or the extra's name
  double start = 0, lower = 0, upper = 0;  // SI
  bool log_space = true;
  double scale = 1;  // linear: u = x / scale

  double value(double u) const { return log_space ? std::exp(u) : u * scale; }
  double u_of(double x) const { return log_space ? std::log(x) : x / scale; }
};

/// The variable of key `k` from `start`: positive keys in log space within a factor `factor`,
/// signed keys with a declared range linear within it, others linear within +-factor.
Variable make_variable(const config::Key& k, double start, double factor);

// Scale of the offset fit variable (s): u = delta / kOffsetScale keeps u of order 1.
inline constexpr double kOffsetScale = 1e-5;
// Points of the scan that starts each file's offset (CalibrationOptions::scan_time_offsets).
inline constexpr int kOffsetScanPoints = 21;

// The weights of one file: 1 / sigma per channel.
struct FileWeights {
  std::vector<double> sigma;
  std::vector<bool> given;
};

/// Throws InputError for a constant channel without a given sigma.
FileWeights weights(const config::Measurement& d);

/// The range of k_c1 and of b_c1 over the 95 % region of their valley profile, and the lowest
/// point the profile met (the valley's cost is rippled: it can lie below the point it started from).
struct ValleyRange {
  double k_lo, k_hi, b_lo, b_hi;
  VectorXd lowest;         // every fit variable
  double lowest_cost = 0;  // its cost (the start's where nothing lay lower)
  int evaluations = 0, jacobians = 0;
};

class Fit {
 public:
  /// Checks the fit keys, the data and the memory model; throws InputError.
  Fit(const std::vector<Experiment>& e, const CalibrationOptions& o);

  size_t unknowns() const { return n_; }
  const std::vector<Variable>& vars() const { return vars_; }
  /// Name of fit variable j, for the unidentifiable directions.
  std::string variable_name(size_t j) const {
    return j < vars_.size() ? vars_[j].name : "offset:" + e_[j - vars_.size()].data.name;
  }
  int threads() const;
  double upper(size_t j) const {
    return j < vars_.size() ? vars_[j].u_of(vars_[j].upper) : o_.max_time_offset / kOffsetScale;
  }
  double lower(size_t j) const {
    return j < vars_.size() ? vars_[j].u_of(vars_[j].lower) : -o_.max_time_offset / kOffsetScale;
  }

  /// Every variable free.
  LeastSquaresProblem problem() const;
  /// The sub-problem of the staged search: only the variables in `free` move (the others are
  /// held at their values in `held`). Its u holds the free variables, in `free` order.
  LeastSquaresProblem problem(const std::vector<size_t>& free, const VectorXd& held) const;
  /// That sub-problem solved from `held`: the full point (held with the free variables fitted)
  /// and the solver's result. Throws SimulationError where the model fails.
  std::pair<VectorXd, LeastSquaresResult> fit_free(const std::vector<size_t>& free, const VectorXd& held,
                                                   const LeastSquaresOptions& so) const;
  VectorXd start() const;
  /// Start point k of the global search: k = 0 the configuration's values; k >= 1 point k of
  /// a Halton sequence over the keyed variables, +-ln(spread) around the start in log space
  /// (+-ln(spread) scale units for a linear one), clamped into the bounds. Extras and time
  /// offsets keep their start.
  VectorXd start_point(int k, double spread) const;
  /// The configuration of experiment f at u; nullopt if a value breaks a rule of the schema.
  std::optional<config::Config> config_at(size_t f, const VectorXd& u) const;
  double offset_at(size_t f, const VectorXd& u) const;
  /// The model's observation of experiment f at u: at the data's times only, or (`grid`) with
  /// the simulator's grid in its result, for the fit plot. Throws SimulationError.
  Observation observe_at(size_t f, const VectorXd& u, bool grid = false) const;
  bool residuals(const VectorXd& u, VectorXd& r, int threads) const;
  /// The phase of the firing cycle of every sample of file f, from the run `obs` at u (its own
  /// events; before the first shot: recovery, at rest).
  std::vector<model::Phase> sample_phases(size_t f, const Observation& obs, const VectorXd& u) const;
  /// The fitted keys of a group of the schema (the hand, the contact); indices into vars().
  std::vector<size_t> group(config::Group g) const;

  /// The staged start applies when the fit holds hand and contact coefficients.
  bool staged_applies() const { return !group(config::Group::Hand).empty() && !group(config::Group::Contact).empty(); }

  /// The staged start (docs/diagnosis.md, "Staged search"): from the configuration's values,
  /// the offsets fitted in every stage,
  ///  1. "hand": the hand coefficients with the contact damping, the contact stiffness held;
  ///  2. "contact": grids of costs over the damping ratio and the stiffness along it (below),
  ///     the contact fitted locally from the best points, the hand held; then the hand and the
  ///     damping again at the stiffness found;
  ///  3. "joint": every variable on every sample from there.
  /// Returns the joint stage's result, with the evaluations and Jacobians of all three, and
  /// the stages' costs in `stages`. Throws SimulationError where the model fails at the start.
  LeastSquaresResult staged(const LeastSquaresOptions& so, double spread, int profile,
                            std::vector<StartStage>& stages) const;

  /// The profile likelihood of the contact stiffness along its restitution valley (docs/diagnosis.md,
  /// "Staged search"): from the best point u (cost `best`), k_c1 stepped by a factor 1.03 either
  /// way, b_c1 carried along with sqrt(k_c1) and every other variable refitted at each step; the
  /// steps whose cost stays within 1.92 (a chi-square of 3.84, one degree of freedom) of the best
  /// span the 95 % region. A side ends after two steps above it or at 8 steps. Returns the
  /// range of k_c1 and of b_c1 over that region (u's own values where nothing qualifies), and the
  /// lowest point met on the way.
  /// `fine` (log units, e.g. the linearised standard deviation of log k_c1; 0: none): where the
  /// valley is narrow and sharp (an unfiltered accelerometer's samples inside the backstop pin
  /// k_c1 to a few tenths of a per cent), steps of fine, 2 fine, 4 fine, ... come before the
  /// first full step, so that a lower point within it is met.
  std::optional<ValleyRange> valley_profile(const VectorXd& u, double best, const LeastSquaresOptions& so,
                                            double fine = 0.0) const;

  /// Per-file and per-channel summaries, and the fitted model for plots.
  void summarise(const VectorXd& u, const VectorXd& r, CalibrationResult& out) const;

  const std::vector<Experiment>& experiments() const { return e_; }
  const CalibrationOptions& options() const { return o_; }

 private:
  static const config::Key& key_of(const std::string& path);

  const std::vector<Experiment>& e_;
  const CalibrationOptions& o_;
  std::function<model::Model(const config::Config&)> build_;
  std::vector<Variable> vars_;  // the keys first (keyed_ of them), then the extras
  size_t keyed_ = 0;
  std::vector<FileWeights> w_;
  std::vector<size_t> offsets_;       // first residual of each file
  std::vector<double> offset_start_;  // each file's offset at the start (s); empty: 0
  std::vector<double> scanned_offsets() const;
  size_t m_ = 0, n_ = 0;
  ObserveOptions oo_;
};

}  // namespace recoil::analysis::calibration
