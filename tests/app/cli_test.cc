// The command line as INTERFACE.md promises it: columns, files, exit codes, error lines.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_support.h"

using cli::run;
using cli::TempDir;

namespace {

int count_lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace

TEST(Cli, HelpAndVersionWork) {
  auto h = run("--help");
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("simulate"), std::string::npos);
  auto sh = run("simulate --help");
  EXPECT_EQ(sh.code, 0);
  EXPECT_NE(sh.out.find("--dt-out"), std::string::npos);
  auto v = run("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_EQ(v.out.rfind("recoil ", 0), 0u) << v.out;
}

TEST(Cli, SimulateWritesThePromisedColumnsOnTheDefaultGrid) {
  auto r = run("simulate");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.substr(0, r.out.find('\n')), "t,phi,x_r,y_r,s,x_s,y_s,dphi,dx_r,dy_r,ds,F_h,F_v,M_h,P_s,Q,mode");
  EXPECT_EQ(count_lines(r.out), 1 + 25001);  // header + 0.25 s at 1e-5 s, both ends
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST(Cli, SimulateWritesFilesAndASummaryWithTheContractFields) {
  TempDir d;
  auto r = run("simulate --shots 4 --dt-out 1e-4 -o ts.csv --summary s.json", d.path);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  const auto j = nlohmann::json::parse(cli::slurp(d.path / "s.json"));
  for (const char* k : {"phi_max", "t_phi_max", "x_r_max", "s_peak", "v_backstop", "t_battery", "F_h_max", "F_v_max",
                        "M_h_max", "x_r_exit", "phi_exit", "x_r_before_shot"})
    EXPECT_TRUE(j["metrics"].contains(k)) << k;
  EXPECT_EQ(j["metrics"]["x_r_before_shot"].size(), 4u);
  EXPECT_EQ(j["shots"].size(), 4u);
  for (const char* k : {"steps", "rhs_evaluations", "rtol", "atol", "wall_time_s"})
    EXPECT_TRUE(j["solver"].contains(k)) << k;
  std::set<std::string> types;
  for (const auto& e : j["events"]) types.insert(e["type"]);
  for (const char* t :
       {"shot", "unlock", "bullet_exit", "backstop_contact", "backstop_release", "peak_climb", "battery"})
    EXPECT_TRUE(types.count(t)) << t;
  EXPECT_EQ(count_lines(cli::slurp(d.path / "ts.csv")), 1 + 10001);
}

TEST(Cli, TheSameInputGivesTheSameSummary) {
  TempDir d;
  ASSERT_EQ(run("simulate --dt-out 1e-3 -o a.csv --summary a.json", d.path).code, 0);
  ASSERT_EQ(run("simulate --dt-out 1e-3 -o b.csv --summary b.json", d.path).code, 0);
  auto a = nlohmann::json::parse(cli::slurp(d.path / "a.json"));
  auto b = nlohmann::json::parse(cli::slurp(d.path / "b.json"));
  a["solver"].erase("wall_time_s");
  b["solver"].erase("wall_time_s");
  a["run"].erase("command");
  b["run"].erase("command");
  EXPECT_EQ(a, b);
  EXPECT_EQ(cli::slurp(d.path / "a.csv"), cli::slurp(d.path / "b.csv"));
}

TEST(Cli, OutOfBatteryExitsWith3AndAClearMessage) {
  auto r = run("simulate --shots 2 --set series.interval=0.01");
  EXPECT_EQ(r.code, 3);
  EXPECT_TRUE(r.out.empty());
  EXPECT_NE(r.err.find("out of battery at shot 2 of 2, t = 0.01 s"), std::string::npos) << r.err;
}

TEST(Cli, AnUnwritableOutputExitsWith4AndLeavesNothing) {
  auto r = run("simulate -o /nonexistent-dir/x.csv");
  EXPECT_EQ(r.code, 4);
  EXPECT_NE(r.err.find("cannot write '/nonexistent-dir/x.csv'"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty());
}

TEST(Cli, BadCommandLinesExitWith2) {
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("frobnicate").code, 2);
  EXPECT_EQ(run("simulate --shots 0").code, 2);
  EXPECT_EQ(run("simulate --dt-out -1").code, 2);
  auto r = run("simulate --set nonsense");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(r.out.empty());
}

// A dozen kinds of bad configuration: exit 2, one line per problem naming file, line and key.
struct BadConfig {
  const char* name;
  const char* toml;
  const char* expected;  // a line that stderr must contain
};

class BadConfigs : public ::testing::TestWithParam<BadConfig> {};

TEST_P(BadConfigs, FailWithExit2NamingFileLineAndKey) {
  TempDir d;
  d.write("bad.toml", GetParam().toml);
  auto r = run("simulate bad.toml", d.path);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(r.out.empty()) << "nothing on stdout for errors";
  EXPECT_NE(r.err.find(GetParam().expected), std::string::npos) << r.err;
}

INSTANTIATE_TEST_SUITE_P(
    Kinds, BadConfigs,
    ::testing::Values(
        BadConfig{"NegativeMass", "[pistol]\nm_s = -0.2\n", "bad.toml:2: pistol.m_s: must be > 0, got -0.2"},
        BadConfig{"UnknownKey", "[hand]\nk_hpi = 3\n",
                  "bad.toml:2: unknown key 'k_hpi' in [hand], did you mean 'k_hphi'?"},
        BadConfig{"WrongSection", "[spring]\nm_s = 0.2\n",
                  "bad.toml:2: unknown key 'm_s' in [spring]; 'm_s' belongs in [pistol]"},
        BadConfig{"UnknownSection", "[pistl]\nm_s = 0.2\n",
                  "bad.toml:1: unknown section [pistl], did you mean [pistol]?"},
        BadConfig{"WrongType", "[pistol]\nm_s = true\n", "bad.toml:2: pistol.m_s: must be a number"},
        BadConfig{"UnknownUnit", "[slide]\ns_max = \"30 furlongs\"\n", "bad.toml:2: slide.s_max:"},
        BadConfig{"WrongDimension", "[slide]\ns_max = \"30 g\"\n",
                  "bad.toml:2: slide.s_max: unit of the wrong dimension"},
        BadConfig{"ContactLongerThanTravel", "[slide]\ne_1 = 0.03\n", "bad.toml:2: slide.e_1: must be < slide.s_max"},
        BadConfig{"ToleranceOutOfRange", "[solver]\nrtol = 0.5\n", "bad.toml:2: solver.rtol:"},
        BadConfig{"FractionalShots", "[series]\nshots = 2.5\n", "bad.toml:2: series.shots:"},
        BadConfig{"SyntaxError", "[pistol]\nm_s = = 3\n", "bad.toml:2:"},
        BadConfig{"BadBreechModel", "[breech]\nmodel = \"laser\"\n", "bad.toml:2: breech.model:"},
        BadConfig{"MissingTableFile", "[breech]\nmodel = \"table\"\nfile = \"nope.csv\"\n", "nope.csv"},
        BadConfig{"SeveralAtOnce", "[pistol]\nm_r = -1\nm_s = -2\n", "bad.toml:3: pistol.m_s: must be > 0, got -2"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(Cli, SeveralConfigErrorsAreAllReported) {
  TempDir d;
  d.write("bad.toml", "[pistol]\nm_r = -1\nm_s = -2\n[hand]\nk_hq = 1\n");
  auto r = run("simulate bad.toml", d.path);
  EXPECT_EQ(r.code, 2);
  EXPECT_GE(count_lines(r.err), 3) << r.err;
}

TEST(Cli, AMissingConfigFileIsAnInputError) {
  auto r = run("simulate /no/such/config.toml");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("cannot read config '/no/such/config.toml'"), std::string::npos) << r.err;
}
