// The roles of the schema at the command line: a setting is refused as a variable by
// calibrate --fit, sweep --vary and montecarlo --dist with exit 2 (bad input), naming the key and
// the rule, before anything runs.
#include <gtest/gtest.h>

#include "tests/app/cli_support.h"

namespace {

const std::string kP64 = RECOIL_SOURCE_DIR "/reports/p64.toml";
const std::string kData = RECOIL_SOURCE_DIR "/tests/data/gap_bench/case01/fit.csv";
const std::string kRule = "only physical, calibrated and candidate keys can be ";

void expect_refused(const cli::Output& r, const std::string& flag, const std::string& verb) {
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find(flag), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("limits.run.max_samples is a setting"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(kRule + verb), std::string::npos) << r.err;
}

TEST(RolesCli, CalibrateRefusesToFitASetting) {
  cli::TempDir t;
  // Raised so that the fit would start: it exited 3 ("simulation failed") for what is bad input.
  expect_refused(cli::run("calibrate " + kP64 + " --data " + kData +
                              " --fit limits.run.max_samples --set limits.run.max_samples=2e6 -q -o cal",
                          t.path),
                 "--fit", "fitted");
  expect_refused(cli::run("calibrate " + kP64 + " --data " + kData + " --fit limits.run.max_samples -q -o cal", t.path),
                 "--fit", "fitted");
}

TEST(RolesCli, SweepRefusesToVaryASetting) {
  cli::TempDir t;
  expect_refused(cli::run("sweep " + kP64 + " --vary limits.run.max_samples=1e6,2e6 -j 1 -q -o sw", t.path), "--vary",
                 "varied");
}

TEST(RolesCli, MonteCarloRefusesToDistributeASetting) {
  cli::TempDir t;
  expect_refused(
      cli::run("montecarlo " + kP64 + " -n 4 --dist 'limits.run.max_samples=uniform(1e6, 2e6)' -j 1 -q -o mc", t.path),
      "--dist", "distributed");
}

}  // namespace
