// recoil sweep --shard i/N + recoil merge, and mpirun -np 2: a grid is a sample design too,
// split into contiguous blocks of grid points; the merged sweep.csv is byte-identical to -j 1
// and sensitivity.json too apart from the command line and wall time it records.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>

#include <nlohmann/json.hpp>

#include "tests/app/cli_support.h"

namespace {

namespace fs = std::filesystem;
using cli::slurp;

// 3 x 2 = 6 grid points.
const std::string kGrid = "sweep c.toml --vary spring.k=800,1000,1200 --vary pistol.m_s=0.24,0.26 -q";

cli::Output recoil(const cli::TempDir& t, const std::string& args) { return cli::run(args, t.path); }

// sensitivity.json without the lines that describe the run rather than the result: the
// command line and the wall time.
std::string without_command(const std::string& s) {
  std::string out;
  for (size_t at = 0; at < s.size();) {
    const size_t end = std::min(s.find('\n', at), s.size());
    const std::string line = s.substr(at, end - at);
    if (line.find("\"command\":") == std::string::npos && line.find("\"wall_time_s\":") == std::string::npos)
      out += line + "\n";
    at = end + 1;
  }
  return out;
}

void expect_same_sweep(const fs::path& a, const fs::path& b) {
  for (const char* f : {"sweep.csv", "sensitivity.json", "sensitivity.png"}) {
    ASSERT_TRUE(fs::exists(a / f)) << a / f;
    ASSERT_TRUE(fs::exists(b / f)) << b / f;
  }
  EXPECT_TRUE(slurp(a / "sweep.csv") == slurp(b / "sweep.csv")) << "sweep.csv differs between " << a << " and " << b;
  EXPECT_TRUE(slurp(a / "sensitivity.png") == slurp(b / "sensitivity.png")) << "sensitivity.png differs";
  EXPECT_EQ(without_command(slurp(a / "sensitivity.json")), without_command(slurp(b / "sensitivity.json")))
      << "sensitivity.json differs between " << a << " and " << b;
}

cli::TempDir with_config() {
  cli::TempDir t;
  std::ofstream(t.path / "c.toml") << "";
  return t;
}

TEST(SweepShardCli, GivesAByteIdenticalSweepCsvFromShardsMergedInAnyOrder) {
  auto t = with_config();
  const auto one = recoil(t, kGrid + " -j 1 -o j1");
  ASSERT_EQ(one.code, 0) << one.err;
  // 6 points in 4 shards: blocks of 1, 2, 1, 2 points (6 (i-1)/4 .. 6 i/4)
  for (int i = 1; i <= 4; ++i) {
    const auto r = recoil(t, kGrid + " -j 2 --shard " + std::to_string(i) + "/4 -o s" + std::to_string(i));
    ASSERT_EQ(r.code, 0) << r.err;
    const fs::path d = t.path / ("s" + std::to_string(i));
    const auto j = nlohmann::json::parse(slurp(d / "shard.json"));
    EXPECT_EQ(j["kind"], "sweep");
    EXPECT_EQ(j["shard"]["first"].get<int>(), 6 * (i - 1) / 4);
    EXPECT_EQ(j["shard"]["last"].get<int>(), 6 * i / 4);
    const std::string csv = slurp(d / "sweep.csv");
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 6 * i / 4 - 6 * (i - 1) / 4) << csv;
    EXPECT_EQ(fs::exists(d / "sensitivity.json"), i == 1);  // the sensitivities do not depend on the grid
  }
  const auto m = recoil(t, "merge s4 s2 s1 s3 -o merged -q");
  ASSERT_EQ(m.code, 0) << m.err;
  expect_same_sweep(t.path / "j1", t.path / "merged");
  const std::string csv = slurp(t.path / "merged/sweep.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7);
}

TEST(SweepShardCli, MergeRefusesAMixAMissingOrDuplicatedShardAndShardsOfAnotherGrid) {
  auto t = with_config();
  ASSERT_EQ(recoil(t, kGrid + " --shard 1/2 -o a1").code, 0);
  ASSERT_EQ(recoil(t, kGrid + " --shard 2/2 -o a2").code, 0);
  std::string other = kGrid;
  other.replace(other.find("1200"), 4, "1300");
  ASSERT_EQ(recoil(t, other + " --shard 2/2 -o b2").code, 0);
  ASSERT_EQ(recoil(t, "montecarlo --samples 4 --dist 'spring.k=normal(1000 N/m, 40 N/m)' --shard 2/2 -q -o mc2").code,
            0);
  auto r = recoil(t, "merge a1 b2 -o m");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("b2: a shard of another study"), std::string::npos) << r.err;
  r = recoil(t, "merge a1 mc2 -o m");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("mc2: a montecarlo shard"), std::string::npos) << r.err;
  r = recoil(t, "merge a1 a1 a2 -o m");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("given twice"), std::string::npos) << r.err;
  r = recoil(t, "merge a2 -o m");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("missing shard(s) 1"), std::string::npos) << r.err;
  // a shard whose sweep.csv lost a row is incomplete, named by its file
  const std::string csv = slurp(t.path / "a2/sweep.csv");
  std::ofstream(t.path / "a2/sweep.csv", std::ios::binary) << csv.substr(0, csv.rfind('\n', csv.size() - 2) + 1);
  r = recoil(t, "merge a1 a2 -o m");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("a2/sweep.csv"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t.path / "m"));
  r = recoil(t, kGrid + " --shard 7/6 -o x");
  EXPECT_EQ(r.code, 2);
  r = recoil(t, kGrid + " --shard 7/7 -o x");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("more shards than grid points (6)"), std::string::npos) << r.err;
}

#ifndef RECOIL_MPIEXEC
// Without MPI the tests below say so (a skip with its reason) instead of vanishing.
TEST(SweepShardCli, GivesAByteIdenticalSweepUnderMpirunWithTwoRanks) {
  GTEST_SKIP() << "no mpiexec was found when the build was configured (Debian: openmpi-bin, libopenmpi-dev)";
}
#else
TEST(SweepShardCli, GivesAByteIdenticalSweepUnderMpirunWithTwoRanks) {
  auto t = with_config();
  ASSERT_EQ(recoil(t, kGrid + " -j 1 -o j1").code, 0);
  const std::string cmd = "cd '" + t.path.string() +
                          "' && " RECOIL_MPIEXEC " -np 2 --oversubscribe --allow-run-as-root " RECOIL_BINARY " " +
                          kGrid + " -j 1 -o mpi > mpi.out 2> mpi.err";
  const int rc = std::system(cmd.c_str());
  ASSERT_EQ(rc, 0) << slurp(t.path / "mpi.err");
  expect_same_sweep(t.path / "j1", t.path / "mpi");
  // and a shard run under mpirun, merged with a plain one
  const std::string shard = "cd '" + t.path.string() +
                            "' && " RECOIL_MPIEXEC " -np 2 --oversubscribe --allow-run-as-root " RECOIL_BINARY " " +
                            kGrid + " --shard 2/2 -o p2 > p2.out 2> p2.err";
  ASSERT_EQ(std::system(shard.c_str()), 0) << slurp(t.path / "p2.err");
  ASSERT_EQ(recoil(t, kGrid + " --shard 1/2 -o p1").code, 0);
  ASSERT_EQ(recoil(t, "merge p1 p2 -o merged -q").code, 0);
  expect_same_sweep(t.path / "j1", t.path / "merged");
}
#endif

}  // namespace
