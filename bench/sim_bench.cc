// Timings of the simulation core against its goals (README, "Measured figures"):
//   BM_OneShot         one shot, 0.25 s of motion, default Params and tolerance, 1e-5 s grid
//                      (what `recoil simulate` does); goal: under 0.5 ms median
//   BM_OneShotNoGrid   the same without grid samples (integration, events, ledger only)
//   BM_FourShotSeries  the paper's 4-shot series on the 1e-5 s grid; goal: under 2 ms median
//   BM_MassMatrixSolve one accel_free call (mass matrix, force vector, 4x4 SPD solve)
//   BM_DiagnosisRun    one simulation as the diagnosis runs it for two 0.5 s records at 20 kHz:
//                      2 shots (0.5 s), grid 1.25e-5 s (a quarter of the sampling step); a
//                      diagnosis of that case runs about 4000 of them
//   BM_SweepShots/N    the simulations of `recoil sweep`'s 1000-point grid (40 spring rates x 25
//                      peak breech forces, one shot each on its 5e-5 s trace grid) on N threads;
//                      items_per_second = shots/s (wall). Without the configuration parsing, the
//                      metrics and the report the whole command adds; goal: 2000 shots/s on 2 cores
//   BM_ObserveAccelerometer/F  one observe() as a fit evaluates it (ObserveOptions::at_samples,
//                      4 subdivisions, +-50 us offset bound) of a 0.3 s record of a receiver
//                      accelerometer (u and v) at 50 kHz, 15001 samples; F = 1: acc.g.u behind a
//                      declared 5 kHz Butterworth low-pass of order 2
//   BM_OneShotBallistics  BM_OneShot with breech.model = "ballistics" (the 9x18 load's gas
//                      integrated with the slide); goal: at most 1.5 x BM_OneShot
//   BM_FixedBreech     one fixed-breech interior-ballistics solve (recoil ballistics, rtol 1e-12)
//   BM_OneShotShortRecoil  one shot of reports/g17-class.toml (pistol.action = "short_recoil", 5
//                      coordinates, the barrel's events), 1e-5 s grid; goal: at most 2 x BM_OneShot
//                      (docs/model.md, "Cost": about 2.2 x; the shot takes 1.5 x the blowback's
//                      right-hand sides and adds a coupling force per coupled sample)
//   BM_OneShotShortRecoilNoGrid  the same without grid samples (integration, events, ledger only)
//   BM_OneShotShortRecoilLimit  BM_OneShot's P-64 through the locked-breech integrator in its
//                      blowback limit (massless barrel, no cam): the integrator's own overhead
// The run_params benchmarks report rhs, steps and rejected as run_series's do.
// bench/compare_scipy.py runs this with --benchmark_repetitions and reads the medians.
#include <benchmark/benchmark.h>

#include <atomic>
#include <thread>
#include <vector>

#include "analysis/observe.h"
#include "config/measurement.h"
#include "model/channels.h"
#include "model/dynamics.h"
#include "model/params.h"
#include "sim/ballistics.h"
#include "sim/simulator.h"
#include "tests/g17_class.h"

namespace {

using recoil::model::Params;
namespace sim = recoil::sim;
namespace model = recoil::model;

void run_series(benchmark::State& state, int shots, double dt_out,
                model::BreechModel breech = model::BreechModel::Pulse) {
  Params p;
  p.shots = shots;
  p.breech_model = breech;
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
void BM_DiagnosisRun(benchmark::State& state) { run_series(state, 2, 1.25e-5); }
void BM_OneShotBallistics(benchmark::State& state) { run_series(state, 1, 1e-5, model::BreechModel::Ballistics); }

// reports/g17-class.toml's values (tests/g17_class.h).
Params g17_class() { return test_g17::g17_class(); }

void run_params(benchmark::State& state, const Params& p, double dt_out = 1e-5) {
  sim::Options o;
  o.dt_out = dt_out;
  long steps = 0, rhs = 0, rejected = 0;
  for (auto _ : state) {
    auto r = sim::simulate(p, o);
    benchmark::DoNotOptimize(r.samples.data());
    benchmark::ClobberMemory();
    steps = r.stats.steps;
    rhs = r.stats.rhs_evaluations;
    rejected = r.stats.rejected;
  }
  state.counters["rhs"] = static_cast<double>(rhs);
  state.counters["steps"] = static_cast<double>(steps);
  state.counters["rejected"] = static_cast<double>(rejected);
}

void BM_OneShotShortRecoil(benchmark::State& state) { run_params(state, g17_class()); }
void BM_OneShotShortRecoilNoGrid(benchmark::State& state) { run_params(state, g17_class(), 0.0); }
void BM_OneShotShortRecoilLimit(benchmark::State& state) {
  Params p;
  p.action = model::Action::ShortRecoil;
  p.barrel.m_b = p.barrel.J_b = p.barrel.d_free = p.barrel.d_stop = p.barrel.th_max = 0.0;
  run_params(state, p);
}

void BM_FixedBreech(benchmark::State& state) {
  const model::Ballistics in;
  long steps = 0;
  for (auto _ : state) {
    auto r = sim::solve_fixed_breech(in);
    benchmark::DoNotOptimize(r.v_e);
    steps = r.steps;
  }
  state.counters["steps"] = static_cast<double>(steps);
}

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

void BM_SweepShots(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  std::vector<Params> points;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 25; ++j) {
      Params p;
      p.k = 500.0 + 50.0 * i;
      p.P_max = 8000.0 + 100.0 * j;
      points.push_back(p);
    }
  sim::Options o;
  o.dt_out = 5e-5;  // analysis::SweepOptions::dt_trace
  std::atomic<long> failed{0};
  for (auto _ : state) {
    std::atomic<size_t> next{0};
    auto work = [&] {
      for (size_t i; (i = next++) < points.size();) {
        try {
          auto r = sim::simulate(points[i], o);
          benchmark::DoNotOptimize(r.samples.data());
        } catch (const recoil::SimulationError&) {
          ++failed;  // a point out of battery is a result of the sweep, as in recoil sweep
        }
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (auto& t : pool) t.join();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * points.size()));
  state.counters["failed_points"] = static_cast<double>(failed) / static_cast<double>(state.iterations());
}

void BM_ObserveAccelerometer(benchmark::State& state) {
  const model::Model m{Params{}, {}};
  recoil::config::Measurement d;
  d.name = "bench.csv";
  d.accelerometers["g"] = {model::Body::Receiver, 0.01, -0.05};
  d.channels = {"acc.g.u", "acc.g.v"};
  for (int i = 0; i <= 15000; ++i) d.t.push_back(i / 50000.0);
  d.values.assign(2, std::vector<double>(d.t.size()));
  if (state.range(0) == 1) d.sensors["acc.g.u"] = {.lowpass = 5000.0, .order = 2};
  recoil::analysis::ObserveOptions oo;
  oo.subdivisions = 4;
  oo.max_offset = 50e-6;
  oo.at_samples = true;
  for (auto _ : state) {
    auto obs = recoil::analysis::observe(m, d, 12e-6, oo);
    benchmark::DoNotOptimize(obs.values.data());
    benchmark::ClobberMemory();
  }
}

}  // namespace

BENCHMARK(BM_OneShot)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OneShotNoGrid)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FourShotSeries)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DiagnosisRun)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OneShotBallistics)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FixedBreech)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OneShotShortRecoil)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OneShotShortRecoilNoGrid)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OneShotShortRecoilLimit)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MassMatrixSolve)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_ObserveAccelerometer)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SweepShots)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
