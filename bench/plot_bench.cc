// The sweep overlay at 10, 100 and 1000 points (the goal: an overlay of 1000 sweep
// points stays readable): drawing it into a 1440 x 1000 PNG surface and into a PDF, with the file sizes as
// counters (png_bytes, pdf_bytes). Traces as `recoil sweep` stores them for one 250 ms shot of
// the embedded P-64 (5000 samples at 50 us), x_r and phi from a damped oscillation whose
// amplitude and period change with the swept spring rate.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include "render/plot/writers.h"
#include "report/sweep_figures.h"

namespace {

using namespace recoil;

analysis::SweepResult spring_sweep(size_t n) {
  analysis::SweepResult r;
  r.keys = {"spring.k"};
  r.shots = 1;
  for (size_t i = 0; i < n; ++i) {
    analysis::SweepPoint p;
    const double k = 500.0 + 1500.0 * static_cast<double>(i) / static_cast<double>(std::max<size_t>(n - 1, 1));
    p.values = {k};
    p.text = {std::to_string(k)};
    p.ok = true;
    const double tb = 0.02 * std::sqrt(2000.0 / k);
    p.metrics.run.t_battery = tb;
    for (size_t j = 0; j < 5000; ++j) {
      const double t = 5e-5 * static_cast<double>(j);
      const double decay = std::exp(-t / 0.05);
      p.t.push_back(t);
      p.x_r.push_back(0.02 * decay * std::sin(std::numbers::pi * t / tb));
      p.phi.push_back(0.1 * decay * std::sin(std::numbers::pi * t / tb + 0.3));
    }
    r.points.push_back(std::move(p));
  }
  return r;
}

std::string temp_path(const char* ext) {
  return (std::filesystem::temp_directory_path() / ("recoil_plot_bench_" + std::to_string(::getpid()) + ext)).string();
}

void BM_SweepOverlayPng(benchmark::State& state) {
  const auto r = spring_sweep(static_cast<size_t>(state.range(0)));
  const plot::Figure fig = report::sweep_overlay_figure(r);
  const std::string path = temp_path(".png");
  for (auto _ : state) plot::write_png(fig, path, 1440, 1000, 2.0);
  state.counters["png_bytes"] = static_cast<double>(std::filesystem::file_size(path));
  std::filesystem::remove(path);
}
BENCHMARK(BM_SweepOverlayPng)->Arg(10)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_SweepOverlayPdf(benchmark::State& state) {
  const auto r = spring_sweep(static_cast<size_t>(state.range(0)));
  const plot::Figure fig = report::sweep_overlay_figure(r);
  const std::string path = temp_path(".pdf");
  for (auto _ : state) plot::write_pdf(fig, path, 720, 500);
  state.counters["pdf_bytes"] = static_cast<double>(std::filesystem::file_size(path));
  std::filesystem::remove(path);
}
BENCHMARK(BM_SweepOverlayPdf)->Arg(10)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
