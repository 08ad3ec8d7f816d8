// Chaos: runs stopped at random points (kill -9, SIGINT, SIGTERM, SIGHUP) by the fault hook of
// common/cleanup.h, never by a timing window. After each stop the previous output is whole
// (byte for byte) or the new one is (every file of a complete run); a signal the program can
// catch leaves nothing behind; the next run removes what a kill -9 left. Also runs in separate
// PID namespaces (unshare -p, skipped with a message where the machine does not allow it).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "cli_support.h"

namespace fs = std::filesystem;
using cli::run;
using cli::TempDir;

namespace {

// Every file under `dir` with its content (the marker and staging names included).
std::map<std::string, std::string> tree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file()) files[fs::relative(it->path(), dir).string()] = cli::slurp(it->path());
  return files;
}

std::set<std::string> names(const std::map<std::string, std::string>& t) {
  std::set<std::string> n;
  for (const auto& [k, v] : t) n.insert(k);
  return n;
}

// What recoil may leave in a directory it writes into: nothing of its own but a collection's marker.
std::vector<std::string> leftovers(const fs::path& dir) {
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.starts_with(".recoil-") && n != ".recoil-collection") left.push_back(n);
  }
  return left;
}

long fault_points(const std::string& args, const fs::path& cwd) {
  const fs::path count = cwd / "points.txt";
  const auto r = run(args, cwd, "RECOIL_FAULT_COUNT='" + count.string() + "'");
  EXPECT_EQ(r.code, 0) << args << ": " << r.err;
  return std::stol("0" + cli::slurp(count));
}

struct Case {
  std::string name, before, after;  ///< the command lines of the earlier and of the stopped run
  std::string out;                  ///< the output directory both write (relative to the scratch directory)
};

struct Scratch : TempDir {
  Scratch() {
    write("p.toml", "name = \"p\"\n");
    const auto r = run("synth --seed 1 --duration 0.05 -o data.csv", path);
    EXPECT_EQ(r.code, 0) << r.err;
  }
};

const std::string kQuick =
    " --set report.frames=4 --set report.width=320 --set report.height=180 --set 'study.P_max_scale=[1]'"
    " --set 'study.k_values=[1000]' -q";

std::vector<Case> cases() {
  return {
      {"report", "report p.toml" + kQuick + " -o out", "report p.toml --set spring.k=1200" + kQuick + " -o out",
       "out/p"},
      {"calibrate", "calibrate p.toml --data data.csv --fit k_c1 --starts 1 -q -o cal",
       "calibrate p.toml --data data.csv --fit k_c1,b_c1 --starts 2 -q -o cal", "cal"},
      {"diagnose", "diagnose p.toml --data data.csv --kinds effect --candidates rail_friction -q -o diag",
       "diagnose p.toml --data data.csv --kinds effect --candidates rail_friction,spring_preload -q -o diag", "diag"},
      {"sweep", "sweep p.toml --vary spring.k=900,1000 -q -o sw", "sweep p.toml --vary spring.k=900,1100 -q -o sw",
       "sw"},
      {"montecarlo", "montecarlo p.toml -n 8 --dist 'spring.k=normal(1000,40)' -q -o mc",
       "montecarlo p.toml -n 12 --dist 'spring.k=normal(1000,40)' -q -o mc", "mc"},
  };
}

// The test's name in ctest, instead of the bytes of the object.
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class Chaos : public ::testing::TestWithParam<Case> {};

TEST_P(Chaos, AStoppedRunLeavesTheEarlierOutputWholeAndTheNextRunCleansUp) {
  const Case& c = GetParam();
  Scratch t;
  const fs::path out = t.path / c.out, parent = out.parent_path();
  // The complete new output, for its list of files; then the earlier one, which must survive.
  const long points = fault_points(c.after, t.path);
  ASSERT_GT(points, 1) << "no fault points in " << c.after;
  const auto complete = names(tree(out));
  ASSERT_EQ(run(c.before, t.path).code, 0);
  auto earlier = tree(out);
  ASSERT_FALSE(earlier.empty());

  std::mt19937 rng(std::hash<std::string>{}(c.name) & 0xffff);
  std::uniform_int_distribution<long> at(1, points);
  std::vector<std::pair<std::string, long>> stops{{"KILL", at(rng)}, {"KILL", at(rng)}, {"KILL", points},
                                                  {"INT", at(rng)},  {"TERM", at(rng)}, {"HUP", at(rng)}};
  for (const auto& [sig, n] : stops) {
    SCOPED_TRACE(c.name + " stopped by SIG" + sig + " at fault point " + std::to_string(n) + " of " +
                 std::to_string(points));
    const auto left_before = leftovers(parent);
    const auto r = run(c.after, t.path, "RECOIL_FAULT=" + sig + "@" + std::to_string(n));
    const int signo = sig == "KILL" ? SIGKILL : sig == "INT" ? SIGINT : sig == "TERM" ? SIGTERM : SIGHUP;
    EXPECT_EQ(r.code, 128 + signo) << "not ended by the signal: " << r.err;  // the shell's code for it
    const auto now = tree(out);
    if (now != earlier) {
      // The stop came after the new output was in place: then it is whole.
      EXPECT_EQ(names(now), complete);
      ASSERT_EQ(run(c.before, t.path).code, 0);  // the earlier output again, for the next stop
      earlier = tree(out);
    }
    if (sig != "KILL") {
      for (const auto& l : leftovers(parent))  // a kill -9 before may have left some: none new
        EXPECT_NE(std::find(left_before.begin(), left_before.end(), l), left_before.end())
            << "left by SIG" << sig << ": " << l;
    }
  }
  // The next run removes what the kills left.
  ASSERT_EQ(run(c.before, t.path).code, 0);
  EXPECT_EQ(leftovers(parent), std::vector<std::string>{});
}

INSTANTIATE_TEST_SUITE_P(EveryLongCommand, Chaos, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& p) { return p.param.name; });

TEST(Chaos, AKilledSingleFileWriteLeavesNothing) {
  Scratch t;
  t.write("ts.csv", "earlier\n");
  // Point 1: the whole content written, not yet in place.
  const auto r = run("simulate --dt-out 1e-5 -o ts.csv --summary s.json", t.path, "RECOIL_FAULT=KILL@2");
  EXPECT_EQ(r.code, 128 + SIGKILL) << r.err;
  EXPECT_EQ(cli::slurp(t.path / "ts.csv"), "earlier\n");
  EXPECT_FALSE(fs::exists(t.path / "s.json"));
  EXPECT_EQ(leftovers(t.path), std::vector<std::string>{});
}

bool can_unshare_pid() {
  static const bool ok = std::system("unshare -pf --mount-proc true >/dev/null 2>&1") == 0;
  return ok;
}

// Runs `args` in `cwd` in a PID namespace of its own (recoil is PID 1 there, or 2 under sh).
std::string in_namespace(const std::string& args, bool pid1) {
  return std::string("unshare -pf --mount-proc ") + (pid1 ? "" : "sh -c '") + RECOIL_BINARY + " " + args +
         (pid1 ? "" : "; exit $?'");
}

TEST(Chaos, ARunInAnotherPidNamespaceNeverRemovesALiveStagingDirectory) {
  if (!can_unshare_pid()) GTEST_SKIP() << "unshare -p is not allowed here (needs root or user namespaces)";
  Scratch t;
  fs::create_directories(t.path / "shared");
  const fs::path go = t.path / "go";
  // Run A (PID 2 of its namespace, under sh) pauses with its staging directory live ...
  std::thread a([&] {
    const std::string cmd = "cd '" + t.path.string() + "' && RECOIL_FAULT='pause@4:" + go.string() + "' " +
                            in_namespace("report p.toml" + kQuick + " -o shared", false) + " >'" +
                            (t.path / "a.out").string() + "' 2>&1; echo $? >'" + (t.path / "a.rc").string() + "'";
    std::system(cmd.c_str());
  });
  // (Until A pauses, or ends without pausing: then the checks below fail instead of hanging.)
  while (!fs::exists(go.string() + ".paused") && !fs::exists(t.path / "a.rc"))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  bool staging = false;
  for (const auto& e : fs::directory_iterator(t.path / "shared"))
    staging = staging || e.path().filename().string().starts_with(".recoil-stage-");
  EXPECT_TRUE(staging);
  // ... while run B, PID 1 of another namespace (where A's process id names nothing), writes beside it.
  const std::string b = "cd '" + t.path.string() + "' && " +
                        in_namespace("report --set name=other" + kQuick + " -o shared", true) + " >/dev/null 2>&1";
  EXPECT_EQ(std::system(b.c_str()), 0);
  std::ofstream(go) << "\n";
  a.join();
  EXPECT_EQ(cli::slurp(t.path / "a.rc"), "0\n") << cli::slurp(t.path / "a.out");
  EXPECT_TRUE(fs::exists(t.path / "shared/p/report.pdf"));
  EXPECT_TRUE(fs::exists(t.path / "shared/other/report.pdf"));
  EXPECT_EQ(leftovers(t.path / "shared"), std::vector<std::string>{});
}

TEST(Chaos, WhatAKilledPid1LeftIsRemovedByTheNextPid1AndSigtermEndsAPid1) {
  // In a container every run is PID 1: a process-id test calls every staging directory live.
  if (!can_unshare_pid()) GTEST_SKIP() << "unshare -p is not allowed here (needs root or user namespaces)";
  Scratch t;
  // PID 1 ignores its own SIGKILL: it is killed from outside (unshare's parent-death signal), while
  // paused at a fault point with its staging directory live.
  // Then wait until the lock is free: the process is gone.
  t.write("kill.sh",
          "cd '" + t.path.string() + "'\nRECOIL_FAULT='pause@4:" + (t.path / "go").string() +
              "' unshare -pf --mount-proc --kill-child=SIGKILL " RECOIL_BINARY
              " sweep p.toml --vary spring.k=900,1000 -q -o sw >/dev/null 2>&1 &\npid=$!\n"
              "while [ ! -e go.paused ] && kill -0 $pid 2>/dev/null; do sleep 0.02; done\nkill -9 $pid; wait $pid\n"
              "for l in .recoil-stage-*.lock; do flock \"$l\" true; done\n");
  std::system(("bash '" + (t.path / "kill.sh").string() + "'").c_str());
  EXPECT_FALSE(leftovers(t.path).empty()) << "the kill left no staging directory to find";
  const std::string dir = "cd '" + t.path.string() + "' && ";
  EXPECT_EQ(
      std::system(
          (dir + in_namespace("sweep p.toml --vary spring.k=900,1000 -q -o sw2", true) + " >/dev/null 2>&1").c_str()),
      0);
  EXPECT_EQ(leftovers(t.path), std::vector<std::string>{});
  // SIGTERM (kubectl delete) to PID 1: its staging removed and the run ended, not carried on.
  const int status =
      std::system((dir + "RECOIL_FAULT=TERM@4 " +
                   in_namespace("sweep p.toml --vary spring.k=900,1000 -q -o sw3", true) + " >/dev/null 2>&1")
                      .c_str());
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGTERM);
  EXPECT_FALSE(fs::exists(t.path / "sw3"));
  EXPECT_EQ(leftovers(t.path), std::vector<std::string>{});
}

}  // namespace
