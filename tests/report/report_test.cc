// `recoil report`: the directory it promises, links that resolve, escaping, PDF numbers equal
// to summary.json's, atomic replacement.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <regex>
#include <set>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_support.h"
#include "report/format.h"
#include "results/metrics.h"

namespace fs = std::filesystem;
using cli::run;
using cli::TempDir;

namespace {

// One report shared by the tests of this file (it takes a few seconds to make).
class Report : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    dir_->write("evil.toml",
                "name = \"evil\"\ntitle = \"Test <script>alert(1)</script> & co\"\n"
                "[limits]\nphi_max = \"3 deg\"\nF_h_max = \"2 kN\"\n[report]\nframes = 24\n");
    result_ = new cli::Output(run("report evil.toml -o out", dir_->path));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete dir_;
  }
  static fs::path root() { return dir_->path / "out" / "evil"; }
  static std::string pdftotext() {
    auto r = cli::Output{};
    const std::string cmd =
        "pdftotext -layout '" + (root() / "report.pdf").string() + "' '" + (dir_->path / "report.txt").string() + "'";
    EXPECT_EQ(std::system(cmd.c_str()), 0);
    return cli::slurp(dir_->path / "report.txt");
  }
  static TempDir* dir_;
  static cli::Output* result_;
};
TempDir* Report::dir_ = nullptr;
cli::Output* Report::result_ = nullptr;

}  // namespace

TEST_F(Report, WritesEveryFileItPromises) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  for (const char* f : {"index.html", "report.pdf", "summary.json", "timeseries.csv", "plots", "frames"})
    EXPECT_TRUE(fs::exists(root() / f)) << f;
  int frames = 0, plots = 0;
  for (const auto& e : fs::directory_iterator(root() / "frames")) frames += e.path().extension() == ".png";
  for (const auto& e : fs::directory_iterator(root() / "plots")) plots += e.path().extension() == ".png";
  EXPECT_EQ(frames, 24);
  EXPECT_GE(plots, 7);
  // Nothing left aside.
  for (const auto& e : fs::directory_iterator(dir_->path / "out"))
    EXPECT_EQ(e.path().filename().string().find(".recoil-stage"), std::string::npos) << e.path();
}

TEST_F(Report, EveryLinkOfTheHtmlResolvesToAFileBesideIt) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const std::string html = cli::slurp(root() / "index.html");
  const std::regex attr(R"#((?:src|href|data-src)="([^"#][^"]*)")#");
  int n = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), attr); it != std::sregex_iterator(); ++it) {
    const std::string link = (*it)[1];
    EXPECT_EQ(link.find("://"), std::string::npos) << "no network: " << link;
    EXPECT_NE(link.front(), '/') << "relative links only: " << link;
    EXPECT_TRUE(fs::exists(root() / link)) << link;
    ++n;
  }
  EXPECT_GT(n, 30);
}

TEST_F(Report, EscapesTheConfigurationTitle) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const std::string html = cli::slurp(root() / "index.html");
  EXPECT_EQ(html.find("<script>alert(1)"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(1)&lt;/script&gt; &amp; co"), std::string::npos);
}

TEST_F(Report, PdfShowsTheSameMetricValuesAsSummaryJson) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const auto j = nlohmann::json::parse(cli::slurp(root() / "summary.json"));
  const std::string text = pdftotext();
  for (const auto& info : recoil::results::metric_table()) {
    const auto& v = j["metrics"][std::string(info.name)];
    if (v.is_null()) continue;
    const std::string shown = recoil::report::format_display(v.get<double>(), info.dim);
    EXPECT_NE(text.find(shown), std::string::npos) << info.name << " = " << shown;
  }
  EXPECT_NE(text.find("pass"), std::string::npos);  // F_h_max under 2 kN
  EXPECT_NE(text.find("fail"), std::string::npos);  // phi_max over 3 deg
}

TEST_F(Report, PdfIsA4WithAPageCountInRange) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  TempDir t;
  const std::string cmd = "pdfinfo '" + (root() / "report.pdf").string() + "' > '" + (t.path / "info").string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string info = cli::slurp(t.path / "info");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(info, m, std::regex(R"(Pages:\s+(\d+))")));
  const int pages = std::stoi(m[1]);
  EXPECT_GE(pages, 6);
  EXPECT_LE(pages, 30);
  EXPECT_NE(info.find("(A4)"), std::string::npos) << info;
}

TEST_F(Report, AFailingDesignReplacesTheReportWithItsFailedRunReport) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  // Same name, but its own two-shot run is out of battery at the second shot: the report is
  // still written (up to the failure) and the command exits 3 after writing it.
  TempDir t;
  fs::copy(dir_->path / "out", t.path / "out", fs::copy_options::recursive);
  t.write("broken.toml", "name = \"evil\"\n[series]\nshots = 2\ninterval = 0.01\n[report]\nframes = 4\n");
  auto r = run("report broken.toml -o out", t.path);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("out of battery"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(cli::slurp(t.path / "out" / "evil" / "summary.json"));
  EXPECT_EQ(j["status"], "failed_run");
  EXPECT_NE(j["error"].get<std::string>().find("out of battery at shot 2 of 2"), std::string::npos) << j["error"];
  // The trajectory stops where the run did: the time series ends at the failure, 0.01 s.
  EXPECT_NEAR(j["failed_at"]["t"].get<double>(), 0.01, 1e-12);
  const std::string csv = cli::slurp(t.path / "out" / "evil" / "timeseries.csv");
  const std::string last = csv.substr(csv.rfind('\n', csv.size() - 2) + 1);
  EXPECT_LE(std::stod(last.substr(0, last.find(','))), 0.01 + 1e-12) << last;
  EXPECT_NE(cli::slurp(t.path / "out" / "evil" / "index.html").find("FAILED RUN"), std::string::npos);
  for (const auto& e : fs::directory_iterator(t.path / "out"))
    EXPECT_EQ(e.path().filename().string().find(".recoil-stage"), std::string::npos) << e.path();
}

TEST_F(Report, SectionsAreNumberedInTheirOrder) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const std::string html = cli::slurp(root() / "index.html");
  const std::regex h2(R"(<h2>(\d+)\. )");
  int expected = 1;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), h2); it != std::sregex_iterator(); ++it)
    EXPECT_EQ(std::stoi((*it)[1]), expected++);
  EXPECT_GE(expected, 9);
}

TEST_F(Report, TheOutputDirectoryGetsAnIndexOfItsReports) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const std::string html = cli::slurp(dir_->path / "out" / "index.html");
  EXPECT_NE(html.find("href=\"evil/index.html\""), std::string::npos);
  EXPECT_NE(html.find(">fail<"), std::string::npos);  // phi_max over 3 deg
}

TEST(ReportCommand, ABadConfigurationWritesNothing) {
  TempDir d;
  d.write("bad.toml", "[pistol]\nm_s = -1\n");
  auto r = run("report bad.toml -o out", d.path);
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(fs::exists(d.path / "out" / "bad"));
}

TEST_F(Report, TheTimeSeriesIsWrittenAtATenthOfAMillisecondFromTheFullRateRun) {
  // report.dt_out = 1e-5 s (the default): the CSV keeps every 10th sample, t = 0, 0.1 ms, ...,
  // and the last one (0.25 s), with the header of recoil simulate's CSV.
  ASSERT_EQ(result_->code, 0) << result_->err;
  std::istringstream in(cli::slurp(root() / "timeseries.csv"));
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("t,phi,", 0), 0u) << header;
  std::vector<double> t;
  while (std::getline(in, line)) t.push_back(std::stod(line.substr(0, line.find(','))));
  ASSERT_EQ(t.size(), 2501u);
  for (size_t i = 0; i < t.size(); i += 250) EXPECT_NEAR(t[i], 1e-4 * static_cast<double>(i), 1e-12) << i;
  EXPECT_NEAR(t.back(), 0.25, 1e-12);
}

// A locked breech's report: its timeseries.csv has the barrel's columns, thinned with their
// samples, equal to `recoil simulate`'s full-rate file at the same times.
TEST(ReportCommand, ALockedBreechsTimeSeriesKeepsTheBarrelsColumns) {
  TempDir d;
  const std::string cfg = std::string(RECOIL_SOURCE_DIR) + "/reports/g17-class.toml";
  ASSERT_EQ(run("report " + cfg + " --set report.frames=0 --set study.shots=1 -o out -q", d.path).code, 0);
  ASSERT_EQ(run("simulate " + cfg + " -o full.csv", d.path).code, 0);
  auto rows = [](const std::string& text) {
    std::istringstream in(text);
    std::vector<std::vector<std::string>> out;
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::vector<std::string> cells;
      std::istringstream ls(line);
      for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
      out.push_back(cells);
    }
    return out;
  };
  const auto report = rows(cli::slurp(d.path / "out/g17-class/timeseries.csv"));
  const auto full = rows(cli::slurp(d.path / "full.csv"));
  ASSERT_GT(report.size(), 100u);
  ASSERT_EQ(report.front(), full.front());  // the same header, barrel columns included
  const auto& h = report.front();
  for (const char* c : {"s_b", "theta_b", "lambda", "lock_state"})
    EXPECT_NE(std::find(h.begin(), h.end(), c), h.end()) << c;
  // Every 10th row of the 1e-5 s run.
  for (size_t i = 1; i < report.size() - 1; i += 97) EXPECT_EQ(report[i], full[1 + 10 * (i - 1)]) << "row " << i;
}
