// Memory bounded before work starts (issue 23; docs/limits.md, "Memory model").
//
// Findings: each input that grew past the limits' ~500 MB now ends in exit 2 before any work
// (or, for a stalled Monte Carlo sample, runs in bounded memory). The binary runs under
// `ulimit -v 512000` (500 MB of address space), so the old behaviour fails by exceeding memory
// (exit 1 "out of memory" or a signal); `ulimit -t` (CPU seconds, not the wall clock) guards a
// request that would only run for ever.
//
// Model: the peak RSS of the binary (wait4's ru_maxrss of that child) on a few sized inputs is
// at most the model's prediction (the constants of recoil::memory_model) x kMargin, and for
// the large case at least a tenth of it, so the model is neither broken nor absurdly loose.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_support.h"
#include "common/limits.h"

namespace {

namespace fs = std::filesystem;
namespace mm = recoil::memory_model;

using cli::Output;
using cli::slurp;
using cli::TempDir;

// `recoil args` in `cwd` under 500 MB of address space and `cpu_s` CPU seconds.
Output bounded(const std::string& args, const fs::path& cwd, int cpu_s = 60) {
  TempDir io;
  const std::string cmd = "cd '" + cwd.string() + "' && ulimit -v 512000 && ulimit -t " + std::to_string(cpu_s) +
                          " && exec " RECOIL_BINARY " " + args + " >" + (io.path / "out").string() + " 2>" +
                          (io.path / "err").string() + " </dev/null";
  const int status = std::system(("bash -c \"" + cmd + "\"").c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(io.path / "out"), slurp(io.path / "err")};
}

// A measurement file of `rows` rows at step `dt` with phi and x_r moving.
std::string measurement(size_t rows, double dt) {
  std::string s = "t,phi,x_r\n";
  char line[128];
  for (size_t i = 0; i < rows; ++i) {
    const double t = static_cast<double>(i) * dt;
    std::snprintf(line, sizeof line, "%.9g,%.4g,%.4g\n", t, 1e-2 * std::sin(0.001 * static_cast<double>(i)),
                  1e-3 * std::cos(0.002 * static_cast<double>(i)));
    s += line;
  }
  return s;
}

class Memory : public ::testing::Test {
 protected:
  TempDir dir;
  void SetUp() override { dir.write("c.toml", ""); }
  // Exit 2 naming `needle` (the option or key and the limit).
  void expect_refused(const std::string& args, const std::string& needle, int cpu_s = 60) {
    const Output r = bounded(args, dir.path, cpu_s);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err.substr(0, 2000);
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << "\n" << r.err.substr(0, 2000);
  }
};

// --- findings ---------------------------------------------------------------------------

// 2600 rows at 1e-11 s: a 30 KB file whose fit grid (offsets +-50 us at a quarter step) was
// 2e7 samples, 2.5 GB.
TEST_F(Memory, ATinyDataStepIsRefusedByCalibrateBeforeTheFit) {
  dir.write("m.csv", measurement(2600, 1e-11));
  expect_refused("calibrate c.toml --data m.csv -o cal -q", "m.csv: the model's grid for its samples");
  expect_refused("calibrate c.toml --data m.csv -o cal -q", "limits.run.max_samples=N");
  EXPECT_FALSE(fs::exists(dir.path / "cal"));
}

TEST_F(Memory, ATinyDataStepIsRefusedByDiagnoseBeforeTheFits) {
  dir.write("m.csv", measurement(2600, 1e-11));
  expect_refused("diagnose c.toml --data m.csv -o diag -q", "output samples, more than the limit of 1e+06");
}

TEST_F(Memory, ASynthGridOverTheLimitIsRefusedBeforeTheTruthRuns) {
  expect_refused("synth c.toml --rate 1e8 --duration 0.01 -o s.csv", "--rate 1e+08 Hz");
  expect_refused("synth c.toml --rate 1e8 --duration 0.01 -o s.csv", "max_samples");
}

// 10^4 points of 4 shots kept 2e8 trace samples: 5.1 GB.
TEST_F(Memory, ASweepWhoseTracesExceedTheMemoryLimitIsRefusedBeforeAnyRun) {
  std::string ks;
  for (int i = 0; i < 100; ++i) ks += (i ? "," : "") + std::to_string(500 + 10 * i);
  std::string ms;
  for (int i = 0; i < 100; ++i) ms += (i ? "," : "") + std::to_string(0.2 + 0.001 * i);
  expect_refused("sweep c.toml --set series.shots=4 --vary spring.k=" + ks + " --vary pistol.m_s=" + ms + " -o sw -q",
                 "limits.run.max_memory=N");
  EXPECT_FALSE(fs::exists(dir.path / "sw"));
}

// A stalled sample (hand damping 1e7-1e8 N s/m: the step limit) held 220 MB of ledger per
// thread; four threads went past 500 MB.
TEST_F(Memory, StalledMonteCarloSamplesRunInBoundedMemory) {
  const Output r =
      bounded("montecarlo c.toml --samples 4 -j 4 --dist 'hand.b_hy=uniform(1e7, 1e8)' -o mc -q", dir.path, 120);
  ASSERT_EQ(r.code, 0) << r.err.substr(0, 2000);
  const std::string csv = slurp(dir.path / "mc" / "samples.csv");
  EXPECT_NE(csv.find("step limit"), std::string::npos) << csv.substr(0, 2000);
}

TEST_F(Memory, AMonteCarloRequestOverTheSampleLimitIsRefused) {
  expect_refused("montecarlo c.toml --samples 1000000000000 --dist 'spring.k=normal(1000 N/m, 40 N/m)' -o mc -q",
                 "--samples = 1e+12: 1e+12 samples", 20);
  expect_refused("montecarlo c.toml --samples 1e12 -o mc -q", "--samples = 1e+12: 1e+12 samples", 20);
  expect_refused("montecarlo c.toml --samples 1e12 -o mc -q", "limits.run.max_mc_samples=N", 20);
  dir.write("n.toml", "[montecarlo]\nsamples = 1e11\ndist = \"spring.k=normal(1000 N/m, 40 N/m)\"\n");
  expect_refused("montecarlo n.toml -o mc -q", "montecarlo.samples = 1e+11", 20);
  expect_refused("montecarlo c.toml --samples 1.5 -o mc -q", "--samples: must be an integer in [1, 1e+12], got 1.5");
  EXPECT_FALSE(fs::exists(dir.path / "mc"));
}

TEST_F(Memory, DistributionsWhoseValuesOverflowAreRefused) {
  expect_refused("montecarlo c.toml --samples 4 --dist 'spring.k=uniform(-1e308, 1e308)' -o mc -q",
                 "the sd overflows to inf");
  expect_refused("montecarlo c.toml --samples 4 --dist 'spring.k=lognormal(1e300, 1e10)' -o mc -q", "overflows to inf");
  expect_refused("montecarlo c.toml --samples 4 --dist 'spring.k=normal(1e308, 1e308)' -o mc -q", "overflows to inf");
  EXPECT_FALSE(fs::exists(dir.path / "mc"));
}

// --- the model against the measured peak ---------------------------------------------------

// Peak RSS (bytes) of `recoil args` run in `cwd`; the exit code in `code`.
double peak_rss(const std::vector<std::string>& args, const fs::path& cwd, int& code) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(cwd.c_str()) != 0) ::_exit(127);
    std::vector<char*> argv{const_cast<char*>(RECOIL_BINARY)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(RECOIL_BINARY, argv.data());
    ::_exit(127);
  }
  int status = 0;
  struct rusage ru {};
  ::wait4(pid, &status, 0, &ru);
  code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return static_cast<double>(ru.ru_maxrss) * 1024.0;  // KB on Linux
}

// The model's constants are upper bounds; the margin covers allocator slack and libraries.
constexpr double kMargin = 1.25;

class MemoryModel : public Memory {
 protected:
  void expect_within(const std::vector<std::string>& args, double predicted, bool large, int expect_code = 0) {
    int code = -1;
    const double peak = peak_rss(args, dir.path, code);
    EXPECT_EQ(code, expect_code) << args.front();
    EXPECT_LE(peak, kMargin * predicted) << args.front() << ": peak " << peak << " B, model " << predicted << " B";
    if (large) {
      EXPECT_GE(peak, predicted / 10) << args.front() << ": the model is loose: " << predicted << " B";
    }
  }
};

TEST_F(MemoryModel, SimulateHoldsAtMostTheBaselinePlusItsOutputSamples) {
  for (const double n : {1e5, 1e6}) {
    char dt[32];
    std::snprintf(dt, sizeof dt, "%.17g", 1.0 / (n - 1));  // n samples over 4 shots x 0.25 s
    expect_within({"simulate", "c.toml", "--shots", "4", "--dt-out", dt, "-o", "ts.csv"},
                  mm::kBaseline + n * mm::kOutputSample, n == 1e6);
  }
}

TEST_F(MemoryModel, ASweepHoldsAtMostItsPointsTracesAndOverlay) {
  for (const int points : {100, 800}) {
    std::string ks = "spring.k=";
    for (int i = 0; i < points; ++i) ks += (i ? "," : "") + std::to_string(500 + i);
    const double trace = std::floor(0.25 / 5e-5) + 1;  // one shot of 0.25 s at the 5e-5 s trace step
    const double drawn = std::min(points, 60);         // the overlay's lines
    const double predicted =
        mm::kBaseline + points * mm::kSweepPoint + points * trace * mm::kTraceSample + drawn * trace * mm::kDrawnSample;
    expect_within({"sweep", "c.toml", "--vary", ks, "-j", "2", "-o", "sw", "-q"}, predicted, points == 800);
  }
}

TEST_F(MemoryModel, AFitHoldsAtMostItsDataSamplesAndGrids) {
  // 80000 rows x 2 channels at 10 us; 9 keys and a time offset; grids at a quarter step over
  // 0.8 s + 50 us on 2 threads. One iteration of one start (exit 3: not converged).
  const size_t rows = 80000;
  dir.write("d.csv", measurement(rows, 1e-5));
  const double data = 2.0 * rows, unknowns = 10, step = 1e-5 / 4;
  const double grid = std::floor((0.8 + 50e-6 + 2 * step) / step) + 1;
  const double predicted =
      mm::kBaseline + data * (mm::kFitSample + unknowns * mm::kFitSampleUnknown) + grid * mm::kGridSample * 2;
  expect_within({"calibrate", "c.toml", "--data", "d.csv", "--starts", "1", "--max-iterations", "1", "-j", "2", "-o",
                 "cal", "-q"},
                predicted, true, 3);
}

}  // namespace
