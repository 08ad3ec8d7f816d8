// --junit FILE and --fail-on-limit: the design-limit gate of report, compare, sweep and
// montecarlo (docs/interface.md): the JUnit file (results/junit.h, one testsuite per design,
// point or study) and exit 5 when a limit failed, after every output is written.
#pragma once
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/output_plan.h"
#include "results/junit.h"

namespace recoil::app {

/// Whether an assessment fails the gate: a limit fails, or the run failed where there were limits
/// to check (a design that cannot be simulated cannot be shown to meet them).
bool fails_limits(const results::Assessment& a);

struct LimitGate {
  std::string junit;  ///< --junit FILE ("" none; "-" stdout)
  bool fail_on_limit = false;

  /// Adds --junit and --fail-on-limit to `sub`: `suites` says what a testsuite is ("one
  /// testsuite per configuration"), `when` what fails ("any design limit fails").
  void add_options(CLI::App* sub, const std::string& suites, const std::string& when);
  /// The JUnit file among the run's outputs, checked with them before any work.
  void plan(files::OutputPlan& outputs) const;
  /// Writes the JUnit file when asked; returns `code` when it is not 0 (a failed run's 3 comes
  /// first), else 5 when --fail-on-limit and a suite fails (fails_limits), else 0. The line of
  /// what was written gets ", FILE".
  int finish(const std::vector<results::JunitSuite>& suites, int code, std::string* written = nullptr) const;
};

}  // namespace recoil::app
