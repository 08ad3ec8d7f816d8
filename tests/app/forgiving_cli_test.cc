// Issue 29: a forgiving, conventional command line (options and CONFIG in any order, "did you
// mean", '-' and /dev/stdout as stdout, the run-limit options in one help section) and studies
// that do not hide failures (sweep points out of battery, a failing base design, --junit and
// --fail-on-limit for compare, sweep and montecarlo), and calibrate's output named apart.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_support.h"

using cli::run;
using cli::run_piped;
using cli::TempDir;
namespace fs = std::filesystem;

namespace {

const std::string kHeavy = std::string(RECOIL_SOURCE_DIR) + "/reports/heavy.toml";
const std::string kP64 = std::string(RECOIL_SOURCE_DIR) + "/reports/p64.toml";
// One shot on a coarse grid: the tests are about the command line, not the numbers.
const std::string kShort = " --shots 1 --dt-out 1e-3";

nlohmann::json json_file(const fs::path& p) { return nlohmann::json::parse(cli::slurp(p)); }

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// The lines of a CSV after its header.
std::vector<std::string> rows(const std::string& csv) {
  std::istringstream in(csv);
  std::vector<std::string> out;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

// The number of occurrences of `<tag` in `xml` (a tag, not a word of a message).
int count_tags(const std::string& xml, const std::string& tag) {
  int n = 0;
  for (size_t at = xml.find("<" + tag); at != std::string::npos; at = xml.find("<" + tag, at + 1))
    n += xml.compare(at + 1 + tag.size(), 1, " ") == 0 || xml.compare(at + 1 + tag.size(), 1, ">") == 0;
  return n;
}

// Runs `args`, expects exit 2, nothing on stdout and `message` on stderr; returns the output.
cli::Output expect_refused(const std::string& args, const std::string& message) {
  const auto r = run(args);
  EXPECT_EQ(r.code, 2) << args;
  EXPECT_TRUE(r.out.empty()) << args;
  EXPECT_TRUE(has(r.err, message)) << args << "\n" << r.err;
  return r;
}

}  // namespace

// --- the command line ---

TEST(ForgivingCli, OptionsAndTheConfigurationComeInAnyOrder) {
  TempDir d;
  const auto before =
      run("simulate " + kHeavy + " --set spring.k=1200" + kShort + " --summary a.json -o a.csv", d.path);
  ASSERT_EQ(before.code, 0) << before.err;
  const auto after = run("simulate --set spring.k=1200 " + kHeavy + kShort + " --summary b.json -o b.csv", d.path);
  ASSERT_EQ(after.code, 0) << after.err;
  const auto joined = run("simulate --set=spring.k=1200 " + kHeavy + kShort + " --summary c.json -o c.csv", d.path);
  ASSERT_EQ(joined.code, 0) << joined.err;
  const auto a = json_file(d.path / "a.json"), b = json_file(d.path / "b.json"), c = json_file(d.path / "c.json");
  EXPECT_EQ(b["run"]["config"], kHeavy);
  EXPECT_EQ(c["run"]["config"], kHeavy);
  EXPECT_EQ(b["metrics"], a["metrics"]);
  EXPECT_EQ(c["metrics"], a["metrics"]);
  // The --set applies in every order: the same run as the configuration alone it is not.
  ASSERT_EQ(run("simulate " + kHeavy + kShort + " --summary plain.json -o plain.csv", d.path).code, 0);
  EXPECT_NE(json_file(d.path / "plain.json")["metrics"], a["metrics"]);
  // Two sets, each with its own --set, around the positional.
  const auto two = run("simulate --set spring.k=1200 " + kHeavy + " --set spring.F_0=0" + kShort + " -o t.csv", d.path);
  EXPECT_EQ(two.code, 0) << two.err;
}

TEST(ForgivingCli, ASetValueThatIsAConfigurationFileSaysHowToNameIt) {
  TempDir d;
  const auto r = run("simulate --set " + kHeavy, d.path);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(r.out.empty());
  EXPECT_TRUE(has(r.err, "expected section.key=value, got the file")) << r.err;
  EXPECT_TRUE(has(r.err, "recoil simulate " + kHeavy + " --set section.key=value")) << r.err;
  d.write("mine.toml", "name = \"mine\"\n");
  const auto sweep = run("sweep --set mine.toml --vary spring.k=900,1000", d.path);
  EXPECT_EQ(sweep.code, 2);
  EXPECT_TRUE(has(sweep.err, "recoil sweep mine.toml --set section.key=value")) << sweep.err;
  // A value that is no file keeps the loader's message.
  const auto plain = run("simulate --set nonsense", d.path);
  EXPECT_EQ(plain.code, 2);
  EXPECT_FALSE(has(plain.err, "got the file")) << plain.err;
}

TEST(ForgivingCli, ASecondValueWithoutItsOwnOptionSaysToRepeatTheOption) {
  TempDir d;
  const auto r = run("sweep " + kP64 + " --vary spring.k=900,1000 hand.k_hx=900,1000 -o sw", d.path);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r.err,
                  "unexpected argument 'hand.k_hx=900,1000': each value of --vary needs its own --vary "
                  "(--vary hand.k_hx=900,1000)"))
      << r.err;
  EXPECT_FALSE(fs::exists(d.path / "sw"));
}

TEST(ForgivingCli, DashIsNotReadAsStandardInput) {
  expect_refused("simulate -", "'-' as a configuration: standard input is not read");
  expect_refused("calibrate " + kP64 + " --data - --fit k_c1", "'-' as a measurement file");
}

TEST(ForgivingCli, AMistypedCommandOrOptionGetsTheNearestOne) {
  expect_refused("simulat", "unknown command 'simulat'; did you mean 'simulate'?");
  expect_refused("simulate --shot 2", "unknown option '--shot' of 'recoil simulate'; did you mean '--shots'?");
  expect_refused("simulate --shot=2", "did you mean '--shots'?");
  // Before the check of a required option: the typo is what the user needs to see.
  expect_refused("sweep " + kP64 + " --vry spring.k=1,2",
                 "unknown option '--vry' of 'recoil sweep'; did you mean '--vary'?");
  expect_refused("doc confg", "unknown command 'confg' of 'recoil doc'; did you mean 'config'?");
  expect_refused("help simulte", "did you mean 'simulate'?");
  // Nothing near: no guess, the list of commands.
  const auto r = expect_refused("frobnicate", "unknown command 'frobnicate'");
  EXPECT_FALSE(has(r.err, "did you mean")) << r.err;
  expect_refused("", "no command given");
  expect_refused("", "simulate, calibrate, sweep");
}

TEST(ForgivingCli, DashAndDevStdoutOnAPipeAreStdout) {
  TempDir d;
  const std::string header = "t,phi,x_r,y_r,s,x_s,y_s,dphi,dx_r,dy_r,ds,F_h,F_v,M_h,P_s,Q,mode\n";
  for (const char* to : {"-o /dev/stdout", "-o -", ""}) {
    const auto r = run_piped("simulate" + kShort + " " + to, d.path);
    ASSERT_EQ(r.code, 0) << to << ": " << r.err;
    EXPECT_EQ(r.out.rfind(header, 0), 0u) << to;
    EXPECT_EQ(rows(r.out).size(), 251u) << to;  // 0.25 s at 1 ms, both ends
  }
  // The summary on stdout, the series in a file: both whole, no file named '-'.
  for (const char* to : {"--summary -", "--summary /dev/stdout"}) {
    const auto r = run_piped("simulate" + kShort + " -o ts.csv " + to, d.path);
    ASSERT_EQ(r.code, 0) << to << ": " << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["run"]["name"], "p64") << to;
    EXPECT_EQ(rows(cli::slurp(d.path / "ts.csv")).size(), 251u) << to;
    EXPECT_FALSE(fs::exists(d.path / "-")) << to;
  }
  // Two outputs on stdout, and stdout where a directory goes: exit 2, nothing written.
  auto r = run_piped("simulate" + kShort + " --summary -", d.path);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r.err, "would go to stdout")) << r.err;
  EXPECT_TRUE(r.out.empty());
  r = run_piped("simulate" + kShort + " -o - --summary /dev/stdout", d.path);
  EXPECT_EQ(r.code, 2);
  r = run("sweep " + kP64 + " --vary spring.k=900,1000 -o -", d.path);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r.err, "cannot write a directory to stdout")) << r.err;
  EXPECT_FALSE(fs::exists(d.path / "-"));
  // A regular file stdout is redirected to is still replaced whole (run() sends stdout to a file).
  r = run("simulate" + kShort + " -o /dev/stdout", d.path);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(rows(r.out).size(), 251u);
}

TEST(ForgivingCli, TheRunLimitOptionsAreOneHelpSectionListedWhereTheyApply) {
  const auto simulate = run("simulate --help");
  ASSERT_EQ(simulate.code, 0);
  const size_t section = simulate.out.find("Run limits:");
  ASSERT_NE(section, std::string::npos) << simulate.out;
  // In the section, after the command's own options; the study limits are the studies'.
  EXPECT_GT(simulate.out.find("--max-samples"), section);
  EXPECT_LT(simulate.out.find("--summary"), section);
  for (const char* other : {"--max-sweep-points", "--max-mc-samples", "--max-study-runs", "--max-depth"})
    EXPECT_FALSE(has(simulate.out, other)) << other;
  EXPECT_TRUE(has(simulate.out, "recoil help limits")) << simulate.out;
  EXPECT_TRUE(has(run("sweep --help").out, "--max-sweep-points"));
  EXPECT_TRUE(has(run("montecarlo --help").out, "--max-mc-samples"));
  EXPECT_TRUE(has(run("report --help").out, "--max-study-runs"));
  // All of them in one place, each with what it bounds.
  const auto limits = run("help limits");
  ASSERT_EQ(limits.code, 0) << limits.err;
  for (const char* o :
       {"--max-samples", "--max-sim-time", "--max-study-runs", "--max-sweep-points", "--max-mc-samples", "--max-memory",
        "--max-input-bytes", "--max-config-bytes", "--max-line-length", "--max-text-length", "--max-depth"})
    EXPECT_TRUE(has(limits.out, o)) << o << "\n" << limits.out;
  EXPECT_TRUE(has(limits.out, "applies to: sweep")) << limits.out;
  // Still taken by every command that takes --set, listed or not.
  const auto taken = run("simulate --max-sweep-points 10 --max-depth 40" + std::string(kShort) + " -o /dev/null");
  EXPECT_EQ(taken.code, 0) << taken.err;
  // `recoil help COMMAND` is its --help; the completion offers the topics.
  EXPECT_EQ(run("help simulate").out.substr(0, 40), simulate.out.substr(0, 40));
  const std::string completion = run("doc completion").out;
  const size_t help_case = completion.find("    help)\n");
  ASSERT_NE(help_case, std::string::npos) << completion;
  EXPECT_EQ(completion.find("limits simulate", help_case), completion.find("compgen -W \"", help_case) + 12);
}

// --- studies ---

TEST(StudyFailures, ASweepPointThatNeverReturnsToBatteryIsFailedWithItsReason) {
  TempDir d;
  // One shot without spring preload: at k = 0 the slide never comes back, and no error is raised.
  const auto r = run("sweep " + kP64 + " --set spring.F_0=0 --vary spring.k=0,1000 -j 1 -q -o sw", d.path);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = rows(cli::slurp(d.path / "sw/sweep.csv"));
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_TRUE(has(lines[0], ",failed,out of battery: the slide did not return to battery after shot 1")) << lines[0];
  EXPECT_TRUE(has(lines[1], ",ok,")) << lines[1];
  EXPECT_TRUE(has(r.err, "1 of 2 points failed")) << r.err;
}

TEST(StudyFailures, ASweepWhoseBaseDesignFailsIsWrittenAndSaysSo) {
  TempDir d;
  // The base (k = 0, no preload) is out of battery at the study's second shot; the points are not.
  const auto r =
      run("sweep " + kP64 + " --set spring.k=0 --set spring.F_0=0 --vary spring.k=900,1000 -j 1 -q -o sw --junit j.xml",
          d.path);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_TRUE(has(r.err, "simulation failed: the base design (p64 as given")) << r.err;
  EXPECT_TRUE(has(r.err, "out of battery at shot 2")) << r.err;
  const auto lines = rows(cli::slurp(d.path / "sw/sweep.csv"));
  ASSERT_EQ(lines.size(), 2u);
  for (const auto& l : lines) EXPECT_TRUE(has(l, ",ok,")) << l;
  const auto s = json_file(d.path / "sw/sensitivity.json");
  EXPECT_EQ(s["status"], "failed_run");
  EXPECT_TRUE(has(s["error"].get<std::string>(), "out of battery at shot 2")) << s["error"];
  for (const auto& p : s["params"]) EXPECT_TRUE(p["s"]["phi_max"].is_null()) << p;
  EXPECT_FALSE(fs::exists(d.path / "sw/sensitivity.png"));
  EXPECT_TRUE(fs::exists(d.path / "sw/overlay.png"));
  EXPECT_TRUE(fs::exists(d.path / "j.xml"));
}

TEST(StudyGates, ASweepGatesOnItsPointsLimitsWithExit5AndAJUnitSuitePerPoint) {
  TempDir d;
  const std::string sweep = "sweep " + kP64 + " --vary spring.k=900,1000,1100 -j 1 -q ";
  auto r = run(sweep + "--set 'limits.phi_max=0.5 deg' --fail-on-limit --junit j.xml -o a", d.path);
  EXPECT_EQ(r.code, 5) << r.err;
  const std::string xml = cli::slurp(d.path / "j.xml");
  EXPECT_EQ(count_tags(xml, "testsuite"), 3) << xml;
  EXPECT_EQ(count_tags(xml, "failure"), 3) << xml;
  EXPECT_TRUE(has(xml, "p64 [spring.k=1000]")) << xml;
  EXPECT_TRUE(fs::exists(d.path / "a/sweep.csv"));
  // Within the limit, or without the gate: 0.
  r = run(sweep + "--set 'limits.phi_max=90 deg' --fail-on-limit -o b", d.path);
  EXPECT_EQ(r.code, 0) << r.err;
  r = run(sweep + "--set 'limits.phi_max=0.5 deg' -o c", d.path);
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST(StudyGates, MonteCarloGatesOnTheFailureProbability) {
  TempDir d;
  const std::string mc = "montecarlo " + kP64 + " -n 12 --dist 'spring.k=normal(1000 N/m, 50 N/m)' -j 1 -q ";
  // Every sample over a 0.5 deg climb: P = 1.
  auto r = run(mc + "--set 'limits.phi_max=0.5 deg' --max-failure-probability 0.5 --junit - -o a", d.path);
  EXPECT_EQ(r.code, 5) << r.err;
  EXPECT_TRUE(has(r.out, "P(phi_max over its limit)")) << r.out;
  EXPECT_EQ(count_tags(r.out, "failure"), 2) << r.out;  // the limit, and "any limit"
  EXPECT_TRUE(has(r.err, "failure probability 1 (12 of 12")) << r.err;
  EXPECT_TRUE(fs::exists(d.path / "a/montecarlo.json"));
  // P = 1 passes a threshold of 1; a 90 deg limit passes the strict gate.
  r = run(mc + "--set 'limits.phi_max=0.5 deg' --max-failure-probability 1 -o b", d.path);
  EXPECT_EQ(r.code, 0) << r.err;
  r = run(mc + "--set 'limits.phi_max=90 deg' --fail-on-limit -o c", d.path);
  EXPECT_EQ(r.code, 0) << r.err;
  // A shard has no probabilities to gate on.
  r = run(mc + "--fail-on-limit --shard 1/2 -o e", d.path);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r.err, "need the whole study")) << r.err;
  r = run(mc + "--max-failure-probability 1.5 -o f", d.path);
  EXPECT_EQ(r.code, 2);
}

TEST(StudyGates, CompareGatesOnTheLimitsOfEveryConfiguration) {
  TempDir d;
  const std::string cmp = "compare " + kP64 + " " + kHeavy + " --set report.frames=2 -q ";
  auto r = run(cmp + "--set 'limits.phi_max=0.5 deg' --fail-on-limit --junit j.xml -o a", d.path);
  EXPECT_EQ(r.code, 5) << r.err;
  EXPECT_TRUE(fs::exists(d.path / "a/comparison.json"));
  const std::string xml = cli::slurp(d.path / "j.xml");
  EXPECT_EQ(count_tags(xml, "testsuite"), 2) << xml;
  EXPECT_GE(count_tags(xml, "failure"), 2) << xml;
  r = run(cmp + "--set 'limits.phi_max=0.5 deg' -o b", d.path);
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST(CalibrateOutput, TheCalibratedConfigurationHasANameOfItsOwn) {
  TempDir d;
  ASSERT_EQ(run("synth --seed 1 --duration 0.05 -o data.csv", d.path).code, 0);
  const auto r = run("calibrate " + kP64 + " --data data.csv --fit k_c1 --starts 1 -q -o cal", d.path);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string toml = cli::slurp(d.path / "cal/calibrated.toml");
  EXPECT_TRUE(has(toml, "name = 'p64-calibrated'")) << toml;
  // It loads, under its own name (so compare takes it beside the base).
  const auto s = run("simulate cal/calibrated.toml" + kShort + " --summary s.json -o /dev/null", d.path);
  ASSERT_EQ(s.code, 0) << s.err;
  EXPECT_EQ(json_file(d.path / "s.json")["run"]["name"], "p64-calibrated");
  // A name at the 64-character limit is cut to keep the suffix.
  const std::string long_name(64, 'n');
  d.write("long.toml", "name = \"" + long_name + "\"\n");
  ASSERT_EQ(run("calibrate long.toml --data data.csv --fit k_c1 --starts 1 -q -o cal2", d.path).code, 0);
  EXPECT_TRUE(has(cli::slurp(d.path / "cal2/calibrated.toml"), "name = '" + long_name.substr(0, 53) + "-calibrated'"));
}

// A synthetic record's answer key: synth --truth-out writes the truth's perturbed coefficients
// (as --set takes them: the default times the factor), never into the CSV; the key set as the
// configuration makes the calibration start at the truth. An output over the CSV is refused.
TEST(ForgivingCli, SynthWritesTheRecordsAnswerKeyApartFromTheFile) {
  cli::TempDir d;
  ASSERT_EQ(run("synth --seed 3 --perturb 0.1 --duration 0.05 -o data.csv --truth-out truth.json", d.path).code, 0);
  const auto key = json_file(d.path / "truth.json");
  ASSERT_TRUE(key["params"].is_object());
  EXPECT_EQ(key["params"].size(), 9u);
  const double k_c1 = key["params"]["slide.k_c1"], f = key["factors"]["slide.k_c1"];
  EXPECT_NEAR(k_c1, 5e7 * f, 1e-6 * k_c1);  // the default k_c1 (docs/parameters.md) times its factor
  EXPECT_NE(f, 1.0);
  EXPECT_FALSE(has(cli::slurp(d.path / "data.csv"), "k_c1"));  // the file stays blind
  const auto same = run("synth --seed 3 -o data.csv --truth-out data.csv", d.path);
  EXPECT_EQ(same.code, 2) << same.err;
}
