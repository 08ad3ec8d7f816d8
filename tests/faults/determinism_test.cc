// The same input gives byte-identical outputs: the time-series CSV and summary.json of
// simulate, every file of a report (summary.json, report.pdf, plots/*.png, frames/*.png)
// across two runs, and a sweep's sweep.csv, sensitivity.json and figures across -j 1 and -j 2.
// SOURCE_DATE_EPOCH fixes the report's date (and the PDF's creation date) and writes wall
// times as 0; without it the PDF carries the run's date, never the clock's time.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/recoil-determinism-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
};

int run(const std::string& args, const fs::path& cwd, const std::string& env = "SOURCE_DATE_EPOCH=1700000000") {
  const std::string cmd =
      "cd '" + cwd.string() + "' && env " + env + " " RECOIL_BINARY " " + args + " >/dev/null 2>stderr.txt";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Every regular file under `root`, by path relative to it.
std::set<std::string> files_under(const fs::path& root) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) out.insert(fs::relative(e.path(), root).string());
  return out;
}

void expect_same_trees(const fs::path& a, const fs::path& b) {
  const auto fa = files_under(a), fb = files_under(b);
  EXPECT_EQ(fa, fb);
  for (const auto& f : fa) {
    if (!fb.count(f)) continue;
    EXPECT_TRUE(slurp(a / f) == slurp(b / f)) << f << " differs between the two runs";
  }
}

TEST(Determinism, SimulateWritesTheSameCsvAndSummaryTwice) {
  TempDir d;
  ASSERT_EQ(run("simulate --shots 2 --dt-out 1e-4 -o a.csv --summary a.json", d.path), 0);
  ASSERT_EQ(run("simulate --shots 2 --dt-out 1e-4 -o b.csv --summary b.json", d.path), 0);
  EXPECT_TRUE(slurp(d.path / "a.csv") == slurp(d.path / "b.csv"));
  EXPECT_TRUE(slurp(d.path / "a.json") == slurp(d.path / "b.json"));
  EXPECT_NE(slurp(d.path / "a.json").find("\"wall_time_s\": 0.0"), std::string::npos);
}

TEST(Determinism, AReportIsByteIdenticalAcrossRunsIncludingPdfAndPngs) {
  TempDir d;
  std::ofstream(d.path / "small.toml") << "name = \"small\"\n[report]\nframes = 6\nwidth = 320\nheight = 180\n";
  ASSERT_EQ(run("report small.toml -o one", d.path), 0) << slurp(d.path / "stderr.txt");
  ASSERT_EQ(run("report small.toml -o two", d.path), 0) << slurp(d.path / "stderr.txt");
  const fs::path a = d.path / "one" / "small", b = d.path / "two" / "small";
  ASSERT_TRUE(fs::exists(a / "report.pdf"));
  ASSERT_TRUE(fs::exists(a / "summary.json"));
  expect_same_trees(a, b);
  // The PDF is dated from SOURCE_DATE_EPOCH (2023-11-14 UTC), not from the clock.
  EXPECT_NE(slurp(a / "report.pdf").find("/CreationDate (D:20231114"), std::string::npos);
}

TEST(Determinism, WithoutSourceDateEpochThePdfCarriesOnlyTheRunsDate) {
  TempDir d;
  std::ofstream(d.path / "small.toml") << "name = \"small\"\n[report]\nframes = 2\nwidth = 160\nheight = 90\n";
  ASSERT_EQ(run("report small.toml -o one", d.path, "-u SOURCE_DATE_EPOCH"), 0) << slurp(d.path / "stderr.txt");
  const std::string pdf = slurp(d.path / "one" / "small" / "report.pdf");
  const size_t at = pdf.find("/CreationDate (D:");
  ASSERT_NE(at, std::string::npos);
  EXPECT_EQ(pdf.substr(at + 17 + 8, 6), "000000") << pdf.substr(at, 40);  // midnight: the date, no time
}

TEST(Determinism, ASweepIsByteIdenticalAcrossThreadCounts) {
  TempDir d;
  std::ofstream(d.path / "c.toml") << "";
  ASSERT_EQ(run("sweep c.toml --vary spring.k=800,1000,1200 --vary pistol.m_s=0.24,0.26 -j 1 -o j1", d.path), 0)
      << slurp(d.path / "stderr.txt");
  ASSERT_EQ(run("sweep c.toml --vary spring.k=800,1000,1200 --vary pistol.m_s=0.24,0.26 -j 2 -o j2", d.path), 0)
      << slurp(d.path / "stderr.txt");
  ASSERT_TRUE(fs::exists(d.path / "j1" / "sweep.csv"));
  expect_same_trees(d.path / "j1", d.path / "j2");
}

TEST(Determinism, AMalformedSourceDateEpochIsAnInputError) {
  TempDir d;
  EXPECT_EQ(run("report -o out", d.path, "SOURCE_DATE_EPOCH=yesterday"), 2);
}

}  // namespace
