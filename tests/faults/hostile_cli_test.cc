// Each input of the hostile-input review gets its clear exit code (2 bad input, 3 simulation
// failure, 4 output failure) within 10 s and 500 MB: the binary runs under `ulimit -v 512000`
// and `timeout 10` (exit 124 = still running; an allocation failure under the cap would be
// exit 1). Messages name the key or option, the value and the limit, on a few lines.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cli_support.h"

namespace {

namespace fs = std::filesystem;

using cli::Output;
using cli::slurp;
using cli::TempDir;

// `recoil args` in `cwd`, bounded to 500 MB of address space and 10 s; `redirect` replaces
// the default stdout capture (e.g. ">/dev/full", ">&-").
Output bounded(const std::string& args, const fs::path& cwd, const std::string& redirect = "") {
  TempDir io;
  const std::string out = redirect.empty() ? ">" + (io.path / "out").string() : redirect;
  const std::string cmd = "cd '" + cwd.string() + "' && ulimit -v 512000 && timeout 10 " RECOIL_BINARY " " + args +
                          " " + out + " 2>" + (io.path / "err").string() + " </dev/null";
  const int status = std::system(("bash -c \"" + cmd + "\"").c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(io.path / "out"), slurp(io.path / "err")};
}

size_t lines(const std::string& s) { return std::count(s.begin(), s.end(), '\n'); }

class Hostile : public ::testing::Test {
 protected:
  TempDir dir;
  // Exit 2 with `needle` in one of a few lines of stderr.
  void expect_input_error(const std::string& args, const std::string& needle, size_t max_lines = 3) {
    const Output r = bounded(args, dir.path);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err.substr(0, 2000);
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << "\n" << r.err.substr(0, 2000);
    EXPECT_LE(lines(r.err), max_lines) << args << "\n" << r.err.substr(0, 2000);
    EXPECT_TRUE(r.out.empty()) << args;
  }
};

TEST_F(Hostile, AThousandShotsAtTheDefaultOutputStepAreRefusedNamingTheLimit) {
  expect_input_error("simulate --shots 1000", "output samples, more than the limit of 1e+06");
  expect_input_error("simulate --shots 1000", "--set limits.run.max_samples=N");
}

TEST_F(Hostile, ManyShotsAtACoarseOutputStepRun) {
  const Output r = bounded("simulate --shots 200 --dt-out 1e-3 -o ts.csv", dir.path);
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST_F(Hostile, AHugeIntervalIsRefused) {
  expect_input_error("simulate --set series.interval=1e308", "series.shots x series.interval");
  expect_input_error("simulate --set 'series.interval=1e6 s'", "limits.run.max_sim_time");
  expect_input_error("simulate --shots 1000 --set 'series.interval=1e6 s'", "s of simulated time");
}

TEST_F(Hostile, TinyOrNonFiniteOutputStepsAreRefused) {
  expect_input_error("simulate --dt-out 1e-9", "--dt-out = 1e-09 s");
  expect_input_error("simulate --dt-out 1e-12", "output samples");
  expect_input_error("simulate --dt-out 1e-300", "output samples");
  expect_input_error("simulate --dt-out nan", "--dt-out: must be a finite number, got nan");
  expect_input_error("simulate --dt-out inf", "must be a finite number");
  expect_input_error("simulate --dt-out 0", "--dt-out: must be a finite number > 0, got 0");
}

TEST_F(Hostile, AReportWithATinyOutputStepIsRefusedBeforeRendering) {
  dir.write("r.toml", "[report]\ndt_out = 1e-8\n");
  expect_input_error("report r.toml -o out", "report.dt_out = 1e-08 s");
  EXPECT_FALSE(fs::exists(dir.path / "out" / "r"));
}

TEST_F(Hostile, TwentyThousandStudyVariantsAreRefused) {
  std::string ks = "[study]\nk_values = [";
  for (int i = 0; i < 20000; ++i) ks += std::to_string(500 + i) + ",";
  ks.back() = ']';
  dir.write("s.toml", ks + "\n");
  expect_input_error("report s.toml -o out", "variants, more than the limit of 100");
}

TEST_F(Hostile, ASweepGridOverTheLimitIsRefused) {
  std::string vary;
  for (const char* key : {"spring.k", "pistol.m_s", "spring.F_0"}) {
    vary += std::string(" --vary ") + key + "=";
    for (int i = 1; i <= 30; ++i) vary += (i > 1 ? "," : "") + std::to_string(i);
  }
  dir.write("c.toml", "");
  expect_input_error("sweep c.toml" + vary + " -o sw", "27000 points, more than the limit of 10000");
}

TEST_F(Hostile, SpecialFilesAreRefusedAsConfigurationsBreechTablesAndMeasurements) {
  expect_input_error("simulate /dev/zero", "cannot read config '/dev/zero': is a character device");
  ASSERT_EQ(::mkfifo((dir.path / "fifo.toml").c_str(), 0600), 0);
  expect_input_error("simulate fifo.toml", "is a FIFO, not a regular file");
  dir.write("z.toml", "[breech]\nmodel = \"table\"\nfile = \"/dev/zero\"\n");
  expect_input_error("simulate z.toml", "breech.file: cannot read '/dev/zero': is a character device");
  dir.write("c.toml", "");
  const Output r = bounded("calibrate c.toml --data /dev/zero -o cal", dir.path);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("/dev/zero"), std::string::npos) << r.err;
}

TEST_F(Hostile, ADottedHeaderAHundredThousandLevelsDeepIsAnInputErrorNotACrash) {
  std::string header = "[a";
  for (int i = 0; i < 100000; ++i) header += ".a";
  dir.write("deep.toml", header + "]\n");
  expect_input_error("simulate deep.toml", "nesting depth");
}

TEST_F(Hostile, AMillionCharacterTitleIsRefusedQuickly) {
  dir.write("t.toml", "title = \"" + std::string(1000000, 'x') + "\"\n");
  expect_input_error("report t.toml -o out", "title: 1000000 characters, more than the limit of 256");
}

TEST_F(Hostile, EmptyListsOnTheCommandLineAreRefused) {
  dir.write("c.toml", "");
  dir.write("m.csv", "t,s\n0,0\n1e-4,0.001\n");
  expect_input_error("calibrate c.toml --data m.csv --fit ''", "--fit: must not be empty");
  expect_input_error("diagnose c.toml --data m.csv --candidates ''", "--candidates: must not be empty");
  expect_input_error("simulate ''", "must not be empty");
}

TEST_F(Hostile, AHundredThousandUnknownKeysGiveAFewLinesAndACount) {
  std::string text;
  for (int i = 0; i < 100000; ++i) text += "key_" + std::to_string(i) + " = 1\n";
  dir.write("k.toml", text);
  expect_input_error("simulate k.toml", "... and 99990 more problems not shown", 12);
}

TEST_F(Hostile, AFileThatIsNotABreechTableIsNeverEchoed) {
  dir.write("secret", "root:$y$j9T$SECRETSALT$SECRETHASH:19000:0:99999:7:::\nbin:*:19000:0:99999:7:::\n");
  dir.write("b.toml", "[breech]\nmodel = \"table\"\nfile = \"secret\"\n");
  const Output r = bounded("simulate b.toml", dir.path);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err.find("SECRET"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("bin:"), std::string::npos) << r.err;
}

TEST_F(Hostile, AWriteErrorOnStdoutIsAnOutputFailure) {
  Output r = bounded("simulate --dt-out 1e-4", dir.path, ">/dev/full");
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("cannot write the time series to stdout"), std::string::npos) << r.err;
  r = bounded("simulate --dt-out 1e-4", dir.path, ">&-");
  EXPECT_EQ(r.code, 4) << r.err;
}

// --max-<name> is generated for every [limits.run] key: the same as --set limits.run.<name>=N,
// with the key's rule; the limit messages name the option.
TEST_F(Hostile, EveryRunLimitHasACommandLineOverride) {
  const Output help = bounded("simulate --help", dir.path);
  EXPECT_EQ(help.code, 0);
  for (const char* o :
       {"--max-samples", "--max-sim-time", "--max-study-runs", "--max-sweep-points", "--max-input-bytes",
        "--max-config-bytes", "--max-line-length", "--max-text-length", "--max-depth"})
    EXPECT_NE(help.out.find(o), std::string::npos) << o << "\n" << help.out;
  // Lowered: the default run is over it, and the message says how to raise it.
  expect_input_error("simulate --max-samples 100", "more than the limit of 100 (raise it with --max-samples N, --set");
  // Raised: a 300-character name... title is refused by default and runs with the option.
  const std::string title = "title=" + std::string(300, 'T');
  expect_input_error("simulate --set " + title + " --dt-out 1e-3", "title: 300 characters, more than the limit of 256");
  const Output r = bounded("simulate --set " + title + " --max-text-length 400 --dt-out 1e-3 -o ts.csv", dir.path);
  EXPECT_EQ(r.code, 0) << r.err;
  // Read before the file, like --set: a deep configuration passes only with --max-depth.
  dir.write("deep.toml", "[a.b.c.d.e]\nx = 1\n");
  expect_input_error("simulate deep.toml --max-depth 3", "max_depth");
  // The key's rule, and the usual refusals of an option value.
  expect_input_error("simulate --max-samples 0", "limits.run.max_samples");
  expect_input_error("simulate --max-samples 2.5", "limits.run.max_samples");
  expect_input_error("simulate --max-samples nan", "must be a finite number");
  dir.write("c.toml", "");
  expect_input_error("sweep c.toml --max-sweep-points 2 --vary spring.k=500,600,700 -o sw",
                     "3 points, more than the limit of 2 (raise it with --max-sweep-points N");
}

// An allocation that fails (here under the 500 MB cap, a run of 1e9 samples let through by a
// raised limit) is one line naming what was being built, exit 1, never a bare std::bad_alloc.
TEST_F(Hostile, AnAllocationFailureNamesWhatWasBeingBuilt) {
  const Output r = bounded("simulate --dt-out 1e-9 --max-samples 1e12 -o ts.csv", dir.path);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("recoil: error: out of memory while building the simulated time series"), std::string::npos)
      << r.err;
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_FALSE(fs::exists(dir.path / "ts.csv"));
  // Outside any named scope, the command whose results they were.
  const Output rep = bounded("report --set report.dt_out=1e-9 --max-samples 1e12 -o out -q", dir.path);
  EXPECT_EQ(rep.code, 1) << rep.err;
  EXPECT_NE(rep.err.find("recoil: error: out of memory while building the results of 'recoil report'"),
            std::string::npos)
      << rep.err;
  EXPECT_EQ(lines(rep.err), 1u) << rep.err;
  EXPECT_FALSE(fs::exists(dir.path / "out" / "p64"));
}

}  // namespace
