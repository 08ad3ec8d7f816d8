// Output faults: a full disk (ENOSPC) and a read-only output directory give exit 4 naming the
// path, and leave no partial file behind. Each case runs in a private mount namespace on a
// tiny tmpfs (unshare -m; skipped where the test may not mount one).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Output {
  int code;
  std::string listing, err;
};

bool can_mount() {
  static const bool ok =
      std::system("unshare -m sh -c 'd=$(mktemp -d) && mount -t tmpfs -o size=64k tmpfs $d' >/dev/null 2>&1") == 0;
  return ok;
}

// Mounts a tmpfs of `size` (with `opts`, e.g. "ro") on a fresh directory M in a private mount
// namespace, runs `recoil args` in M (after `prepare`, a shell command run in M first), and
// returns the exit code, the listing of M afterwards (then the output of `after`) and stderr.
Output on_tmpfs(const std::string& size, const std::string& opts, const std::string& prepare, const std::string& args,
                const std::string& after = "") {
  char tmpl[] = "/tmp/recoil-faults-XXXXXX";
  const fs::path dir = mkdtemp(tmpl);
  const fs::path m = dir / "m";
  fs::create_directories(m);
  const std::string script = "mount -t tmpfs -o size=" + size + " tmpfs " + m.string() + " && cd " + m.string() +
                             " && " + (prepare.empty() ? "true" : prepare) +
                             (opts.empty() ? "" : " && mount -o remount," + opts + " " + m.string()) + " && " +
                             RECOIL_BINARY " " + args + " >/dev/null 2>" + (dir / "err").string() + "; rc=$?; ls -A " +
                             m.string() + " >" + (dir / "ls").string() + "; " + (after.empty() ? "true" : after) +
                             " >>" + (dir / "ls").string() + "; exit $rc";
  std::ofstream(dir / "run.sh") << script << "\n";
  const int status = std::system(("unshare -m sh " + (dir / "run.sh").string()).c_str());
  Output out{WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(dir / "ls"), slurp(dir / "err")};
  fs::remove_all(dir);
  return out;
}

TEST(OutputFaults, AFullDiskGivesExit4NamingTheFileAndLeavesNoPartialCsv) {
  if (!can_mount()) GTEST_SKIP() << "cannot mount a tmpfs here";
  const Output r = on_tmpfs("64k", "", "", "simulate --dt-out 1e-5 -o ts.csv");
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("ts.csv"), std::string::npos) << r.err;
  EXPECT_EQ(r.listing, "") << "left behind: " << r.listing;
}

TEST(OutputFaults, AFailedSummaryOnAFullDiskLeavesNoFile) {
  if (!can_mount()) GTEST_SKIP() << "cannot mount a tmpfs here";
  // 64 KiB: the summary fits, the time series does not; the summary goes with it.
  const Output r = on_tmpfs("64k", "", "", "simulate --dt-out 1e-5 --summary s.json -o ts.csv");
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("ts.csv"), std::string::npos) << r.err;
  EXPECT_EQ(r.listing, "") << "left behind: " << r.listing;
}

TEST(OutputFaults, AFullDiskKeepsTheEarlierSummaryAndTimeSeries) {
  if (!can_mount()) GTEST_SKIP() << "cannot mount a tmpfs here";
  const Output r = on_tmpfs("64k", "", "echo earlier-summary > s.json && echo earlier-series > ts.csv",
                            "simulate --dt-out 1e-5 --summary s.json -o ts.csv", "cat s.json ts.csv");
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_EQ(r.listing, "s.json\nts.csv\nearlier-summary\nearlier-series\n") << r.listing;
}

TEST(OutputFaults, AReadOnlyOutputDirectoryGivesExit4NamingIt) {
  if (!can_mount()) GTEST_SKIP() << "cannot mount a tmpfs here";
  Output r = on_tmpfs("1m", "ro", "", "simulate --dt-out 1e-3 -o ts.csv");
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("ts.csv"), std::string::npos) << r.err;
  r = on_tmpfs("1m", "ro", "", "report -o out");
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("out"), std::string::npos) << r.err;
  EXPECT_EQ(r.listing, "");
}

// A report that meets a full disk at any point (a figure, the CSV, the PDF, the frames) fails
// whole: exit 4 naming the path, the earlier report intact, no staging directory left. Cairo
// aborted the process (SIGABRT, an assertion in its PDF surface) when the PDF's file filled up
// half-way; the PDF is now composed in memory and written like every other file. The disk is
// filled to leave a few fractions of the report's size, and then a little less than the whole
// (by eighths of the PDF's size), so that each stage meets it in turn, the PDF in particular
// (before the fix, 2 of these 10 runs aborted).
TEST(OutputFaults, AFullDiskDuringAReportKeepsTheEarlierReport) {
  if (!can_mount()) GTEST_SKIP() << "cannot mount a tmpfs here";
  const std::string recoil = RECOIL_BINARY " report -o out --set report.frames=12";
  const std::string levels =
      "$(( size / 50 )) $(( size / 2 )) $(for k in 1 3 5 7; do echo $(( size - k * pdf / 8 )); done)";
  const std::string loop =
      recoil + " >/dev/null 2>&1 && cp out/p64/summary.json first.json && size=$(du -sk out/p64 | cut -f1) && " +
      "pdf=$(du -sk out/p64/report.pdf | cut -f1) && " + "for left in " + levels + "; do " +
      "head -c $(( $(df --output=avail -B1 . | tail -1) - left * 1024 )) /dev/zero > filler; " + recoil +
      " >/dev/null 2>err.txt; rc=$?; rm -f filler; " +
      "if [ $rc = 0 ]; then cp out/p64/summary.json first.json; state=replaced; " +
      "elif cmp -s out/p64/summary.json first.json; then state=intact; else state=BROKEN; fi; " +
      "named=$(grep -c \"'out/\" err.txt); stages=$(ls -A out | grep -c recoil-stage); " +
      "echo \"left=${left}k rc=$rc $state stage-dirs=$stages $named $(tail -1 err.txt)\" >> results.txt; done; true";
  const Output r = on_tmpfs("24m", "", loop, "report --help", "cat results.txt");
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream results(r.listing.substr(r.listing.find("left=")));
  int failed = 0, runs = 0;
  for (std::string line; std::getline(results, line);) {
    ++runs;
    const bool ok = line.find(" rc=0 replaced stage-dirs=0 ") != std::string::npos;
    const bool full = line.find(" rc=4 intact stage-dirs=0 1 ") != std::string::npos;
    EXPECT_TRUE(ok || full) << line;
    failed += full;
  }
  EXPECT_EQ(runs, 6) << r.listing;
  std::printf("%s", r.listing.substr(r.listing.find("left=")).c_str());  // which stage met the full disk
  EXPECT_GE(failed, 2) << r.listing;                                     // the smaller fractions cannot hold a report
}

}  // namespace
