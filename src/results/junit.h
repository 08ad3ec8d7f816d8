// The JUnit XML file of `recoil report --junit FILE`, the test-report format GitLab, GitHub
// Actions and Jenkins read: one <testsuite> per configuration; a "simulation" testcase (an
// <error> when the run failed) and one testcase per design limit (a <failure> with value,
// limit and unit when it fails; <skipped> when the run failed before it could be checked).
#pragma once
#include <string>
#include <vector>

#include "results/limits.h"

namespace recoil::results {

struct JunitSuite {
  std::string name;  ///< the configuration's name
  std::string file;  ///< its configuration file ("" for the embedded default)
  Assessment assessment;
  double time_s = 0;  ///< wall time of its report
};

/// The whole XML document (UTF-8, escaped).
std::string junit_xml(const std::vector<JunitSuite>& suites);

}  // namespace recoil::results
