// recoil: semi-automatic pistol recoil simulator and report generator.
// Parses the command line, runs one pipeline function, and maps errors to the exit codes of
// docs/interface.md: 0 ok, 2 bad input, 3 simulation failure, 4 output failure, 1 anything else
// (and 5, returned by `report --fail-on-limit` itself when a design limit failed).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <iostream>
#include <new>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.h"
#include "common/cleanup.h"
#include "common/error.h"
#include "common/limits.h"
#include "common/text.h"

namespace {

std::string joined(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) {
    if (i) s += ' ';
    s += argv[i];
  }
  return s;
}

// One line per problem on stderr, nothing on stdout; each in its visible form (text::visible),
// whatever a message quotes: valid UTF-8 without control characters.
void report_error(const char* kind, const std::string& what) {
  std::istringstream lines(what);
  std::string line;
  while (std::getline(lines, line))
    if (!line.empty()) std::fprintf(stderr, "recoil: %s: %s\n", kind, recoil::text::visible(line).c_str());
}

// CLI11's messages quote arguments whole ("Could not convert: --dt-out = <value>", "The following
// argument was not expected: <arg>"): each argument (and the value of --name=value) is quoted
// in them as text::echo quotes any input, or text::echo_path when it names an existing file.
std::string bounded_quotes(std::string message, int argc, char** argv) {
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (const size_t eq = a.find('='); a.starts_with("--") && eq != std::string::npos) args.push_back(a.substr(eq + 1));
    args.push_back(a);
  }
  // Longest first, so that an argument inside a longer one is not replaced in it first.
  std::stable_sort(args.begin(), args.end(), [](const auto& x, const auto& y) { return x.size() > y.size(); });
  for (const auto& a : args) {
    if (a.size() <= recoil::text::kEchoChars) continue;
    // A file's name is what the user must find: cut only past any real path (docs/limits.md).
    std::error_code ec;
    const std::string e = std::filesystem::exists(a, ec) ? recoil::text::echo_path(a) : recoil::text::echo(a);
    if (e == a) continue;
    for (size_t at = message.find(a); at != std::string::npos; at = message.find(a, at + e.size()))
      message.replace(at, a.size(), e);
  }
  return message;
}

// Whatever a command printed on stdout (a reference, the help, a time series): a full disk,
// /dev/full or a closed stdout is exit 4, never a silent 0.
int checked_stdout(int code) {
  std::cout.flush();
  errno = 0;
  if (std::fflush(stdout) == 0 && !std::ferror(stdout) && std::cout.good()) return code;
  report_error("output error",
               std::string("cannot write to stdout") + (errno ? std::string(": ") + std::strerror(errno) : ""));
  return 4;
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
    if (e.get_exit_code() == 0) return checked_stdout(cli.exit(e));  // --help, --version
    report_error("error", bounded_quotes(app::parse_error_message(cli, e, {argv + 1, argv + argc}), argc, argv));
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
        return checked_stdout(c.action());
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
