// Run limits: how much work and memory one command may take before it starts, so that a
// hostile or mistaken input ends in a clear exit 2 instead of an open-ended run.
// Each limit is a key of [limits.run] (raise it in the configuration, with --max-<name> N on the
// command line, or --set limits.run.<name>=N: the options are generated from the schema's
// [limits.run] keys, see app/main.cc);
// docs/limits.md lists them. [limits] itself holds design limits (phi_max, ...), not these.
#pragma once
#include <cstddef>
#include <string>
#include <string_view>

namespace recoil {

struct RunLimits {
  double max_samples = 1e6;      ///< output samples of one simulated run (rows of the time series)
  double max_sim_time = 1000.0;  ///< simulated time of one run: shots x interval (s)
  int max_study_runs = 100;      ///< [study] variants of a report (P_max_scale + k_values)
  int max_sweep_points = 10000;  ///< points of a sweep grid (product of the --vary lists)
  double max_mc_samples = 1e7;   ///< samples of a Monte Carlo design (--samples, montecarlo.samples)
  double max_memory = 5e8;       ///< bytes a command may hold by the memory model (docs/limits.md): a sweep's points
  double max_input_bytes = 64.0 * 1024 * 1024;  ///< size of a data file (measurement, breech table)
  double max_config_bytes = 4.0 * 1024 * 1024;  ///< size of a configuration file
  double max_line_length = 64.0 * 1024;         ///< characters of one line of a CSV file
  int max_text_length = 256;                    ///< characters of a text key (title, name)
  int max_depth = 32;                           ///< nesting depth of a TOML document (tables, arrays, dotted keys)
};

/// The memory model (docs/limits.md, "Memory model"): bytes per unit of what a command holds,
/// from which its peak follows. Upper bounds measured on x86-64 glibc (tests/faults/
/// memory_model_test.cc checks them against the peak RSS of the binary).
namespace memory_model {
inline constexpr double kBaseline = 40e6;        ///< the program, its libraries and a configuration
inline constexpr double kOutputSample = 400;     ///< a sample of a simulated run's output (simulate: state, CSV row)
inline constexpr double kGridSample = 200;       ///< a sample of a fit's observation grid (per fit running at once)
inline constexpr double kFitSampleUnknown = 24;  ///< a data sample of a fit, per unknown (Jacobian and its copies)
inline constexpr double kFitSample = 200;        ///< a data sample of a fit (the file, residuals, plot data)
inline constexpr double kSweepPoint = 16e3;      ///< a sweep point: its configuration, metrics and values
inline constexpr double kTraceSample = 24;       ///< a sample of a sweep point's kept traces (t, phi, x_r)
inline constexpr double kDrawnSample = 128;      ///< a sample of a trace drawn in a figure (copies, PNG and PDF paths)
}  // namespace memory_model

/// The command-line option of a limit: "max_samples" -> "--max-samples".
std::string limit_option(std::string_view limit_name);

/// "more than the limit of 1e+06 (raise it with --max-samples N, --set limits.run.max_samples=N
/// or [limits.run] max_samples = N)": the tail of every limit message.
std::string over_limit(std::string_view limit_name, double limit);

/// Throws InputError "<what>: <value> <noun>, more than the limit ..." when value > limit.
void enforce(std::string_view what, double value, std::string_view noun, std::string_view limit_name, double limit);

/// Names what is being built while it is alive, for the one-line message of an allocation
/// failure ("out of memory while building the time series CSV"). Nested scopes: innermost wins.
class Building {
 public:
  explicit Building(const char* what);
  ~Building();
  Building(const Building&) = delete;
  Building& operator=(const Building&) = delete;

  /// The innermost live scope of this thread, or nullptr.
  static const char* current();
  /// What was being built when the exception now being handled was thrown: the innermost scope
  /// it unwound through since the outermost scope last began, else current(); for the catch in
  /// main, after the scopes are gone.
  static const char* failed();

 private:
  const char* what_;
  const char* outer_;
  int exceptions_;
};

}  // namespace recoil
