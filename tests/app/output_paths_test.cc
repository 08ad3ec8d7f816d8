// Output paths that cannot hurt: a configuration's `name` and a command's `-o` never remove or
// replace anything that recoil did not write, and a result appears whole or not at all.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_support.h"

using cli::run;
using cli::TempDir;
namespace fs = std::filesystem;

namespace {

// A directory of the user's with a file in it, which no command may touch.
fs::path users_directory(const TempDir& t, const std::string& name) {
  fs::create_directories(t.path / name);
  t.write(name + "/thesis.txt", "three years of work\n");
  return t.path / name;
}

void expect_intact(const fs::path& dir) {
  ASSERT_TRUE(fs::is_directory(dir)) << dir;
  EXPECT_EQ(cli::slurp(dir / "thesis.txt"), "three years of work\n") << dir;
}

// A quick report: few frames, small frames, no study variants.
const std::string kQuick =
    "--set report.frames=4 --set report.width=320 --set report.height=180 --set 'study.P_max_scale=[1]' "
    "--set 'study.k_values=[1000]'";

const std::string kQuickSweep = "sweep p.toml --vary spring.k=900,1000";

// The smallest configuration: everything at its default.
struct Scratch : TempDir {
  Scratch() { write("p.toml", "name = \"p\"\n"); }
};

}  // namespace

TEST(OutputPaths, ANameThatClimbsOutOfTheOutputDirectoryIsRefusedAndDeletesNothing) {
  Scratch t;
  const auto victim = users_directory(t, "victim");
  fs::create_directories(t.path / "out");
  for (const std::string& name :
       std::vector<std::string>{"../victim", "/", "", ".", "..", "a/b", "-rf", ".hidden", std::string(65, 'x')}) {
    auto r = run("report --set 'name=" + name + "' " + kQuick + " -o out", t.path);
    EXPECT_EQ(r.code, 2) << "name '" << name << "': " << r.err;
    EXPECT_NE(r.err.find("name: names the output directory"), std::string::npos) << r.err;
    expect_intact(victim);
  }
  EXPECT_TRUE(fs::is_empty(t.path / "out"));
}

TEST(OutputPaths, AnEmptyNameDoesNotReplaceWhatIsAlreadyInTheOutputDirectory) {
  Scratch t;
  const auto out = users_directory(t, "out");
  auto r = run("report --set name= " + kQuick + " -o out", t.path);
  EXPECT_EQ(r.code, 2) << r.err;
  expect_intact(out);
}

TEST(OutputPaths, ALongSafeNameWorksAgainAndAgain) {
  Scratch t;
  const std::string name(64, 'n');
  for (int i = 0; i < 2; ++i) {
    auto r = run("report --set name=" + name + " " + kQuick + " -o out", t.path);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  EXPECT_TRUE(fs::exists(t.path / "out" / name / "summary.json"));
  // Nothing but the result (and the reports' index page) is left beside it.
  for (const auto& e : fs::directory_iterator(t.path / "out")) {
    const std::string f = e.path().filename().string();
    EXPECT_TRUE(f == name || f == "index.html") << f;
  }
}

TEST(OutputPaths, AnExistingDirectoryOfTheUsersIsRefusedByEveryCommandBeforeAnyWork) {
  Scratch t;
  const auto mydocs = users_directory(t, "mydocs");
  auto s = run(kQuickSweep + " -o mydocs", t.path);
  EXPECT_EQ(s.code, 2) << s.err;
  EXPECT_NE(s.err.find("refusing to replace 'mydocs'"), std::string::npos) << s.err;
  expect_intact(mydocs);

  auto synth = run("synth --seed 1 --duration 0.05 -o data.csv", t.path);
  ASSERT_EQ(synth.code, 0) << synth.err;
  auto c = run("calibrate p.toml --data data.csv --fit k_c1 -o mydocs", t.path);
  EXPECT_EQ(c.code, 2) << c.err;
  EXPECT_NE(c.err.find("refusing to replace 'mydocs'"), std::string::npos) << c.err;
  expect_intact(mydocs);

  auto d = run("diagnose p.toml --data data.csv -o mydocs", t.path);
  EXPECT_EQ(d.code, 2) << d.err;
  expect_intact(mydocs);

  // report -o names the parent of <name>/: a user's directory there is kept, the report goes beside it.
  users_directory(t, "reports/p64");
  auto r = run("report " + kQuick + " -o reports", t.path);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("refusing to replace 'reports/p64'"), std::string::npos) << r.err;
  expect_intact(t.path / "reports/p64");
}

TEST(OutputPaths, AnEmptyDirectoryOrAnEarlierResultOfOursIsReplacedWhole) {
  Scratch t;
  fs::create_directories(t.path / "empty");
  auto first = run(kQuickSweep + " -o empty", t.path);
  ASSERT_EQ(first.code, 0) << first.err;
  EXPECT_TRUE(fs::exists(t.path / "empty/sweep.csv"));
  EXPECT_TRUE(fs::exists(t.path / "empty/.recoil-output"));
  t.write("empty/stale.txt", "left from before\n");  // inside our own result: replaced with it
  auto second = run(kQuickSweep + " -o empty", t.path);
  ASSERT_EQ(second.code, 0) << second.err;
  EXPECT_TRUE(fs::exists(t.path / "empty/sweep.csv"));
  EXPECT_FALSE(fs::exists(t.path / "empty/stale.txt"));
}

TEST(OutputPaths, ASymbolicLinkOrAFileAsOutputDirectoryIsRefusedAndKept) {
  Scratch t;
  const auto target = users_directory(t, "real");
  fs::create_directory_symlink(target, t.path / "link");
  auto r = run(kQuickSweep + " -o link", t.path);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("symbolic link"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_symlink(t.path / "link"));
  expect_intact(target);

  t.write("plain", "a file\n");
  auto f = run(kQuickSweep + " -o plain", t.path);
  EXPECT_EQ(f.code, 2) << f.err;
  EXPECT_EQ(cli::slurp(t.path / "plain"), "a file\n");
}

TEST(OutputPaths, AFileOutputThroughALinkReplacesTheTargetAndKeepsTheLink) {
  Scratch t;
  t.write("target.csv", "old\n");
  fs::create_symlink(t.path / "target.csv", t.path / "link.csv");
  auto r = run("simulate --dt-out 0.01 -o link.csv", t.path);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(t.path / "link.csv"));
  EXPECT_EQ(cli::slurp(t.path / "target.csv").rfind("t,phi,", 0), 0u);
}

TEST(OutputPaths, AFifoIsWrittenInPlaceAndStaysAFifo) {
  Scratch t;
  ASSERT_EQ(::mkfifo((t.path / "pipe").c_str(), 0600), 0);
  // A reader drains the FIFO into a file while recoil writes.
  auto r = run("simulate --dt-out 0.01 -o pipe & cat '" + (t.path / "pipe").string() + "' > '" +
                   (t.path / "drained.csv").string() + "'; wait $!",
               t.path);
  ASSERT_EQ(r.code, 0) << r.err;
  struct stat st {};
  ASSERT_EQ(::lstat((t.path / "pipe").c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  EXPECT_EQ(cli::slurp(t.path / "drained.csv").rfind("t,phi,", 0), 0u);
}

TEST(OutputPaths, AFileOutputKeepsTheExistingFilesPermissions) {
  Scratch t;
  t.write("out.csv", "old\n");
  fs::permissions(t.path / "out.csv", fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  auto r = run("simulate --dt-out 0.01 -o out.csv", t.path);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(fs::status(t.path / "out.csv").permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
}

TEST(OutputPaths, StagingDirectoriesOfKilledRunsAreCleanedByTheNextRunButNotOthers) {
  Scratch t;
  // A dead process: a child that has exited and been reaped.
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  int status = 0;
  waitpid(dead, &status, 0);
  const fs::path stale = t.path / (".recoil-stage-" + std::to_string(dead) + "-abcdef");
  fs::create_directories(stale / "frames");
  t.write(stale.filename().string() + "/.recoil-output", "");
  const fs::path foreign = t.path / (".recoil-stage-" + std::to_string(dead) + "-notour");  // no marker
  fs::create_directories(foreign);
  const fs::path alive = t.path / (".recoil-stage-" + std::to_string(::getpid()) + "-living");
  fs::create_directories(alive);
  t.write(alive.filename().string() + "/.recoil-output", "");

  auto r = run(kQuickSweep + " -o result", t.path);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(foreign));
  EXPECT_TRUE(fs::exists(alive));
}

// Runs a bash script in `cwd` with $R the recoil binary: exit code, stdout and stderr.
static cli::Output bash(const std::string& script, const fs::path& cwd) {
  TempDir io;
  io.write("script.sh", "R=" RECOIL_BINARY "\n" + script + "\n");
  const std::string cmd = "cd '" + cwd.string() + "' && bash '" + (io.path / "script.sh").string() + "' >'" +
                          (io.path / "out").string() + "' 2>'" + (io.path / "err").string() + "' </dev/null";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, cli::slurp(io.path / "out"), cli::slurp(io.path / "err")};
}

TEST(OutputPaths, AReportKilledWhileWritingLeavesTheEarlierReportWholeAndTheNextRunCleansUp) {
  Scratch t;
  auto first = run("report " + kQuick + " -o out", t.path);
  ASSERT_EQ(first.code, 0) << first.err;
  const std::string before = cli::slurp(t.path / "out/p64/summary.json");
  ASSERT_FALSE(before.empty());
  // The second run is killed while its staging directory is being filled (at most 60 s of waiting).
  auto killed = bash(
      "$R report --set report.frames=60 -o out & pid=$!\n"
      "for i in $(seq 6000); do ls -a out | grep -q '^.recoil-stage-' && break; kill -0 $pid || break; sleep 0.01; "
      "done\n"
      "kill -9 $pid; wait $pid; echo \"exit $?\"; ls -a out",
      t.path);
  EXPECT_NE(killed.out.find("exit 137"), std::string::npos) << killed.out << killed.err;  // 128 + SIGKILL
  EXPECT_NE(killed.out.find(".recoil-stage-"), std::string::npos) << "not killed while staging: " << killed.out;
  EXPECT_EQ(cli::slurp(t.path / "out/p64/summary.json"), before);
  EXPECT_TRUE(fs::exists(t.path / "out/p64/report.pdf"));
  // The next run into the same place removes what the killed one left.
  auto next = run("report " + kQuick + " -o out", t.path);
  ASSERT_EQ(next.code, 0) << next.err;
  for (const auto& e : fs::directory_iterator(t.path / "out"))
    EXPECT_EQ(e.path().filename().string().find(".recoil-stage-"), std::string::npos) << e.path();
}

TEST(OutputPaths, ConcurrentRunsIntoOneDirectoryLeaveOneWholeResult) {
  Scratch t;
  auto r = bash("for i in 1 2 3; do $R " + kQuickSweep +
                    " -o same & done\nfail=0; for j in 1 2 3; do wait -n || fail=1; done; exit $fail",
                t.path);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(t.path / "same/sweep.csv"));
  EXPECT_TRUE(fs::exists(t.path / "same/sensitivity.json"));
  EXPECT_TRUE(fs::exists(t.path / "same/.recoil-output"));
  int entries = 0;
  for (const auto& e : fs::directory_iterator(t.path)) {
    EXPECT_EQ(e.path().filename().string().find(".recoil-stage-"), std::string::npos) << e.path();
    ++entries;
  }
  EXPECT_EQ(entries, 2);  // p.toml and the one result
}
