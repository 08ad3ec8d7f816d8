// The command line as docs/interface.md promises it: columns, files, exit codes, error lines.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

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

// The integrator's other failures (docs/interface.md, exit 3), each by a configuration that
// forces it: a breech peak of 1e30 N accelerates the slide at ~1e30 m/s^2, so no step above
// 1e-14 s meets the tolerance (the step-size floor); at 1e200 N the first trial step already
// overflows the state (non-finite); a pulse of 0.375 ms cannot end before the next shot 0.2 ms
// later (checked before any step). No output file is written.
TEST(Cli, StepSizeUnderflowExitsWith3AndAClearMessage) {
  TempDir d;
  auto r = run("simulate --set breech.P_max=1e30 --dt-out 0.01 -o out.csv", d.path);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("recoil: simulation failed: step size underflow at t = "), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(d.path / "out.csv"));
}

TEST(Cli, ANonFiniteStateExitsWith3AndAClearMessage) {
  TempDir d;
  auto r = run("simulate --set breech.P_max=1e200 --dt-out 0.01 -o out.csv", d.path);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("recoil: simulation failed: non-finite state at t = "), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(d.path / "out.csv"));
}

TEST(Cli, ABreechLoadLongerThanTheShotIntervalExitsWith3AndAClearMessage) {
  TempDir d;
  auto r = run("simulate --shots 2 --set series.interval=0.0002 -o out.csv", d.path);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("recoil: simulation failed: breech load lasts 0.000375 s, longer than the shot interval "
                       "0.0002 s"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(d.path / "out.csv"));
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

// The case's name in ctest's test name, not the bytes of the struct (stable across builds).
void PrintTo(const BadConfig& c, std::ostream* os) { *os << c.name; }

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
        BadConfig{"SeveralAtOnce", "[pistol]\nm_r = -1\nm_s = -2\n", "bad.toml:3: pistol.m_s: must be > 0, got -2"},
        BadConfig{"ShotStartUnreachable", "[ballistics]\np_0 = \"5000 MPa\"\n",
                  "bad.toml:2: ballistics.p_0: the charge cannot reach the shot-start pressure"},
        BadConfig{"ChargeFillsTheCase", "[ballistics]\nV_0 = \"0.1 cm^3\"\n",
                  "bad.toml:2: ballistics.p_0: the loading density is too high for p_0"},
        BadConfig{"BreechNarrowerThanBore", "[ballistics]\nA_h = \"60 mm^2\"\n",
                  "bad.toml:2: ballistics.A_h: must be >= ballistics.A_b"}),
    [](const auto& test) { return std::string(test.param.name); });

// recoil ballistics: the table on stdout, the figures and the pressure history in -o DIR.
TEST(Cli, BallisticsPrintsTheFiguresAndWritesJsonAndCsv) {
  TempDir d;
  auto r = run("ballistics -o out --set ballistics.omega=\"0.27 g\"", d.path);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("v_e"), std::string::npos);
  EXPECT_NE(r.out.find("p_b_max"), std::string::npos);
  const auto j = nlohmann::json::parse(cli::slurp(d.path / "out/ballistics.json"));
  for (const char* k : {"v_e", "t_e", "p_max", "p_b_max", "p_s_max", "t_m", "l_m", "psi_e"})
    EXPECT_TRUE(j["figures"].contains(k)) << k;
  EXPECT_NEAR(double(j["checks"]["momentum"]), 1.0, 1e-9);
  EXPECT_NEAR(double(j["checks"]["energy"]), 1.0, 1e-9);
  const std::string csv = cli::slurp(d.path / "out/ballistics.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "t,p,p_b,p_s,v,l,psi");
  // A load that cannot be fired is bad input; a bad option too.
  EXPECT_EQ(run("ballistics -o out2 --set ballistics.p_0=1e10", d.path).code, 2);
  EXPECT_EQ(run("ballistics --rtol 0.5", d.path).code, 2);
  EXPECT_FALSE(std::filesystem::exists(d.path / "out2"));
}

TEST(Cli, BallisticsOfTheParabellumExampleGivesItsDesignFigures) {
  TempDir d;
  auto r = run("ballistics " RECOIL_SOURCE_DIR "/examples/9x19-fixed-breech.toml -o out", d.path);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(cli::slurp(d.path / "out/ballistics.json"));
  // docs/parameters.md: 337.8 m/s and 203.9 MPa at the breech from 114 mm.
  EXPECT_NEAR(double(j["figures"]["v_e"]), 337.8, 0.05);
  EXPECT_NEAR(double(j["figures"]["p_b_max"]) * 1e-6, 203.9, 0.05);
}

// The coupled shot's muzzle velocity and peak breech pressure as metrics: the slide's opening
// lowers both below the fixed breech's (the gas does work on the slide and has more room), by
// less than 3 % for the P-64's 9x18 load; [limits] p_b_max is the cartridge's maximum pressure and
// fails the report past it; under the pulse model both are null.
TEST(Cli, TheCoupledBallisticsGiveMuzzleVelocityAndPeakPressureMetricsWithALimit) {
  TempDir d;
  const std::string cfg = RECOIL_SOURCE_DIR "/reports/p64-ballistics.toml";
  auto fixed = run("ballistics " + cfg + " -o fixed", d.path);
  ASSERT_EQ(fixed.code, 0) << fixed.err;
  const auto f = nlohmann::json::parse(cli::slurp(d.path / "fixed/ballistics.json"))["figures"];
  auto r = run("simulate " + cfg + " -o ts.csv --summary s.json", d.path);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto m = nlohmann::json::parse(cli::slurp(d.path / "s.json"))["metrics"];
  const double v = m["v_muzzle"], p = m["p_b_max"], v_f = f["v_e"], p_f = f["p_b_max"];
  EXPECT_LT(v, v_f);
  EXPECT_GT(v, 0.97 * v_f);
  EXPECT_LT(p, p_f);
  EXPECT_GT(p, 0.97 * p_f);
  const std::string frames = " --set report.frames=0 --fail-on-limit";
  EXPECT_EQ(run("report " + cfg + frames + " -o ok", d.path).code, 0);  // 160 MPa: passes
  EXPECT_EQ(
      run("report " + cfg + frames + " --set limits.p_b_max=" + std::to_string(0.99 * p) + " -o over", d.path).code, 5);
  auto pulse = run("simulate -o ts2.csv --summary s2.json", d.path);
  ASSERT_EQ(pulse.code, 0) << pulse.err;
  const auto m2 = nlohmann::json::parse(cli::slurp(d.path / "s2.json"))["metrics"];
  EXPECT_TRUE(m2["v_muzzle"].is_null());
  EXPECT_TRUE(m2["p_b_max"].is_null());
}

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

// --- Design reviews and CI: limits as a gate, failing designs reported, names, progress ---

namespace {

const std::string kHeavy = std::string(RECOIL_SOURCE_DIR) + "/reports/heavy.toml";
const std::string kP64 = std::string(RECOIL_SOURCE_DIR) + "/reports/p64.toml";
// Fewer frames: the tests are about the data, not the animation.
const std::string kFew = " --set report.frames=2";

nlohmann::json summary(const std::filesystem::path& p) { return nlohmann::json::parse(cli::slurp(p)); }

// Number of elements called `tag` in an XML file, by Python's XML parser (-1 if it is not
// well-formed XML).
int xml_count(const std::filesystem::path& file, const std::string& tag) {
  TempDir t;
  const std::string cmd =
      "python3 -c 'import sys, xml.etree.ElementTree as E; "
      "print(len(E.parse(sys.argv[1]).getroot().findall(\".//" +
      tag + "\")))' '" + file.string() + "' > '" + (t.path / "n").string() + "' 2>/dev/null";
  if (std::system(cmd.c_str()) != 0) return -1;
  return std::stoi(cli::slurp(t.path / "n"));
}

}  // namespace

TEST(Cli, AFailedLimitIsInSummaryJsonAndTheJUnitFileAndGatesWithExit5) {
  TempDir d;
  auto r =
      run("report " + kHeavy + kFew + " --set 'limits.phi_max=5 deg' --junit junit.xml --fail-on-limit -o out", d.path);
  EXPECT_EQ(r.code, 5) << r.err;
  const auto j = summary(d.path / "out/heavy/summary.json");
  EXPECT_EQ(j["status"], "fail");
  bool seen = false;
  for (const auto& l : j["limits"]) {
    EXPECT_EQ(l["kind"], "max");
    // Each verdict agrees with its own numbers.
    EXPECT_EQ(l["pass"].get<bool>(), l["value"].get<double>() <= l["limit"].get<double>()) << l;
    if (l["metric"] == "phi_max") {
      seen = true;
      EXPECT_FALSE(l["pass"].get<bool>());
      EXPECT_NEAR(l["limit"].get<double>(), 5.0 * M_PI / 180.0, 1e-15);
      EXPECT_EQ(l["value"], j["metrics"]["phi_max"]);
    }
  }
  EXPECT_TRUE(seen);
  EXPECT_EQ(xml_count(d.path / "junit.xml", "testsuite"), 1);
  EXPECT_EQ(xml_count(d.path / "junit.xml", "testcase"), 1 + static_cast<int>(j["limits"].size()));
  EXPECT_EQ(xml_count(d.path / "junit.xml", "failure"), 1);
  EXPECT_EQ(xml_count(d.path / "junit.xml", "error"), 0);
  const std::string xml = cli::slurp(d.path / "junit.xml");
  EXPECT_NE(xml.find("limit 5 deg"), std::string::npos) << xml;
}

TEST(Cli, AFailedLimitWithoutFailOnLimitExits0) {
  TempDir d;
  auto r = run("report " + kHeavy + kFew + " --set 'limits.phi_max=5 deg' -o out", d.path);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(summary(d.path / "out/heavy/summary.json")["status"], "fail");
}

TEST(Cli, AConfigurationWithoutLimitsHasStatusNoLimits) {
  TempDir d;
  auto r = run("report" + kFew + " --fail-on-limit -o out", d.path);
  EXPECT_EQ(r.code, 0) << r.err;
  const auto j = summary(d.path / "out/p64/summary.json");
  EXPECT_EQ(j["status"], "no_limits");
  EXPECT_TRUE(j["limits"].empty());
}

TEST(Cli, ADesignWhoseSlideDoesNotReturnGetsItsReportAndExits3) {
  TempDir d;
  auto r = run("report " + kHeavy + kFew + " --set spring.k=1 --set spring.F_0=0 --junit j.xml -o out", d.path);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("out of battery at shot 2"), std::string::npos) << r.err;
  for (const char* f : {"index.html", "report.pdf", "summary.json", "timeseries.csv"})
    EXPECT_TRUE(std::filesystem::exists(d.path / "out/heavy" / f)) << f;
  const auto j = summary(d.path / "out/heavy/summary.json");
  EXPECT_EQ(j["status"], "failed_run");
  EXPECT_NE(j["error"].get<std::string>().find("out of battery at shot 2 of 4"), std::string::npos) << j["error"];
  // Out of battery: the slide is still open when the next shot is due.
  EXPECT_NEAR(j["failed_at"]["t"].get<double>(), 0.25, 1e-12);
  EXPECT_GT(j["failed_at"]["s"].get<double>(), 0.0);
  EXPECT_EQ(xml_count(d.path / "j.xml", "error"), 1);
  EXPECT_EQ(xml_count(d.path / "j.xml", "failure"), 0);
}

TEST(Cli, ASweepMarksTheFailingDesignFailedWithTheReportsReason) {
  TempDir d;
  auto r =
      run("sweep " + kHeavy + " --set spring.F_0=0 --set series.shots=4 --vary spring.k=1,1500 -j 1 -o sw", d.path);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string csv = cli::slurp(d.path / "sw/sweep.csv");
  std::istringstream lines(csv);
  std::string header, k1, k1500;
  std::getline(lines, header);
  std::getline(lines, k1);
  std::getline(lines, k1500);
  EXPECT_NE(k1.find(",failed,"), std::string::npos) << k1;
  EXPECT_NE(k1.find("out of battery at shot 2 of 4"), std::string::npos) << k1;
  EXPECT_NE(k1500.find(",ok,"), std::string::npos) << k1500;
}

TEST(Cli, TwoConfigurationsWithTheSameNameExit2NamingBothFiles) {
  TempDir d;
  d.write("a.toml", "name = \"twin\"\n");
  d.write("b.toml", "name = \"twin\"\n[spring]\nk = 1200\n");
  auto r = run("report a.toml b.toml -o out", d.path);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("'a.toml'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'b.toml'"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(d.path / "out"));
  EXPECT_EQ(run("compare a.toml b.toml -o cmp", d.path).code, 2);
}

TEST(Cli, ReportWithStderrInAFileShowsProgressLinesAndQuietSilencesThem) {
  TempDir d;
  auto r = run("report" + kFew + " -o out", d.path);  // stderr goes to a file
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("recoil: report: [1/1] p64"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("recoil: report: wrote 1 report and out/index.html"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << "plain lines in a log";
  auto q = run("report" + kFew + " -o out --quiet", d.path);
  ASSERT_EQ(q.code, 0) << q.err;
  EXPECT_TRUE(q.err.empty()) << q.err;
}

TEST(Cli, SweepShowsItsProgressAndWhatItWrote) {
  TempDir d;
  auto r = run("sweep " + kP64 + " --vary spring.k=900,1100 -j 1 -o sw", d.path);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("recoil: sweep: 1/2 points"), std::string::npos) << r.err;  // the first finished point
  EXPECT_NE(r.err.find("recoil: sweep: wrote sw/"), std::string::npos) << r.err;
}

// The two actions side by side (what `make report` writes to reports/out/actions/): the locked
// breech against the same pistol and pulse as a straight blowback. The barrel's metrics exist for
// the locked breech only (null for the blowback, no delta), and the locked breech's slide meets the
// backstop at under two thirds of the blowback's speed (4.3 against 9.1 m/s) with a lower peak hand
// force (390 against 661 N).
TEST(Cli, CompareShowsALockedBreechBesideTheSamePistolAsABlowback) {
  TempDir d;
  const std::string dir = std::string(RECOIL_SOURCE_DIR) + "/reports/";
  auto r =
      run("compare " + dir + "g17-class.toml " + dir + "g17-class-blowback.toml --set report.frames=2 -o cmp", d.path);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto c = summary(d.path / "cmp/comparison.json");
  EXPECT_EQ(c["baseline"], "g17-class");
  std::map<std::string, nlohmann::json> m;
  for (const auto& row : c["metrics"]) m[row["metric"]] = row;
  ASSERT_TRUE(m.count("t_barrel_unlock") && m.count("v_backstop") && m.count("F_h_max"));
  EXPECT_TRUE(m["t_barrel_unlock"]["values"][0].is_number());
  EXPECT_TRUE(m["t_barrel_unlock"]["values"][1].is_null());
  EXPECT_TRUE(m["t_barrel_unlock"]["delta"][1].is_null());
  EXPECT_LT(m["v_backstop"]["values"][0].get<double>(), 0.67 * m["v_backstop"]["values"][1].get<double>());
  EXPECT_LT(m["F_h_max"]["values"][0].get<double>(), m["F_h_max"]["values"][1].get<double>());
  std::set<std::string> keys;
  for (const auto& k : c["differing_keys"]) keys.insert(k["key"]);
  for (const char* k : {"pistol.action", "pistol.m_r", "barrel.d_free"}) EXPECT_TRUE(keys.count(k)) << k;
}

TEST(Cli, CompareDeltasAreTheDifferencesOfTheTwoSummaries) {
  TempDir d;
  ASSERT_EQ(run("report " + kP64 + " " + kHeavy + kFew + " -o out --quiet", d.path).code, 0);
  auto r = run("compare " + kP64 + " " + kHeavy + " -o cmp", d.path);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"comparison.json", "index.html", "report.pdf", "plots/compare_cycle.png"})
    EXPECT_TRUE(std::filesystem::exists(d.path / "cmp" / f)) << f;
  const auto c = summary(d.path / "cmp/comparison.json");
  const auto base = summary(d.path / "out/p64/summary.json");
  const auto variant = summary(d.path / "out/heavy/summary.json");
  EXPECT_EQ(c["baseline"], "p64");
  int checked = 0;
  for (const auto& m : c["metrics"]) {
    const std::string name = m["metric"];
    if (!base["metrics"].contains(name) || base["metrics"][name].is_null() || variant["metrics"][name].is_null())
      continue;
    const double b = base["metrics"][name], v = variant["metrics"][name];
    EXPECT_EQ(m["values"][0].get<double>(), b) << name;
    EXPECT_EQ(m["values"][1].get<double>(), v) << name;
    EXPECT_EQ(m["delta"][1].get<double>(), v - b) << name;
    if (b != 0) {
      EXPECT_NEAR(m["delta_pct"][1].get<double>(), 100 * (v - b) / std::abs(b),
                  1e-9 * std::abs(v - b) * 100 / std::abs(b))
          << name;
    }
    ++checked;
  }
  EXPECT_GE(checked, 10);
  // The keys heavy.toml sets differently, with the values of both files.
  std::set<std::string> keys;
  for (const auto& k : c["differing_keys"]) keys.insert(k["key"]);
  for (const char* k : {"spring.k", "spring.F_0", "breech.P_max", "limits.phi_max"}) EXPECT_TRUE(keys.count(k)) << k;
  for (const auto& k : c["differing_keys"])
    if (k["key"] == "spring.k") {
      EXPECT_EQ(k["values"][1].get<double>(), 1500.0);
      EXPECT_EQ(k["unit"], "N/m");
    }
  EXPECT_EQ(c["configurations"][1]["status"], variant["status"]);
  const std::string html = cli::slurp(d.path / "cmp/index.html");
  EXPECT_NE(html.find("spring.k"), std::string::npos);
  EXPECT_NE(html.find("plots/compare_series.png"), std::string::npos);
}
