// Monte Carlo throughput (goal: >= 2000 samples/s on 2 cores, one shot each): a design of ten
// inputs (shooter: six hand coefficients; lot: P_max and t_m, correlated;
// spring: k and F_0) on the embedded P-64, run by analysis::mc::run_samples on 1 and 2 threads,
// with the first statistics pass on every row. samples/s is the "items_per_second" counter.
#include <benchmark/benchmark.h>

#include "analysis/montecarlo.h"
#include "config/loader.h"

namespace {

using namespace recoil;
namespace amc = analysis::mc;

amc::Design issue_design(std::uint64_t n) {
  std::vector<amc::Input> in;
  for (const char* d : {"hand.k_hx=lognormal(1000 N/m, 1.3)", "hand.k_hy=lognormal(5000 N/m, 1.3)",
                        "hand.k_hphi=lognormal(20 N m/rad, 1.3)", "hand.b_hx=lognormal(200 N s/m, 1.3)",
                        "hand.b_hy=lognormal(150 N s/m, 1.3)", "hand.b_hphi=lognormal(0.5 N m s/rad, 1.3)",
                        "breech.P_max=normal(8.6 kN, 0.25 kN)", "breech.t_m=normal(0.11 ms, 0.005 ms)",
                        "spring.k=normal(1000 N/m, 40 N/m)", "spring.F_0=normal(40 N, 4 N)"})
    in.push_back(amc::parse_input(d));
  return amc::make_design(in, {amc::parse_correlation("breech.P_max,breech.t_m=0.5")}, amc::Sampler::Lhs, 1, n);
}

void BM_MonteCarloSamples(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const std::uint64_t n = 1024;
  const amc::Design d = issue_design(n);
  const config::Config base = config::load_default();
  std::uint64_t done = 0;
  for (auto _ : state) {
    amc::Accumulator acc(d, base.limits);
    amc::run_samples(d, base, {}, 0, n, threads, [&](std::vector<amc::Row>& rows) {
      for (const auto& r : rows) acc.add(r);
    });
    benchmark::DoNotOptimize(acc);
    done += n;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(done));
}

void BM_MonteCarloStatistics(benchmark::State& state) {
  const std::uint64_t n = 10000;
  const amc::Design d = issue_design(n);
  std::vector<amc::Row> rows;
  for (std::uint64_t i = 0; i < n; ++i) {
    amc::Row r;
    r.index = i;
    r.inputs = amc::sample_values(d, i);
    r.ok = true;
    for (size_t q = 0; q < amc::metric_names().size(); ++q) r.metrics.emplace_back(r.inputs[q % r.inputs.size()] * 1.5);
    rows.push_back(r);
  }
  for (auto _ : state) {
    amc::Accumulator acc(d, {});
    for (const auto& r : rows) acc.add(r);
    for (const auto& r : rows) acc.add_rank(r);
    benchmark::DoNotOptimize(acc.finish());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
}

}  // namespace

BENCHMARK(BM_MonteCarloSamples)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_MonteCarloStatistics)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
