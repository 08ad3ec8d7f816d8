// The writers of simulation results (docs/interface.md, "Output files"): the time-series CSV of
// `recoil simulate` and summary.json. The only place that formats results as CSV/JSON.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "model/params.h"
#include "results/limits.h"
#include "results/metrics.h"
#include "sim/simulator.h"

namespace recoil::results {

/// One column of the time series (docs/interface.md, "timeseries.csv"): its name and its value
/// of a sample (SI), given the sample's derived quantities.
struct TimeseriesColumn {
  std::string_view name;
  double (*get)(const sim::Sample& s, const sim::Derived& d);
};

/// The value columns of the time series, in file order; the CSV, the .npy and the Python module
/// all write these, then `mode` (0 locked / 1 free). A new column is one row here.
const std::vector<TimeseriesColumn>& timeseries_columns();

/// pistol.action = "short_recoil": the barrel's columns (docs/outputs.md), written after
/// timeseries_columns() and before `mode` when the run has barrel samples (Result::barrel).
struct BarrelColumn {
  std::string_view name;
  double (*get)(const model::Params& p, const sim::Sample& s, const sim::BarrelSample& b);
};
const std::vector<BarrelColumn>& barrel_columns();

/// Name of the last column, the slide's mode (int8 in the .npy).
inline constexpr std::string_view kModeColumn = "mode";

/// One sample's values in the order of timeseries_columns() (mode apart: s.free).
void timeseries_row(const model::Params& p, const sim::Sample& s, double* out);

/// The grid samples as CSV (header first, SI, mode 0 locked / 1 free).
std::string timeseries_csv(const model::Params& p, const sim::Result& r);

/// The same samples as a NumPy .npy file (format 1.0): a one-dimensional structured array, one
/// record per sample, fields named as the CSV's columns, every value a little-endian double at
/// full precision except `mode` (int8). numpy.load(path)["x_r"] is the x_r column.
std::string timeseries_npy(const model::Params& p, const sim::Result& r);

/// summary.json: metrics, per-shot metrics, events, solver statistics, energy balance.
/// `meta` (name, config hash, version, ...) is copied in under "run". With an assessment, also
/// "status" (pass, fail, no_limits, failed_run), "error" (a failed run's error, with "failed_at":
/// t and the state there) and "limits" (list of {metric, value, limit, kind, pass}, SI).
nlohmann::ordered_json summary_json(const model::Params& p, const sim::Result& r, const RunMetrics& m,
                                    const nlohmann::ordered_json& meta = nlohmann::ordered_json::object(),
                                    const Assessment* assessment = nullptr);

/// summary.json "limits": list of {metric, value, limit, kind, pass} (SI; value null when undefined).
nlohmann::ordered_json limits_json(const std::vector<LimitCheck>& checks);

/// One row of sweep.csv: the varied values (SI) and the point's metrics, or why it failed.
struct SweepRow {
  std::vector<double> values;
  const RunMetrics* metrics = nullptr;  ///< null when the point failed
  std::string reason;                   ///< why it failed ("" when ok)
};

/// sweep.csv: the varied keys' values (SI), every metric of metric_table(), drift, status
/// (ok or failed) and reason; one row per point.
std::string sweep_csv(const std::vector<std::string>& keys, const std::vector<SweepRow>& rows);

/// JSON value of an optional number: null when absent or not finite.
nlohmann::ordered_json number_or_null(std::optional<double> v);

}  // namespace recoil::results
