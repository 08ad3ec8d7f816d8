// Each input of the hostile-input review gets its clear exit code (2 bad input, 3 simulation
// failure, 4 output failure) within 10 s of CPU time and 500 MB: the binary runs under
// `ulimit -v 512000 -t 10` (killed past them; an allocation failure under the cap would be exit 1)
// and `timeout 300` against a hang (exit 124). Messages name the key or option, the value and the limit, on a few
// lines.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cli_support.h"
#include "tests/utf8_check.h"

namespace {

namespace fs = std::filesystem;

using cli::Output;
using cli::slurp;
using cli::TempDir;

// `recoil args` in `cwd`, bounded to 500 MB of address space and 10 s of CPU; `redirect` replaces
// the default stdout capture (e.g. ">/dev/full", ">&-").
Output bounded(const std::string& args, const fs::path& cwd, const std::string& redirect = "") {
  TempDir io;
  const std::string out = redirect.empty() ? ">" + (io.path / "out").string() : redirect;
  // 500 MB of address space and 10 s of CPU time (not of the wall clock: a loaded machine must not
  // fail a test); the wall-clock timeout only turns a hang (a FIFO waited on) into a failure.
  const std::string cmd = "cd '" + cwd.string() + "' && ulimit -v 512000 -t 10 && timeout 300 " RECOIL_BINARY " " +
                          args + " " + out + " 2>" + (io.path / "err").string() + " </dev/null";
  const int status = std::system(("bash -c \"" + cmd + "\"").c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(io.path / "out"), slurp(io.path / "err")};
}

size_t lines(const std::string& s) { return std::count(s.begin(), s.end(), '\n'); }

size_t longest_line(const std::string& s) {
  size_t most = 0;
  std::istringstream in(s);
  for (std::string line; std::getline(in, line);) most = std::max(most, line.size());
  return most;
}

// The longest run of decimal digits in `s` (a range message that prints 1.8e308 in full has 309).
size_t longest_number(const std::string& s) {
  size_t most = 0, run = 0;
  for (char c : s) most = std::max(most, run = std::isdigit(static_cast<unsigned char>(c)) ? run + 1 : 0);
  return most;
}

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
  EXPECT_EQ(r.err.find("SECRETHASH"), std::string::npos) << r.err;  // the start of the salt at most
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
// with the key's rule; the limit messages name the option. `recoil help limits` lists them all
// (a command's --help only those that bound its work).
TEST_F(Hostile, EveryRunLimitHasACommandLineOverride) {
  const Output help = bounded("help limits", dir.path);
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

// Bounded echo (docs/limits.md, "Echoes"): a message quotes at most the first few characters of
// an input, never a file's line, with control characters escaped, always in valid UTF-8.
TEST_F(Hostile, AShadowLikeMeasurementFileIsNotEchoed) {
  dir.write("c.toml", "");
  const std::string hash(43, 'H'), salt(22, 'S');
  dir.write("shadow", "root:$y$j9T$" + salt + "$" + hash + ":19000:0:99999:7:::\ndaemon:*:19000:0:99999:7:::\n");
  const Output r = bounded("calibrate c.toml --data shadow -o cal", dir.path);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.err.find("HHHH"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(salt), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("daemon:*:19000:0:99999:7:::"), std::string::npos) << r.err;  // never a whole line
}

TEST_F(Hostile, AFiveThousandCharacterHeaderGivesABoundedMessage) {
  dir.write("c.toml", "");
  const std::string name(5000, 'a');
  for (const std::string& header : {"t," + name, "t," + name + " [mm]", "t,marker." + name + ".x", name}) {
    dir.write("m.csv", header + "\n0,1\n1e-4,2\n");
    const Output r = bounded("calibrate c.toml --data m.csv -o cal", dir.path);
    EXPECT_EQ(r.code, 2) << header.substr(0, 20) << "\n" << r.err.substr(0, 500);
    EXPECT_LE(longest_line(r.err), 400u) << header.substr(0, 20) << "\n" << r.err.substr(0, 500);
    EXPECT_NE(r.err.find("(5"), std::string::npos) << r.err.substr(0, 500);  // the length, e.g. "(5000 characters)"
  }
}

TEST_F(Hostile, TerminalEscapeSequencesAreShownEscaped) {
  dir.write("c.toml", "");
  const std::string esc = "\x1b[2J\x1b]0;owned\x07";
  dir.write("m.csv", "t," + esc + "\n0,1\n");
  dir.write("k.toml", "[pistol]\nm_" + esc + " = 1\n");
  dir.write("v.toml", "[pistol]\nm_s = \"1 \\u001b[2J\"\n");  // TOML's escape: the string holds ESC
  for (const std::string& args : {std::string("calibrate c.toml --data m.csv -o cal"), std::string("simulate k.toml"),
                                  std::string("simulate v.toml"), "simulate --set 'pistol.m_s=" + esc + "'",
                                  "simulate --shots '" + esc + "'", "simulate --dt-out '" + esc + "'"}) {
    const Output r = bounded(args, dir.path);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_EQ(r.err.find('\x1b'), std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(r.err.find('\x07'), std::string::npos) << args << "\n" << r.err;
    // Escaped here, or by the TOML parser's own message ("saw '\u001B'").
    EXPECT_TRUE(r.err.find("\\x1b") != std::string::npos || r.err.find("\\u001B") != std::string::npos) << args << "\n"
                                                                                                        << r.err;
  }
}

TEST_F(Hostile, EveryMessageIsValidUtf8) {
  dir.write("c.toml", "");
  const std::string latin1 = "\xe9\xff\x80", cut = "\xc3\xa9\xc3";  // not UTF-8; a sequence cut short
  dir.write("key.toml", "pist" + latin1 + "l = 1\n");
  dir.write("value.toml", "[pistol]\nm_s = \"1 " + latin1 + "\"\n");
  dir.write("name.toml", "name = \"\xc3\xa9t\xc3\xa9\"\n");  // valid UTF-8, but a name must start with a letter
  dir.write("m.csv", "t,x_r [m" + latin1 + "]\n0,1\n");
  dir.write("s.csv", "# sigma.x_r: " + cut + "\nt,x_r\n0,1\n1e-4,2\n");
  for (const std::string& args :
       {std::string("simulate key.toml"), std::string("simulate value.toml"), std::string("simulate name.toml"),
        std::string("calibrate c.toml --data m.csv -o cal"), std::string("calibrate c.toml --data s.csv -o cal"),
        "simulate --set 'pistol.m_" + latin1 + "=1'", "simulate --set 'pistol.m_s=" + latin1 + "'",
        "simulate --dt-out '" + latin1 + "'", "simulate --shots '" + cut + "'", "simulate extra" + latin1}) {
    const Output r = bounded(args, dir.path);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_FALSE(r.err.empty()) << args;
    EXPECT_TRUE(test_utf8::valid(r.err)) << args << "\n" << r.err;
  }
}

// Option ranges: a readable rule (no 309-digit bound), and --budget within what the clock holds.
TEST_F(Hostile, AHugeOrZeroBudgetIsRefusedWithAReadableRange) {
  dir.write("c.toml", "");
  ASSERT_EQ(bounded("synth c.toml -o m.csv", dir.path).code, 0);
  for (const char* command : {"calibrate c.toml --data m.csv -o cal", "diagnose c.toml --data m.csv -o diag"})
    for (const char* budget : {"1e10", "0", "-5"}) {
      const std::string args = std::string(command) + " --budget " + budget;
      const Output r = bounded(args, dir.path);
      EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
      EXPECT_NE(r.err.find("--budget: must be a number > 0 and <= "), std::string::npos) << args << "\n" << r.err;
      EXPECT_LE(longest_number(r.err), 16u) << args << "\n" << r.err;
    }
}

TEST_F(Hostile, EveryOptionRangeMessageIsReadable) {
  dir.write("c.toml", "");
  const std::string sim = "simulate", cal = "calibrate c.toml --data m.csv", diag = "diagnose c.toml --data m.csv",
                    syn = "synth c.toml -o s.csv", mc = "montecarlo c.toml --dist 'spring.k=normal(1000,10)'";
  for (const std::string& args :
       {sim + " --shots 0", cal + " --starts 0", cal + " --max-iterations 0", cal + " --jobs 999",
        diag + " --max-iterations 0", diag + " --jobs -1", syn + " --rate 0", syn + " --duration -1", syn + " --lag -1",
        syn + " --perturb 1", syn + " --rtol 1", mc + " --samples 0", mc + " --seed -1",
        std::string("sweep c.toml --vary spring.k=1,2 --jobs 999")}) {
    const Output r = bounded(args + " -o out", dir.path);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_TRUE(r.err.find(": must be a ") != std::string::npos || r.err.find(": must be an ") != std::string::npos)
        << args << "\n"
        << r.err;
    EXPECT_LE(longest_number(r.err), 16u) << args << "\n" << r.err;
  }
}

// Every command that prints to stdout: a write error there is exit 4 (main checks it once).
TEST_F(Hostile, AWriteErrorOnStdoutIsAnOutputFailureForEveryPrintingCommand) {
  for (const char* args :
       {"schema", "doc config", "doc effects", "doc completion", "--help", "--version", "simulate --help"}) {
    Output r = bounded(args, dir.path, ">/dev/full");
    EXPECT_EQ(r.code, 4) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("cannot write to stdout"), std::string::npos) << args << "\n" << r.err;
    r = bounded(args, dir.path, ">&-");
    EXPECT_EQ(r.code, 4) << args << "\n" << r.err;
    EXPECT_EQ(bounded(args, dir.path, ">/dev/null").code, 0) << args;
  }
}

// merge reads its inputs as every reader does: no FIFO or device (a FIFO hung it, /dev/zero was
// read for gigabytes), shard.json within max_input_bytes, finite cells only, the shard file named.
class HostileMerge : public Hostile {
 protected:
  void SetUp() override {
    dir.write("c.toml", "");
    for (const char* i : {"1", "2"}) {
      const Output r =
          bounded(std::string("montecarlo c.toml --samples 4 --dist 'spring.k=normal(1000,10)' -q --shard ") + i +
                      "/2 -o s" + i,
                  dir.path);
      ASSERT_EQ(r.code, 0) << r.err;
    }
    ASSERT_EQ(bounded("merge s1 s2 -o ok -q", dir.path).code, 0);
  }
  void replace_with_fifo(const fs::path& p) {
    fs::remove(p);
    ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0);
  }
};

TEST_F(HostileMerge, AFifoAsSamplesOrShardFileIsRefused) {
  replace_with_fifo(dir.path / "s1" / "samples.csv");
  expect_input_error("merge s1 s2 -o m", "s1/samples.csv': is a FIFO, not a regular file");
  replace_with_fifo(dir.path / "s2" / "shard.json");
  expect_input_error("merge s2 s1 -o m", "s2/shard.json': is a FIFO, not a regular file");
}

TEST_F(HostileMerge, ALinkToADeviceIsRefused) {
  fs::remove(dir.path / "s2" / "samples.csv");
  fs::create_symlink("/dev/zero", dir.path / "s2" / "samples.csv");
  expect_input_error("merge s1 s2 -o m", "s2/samples.csv': is a character device, not a regular file");
}

TEST_F(HostileMerge, AShardFileOverTheSizeLimitIsNotRead) {
  // 80 MB, sparse: refused by its size before a byte is read.
  ASSERT_EQ(::truncate((dir.path / "s1" / "shard.json").c_str(), 80 << 20), 0);
  expect_input_error("merge s1 s2 -o m", "s1/shard.json': 83886080 bytes, more than the limit of");
}

TEST_F(HostileMerge, NonFiniteCellsAreRefusedNamingTheShardFileLineAndColumn) {
  const std::string csv = slurp(dir.path / "s2" / "samples.csv");
  const size_t row2 = csv.find('\n') + 1, cell2 = csv.find(',', row2) + 1;
  for (const char* bad : {"nan", "inf", "-inf", "1e999"}) {
    dir.write("s2/samples.csv", csv.substr(0, cell2) + bad + csv.substr(csv.find(',', cell2)));
    expect_input_error("merge s1 s2 -o m", std::string("s2/samples.csv:2:2: must be finite, got ") + bad);
  }
  dir.write("s2/samples.csv", csv.substr(0, cell2) + "x" + csv.substr(csv.find(',', cell2)));
  expect_input_error("merge s1 s2 -o m", "s2/samples.csv:2:2: not a number, got \"x\"");
  EXPECT_FALSE(fs::exists(dir.path / "m"));
}

// A hung ffmpeg does not hang the report: past its wait (RECOIL_FFMPEG_TIMEOUT, 1 s here, against
// a fake ffmpeg that sleeps 1000 s) it is stopped and the report is written with the frames alone.
// `timeout 100` only turns the old hang into a failure; the run needs a few seconds.
TEST_F(Hostile, AHungFfmpegIsStoppedAndTheReportHasTheFramesWithoutTheVideo) {
  fs::create_directories(dir.path / "bin");
  dir.write("bin/ffmpeg", "#!/bin/sh\nsleep 1000\n");
  fs::permissions(dir.path / "bin" / "ffmpeg", fs::perms::owner_all);
  dir.write("c.toml", "name = \"hung\"\n");
  const std::string env = "PATH='" + (dir.path / "bin").string() + "':\"$PATH\" RECOIL_FFMPEG_TIMEOUT=1 timeout 100";
  const Output r = cli::run("report c.toml -o out -q", dir.path, env);
  EXPECT_EQ(r.code, 0) << r.err;
  const fs::path out = dir.path / "out" / "hung";
  EXPECT_FALSE(fs::exists(out / "animation.mp4"));
  EXPECT_TRUE(fs::exists(out / "frames" / "frame_0000.png"));
  EXPECT_EQ(slurp(out / "index.html").find("animation.mp4"), std::string::npos);
  EXPECT_NE(r.err.find("warning: out/hung/animation.mp4 left out: ffmpeg did not finish within 1 s"), std::string::npos)
      << r.err;
}

// Hundreds of marker channels: refused before the fit when fit.png (one panel per channel, two a
// row, 190 pt a row at 2 px/pt) would pass Cairo's 32767-pixel side, instead of exit 4 after it;
// up to that, the outputs are written.
TEST_F(Hostile, MoreChannelsThanTheFitFigureHoldsAreRefusedBeforeTheFit) {
  dir.write("c.toml", "");
  const int most = ((32767 / 2 - 80) / 190) * 2;  // rows of the figure x 2 panels
  auto synth = [&](int markers, const std::string& file) {
    std::string args, channels;
    for (int i = 1; i <= markers; ++i) {
      args += " --marker m" + std::to_string(i) + "=receiver,0.01,0.01";
      channels += (i > 1 ? ",marker.m" : "marker.m") + std::to_string(i) + ".x,marker.m" + std::to_string(i) + ".y";
    }
    const Output r = bounded(
        "synth c.toml" + args + " --channels " + channels + " --duration 0.02 --rate 5000 -o " + file, dir.path);
    ASSERT_EQ(r.code, 0) << r.err;
  };
  synth(150, "many.csv");
  const Output r = bounded("calibrate c.toml --data many.csv --starts 1 --max-iterations 1 -o cal", dir.path);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--data: 300 channels in the measurement files, more than the " + std::to_string(most) +
                       " the fit figure"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("start(s)"), std::string::npos) << r.err;  // no fit ran
  EXPECT_FALSE(fs::exists(dir.path / "cal"));
  synth(most / 2, "most.csv");
  const Output ok = bounded("calibrate c.toml --data most.csv --starts 1 --max-iterations 1 -o cal -q", dir.path);
  EXPECT_TRUE(ok.code == 0 || ok.code == 3) << ok.err;  // 3: one iteration does not converge
  EXPECT_TRUE(fs::exists(dir.path / "cal" / "fit.png")) << ok.err;
}

}  // namespace
