// Running the recoil binary from tests: exit code, stdout and stderr of one invocation (run(), for
// tests that define RECOIL_BINARY); and the output of an external tool (command_output()).
#pragma once
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace cli {

struct Output {
  int code;
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A fresh scratch directory per test, removed at the end.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/recoil-test-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::filesystem::path write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name) << text;
    return path / name;
  }
};

/// The standard output of the shell command `cmd` (e.g. pdftotext); "" when it cannot start.
inline std::string command_output(const std::string& cmd) {
  std::string out;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return out;
  char buf[4096];
  while (size_t n = std::fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  ::pclose(pipe);
  return out;
}

#ifdef RECOIL_BINARY
/// The budget clock of every test run (common/budget_clock.h): a count of model evaluations that
/// never advances, so the default --budget of calibrate and diagnose is never spent, however slow
/// the machine (a sanitizer build, a loaded CI host). A test of the budget sets its own
/// RECOIL_BUDGET_CLOCK in `env` (it comes later on the command line, so it wins).
inline constexpr const char* kBudgetClock = "RECOIL_BUDGET_CLOCK=evaluations:0";

/// Runs `RECOIL_BINARY args` in `cwd`, with the environment assignments `env` ("A=1 B=2") before it.
inline Output run(const std::string& args, const std::filesystem::path& cwd = std::filesystem::temp_directory_path(),
                  const std::string& env = "") {
  TempDir io;
  const std::string cmd = "cd '" + cwd.string() + "' && " + kBudgetClock + " " + env + " " RECOIL_BINARY " " + args +
                          " >" + (io.path / "out").string() + " 2>" + (io.path / "err").string() + " </dev/null";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(io.path / "out"), slurp(io.path / "err")};
}

/// The same with stdout a pipe (`recoil ... | cat`), as a shell pipeline gives it: what
/// `-o /dev/stdout` must write through.
inline Output run_piped(const std::string& args,
                        const std::filesystem::path& cwd = std::filesystem::temp_directory_path()) {
  TempDir io;
  const std::string cmd = "cd '" + cwd.string() + "' && { " + kBudgetClock + " " RECOIL_BINARY " " + args + " 2>" +
                          (io.path / "err").string() + " </dev/null; echo $? >" + (io.path / "code").string() +
                          "; } | cat >" + (io.path / "out").string();
  const int status = std::system(cmd.c_str());
  const std::string code = slurp(io.path / "code");
  return {WIFEXITED(status) && !code.empty() ? std::stoi(code) : -1, slurp(io.path / "out"), slurp(io.path / "err")};
}
#endif

}  // namespace cli
