// `recoil compare`: a baseline and its variants side by side (comparison.json and the report
// model of the comparison), and the index page over every report of an output directory.
// Pure: the runs and the frames are made by the caller.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "config/config.h"
#include "config/schema.h"
#include "report/report_model.h"
#include "results/limits.h"
#include "results/metrics.h"
#include "sim/simulator.h"

namespace recoil::report {

/// One configuration of a comparison; entries[0] is the baseline.
struct CompareEntry {
  const config::Config* config = nullptr;
  const sim::Result* main = nullptr;  ///< its own run (or the trajectory up to its failure)
  const results::RunMetrics* main_metrics = nullptr;
  const sim::Result* series = nullptr;  ///< its study shot series
  const results::RunMetrics* series_metrics = nullptr;
  const results::Assessment* assessment = nullptr;
  std::string sheet;  ///< contact sheet at the common instants, relative to the output directory
};

struct CompareInputs {
  std::vector<CompareEntry> entries;
  std::vector<double> instants;  ///< the times of the frames (s)
  std::string version, date, command;
};

/// A configuration key whose value differs between the configurations.
struct KeyDifference {
  const config::Key* key = nullptr;
  std::vector<std::optional<config::Value>> values;  ///< one per configuration (SI); empty = not set
  std::vector<std::string> origins;                  ///< "default", "file (p64.toml:14)", "set (--set ...)"
};

/// Every key of the schema whose value is not the same in all `configs`, in schema order.
std::vector<KeyDifference> differing_keys(const std::vector<const config::Config*>& configs);

/// comparison.json: baseline, configurations (name, title, file, status, error, limits),
/// differing_keys (key, unit, meaning, values, origins; SI), metrics (metric, unit, values,
/// delta, delta_pct against the baseline; SI), energy (ledger items per configuration).
nlohmann::ordered_json comparison_json(const CompareInputs& in);

/// The comparison report: differing keys, metrics with deltas, limits, overlaid time
/// histories and shot series, frames at the same instants, energy ledgers side by side.
ReportModel build_comparison(const CompareInputs& in);

/// The index page of an output directory: one row per report (name linked to its index.html,
/// title, status, key metrics). `summaries` are (directory name, its summary.json).
ReportModel build_index(const std::vector<std::pair<std::string, nlohmann::json>>& summaries,
                        const std::string& version);

}  // namespace recoil::report
