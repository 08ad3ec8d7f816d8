// The program's stages, read top to bottom: config -> model -> sim -> results (-> render ->
// report). Each command of the CLI is one function here; main() only parses and maps errors.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "config/config.h"
#include "results/metrics.h"
#include "sim/simulator.h"

namespace recoil::app {

/// A configuration from a file, or the embedded default when `path` is empty.
config::Config load(const std::string& path, const std::vector<std::string>& sets);

/// The model a configuration describes (parameters and switched-on effects).
model::Model build_model(const config::Config& c);

/// One simulated configuration with its metrics.
struct Run {
  config::Config config;
  sim::Result result;
  results::RunMetrics metrics;
};
Run run(const config::Config& c, const sim::Options& o);

/// The "run" block of summary.json: name, title, version, config hash, command.
nlohmann::ordered_json run_meta(const config::Config& c, const std::string& command);

struct SimulateArgs {
  std::string config;
  std::vector<std::string> sets;
  std::optional<int> shots;
  double dt_out = 1e-5;
  std::string csv_path;      ///< "" = stdout
  std::string summary_path;  ///< "" = none
  std::string command;       ///< the command line, for the record
};
int simulate(const SimulateArgs& a);

}  // namespace recoil::app

namespace recoil::app {

/// Writes the report of one configuration to `out_dir`/<name>/ (written aside, renamed into
/// place). Throws InputError, SimulationError (the configuration's own run failed; study
/// variants that fail are shown as failed), OutputError.
void write_report(const config::Config& c, const std::string& out_dir, const std::string& command);

}  // namespace recoil::app
