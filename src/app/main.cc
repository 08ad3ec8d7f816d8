// recoil: semi-automatic pistol recoil simulator and report generator.
// Parses the command line, runs one pipeline function, and maps errors to the exit codes of
// docs/interface.md: 0 ok, 2 bad input, 3 simulation failure, 4 output failure, 1 anything else
// (and 5, returned by `report --fail-on-limit` itself when a design limit failed).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <new>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.h"
#include "common/cleanup.h"
#include "common/error.h"
#include "common/limits.h"

namespace {

std::string joined(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) {
    if (i) s += ' ';
    s += argv[i];
  }
  return s;
}

// One line per problem on stderr, nothing on stdout.
void report_error(const char* kind, const std::string& what) {
  std::istringstream lines(what);
  std::string line;
  while (std::getline(lines, line))
    if (!line.empty()) std::fprintf(stderr, "recoil: %s: %s\n", kind, line.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  using namespace recoil;
  files::install_signal_cleanup();  // before any thread: a stopped run removes its staging
  CLI::App cli{
      "recoil: simulates the recoil of a semi-automatic pistol (4-DOF planar model of\n"
      "the P-64) and writes engineering reports of recoil, muzzle climb and hand loads."};
  cli.set_version_flag("--version", std::string("recoil ") + RECOIL_VERSION);
  cli.require_subcommand(1);
  const std::string command = joined(argc, argv);

  const std::vector<app::Command> commands = app::register_all(cli, command);

  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return cli.exit(e);
    report_error("error", e.what());
    std::fprintf(stderr, "recoil: run 'recoil --help' for usage\n");
    return 2;
  }

  std::string results;  // outlives the catch clauses that name it
  try {
    for (const auto& c : commands)
      if (*c.sub) {
        // The outermost scope of what is being built: an allocation failure outside any inner
        // scope still names the command whose results they were.
        results = "the results of 'recoil " + c.sub->get_name() + "'";
        Building whole(results.c_str());
        return c.action();
      }
  } catch (const InputError& e) {
    report_error("input error", e.what());
    return 2;
  } catch (const SimulationError& e) {
    report_error("simulation failed", e.what());
    return 3;
  } catch (const OutputError& e) {
    report_error("output error", e.what());
    return 4;
  } catch (const std::bad_alloc&) {
    report_error("error", app::out_of_memory_message());
    return 1;
  } catch (const std::length_error&) {  // a size past what a container can hold: the same failure
    report_error("error", app::out_of_memory_message());
    return 1;
  } catch (const std::exception& e) {
    report_error("error", e.what());
    return 1;
  }
  return 1;
}
