#include "app/limit_gate.h"

#include "common/files.h"

namespace recoil::app {

bool fails_limits(const results::Assessment& a) {
  return a.status == results::Status::Fail || (a.status == results::Status::FailedRun && !a.limits.empty());
}

void LimitGate::add_options(CLI::App* sub, const std::string& suites, const std::string& when) {
  sub->add_option("--junit", junit,
                  "also write the design limits as JUnit XML to FILE ('-': stdout; " + suites +
                      ", one testcase per limit; a failed run is an <error>)");
  sub->add_flag("--fail-on-limit", fail_on_limit, "exit 5 when " + when + " (after every output is written)");
}

void LimitGate::plan(files::OutputPlan& outputs) const {
  if (!junit.empty()) outputs.file(junit, "--junit");
}

int LimitGate::finish(const std::vector<results::JunitSuite>& suites, int code, std::string* written) const {
  if (!junit.empty()) {
    files::write_atomic(junit, results::junit_xml(suites));
    if (written) *written += ", " + junit;
  }
  if (code != 0 || !fail_on_limit) return code;
  for (const auto& s : suites)
    if (fails_limits(s.assessment)) return 5;
  return 0;
}

}  // namespace recoil::app
