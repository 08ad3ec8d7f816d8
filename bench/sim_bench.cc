// Timings of the simulation core against its goals (README, "Measured figures"):
//   BM_OneShot         one shot, 0.25 s of motion, default Params and tolerance, 1e-5 s grid
//                      (what `recoil simulate` does); goal: under 0.5 ms median
//   BM_OneShotNoGrid   the same without grid samples (integration, events, ledger only)
//   BM_FourShotSeries  the paper's 4-shot series on the 1e-5 s grid; goal: under 2 ms median
//   BM_MassMatrixSolve one accel_free call (mass matrix, force vector, 4x4 SPD solve)
// bench/compare_scipy.py runs this with --benchmark_repetitions and reads the medians.
#include <benchmark/benchmark.h>

#include "model/dynamics.h"
#include "model/params.h"
#include "sim/simulator.h"

namespace {

using recoil::model::Params;
namespace sim = recoil::sim;
namespace model = recoil::model;

void run_series(benchmark::State& state, int shots, double dt_out) {
  Params p;
  p.shots = shots;
  sim::Options o;
  o.dt_out = dt_out;
  long rhs = 0, steps = 0, rejected = 0;
  for (auto _ : state) {
    auto r = sim::simulate(p, o);
    benchmark::DoNotOptimize(r.samples.data());
    benchmark::ClobberMemory();
    rhs = r.stats.rhs_evaluations;
    steps = r.stats.steps;
    rejected = r.stats.rejected;
  }
  state.counters["rhs"] = static_cast<double>(rhs);
  state.counters["steps"] = static_cast<double>(steps);
  state.counters["rejected"] = static_cast<double>(rejected);
}

void BM_OneShot(benchmark::State& state) { run_series(state, 1, 1e-5); }
void BM_OneShotNoGrid(benchmark::State& state) { run_series(state, 1, 0.0); }
void BM_FourShotSeries(benchmark::State& state) { run_series(state, 4, 1e-5); }

void BM_MassMatrixSolve(benchmark::State& state) {
  const Params p;
  // A state in free recoil: slide half-way back, receiver rotating and moving.
  model::Vec4 q{0.02, 0.001, -0.0013, 0.015}, qd{3.0, 0.8, 0.1, 9.0};
  const model::BreechLoad f{1000.0, 120.0};
  const model::Regions r{false, false};
  for (auto _ : state) {
    benchmark::DoNotOptimize(q);
    benchmark::DoNotOptimize(qd);
    model::Vec4 a = model::accel_free(p, q, qd, f, r);
    benchmark::DoNotOptimize(a);
  }
}

}  // namespace

BENCHMARK(BM_OneShot)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OneShotNoGrid)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FourShotSeries)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MassMatrixSolve)->Unit(benchmark::kNanosecond);

BENCHMARK_MAIN();
