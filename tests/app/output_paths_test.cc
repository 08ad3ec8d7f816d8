// Output paths that cannot hurt: a configuration's `name` and a command's `-o` never remove or
// replace anything that recoil did not write, and a result appears whole or not at all.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>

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
  // Nothing but the result (and the reports' index page and the collection's marker) is left beside it.
  for (const auto& e : fs::directory_iterator(t.path / "out")) {
    const std::string f = e.path().filename().string();
    EXPECT_TRUE(f == name || f == "index.html" || f == ".recoil-collection") << f;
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

// Holds an flock on `path` (created) in a child process until the returned pid is killed: a live
// run of another process, as far as the lock says.
// The child says so through a pipe once it holds the lock (no polling against a clock).
static pid_t hold_lock(const fs::path& path) {
  int ready[2];
  if (::pipe(ready) != 0) std::abort();
  const pid_t pid = fork();
  if (pid < 0) std::abort();  // never kill(-1, ...) below
  if (pid == 0) {
    ::close(ready[0]);
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT, 0644);
    if (fd < 0 || ::flock(fd, LOCK_EX) != 0) _exit(1);
    if (::write(ready[1], "1", 1) != 1) _exit(1);
    for (;;) ::pause();
  }
  ::close(ready[1]);
  char c = 0;
  const bool held = ::read(ready[0], &c, 1) == 1;  // 0 bytes: the child failed and exited
  ::close(ready[0]);
  EXPECT_TRUE(held) << "the child could not lock " << path;
  return pid;
}

TEST(OutputPaths, StagingDirectoriesOfStoppedRunsAreFoundByTheirLockNotByAProcessId) {
  Scratch t;
  // Stopped runs: a lock file no process holds, or none at all (a removal stopped half way, or
  // the marker gone first); an empty one too.
  const fs::path stale = t.path / ".recoil-stage-dead01";
  fs::create_directories(stale / "frames");
  t.write(".recoil-stage-dead01.lock", "");
  const fs::path no_lock = t.path / ".recoil-stage-nolock";
  fs::create_directories(no_lock / "plots");
  const fs::path empty = t.path / ".recoil-stage-empty1";
  fs::create_directories(empty);
  t.write(".recoil-stage-empty1.lock", "");
  const fs::path trash = t.path / ".recoil-trash-half01";
  fs::create_directories(trash / "frames");
  t.write(".recoil-tmp-killed", std::string(4096, 'x'));  // a single-file write that was killed
  // A live run, whatever its process id says in this namespace: its lock is held.
  const fs::path alive = t.path / ".recoil-stage-living";
  fs::create_directories(alive);
  const pid_t holder = hold_lock(t.path / ".recoil-stage-living.lock");
  const pid_t tmp_holder = hold_lock(t.path / ".recoil-tmp-living");

  auto r = run(kQuickSweep + " -o result", t.path);
  ::kill(holder, SIGKILL);
  ::kill(tmp_holder, SIGKILL);
  int status = 0;
  waitpid(holder, &status, 0);
  waitpid(tmp_holder, &status, 0);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_FALSE(fs::exists(t.path / ".recoil-stage-dead01.lock"));
  EXPECT_FALSE(fs::exists(no_lock));
  EXPECT_FALSE(fs::exists(empty));
  EXPECT_FALSE(fs::exists(trash));
  EXPECT_FALSE(fs::exists(t.path / ".recoil-tmp-killed"));
  EXPECT_TRUE(fs::exists(alive));
  EXPECT_TRUE(fs::exists(t.path / ".recoil-stage-living.lock"));
  EXPECT_TRUE(fs::exists(t.path / ".recoil-tmp-living"));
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
  // The second run is killed at its 4th fault point: its staging directory is being filled.
  auto killed = run("report " + kQuick + " --set spring.k=1200 -o out", t.path, "RECOIL_FAULT=KILL@4");
  EXPECT_EQ(killed.code, 128 + SIGKILL) << killed.err;  // ended by the signal (the shell's code for it)
  bool staging = false;
  for (const auto& e : fs::directory_iterator(t.path / "out"))
    staging = staging || e.path().filename().string().starts_with(".recoil-stage-");
  EXPECT_TRUE(staging) << "not killed while staging";
  EXPECT_EQ(cli::slurp(t.path / "out/p64/summary.json"), before);
  EXPECT_TRUE(fs::exists(t.path / "out/p64/report.pdf"));
  // The next run into the same place removes what the killed one left.
  auto next = run("report " + kQuick + " -o out", t.path);
  ASSERT_EQ(next.code, 0) << next.err;
  for (const auto& e : fs::directory_iterator(t.path / "out"))
    EXPECT_FALSE(e.path().filename().string().starts_with(".recoil-stage-")) << e.path();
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

TEST(OutputPaths, AFailedTimeSeriesKeepsTheEarlierSummary) {
  Scratch t;
  t.write("notes.json", "my earlier summary\n");
  auto r = run("simulate --dt-out 0.01 -o nodir/ts.csv --summary notes.json", t.path);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("nodir/ts.csv"), std::string::npos) << r.err;
  EXPECT_EQ(cli::slurp(t.path / "notes.json"), "my earlier summary\n");
}

TEST(OutputPaths, TwoOutputsOfOneRunNeverShareAPath) {
  Scratch t;
  auto r = run("simulate --dt-out 0.01 -o same.json --summary ./same.json", t.path);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("two outputs of this run would share one path"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t.path / "same.json"));
  // A configuration named like the reports' index page or the JUnit file beside it.
  for (const std::string name : {"index.html", "junit.xml"}) {
    auto q = run("report --set name=" + name + " " + kQuick + " -o out --junit out/junit.xml", t.path);
    EXPECT_EQ(q.code, 2) << name << ": " << q.err;
    EXPECT_NE(q.err.find("two outputs of this run would share one path"), std::string::npos) << q.err;
    EXPECT_FALSE(fs::exists(t.path / "out" / name)) << name;
  }
}

TEST(OutputPaths, TheReportNeverReplacesAPageOrADirectoryOfTheUsers) {
  Scratch t;
  ASSERT_EQ(run("report " + kQuick + " -o out", t.path).code, 0);
  t.write("out/index.html", "<html>my own index</html>\n");  // the user's page where ours was
  auto r = run("report " + kQuick + " -o out", t.path);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("recoil did not write it"), std::string::npos) << r.err;
  EXPECT_EQ(cli::slurp(t.path / "out/index.html"), "<html>my own index</html>\n");

  // A directory of the user's (the file-system root, a home directory) is not a place for reports.
  const auto home = users_directory(t, "home");
  auto h = run("report " + kQuick + " -o home", t.path);
  EXPECT_EQ(h.code, 2) << h.err;
  EXPECT_NE(h.err.find("recoil did not make"), std::string::npos) << h.err;
  EXPECT_FALSE(fs::exists(home / "p64"));
  EXPECT_FALSE(fs::exists(home / "index.html"));
  expect_intact(home);

  // An earlier report directory (before the collection's marker) is one of ours: written again.
  fs::remove(t.path / "out/index.html");
  fs::remove(t.path / "out/.recoil-collection");
  ASSERT_EQ(run("report " + kQuick + " -o out", t.path).code, 0);
  auto again = run("report " + kQuick + " -o out", t.path);
  EXPECT_EQ(again.code, 0) << again.err;
}

TEST(OutputPaths, AnInputInsideTheOutputIsNeverDeletedByTheRunThatReadsIt) {
  Scratch t;
  ASSERT_EQ(run("synth --seed 1 --duration 0.05 -o data.csv", t.path).code, 0);
  ASSERT_EQ(run("calibrate p.toml --data data.csv --fit k_c1 --starts 1 -o out", t.path).code, 0);
  // The user keeps the data and the configuration beside the results of an earlier run.
  fs::copy_file(t.path / "data.csv", t.path / "out/m.csv");
  fs::copy_file(t.path / "p.toml", t.path / "out/p.toml");
  const std::string data = cli::slurp(t.path / "out/m.csv");
  auto d = run("calibrate p.toml --data out/m.csv --fit k_c1 --starts 1 -o out", t.path);
  EXPECT_EQ(d.code, 2) << d.err;
  EXPECT_NE(d.err.find("this run reads"), std::string::npos) << d.err;
  auto c = run("calibrate out/p.toml --data data.csv --fit k_c1 --starts 1 -o out", t.path);
  EXPECT_EQ(c.code, 2) << c.err;
  auto g = run("diagnose p.toml --data data.csv --holdout out/m.csv -o out", t.path);
  EXPECT_EQ(g.code, 2) << g.err;
  EXPECT_EQ(cli::slurp(t.path / "out/m.csv"), data);
  EXPECT_TRUE(fs::exists(t.path / "out/p.toml"));
  // A file output over the configuration the run reads.
  auto s = run("synth out/p.toml --duration 0.01 -o out/p.toml", t.path);
  EXPECT_EQ(s.code, 2) << s.err;
  EXPECT_EQ(cli::slurp(t.path / "out/p.toml"), "name = \"p\"\n");

  // merge into one of its own shards.
  for (int i = 1; i <= 2; ++i)
    ASSERT_EQ(run(kQuickSweep + " --shard " + std::to_string(i) + "/2 -o s" + std::to_string(i), t.path).code, 0);
  const std::string shard = cli::slurp(t.path / "s1/shard.json");
  auto m = run("merge s1 s2 -o s1", t.path);
  EXPECT_EQ(m.code, 2) << m.err;
  EXPECT_EQ(cli::slurp(t.path / "s1/shard.json"), shard);
  auto ok = run("merge s1 s2 -o merged", t.path);
  EXPECT_EQ(ok.code, 0) << ok.err;
}
