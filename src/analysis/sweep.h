// Parametric studies (the paper's sec. 7): a full grid over some configuration keys, and the
// normalised sensitivities of the main metrics to every model parameter (tornado chart).
//
// Values are parsed by the configuration layer (the caller's make_config applies them as
// --set overrides), so units ("30 mm") and every rule of the schema apply to them. Points
// run in parallel; results are stored by grid index, so the order and the values do not
// depend on the number of threads. A point whose simulation fails (SimulationError, e.g.
// out of battery) or whose slide never returns to battery after a shot (t_battery undefined) is
// recorded as failed with its reason and the sweep goes on.
//
// Pure: no file I/O. Throws InputError for a malformed --vary or an invalid value.
#pragma once
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "config/config.h"
#include "model/effects.h"
#include "results/metrics.h"

namespace recoil::analysis {

/// One --vary: a key path and its values as typed ("spring.k=500,1 kN/m" -> {"500", "1 kN/m"}).
struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
};

/// Parses "section.key=V1,V2,...". Throws InputError naming the text.
SweepAxis parse_vary(const std::string& text);

/// The base configuration with extra "section.key=value" overrides applied (and validated).
using ConfigMaker = std::function<config::Config(const std::vector<std::string>& sets)>;
using ModelBuilder = std::function<model::Model(const config::Config&)>;

struct SweepOptions {
  int threads = 0;         ///< <= 0: all cores
  double dt_trace = 5e-5;  ///< sampling of the stored phi and x_r traces (s)
  /// Called after each finished point with (done, total); calls are serialised.
  std::function<void(std::size_t, std::size_t)> progress;
  ModelBuilder build_model;  ///< the nominal model when empty
  /// sweep(): run only the grid points [first, last) (a shard or an MPI rank's block; last is
  /// clamped to the grid). SweepResult::points then holds just those, in grid order.
  std::size_t first = 0, last = static_cast<std::size_t>(-1);
  /// Points whose traces the caller copies into a figure (the overlay's lines): part of the
  /// memory model that sweep() checks against max_memory before any run.
  std::size_t drawn_traces = 0;
};

/// The memory model of a sweep (docs/limits.md): the bytes held at its peak by `points` points
/// keeping `trace_samples` trace samples in all, with `drawn` traces of up to `longest` samples
/// copied into a figure.
double sweep_memory(double points, double trace_samples, double longest, double drawn);

struct SweepPoint {
  std::vector<std::string> text;  ///< the varied values as given
  std::vector<double> values;     ///< the varied values, SI
  bool ok = false;
  std::string reason;  ///< why the point failed ("" when ok)
  results::RunMetrics metrics;
  std::vector<double> t, phi, x_r;  ///< traces for the overlay plots (SI)
};

struct SweepResult {
  std::vector<std::string> keys;   ///< varied key paths
  std::vector<SweepPoint> points;  ///< grid order: the last key varies fastest
  std::size_t total = 0;           ///< points of the whole grid (points.size() for a full run)
  std::size_t first = 0;           ///< grid index of points.front()
  int shots = 0;                   ///< shots simulated (all points)
  double wall_time_s = 0;
  int threads = 1;
};

/// Runs every point of the grid. Validates every point, and the sweep's memory (sweep_memory
/// against the first point's max_memory), before running any.
SweepResult sweep(const std::vector<SweepAxis>& axes, const ConfigMaker& make_config, const SweepOptions& o = {});

/// Normalised sensitivities S = d ln(metric) / d ln(param), by central differences at
/// param * (1 +- rel_step): S = (M+ - M-) / (M0 (ln(1 + h) - ln(1 - h))).
struct SensitivityRow {
  std::string key;                               ///< "hand.k_hx"
  double value = 0;                              ///< nominal value (SI)
  std::vector<std::optional<double>> s;          ///< per metric; empty when undefined
  std::vector<std::optional<double>> low, high;  ///< metric at the low / high setting (SI)
  std::string note;                              ///< why some are undefined ("nominal value is 0", a failure)
};

struct SensitivityResult {
  std::vector<std::string> metrics;  ///< phi_max, x_r_max, F_h_max, t_battery, drift
  std::vector<std::optional<double>> nominal;
  double rel_step = 0.05;
  int shots = 0;                     ///< shots per run (drift is over these)
  std::vector<SensitivityRow> rows;  ///< every real-valued model parameter, schema order
  double wall_time_s = 0;
  std::string failure;  ///< why the nominal run failed ("" when it ran): then every s is undefined
};

/// The metrics of the sensitivity study, in order.
const std::vector<std::string>& sensitivity_metrics();

/// A metric of sensitivity_metrics() from a run's metrics (drift from RunMetrics::drift).
std::optional<double> study_metric(const results::RunMetrics& m, const std::string& name);

/// Sensitivities of `c` (run as configured: the drift needs several shots) to every
/// real-valued parameter of the pistol, spring, slide, hand and breech sections.
/// A nominal run that fails is recorded (SensitivityResult::failure), every sensitivity undefined.
SensitivityResult sensitivities(const config::Config& c, const SweepOptions& o = {}, double rel_step = 0.05);

}  // namespace recoil::analysis
