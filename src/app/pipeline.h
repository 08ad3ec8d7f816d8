// The steps the commands share, read top to bottom: config -> model -> sim -> results (load a
// configuration and its experiments, run it, its limits, the run metadata), then the runs that
// are defined apart from their command's options (simulate, write_report in report_run.cc,
// compare, write_diagnosis in diagnose_run.cc; the tests call them). Each command's options live
// in its cmd_<name>.cc (commands.h); main() only parses the command line and maps errors to
// exit codes.
#pragma once
#include <ctime>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/calibrate.h"
#include "analysis/diagnose.h"
#include "app/limit_gate.h"
#include "common/progress.h"
#include "common/staged_dir.h"
#include "config/config.h"
#include "results/limits.h"
#include "results/metrics.h"
#include "sim/ballistics.h"
#include "sim/simulator.h"

namespace recoil::app {

/// A configuration from a file, or the embedded default when `path` is empty.
config::Config load(const std::string& path, const std::vector<std::string>& sets);

/// The notes calibrate and diagnose print on stderr about their fitted files: a channel without
/// its '# sigma.<channel>' line (1 % of its range used), and a record that spans more shots of
/// the series than the configuration fires (the series taken to continue).
void note_files(const std::vector<analysis::FileFit>& files);

/// The model a configuration describes (parameters and switched-on effects).
using config::build_model;

/// "a,b,c" -> {"a", "b", "c"} (an empty item stays, so that a check can name it).
std::vector<std::string> split_list(const std::string& s);

/// One experiment per measurement file: the configuration at `config_path` with `sets`, then
/// the file's own "# set:" lines (calibrate, diagnose). Throws InputError naming the file
/// (and line) that is wrong.
std::vector<analysis::Experiment> load_experiments(const std::string& config_path, const std::vector<std::string>& sets,
                                                   const std::vector<std::string>& paths);

/// One simulated configuration with its metrics.
struct Run {
  config::Config config;
  sim::Result result;  ///< the whole run, or the trajectory up to the failure
  results::RunMetrics metrics;
  std::optional<sim::RunFailure> failure;  ///< set when the run stopped part-way (run_to_failure)
};
/// Throws SimulationError when the run fails.
Run run(const config::Config& c, const sim::Options& o);
/// The same, but a run that fails part-way comes back with its partial trajectory and the
/// failure (a design review reports it); rethrows when nothing was computed.
Run run_to_failure(const config::Config& c, const sim::Options& o);

/// The configuration's design limits for results::check_limits.
std::vector<results::Limit> limits_of(const config::Config& c);

/// Two configurations with the same name would write the same output directory: InputError
/// naming both files.
void check_unique_names(const std::vector<config::Config>& configs);

/// Today's date (UTC) as YYYY-MM-DD, for the title block of a report (and the PDF's creation
/// date); the date of SOURCE_DATE_EPOCH when that is set.
std::string today_utc();

/// SOURCE_DATE_EPOCH (reproducible-builds.org) when set: then reports are dated from it and
/// wall times are written as 0, so that the same input gives byte-identical outputs.
/// Throws InputError when it is not whole seconds.
std::optional<std::time_t> source_date_epoch();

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
/// The run of `recoil simulate` (and of the Python module's simulate): the configuration with
/// its sets (and series.shots), the output step checked against the limits
/// (config::check_output_size; named `dt_out_name` in the message). Throws InputError,
/// SimulationError.
Run simulate_run(const SimulateArgs& a, std::string_view dt_out_name);

/// The fixed-breech interior ballistics of a configuration's [ballistics] section, as `recoil
/// ballistics` and the Python module's ballistics() run it (app/cmd_ballistics.cc): loaded,
/// checked against [limits.run] (the samples of --dt-out), solved.
struct BallisticsRun {
  config::Config config;
  sim::BallisticsResult result;
};
BallisticsRun ballistics_run(const std::string& config, const std::vector<std::string>& sets, double rtol,
                             double dt_out);
/// `recoil simulate`: simulate_run, then the time series and the summary written.
int simulate(const SimulateArgs& a);

}  // namespace recoil::app

namespace recoil::app {

/// Writes the report of one configuration to `out_dir`/<name>/ (written aside, renamed into
/// place) and returns its assessment (limits, status). A design whose own run or shot series
/// fails still gets its report (status failed_run, the trajectory up to the failure); the
/// caller decides the exit code. Study variants that fail are shown as failed. Throws
/// InputError, OutputError. `progress` (may be null) hears the stages.
results::Assessment write_report(const config::Config& c, const std::string& out_dir, const std::string& command,
                                 Progress* progress = nullptr);

/// `out_dir`/index.html: every report found in `out_dir`/*/summary.json in one table (key
/// metrics, limits status, links). Throws OutputError.
void write_report_index(const std::string& out_dir);

struct CompareArgs {
  std::string baseline;
  std::vector<std::string> variants;
  std::vector<std::string> sets;
  std::string out_dir = "comparison";
  std::string command;
  bool quiet = false;
  LimitGate gate;  ///< --junit (one testsuite per configuration), --fail-on-limit
};
/// `recoil compare`: comparison.json, index.html, report.pdf, plots/ in `out_dir`, and the JUnit
/// file of --junit. Returns 3 when a configuration's run failed (everything still written), else
/// 5 with --fail-on-limit when a design limit of one failed, else 0.
int compare(const CompareArgs& a);

/// What write_diagnosis writes about: the diagnosis and where it came from.
struct DiagnosisRun {
  const analysis::Diagnosis* diagnosis = nullptr;
  const config::Config* base = nullptr;                        ///< the configuration as given (name, title, hash)
  const std::vector<analysis::Experiment>* fit = nullptr;      ///< the fitting files
  const std::vector<analysis::Experiment>* holdout = nullptr;  ///< the held-out files (may be empty)
  analysis::Thresholds thresholds;                             ///< the decision thresholds used
  std::string command;                                         ///< the command line, for the record
  std::string date;  ///< YYYY-MM-DD, the report's title block only (not the JSON)
};

/// Writes the diagnosis to `out_dir` (written aside, renamed into place): diagnosis.json,
/// index.html, report.pdf and plots/*.png. Throws OutputError.
void write_diagnosis(const DiagnosisRun& run, const std::string& out_dir);

/// The same into a staging directory made beforehand (so that an unwritable place fails
/// before the diagnosis runs), committed at the end.
void write_diagnosis(const DiagnosisRun& run, files::StagedDirectory& dir);

}  // namespace recoil::app
