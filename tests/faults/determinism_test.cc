// The same input gives byte-identical outputs: the time-series CSV and summary.json of
// simulate, every file of a report (summary.json, report.pdf, plots/*.png, frames/*.png)
// across two runs, a sweep's sweep.csv, sensitivity.json and figures across -j 1 and -j 2, and a
// diagnosis' diagnosis.json and figures across -j 1, 2 and 3, a calibration's calibration.json
// and figures across -j 1 and 2.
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

#include "cli_support.h"

namespace {

namespace fs = std::filesystem;

using cli::slurp;
using cli::TempDir;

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

// Two runs of the same command line in two directories (the command is part of the record).
struct TwoRuns {
  TempDir d;
  fs::path one = d.path / "one", two = d.path / "two";
  TwoRuns() {
    fs::create_directories(one);
    fs::create_directories(two);
  }
};

TEST(Determinism, SimulateWritesTheSameCsvAndSummaryTwice) {
  TwoRuns r;
  for (const auto& dir : {r.one, r.two})
    ASSERT_EQ(run("simulate --shots 2 --dt-out 1e-4 -o ts.csv --summary summary.json", dir), 0);
  expect_same_trees(r.one, r.two);
  EXPECT_NE(slurp(r.one / "summary.json").find("\"wall_time_s\": 0.0"), std::string::npos);
}

TEST(Determinism, AReportIsByteIdenticalAcrossRunsIncludingPdfAndPngs) {
  TwoRuns r;
  std::ofstream(r.d.path / "small.toml") << "name = \"small\"\n[report]\nframes = 6\nwidth = 320\nheight = 180\n";
  for (const auto& dir : {r.one, r.two})
    ASSERT_EQ(run("report ../small.toml -o out", dir), 0) << slurp(dir / "stderr.txt");
  const fs::path a = r.one / "out" / "small";
  ASSERT_TRUE(fs::exists(a / "report.pdf"));
  ASSERT_TRUE(fs::exists(a / "summary.json"));
  ASSERT_TRUE(fs::exists(a / "frames"));
  expect_same_trees(a, r.two / "out" / "small");
  // The PDF is dated from SOURCE_DATE_EPOCH (2023-11-14 UTC), not from the clock.
  EXPECT_NE(slurp(a / "report.pdf").find("/CreationDate (20231114"), std::string::npos);
}

TEST(Determinism, WithoutSourceDateEpochThePdfCarriesOnlyTheRunsDate) {
  TempDir d;
  std::ofstream(d.path / "small.toml") << "name = \"small\"\n[report]\nframes = 2\nwidth = 160\nheight = 90\n";
  ASSERT_EQ(run("report small.toml -o one", d.path, "-u SOURCE_DATE_EPOCH"), 0) << slurp(d.path / "stderr.txt");
  const std::string pdf = slurp(d.path / "one" / "small" / "report.pdf");
  const size_t at = pdf.find("/CreationDate (");
  ASSERT_NE(at, std::string::npos);
  EXPECT_EQ(pdf.substr(at + 15 + 8, 6), "000000") << pdf.substr(at, 40);  // midnight: the date, no time
}

// Byte-identical apart from the command line that sensitivity.json records (it holds the -j).
TEST(Determinism, ASweepIsByteIdenticalAcrossThreadCounts) {
  TwoRuns r;
  std::ofstream(r.d.path / "c.toml") << "";
  const std::string sweep = "sweep ../c.toml --vary spring.k=800,1000,1200 --vary pistol.m_s=0.24,0.26 -o out -j ";
  ASSERT_EQ(run(sweep + "1", r.one), 0) << slurp(r.one / "stderr.txt");
  ASSERT_EQ(run(sweep + "2", r.two), 0) << slurp(r.two / "stderr.txt");
  const fs::path a = r.one / "out", b = r.two / "out";
  for (const char* f : {"sweep.csv", "overlay.png", "overlay.pdf", "tornado.png"}) {
    ASSERT_TRUE(fs::exists(a / f)) << f;
    EXPECT_TRUE(slurp(a / f) == slurp(b / f)) << f << " differs between -j 1 and -j 2";
  }
  auto without_command = [](std::string s) {
    const size_t at = s.find("\"command\":");
    if (at != std::string::npos) s.erase(at, s.find('\n', at) - at);
    return s;
  };
  EXPECT_TRUE(without_command(slurp(a / "sensitivity.json")) == without_command(slurp(b / "sensitivity.json")));
  EXPECT_EQ(files_under(a), files_under(b));
}

// The diagnosis runs its fits side by side (screens, refits, the compound-gap search): its
// diagnosis.json and figures are byte-identical across -j 1, 2 and 3 (3 threads on 2 cores give
// the jobs other threads and another interleaving), apart from the command line it records.
TEST(Determinism, ADiagnosisIsByteIdenticalAcrossThreadCounts) {
  TempDir d;
  std::ofstream(d.path / "c.toml") << "";
  const std::string synth =
      "synth --effect feed_resistance:F_fd=30 --seed 3 --perturb 0.1 --duration 0.3 "
      "--rate 10000 --channels phi,s ";
  ASSERT_EQ(run(synth + "-o fit.csv", d.path), 0) << slurp(d.path / "stderr.txt");
  ASSERT_EQ(run(synth + "--noise-seed 2 --set breech.P_max=9000 -o hold.csv", d.path), 0)
      << slurp(d.path / "stderr.txt");
  const auto without_command = [](std::string s) {
    for (size_t at = s.find("\"command\":"); at != std::string::npos; at = s.find("\"command\":", at + 1))
      s.erase(at, s.find('\n', at) - at);
    return s;
  };
  std::string first;
  std::set<std::string> first_plots;
  for (const char* j : {"1", "2", "3"}) {
    const fs::path out = d.path / ("j" + std::string(j));
    ASSERT_EQ(
        run("diagnose c.toml --data fit.csv --holdout hold.csv -o " + out.filename().string() + " -j " + j, d.path), 0)
        << slurp(d.path / "stderr.txt");
    const std::string json = without_command(slurp(out / "diagnosis.json"));
    const auto plots = files_under(out / "plots");
    if (first.empty()) {
      first = json;
      first_plots = plots;
      continue;
    }
    EXPECT_TRUE(json == first) << "diagnosis.json differs between -j 1 and -j " << j;
    EXPECT_EQ(plots, first_plots);
    for (const auto& f : plots)
      EXPECT_TRUE(slurp(out / "plots" / f) == slurp(d.path / "j1" / "plots" / f)) << f << " differs at -j " << j;
  }
}

// A calibration's residuals and Jacobians are computed on several threads (the files, the
// Jacobian's columns): calibration.json is byte-identical with -j 1 and -j 2 (SOURCE_DATE_EPOCH
// writes its wall times as 0), apart from the command line it records; so are calibrated.toml
// and the fit's figures. Two noise draws of one perturbed truth, three starts.
TEST(Determinism, ACalibrationIsByteIdenticalAcrossThreadCounts) {
  TempDir d;
  std::ofstream(d.path / "c.toml") << "";
  const std::string synth = "synth --seed 5 --perturb 0.1 --duration 0.2 --rate 10000 --channels x_r,phi,s ";
  ASSERT_EQ(run(synth + "-o a.csv", d.path), 0) << slurp(d.path / "stderr.txt");
  ASSERT_EQ(run(synth + "--noise-seed 2 -o b.csv", d.path), 0) << slurp(d.path / "stderr.txt");
  const auto without_command = [](std::string s) {
    for (size_t at = s.find("\"command\":"); at != std::string::npos; at = s.find("\"command\":", at + 1))
      s.erase(at, s.find('\n', at) - at);
    return s;
  };
  for (const char* j : {"1", "2"})
    ASSERT_EQ(
        run("calibrate c.toml --data a.csv --data b.csv --starts 3 -q -j " + std::string(j) + " -o j" + j, d.path), 0)
        << slurp(d.path / "stderr.txt");
  const std::string one = slurp(d.path / "j1" / "calibration.json");
  ASSERT_FALSE(one.empty());
  EXPECT_TRUE(without_command(one) == without_command(slurp(d.path / "j2" / "calibration.json")))
      << "calibration.json differs between -j 1 and -j 2";
  const auto files = files_under(d.path / "j1");
  EXPECT_EQ(files, files_under(d.path / "j2"));
  for (const auto& f : files) {
    if (f == "calibration.json") continue;
    EXPECT_TRUE(slurp(d.path / "j1" / f) == slurp(d.path / "j2" / f)) << f << " differs between -j 1 and -j 2";
  }
}

TEST(Determinism, AMalformedSourceDateEpochIsAnInputError) {
  TempDir d;
  EXPECT_EQ(run("report -o out", d.path, "SOURCE_DATE_EPOCH=yesterday"), 2);
}

}  // namespace
