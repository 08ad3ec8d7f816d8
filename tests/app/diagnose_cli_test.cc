// `recoil diagnose` as docs/interface.md promises it: usage, input errors with file and line, exit
// codes, and (end to end, on records made by `recoil synth`) the directory it writes.
#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "cli_support.h"

namespace fs = std::filesystem;
using cli::run;
using cli::TempDir;

namespace {

// A short valid record: diagnose reads every file before it simulates anything.
const char* kTinyRecord = "# sigma.s: 2e-5\nt,s\n0,0\n1e-4,0.0002\n2e-4,0.0006\n";

}  // namespace

TEST(DiagnoseCli, HelpExitsZeroAndNamesTheOptions) {
  auto r = run("diagnose --help");
  EXPECT_EQ(r.code, 0) << r.err;
  for (const char* opt : {"--data", "--holdout", "--candidates", "--refit", "--jobs", "--max-iterations", "--set",
                          "--output", "feed_resistance", "Exit codes"})
    EXPECT_NE(r.out.find(opt), std::string::npos) << opt;
  EXPECT_NE(run("--help").out.find("diagnose"), std::string::npos);
}

TEST(DiagnoseCli, WithoutDataItIsACommandLineError) {
  auto r = run("diagnose reports/p64.toml");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(r.out.empty());
  EXPECT_NE(r.err.find("--data"), std::string::npos) << r.err;
}

TEST(DiagnoseCli, ABadHoldoutFileIsAnInputErrorNamingFileAndLine) {
  TempDir d;
  d.write("fit.csv", kTinyRecord);
  d.write("hold.csv", "# sigma.s: 2e-5\nt,s\n0,0\n1e-4,abc\n");
  d.write("p.toml", "name = \"p\"\n");
  auto r = run("diagnose p.toml --data fit.csv --holdout hold.csv -o out", d.path);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find("hold.csv:4"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not a number"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d.path / "out"));
}

TEST(DiagnoseCli, AMissingDataFileIsAnInputError) {
  TempDir d;
  d.write("p.toml", "name = \"p\"\n");
  auto r = run("diagnose p.toml --data nothere.csv", d.path);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("nothere.csv"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d.path / "diagnosis"));
}

TEST(DiagnoseCli, RejectsUnknownCandidatesAndAFileGivenTwice) {
  TempDir d;
  d.write("p.toml", "name = \"p\"\n");
  d.write("fit.csv", kTinyRecord);
  auto r = run("diagnose p.toml --data fit.csv --candidates feed_resistance,rail_frction", d.path);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("rail_friction"), std::string::npos) << r.err;  // the nearest name
  r = run("diagnose p.toml --data fit.csv --holdout fit.csv", d.path);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("both as --data and as --holdout"), std::string::npos) << r.err;
  r = run("diagnose p.toml --data fit.csv --refit 0", d.path);
  EXPECT_EQ(r.code, 2);
  for (const char* bad : {"0", "-1", "nan", "abc"}) {
    r = run(std::string("diagnose p.toml --data fit.csv --budget ") + bad, d.path);
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_NE(r.err.find("--budget"), std::string::npos) << r.err;
  }
}

// A budget too small for the diagnosis: the directory is still written, whole, exit 0; one
// note on stderr names what was not tried; diagnosis.json says the verdict is provisional.
// The budget clock counts model evaluations at 1 ms each (RECOIL_BUDGET_CLOCK), so the budget of
// 1 ms is spent by the first evaluation on any machine, not by how fast this one runs.
TEST(DiagnoseCli, ASpentBudgetStillWritesTheWholeDirectoryAndSaysWhatWasLeftOut) {
  TempDir d;
  d.write("p.toml", "name = \"p\"\n");
  ASSERT_EQ(run("synth --effect feed_resistance:F_fd=30 --duration 0.1 -o fit.csv", d.path).code, 0);
  auto r = run("diagnose p.toml --data fit.csv --budget 0.001 --kinds effect -o out", d.path,
               "RECOIL_BUDGET_CLOCK=evaluations:0.001");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("recoil: note: The diagnosis stopped after"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the reconstruction of the missing generalized force"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.rfind("Provisional", 0), 0u) << r.out;
  for (const char* f : {"diagnosis.json", "index.html", "report.pdf"}) EXPECT_TRUE(fs::exists(d.path / "out" / f)) << f;
  const auto j = nlohmann::json::parse(cli::slurp(d.path / "out" / "diagnosis.json"));
  EXPECT_TRUE(j.at("verdict").at("provisional").get<bool>());
  EXPECT_TRUE(j.at("budget").at("stopped").get<bool>());
  EXPECT_DOUBLE_EQ(j.at("budget").at("limit_s").get<double>(), 0.001);
  EXPECT_GE(j.at("budget").at("not_tried").size(), 8u) << "the reconstruction, 8 screens, the control";
}

TEST(DiagnoseCli, ABadSetLineInADataFileNamesTheFile) {
  TempDir d;
  d.write("p.toml", "name = \"p\"\n");
  d.write("fit.csv", std::string("# set: spring.kk=1200\n") + kTinyRecord);
  auto r = run("diagnose p.toml --data fit.csv", d.path);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("fit.csv"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("spring.k"), std::string::npos) << r.err;
}

TEST(DiagnoseCli, AnUnwritablePlaceExitsWith4BeforeAnyWork) {
  TempDir d;
  d.write("p.toml", "name = \"p\"\n");
  d.write("fit.csv", kTinyRecord);
  auto r = run("diagnose p.toml --data fit.csv -o nothere/out", d.path);
  EXPECT_EQ(r.code, 4);
  EXPECT_TRUE(r.out.empty());
  EXPECT_NE(r.err.find("cannot write 'nothere/out'"), std::string::npos) << r.err;
}

TEST(DiagnoseCli, ANominalModelThatFailsExitsWith3AndWritesNothing) {
  TempDir d;
  d.write("p.toml", "name = \"p\"\n[series]\nshots = 2\ninterval = 0.01\n");
  ASSERT_EQ(run("synth --duration 0.05 -o fit.csv", d.path).code, 0);
  fs::create_directories(d.path / "out");
  d.write("out/.recoil-output", "");  // an earlier result of ours
  d.write("out/earlier.txt", "kept");
  auto r = run("diagnose p.toml --data fit.csv -o out", d.path);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("out of battery"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(d.path / "out" / "earlier.txt"));
  for (const auto& e : fs::directory_iterator(d.path))
    EXPECT_EQ(e.path().filename().string().find(".recoil-stage"), std::string::npos) << e.path();
}

// End to end: a fitting and a held-out record (another spring) with a feed resistance the
// library does not know in that form, made by synth; then the whole diagnosis.
class DiagnoseRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    const std::string synth = "synth --effect feed_resistance:F_fd=30 --seed 3 --perturb 0.1 --duration 0.3 ";
    made_ = run(synth + "-o fit.csv", dir_->path).code == 0 &&
            run(synth + "--noise-seed 7 --set spring.k=1300 -o hold.csv", dir_->path).code == 0;
    dir_->write("p.toml", "name = \"p\"\n");
    result_ = new cli::Output(run("diagnose p.toml --data fit.csv --holdout hold.csv -o out -j 2", dir_->path));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete dir_;
  }
  static inline TempDir* dir_ = nullptr;
  static inline cli::Output* result_ = nullptr;
  static inline bool made_ = false;
};

TEST_F(DiagnoseRun, WritesTheDirectoryItPromises) {
  ASSERT_TRUE(made_);
  ASSERT_EQ(result_->code, 0) << result_->err;
  const fs::path out = dir_->path / "out";
  for (const char* f : {"diagnosis.json", "index.html", "report.pdf", "plots/gap_map.png", "plots/overlay_1.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  for (const auto& e : fs::directory_iterator(dir_->path))
    EXPECT_EQ(e.path().filename().string().find(".recoil-stage"), std::string::npos) << e.path();
  EXPECT_NE(result_->out.find("diagnosis written to out/"), std::string::npos) << result_->out;
}

TEST_F(DiagnoseRun, DiagnosisJsonFollowsTheContract) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const auto j = nlohmann::json::parse(cli::slurp(dir_->path / "out" / "diagnosis.json"));
  const auto& v = j.at("verdict");
  const std::string status = v.at("status");
  EXPECT_TRUE(status == "attributed" || status == "ambiguous" || status == "partial" || status == "not_explained" ||
              status == "no_gap")
      << status;
  EXPECT_TRUE(v.at("effect").is_null() || v.at("effect").is_string());
  EXPECT_TRUE(v.at("alternatives").is_array());
  EXPECT_TRUE(v.at("params").is_object());
  EXPECT_TRUE(v.at("heldout_shrink").is_null() || v.at("heldout_shrink").is_number());
  const auto& loc = j.at("localization");
  ASSERT_FALSE(loc.empty());
  for (size_t i = 0; i < loc.size(); ++i) {
    for (const char* k : {"channel", "phase", "share", "z"}) EXPECT_TRUE(loc[i].contains(k)) << k;
    if (i) {
      EXPECT_GE(loc[i - 1].at("share").get<double>(), loc[i].at("share").get<double>());
    }
  }
  ASSERT_FALSE(j.at("candidates").empty());
  bool feed = false;
  for (const auto& c : j.at("candidates")) {
    for (const char* k : {"effect", "params", "heldout_shrink", "delta_bic"}) EXPECT_TRUE(c.contains(k)) << k;
    feed |= c.at("effect") == "feed_resistance";
  }
  EXPECT_TRUE(feed);
  EXPECT_EQ(j.at("scoring").at("scoring_files")[0], "hold.csv");
  // The nominal recalibration: how many starts, and whether the global search changed it.
  const auto& rc = j.at("recalibration");
  for (const char* k : {"starts", "starts_run", "global_search", "changed_by_global_search", "one_start_cost", "held"})
    EXPECT_TRUE(rc.contains(k)) << k;
  EXPECT_TRUE(rc.at("held").is_array());
  EXPECT_GE(rc.at("starts_run").get<int>(), rc.at("starts").get<int>());
  EXPECT_EQ(j.at("calibration").at("starts").at("fits")[0].at("kind"), "configuration");
}

// The answer, not only its form: the truth is a feed resistance of 30 N in synth's truth form
// (a Tukey window over 4-22 mm with 3 mm tapers, times 1 + 0.05 |s'|: 1.105 work-averaged over
// the stroke, bench/gap_bench/README.md), whose library-form equivalent is F_fd = 33.2 N. The
// forms differ, so the fitted amplitude is an equivalent, held to 10 %; its interval must be a
// real one around the fit, and the held-out gap must shrink as the bench demands (>= 70 %).
TEST_F(DiagnoseRun, TheVerdictNamesTheTruthWithItsAmplitudeAndInterval) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const auto j = nlohmann::json::parse(cli::slurp(dir_->path / "out" / "diagnosis.json"));
  const auto& v = j.at("verdict");
  EXPECT_EQ(v.at("status"), "attributed") << v.dump();
  EXPECT_EQ(v.at("effect"), "feed_resistance") << v.dump();
  ASSERT_TRUE(v.at("params").contains("F_fd")) << v.dump();
  const double f = v.at("params").at("F_fd").get<double>();
  const double equivalent = 30.0 * 1.105;
  EXPECT_NEAR(f, equivalent, 0.10 * equivalent);
  ASSERT_TRUE(v.at("ci95").contains("F_fd")) << v.dump();
  const double lo = v.at("ci95").at("F_fd")[0].get<double>(), hi = v.at("ci95").at("F_fd")[1].get<double>();
  EXPECT_LT(lo, f);
  EXPECT_GT(hi, f);
  EXPECT_LT(hi - lo, 0.1 * f);  // the data bound it
  EXPECT_GE(v.at("heldout_shrink").get<double>(), 0.7);
}

TEST_F(DiagnoseRun, TheReportStatesTheVerdictSentence) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const auto j = nlohmann::json::parse(cli::slurp(dir_->path / "out" / "diagnosis.json"));
  const std::string sentence = j.at("verdict").at("sentence");
  ASSERT_FALSE(sentence.empty());
  const std::string html = cli::slurp(dir_->path / "out" / "index.html");
  EXPECT_NE(html.find("class=\"lead\""), std::string::npos);
  EXPECT_NE(html.find("Where the gap lies"), std::string::npos);
  EXPECT_NE(result_->out.find(sentence), std::string::npos) << result_->out;
}

// A record longer than the configured series: the fit simulates the series continuing and says
// so (stderr, calibration.json's files[].shots); a file that declares its shots is not noted.
TEST(CalibrateCli, ARecordLongerThanTheSeriesSaysHowManyShotsItSpans) {
  TempDir d;
  d.write("one.toml", "name = \"one\"\n[series]\nshots = 1\n");
  ASSERT_EQ(run("synth --duration 0.6 --seed 4 -o long.csv", d.path).code, 0);
  ASSERT_EQ(run("synth --duration 0.6 --seed 4 --set series.shots=3 -o declared.csv", d.path).code, 0);
  const auto r = run("calibrate one.toml --data long.csv --fit spring.k -q -o cal", d.path);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("long.csv spans 3 shots of the series, more than series.shots = 1"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(cli::slurp(d.path / "cal" / "calibration.json"));
  EXPECT_EQ(j.at("files")[0].at("shots"), 3);
  EXPECT_EQ(j.at("files")[0].at("configured_shots"), 1);
  const auto declared = run("calibrate one.toml --data declared.csv --fit spring.k -q -o cal2", d.path);
  ASSERT_EQ(declared.code, 0) << declared.err;
  EXPECT_EQ(declared.err.find("spans"), std::string::npos) << declared.err;
}

// A clock off by more than the offset search allows (+-50 us): the offset ends on its bound, and
// the fit says it is a misfit instead of giving intervals as if it were at the noise.
TEST(CalibrateCli, ATimeOffsetOnItsBoundIsAMisfitAndSaysSo) {
  TempDir d;
  ASSERT_EQ(run("synth --duration 0.1 --seed 5 --time-offset 3e-4 -o late.csv", d.path).code, 0);
  d.write("p.toml", "name = \"p\"\n");
  const auto r = run("calibrate p.toml --data late.csv --fit spring.k -q -o cal", d.path);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("the time offset of late.csv"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("on its bound"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(cli::slurp(d.path / "cal" / "calibration.json"));
  EXPECT_TRUE(j.at("files")[0].at("time_offset_at_bound").get<bool>());
  EXPECT_TRUE(j.at("misfit").get<bool>());
  EXPECT_EQ(j.at("status"), "misfit");
}
