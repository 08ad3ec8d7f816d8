// Each subcommand of the CLI lives in its own cmd_<name>.cc and registers itself here:
// it adds its options to `cli` and returns the action main() runs when it was chosen.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace recoil::app {

/// What a command runs once the command line is parsed; returns the exit code.
using Action = std::function<int()>;

struct Command {
  CLI::App* sub;
  Action action;
};

/// `command_line` is the whole invocation, for the record in outputs.
Command register_simulate(CLI::App& cli, const std::string& command_line);
Command register_ballistics(CLI::App& cli, const std::string& command_line);
Command register_calibrate(CLI::App& cli, const std::string& command_line);
Command register_sweep(CLI::App& cli, const std::string& command_line);
Command register_report(CLI::App& cli, const std::string& command_line);
Command register_synth(CLI::App& cli, const std::string& command_line);
Command register_diagnose(CLI::App& cli, const std::string& command_line);
Command register_compare(CLI::App& cli, const std::string& command_line);
Command register_montecarlo(CLI::App& cli, const std::string& command_line);
Command register_merge(CLI::App& cli, const std::string& command_line);
Command register_doc(CLI::App& cli, const std::string& command_line);
Command register_schema(CLI::App& cli, const std::string& command_line);
Command register_help(CLI::App& cli, const std::string& command_line);

/// The largest --budget of calibrate and diagnose (s, 11.6 days; docs/interface.md).
constexpr double kMaxBudgetS = 1e6;

/// What a numeric option accepts: a finite number in [lo, hi] ((lo, hi] with Low::Open; no upper
/// bound for an infinite hi; whole with Whole::Yes), else "must be a number in [1, 256], got 1e3"
/// with the bounds in shortest form and the value quoted as text::echo does. CLI11's own Range prints the largest
/// double in 309 digits and quotes the value whole.
enum class Low { Closed, Open };
enum class Whole { No, Yes };
CLI::Validator in_range(double lo, double hi, Low low = Low::Closed, Whole whole = Whole::No,
                        const std::string& unit = "");

/// Every command above, registered on `cli` in the order `recoil --help` lists them, with the
/// options and checks every command shares: --max-<name> for each [limits.run] key, and no
/// option value that says nothing ("", "nan", "inf"). main and the Python module parse with
/// this one front door.
std::vector<Command> register_all(CLI::App& cli, const std::string& command_line);

/// The one line (or lines) a command line that does not parse is reported with: the message of
/// `e`, or for a word that is no command "unknown command 'simulat'; did you mean 'simulate'?",
/// for an option the command does not take "unknown option '--shot' of 'recoil simulate'; did you
/// mean '--shots'?" (text::nearest), for no command at all the list of commands. `args` are the
/// words after the program's name.
std::string parse_error_message(CLI::App& cli, const CLI::ParseError& e, const std::vector<std::string>& args);

/// What `recoil help limits` prints: every --max-<name> option of [limits.run], its meaning and
/// the commands whose work it bounds.
std::string limits_help();

/// What an allocation failure (std::bad_alloc, std::length_error) during a command is reported
/// as: what was being built (Building::failed()) and what to do about it. main and the Python
/// module say the same.
std::string out_of_memory_message();

/// The JSON Schema (draft 2020-12) of the configuration file: what `recoil schema` prints.
std::string schema_json();

}  // namespace recoil::app
