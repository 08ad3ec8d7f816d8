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

/// Every command above, registered on `cli` in the order `recoil --help` lists them (main and
/// the Python module use this one list).
std::vector<Command> register_all(CLI::App& cli, const std::string& command_line);

}  // namespace recoil::app
