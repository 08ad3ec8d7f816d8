// recoil montecarlo and recoil merge through the command line: the files, byte-identical
// results across -j 1, -j 2, shards + merge and mpirun -np 2, and input errors.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/app/cli_support.h"

namespace {

namespace fs = std::filesystem;
using cli::slurp;

const std::string kDesign =
    "--samples 240 --seed 7 --sampler lhs --dist 'hand.k_hphi=normal(20 N m/rad, 3 N m/rad)' "
    "--dist 'breech.P_max=normal(8.6 kN, 0.3 kN)' --dist 'breech.t_m=lognormal(0.11 ms, 1.08)' "
    "--dist 'spring.k=triangular(900 N/m, 1000 N/m, 1150 N/m)' --corr breech.P_max,breech.t_m=0.5 "
    "--set limits.phi_max=6.5deg --set limits.F_h_max=480 -q";

cli::Output recoil(const cli::TempDir& t, const std::string& args) { return cli::run(args, t.path); }

void expect_same_files(const fs::path& a, const fs::path& b) {
  for (const char* f : {"samples.csv", "montecarlo.json"}) {
    ASSERT_TRUE(fs::exists(a / f)) << a / f;
    ASSERT_TRUE(fs::exists(b / f)) << b / f;
    EXPECT_TRUE(slurp(a / f) == slurp(b / f)) << f << " differs between " << a << " and " << b;
  }
}

// A lot of ammunition under breech.model = "ballistics": the charge mass and the powder's burn
// rate spread, and with them the muzzle velocity and the peak pressure, which rank-correlate
// with the charge (more powder, faster and higher); the probability of exceeding the
// cartridge's maximum pressure is a limit's failure probability with its interval.
TEST(MonteCarloCli, ChargeAndPowderLotSpreadGiveVelocityAndPressureSpreadAndTheOverpressureProbability) {
  cli::TempDir t;
  const auto r =
      recoil(t, "montecarlo " RECOIL_SOURCE_DIR
                "/reports/p64-ballistics.toml --samples 40 --seed 3 --sampler lhs "
                "--dist 'ballistics.omega=normal(0.25 g, 0.01 g)' "
                "--dist 'ballistics.u_1=normal(2.3306e-8, 0.05e-8)' --set limits.p_b_max=133MPa -q -j 2 -o mc");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(t.path / "mc/montecarlo.json"));
  const auto& v = j["metrics"]["v_muzzle"];
  EXPECT_EQ(v["n"], 40);
  EXPECT_GT(v["sd"].get<double>(), 1.0);  // m/s: a 4 % charge spread moves it by several m/s
  EXPECT_GT(j["rank_correlation"]["v_muzzle"]["ballistics.omega"].get<double>(), 0.7);
  EXPECT_GT(j["rank_correlation"]["p_b_max"]["ballistics.omega"].get<double>(), 0.5);
  bool found = false;
  for (const auto& l : j["limits"])
    if (l["metric"] == "p_b_max") {
      found = true;
      const double p = l["p"];
      EXPECT_GT(p, 0.0);  // 133 MPa sits inside the spread of the peak (about 126 +- 4 MPa)
      EXPECT_LT(p, 0.6);
      EXPECT_LE(l["wilson95"][0].get<double>(), p);
      EXPECT_GE(l["wilson95"][1].get<double>(), p);
    }
  EXPECT_TRUE(found);
}

// A locked breech's tolerances (reports/g17-class.toml): the spring's rate and preload, the
// locked travel d_free and the cam friction. The unlock time follows the locked travel (the group
// moves at about 6 m/s there, so 0.3 mm is about 50 us), and its limit has a failure probability.
TEST(MonteCarloCli, SpringAndLockedTravelTolerancesOfALockedBreechSpreadTheUnlockTime) {
  cli::TempDir t;
  const auto r = recoil(t, "montecarlo " RECOIL_SOURCE_DIR
                           "/reports/g17-class.toml --samples 48 --seed 5 --sampler lhs "
                           "--dist 'spring.k=normal(1100 N/m, 55 N/m)' --dist 'spring.F_0=normal(40 N, 4 N)' "
                           "--dist 'barrel.d_free=uniform(2.7 mm, 3.3 mm)' --dist 'barrel.b_cam=uniform(50, 150)' "
                           "--set limits.t_barrel_unlock=0.65ms -q -j 2 -o mc");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(t.path / "mc/montecarlo.json"));
  EXPECT_EQ(j["counts"]["samples"], 48);
  EXPECT_EQ(j["counts"]["failed"], 0);
  const auto& unlock = j["metrics"]["t_barrel_unlock"];
  EXPECT_EQ(unlock["n"], 48);
  EXPECT_GT(unlock["max"].get<double>() - unlock["min"].get<double>(), 60e-6);
  EXPECT_GT(j["rank_correlation"]["t_barrel_unlock"]["barrel.d_free"].get<double>(), 0.9);
  EXPECT_EQ(j["metrics"]["lock_load"]["n"], 48);
  bool found = false;
  for (const auto& l : j["limits"])
    if (l["metric"] == "t_barrel_unlock") {
      found = true;
      const double p = l["p"];
      EXPECT_GT(p, 0.1);  // 0.65 ms sits inside the spread (0.58-0.68 ms)
      EXPECT_LT(p, 0.9);
    }
  EXPECT_TRUE(found);
}

TEST(MonteCarloCli, WritesSamplesStatisticsAndTheReport) {
  cli::TempDir t;
  const auto r = recoil(t, "montecarlo " + kDesign + " -j 2 -o one");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f :
       {"samples.csv", "montecarlo.json", "run.json", "index.html", "report.pdf", "plots/mc_histograms.png",
        "plots/mc_cdfs.png", "plots/mc_rank_correlation.png", "plots/mc_scatter.png"})
    EXPECT_TRUE(fs::exists(t.path / "one" / f)) << f;
  const auto j = nlohmann::json::parse(slurp(t.path / "one/montecarlo.json"));
  EXPECT_EQ(j["counts"]["samples"], 240);
  const auto& p95 = j["metrics"]["phi_max"]["percentiles"]["P95"];
  EXPECT_LE(p95["ci95"][0].get<double>(), p95["value"].get<double>());
  EXPECT_GE(p95["ci95"][1].get<double>(), p95["value"].get<double>());
  EXPECT_EQ(j["limits"].size(), 2u);
  const double p = j["limits"][0]["p"], lo = j["limits"][0]["wilson95"][0], hi = j["limits"][0]["wilson95"][1];
  EXPECT_LE(lo, p);
  EXPECT_GE(hi, p);
  // the peak breech force drives the climb more than the hand's angular stiffness's sign would say: positive
  EXPECT_GT(j["rank_correlation"]["phi_max"]["breech.P_max"].get<double>(), 0.3);
  // sampled inputs stay inside their rules and the header lists inputs then metrics
  const std::string csv = slurp(t.path / "one/samples.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "index,hand.k_hphi,breech.P_max,breech.t_m,spring.k,phi_max,t_phi_max,x_r_max,s_peak,v_backstop,"
            "t_battery,F_h_max,F_v_max,M_h_max,x_r_exit,phi_exit,v_muzzle,p_b_max,t_barrel_unlock,v_barrel_stop,"
            "lock_load,drift,status,reason");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 241);
}

TEST(MonteCarloCli, GivesByteIdenticalFilesForOneThreadTwoThreadsAndShardsMerged) {
  cli::TempDir t;
  ASSERT_EQ(recoil(t, "montecarlo " + kDesign + " -j 1 -o j1").code, 0);
  ASSERT_EQ(recoil(t, "montecarlo " + kDesign + " -j 2 -o j2").code, 0);
  // three shards of 240 (80 each), merged in another order than written
  for (int i = 1; i <= 3; ++i) {
    const auto r =
        recoil(t, "montecarlo " + kDesign + " -j 1 --shard " + std::to_string(i) + "/3 -o s" + std::to_string(i));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::exists(t.path / ("s" + std::to_string(i)) / "shard.json"));
    EXPECT_FALSE(fs::exists(t.path / ("s" + std::to_string(i)) / "montecarlo.json"));
  }
  const auto m = recoil(t, "merge s3 s1 s2 -o merged -q");
  ASSERT_EQ(m.code, 0) << m.err;
  expect_same_files(t.path / "j1", t.path / "j2");
  expect_same_files(t.path / "j1", t.path / "merged");
}

#ifndef RECOIL_MPIEXEC
// Without MPI the tests below say so (a skip with its reason) instead of vanishing.
TEST(MonteCarloCli, GivesByteIdenticalFilesUnderMpirunWithTwoRanks) {
  GTEST_SKIP() << "no mpiexec was found when the build was configured (Debian: openmpi-bin, libopenmpi-dev)";
}
#else
TEST(MonteCarloCli, GivesByteIdenticalFilesUnderMpirunWithTwoRanks) {
  cli::TempDir t;
  ASSERT_EQ(recoil(t, "montecarlo " + kDesign + " -j 1 -o j1").code, 0);
  const std::string cmd = "cd '" + t.path.string() +
                          "' && " RECOIL_MPIEXEC " -np 2 --oversubscribe --allow-run-as-root " RECOIL_BINARY
                          " montecarlo " +
                          kDesign + " -j 1 -o mpi > mpi.out 2> mpi.err";
  const int rc = std::system(cmd.c_str());
  ASSERT_EQ(rc, 0) << slurp(t.path / "mpi.err");
  const auto run = nlohmann::json::parse(slurp(t.path / "mpi/run.json"));
  EXPECT_EQ(run["mpi_ranks"], 2);
  expect_same_files(t.path / "j1", t.path / "mpi");
}
#endif

TEST(MonteCarloCli, MergeRefusesShardsOfAnotherStudyOrAMissingShard) {
  cli::TempDir t;
  ASSERT_EQ(recoil(t, "montecarlo " + kDesign + " --shard 1/2 -o a1").code, 0);
  std::string other = kDesign;
  other.replace(other.find("--seed 7"), 8, "--seed 8");
  ASSERT_EQ(recoil(t, "montecarlo " + other + " --shard 2/2 -o b2").code, 0);
  auto r = recoil(t, "merge a1 b2 -o m");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("another study"), std::string::npos) << r.err;
  r = recoil(t, "merge a1 -o m");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("missing shard(s) 2"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t.path / "m"));
}

TEST(MonteCarloCli, BadDistributionsAndShardsAreInputErrors) {
  cli::TempDir t;
  auto r = recoil(t, "montecarlo --samples 10 --dist 'spring.kk=normal(1000, 40)'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("did you mean 'spring.k'"), std::string::npos) << r.err;
  r = recoil(t, "montecarlo --samples 10 --dist 'spring.k=normal(1000 mm, 40 N/m)'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("mean"), std::string::npos) << r.err;
  r = recoil(t, "montecarlo --samples 10 --dist 'spring.k=normal(1000, 40)' --shard 3/2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--shard 3/2"), std::string::npos) << r.err;
  r = recoil(t, "montecarlo --samples 10");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no distribution"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t.path / "montecarlo"));
}

TEST(MonteCarloCli, ReadsTheDesignFromTheMonteCarloSectionWithFileAndLineInErrors) {
  cli::TempDir t;
  t.write(
      "study.toml",
      "[montecarlo]\nsamples = 30\nsampler = \"sobol\"\n"
      "dist = \"\"\"\nspring.k = normal(1000 N/m, 40 N/m)  # spring lot\nbreech.P_max = uniform(8 kN, 9 kN)\n\"\"\"\n");
  auto r = recoil(t, "montecarlo study.toml -q -o out");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(t.path / "out/montecarlo.json"));
  EXPECT_EQ(j["study"]["sampler"], "sobol");
  EXPECT_EQ(j["inputs"].size(), 2u);
  EXPECT_EQ(j["counts"]["samples"], 30);
  t.write("bad.toml", "[montecarlo]\ndist = \"spring.k = normal(1000 N/m, 0 N/m)\"\n");
  r = recoil(t, "montecarlo bad.toml -q -o out2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("bad.toml:2: montecarlo.dist:"), std::string::npos) << r.err;
}

}  // namespace
