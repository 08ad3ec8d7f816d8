// A fit's observation (ObserveOptions::at_samples: the dense output read at the data's times,
// no grid, no ledger) against the grid path it replaces in fits, and the simulator's
// Options::at and Options::ledger against its grid.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "analysis/observe.h"
#include "config/loader.h"
#include "config/measurement.h"
#include "sim/simulator.h"

using namespace recoil;

namespace {

// phi, x_r, y_r, s at 20 kHz over the first 60 ms (the shot, the slide's cycle, the return).
config::Measurement record() {
  config::Measurement d;
  d.channels = {"phi", "x_r", "y_r", "s"};
  for (int i = 0; i <= 1200; ++i) d.t.push_back(i * 5e-5);
  d.values.assign(d.channels.size(), std::vector<double>(d.t.size()));
  return d;
}

model::Model p64() {
  const auto cfg = config::load_default({});
  return {cfg.params, {}};
}

analysis::ObserveOptions fit_options(bool at_samples) {
  analysis::ObserveOptions oo;
  oo.subdivisions = 4;
  oo.max_offset = 5e-4;
  oo.at_samples = at_samples;
  return oo;
}

}  // namespace

// Read at the data's times from the dense output, the model is the exact reading (the grid
// path at 1/64 of the data step, where its cubic Hermite error is ~4^-4 of the fits' grid) to a
// far smaller part of a rig's noise than the grid path fits used (a quarter of the data step),
// on every channel, at offsets on and between grid points.
TEST(Observe, AtSamplesIsTheExactReadingCloserThanTheGridPathFitsUsed) {
  const auto m = p64();
  const auto d = record();
  const double noise[] = {2e-4, 1e-5, 1e-5, 2e-5};  // synth's default sigma per channel
  for (double offset : {0.0, 7.3e-6, -12.1e-6, 1.25e-5}) {
    const auto fast = analysis::observe(m, d, offset, fit_options(true));
    const auto grid = analysis::observe(m, d, offset, fit_options(false));
    auto fine_options = fit_options(false);
    fine_options.subdivisions = 64;
    const auto fine = analysis::observe(m, d, offset, fine_options);
    ASSERT_EQ(fast.result.samples.size(), d.t.size()) << "one sample per data time, no grid";
    EXPECT_TRUE(fast.result.ledger.size() < 10) << "no energy ledger";
    EXPECT_EQ(fast.result.events.size(), grid.result.events.size()) << "the same run";
    for (size_t c = 0; c < d.channels.size(); ++c) {
      double err_fast = 0.0, err_grid = 0.0;
      for (size_t i = 0; i < d.t.size(); ++i) {
        err_fast = std::max(err_fast, std::abs(fast.values[c][i] - fine.values[c][i]));
        err_grid = std::max(err_grid, std::abs(grid.values[c][i] - fine.values[c][i]));
      }
      EXPECT_LT(err_fast, 1e-3 * noise[c]) << d.channels[c] << " at offset " << offset;
      EXPECT_LE(err_fast, err_grid) << d.channels[c] << " at offset " << offset;
      std::printf("%-4s offset %8.2g us: at samples %.3g, grid %.3g of the noise\n", d.channels[c].c_str(),
                  offset * 1e6, err_fast / noise[c], err_grid / noise[c]);
    }
  }
}

// The fitted time offset moves the reading smoothly: a finite difference of the values in the
// offset is the model's own rate there (phi' and s' from the samples), also across the step
// ends of the dense output and the impacts.
TEST(Observe, AtSamplesValuesChangeWithTheOffsetAsTheModelsRates) {
  const auto m = p64();
  const auto d = record();
  const double o0 = 3.1e-6, h = 2e-9;
  const auto at = analysis::observe(m, d, o0, fit_options(true));
  const auto up = analysis::observe(m, d, o0 + h, fit_options(true));
  const auto down = analysis::observe(m, d, o0 - h, fit_options(true));
  for (const auto& [c, rate] : {std::pair{0, 4}, std::pair{3, 7}}) {
    double scale = 0.0, worst = 0.0;
    for (const auto& s : at.result.samples) scale = std::max(scale, std::abs(s.x[static_cast<size_t>(rate)]));
    for (size_t i = 1; i < d.t.size(); ++i) {
      const auto ci = static_cast<size_t>(c);
      const double fd = (up.values[ci][i] - down.values[ci][i]) / (2 * h);
      worst = std::max(worst, std::abs(fd - at.result.samples[i].x[static_cast<size_t>(rate)]));
    }
    EXPECT_LT(worst, 1e-3 * scale) << d.channels[static_cast<size_t>(c)] << ": rate scale " << scale;
  }
}

// Options::at samples the very dense output the grid does (its times on the grid: the same
// states); times <= 0 read the initial state; without the ledger the run is the same.
TEST(Observe, SimulatorSamplesAtGivenTimesAsOnItsGridAndWithoutTheLedgerTheSameRun) {
  const auto m = p64();
  sim::Options grid;
  grid.dt_out = 1e-5;
  grid.t_end = 0.05;
  const auto g = sim::simulate(m, grid);
  std::vector<double> times{-1e-3, 0.0};
  for (size_t j = 1; j < g.samples.size(); j += 7) times.push_back(g.samples[j].t);
  sim::Options o = grid;
  o.at = &times;
  o.ledger = false;
  const auto a = sim::simulate(m, o);
  ASSERT_EQ(a.samples.size(), times.size());
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(a.samples[0].x[static_cast<size_t>(i)], g.initial[static_cast<size_t>(i)]);
    EXPECT_EQ(a.samples[1].x[static_cast<size_t>(i)], g.initial[static_cast<size_t>(i)]);
  }
  for (size_t k = 2; k < times.size(); ++k) {
    const auto& want = g.samples[1 + 7 * (k - 2)];
    ASSERT_EQ(a.samples[k].t, want.t);
    for (size_t i = 0; i < 8; ++i)
      EXPECT_NEAR(a.samples[k].x[i], want.x[i], 1e-12 * (1.0 + std::abs(want.x[i]))) << "t " << want.t << " x" << i;
  }
  ASSERT_EQ(a.events.size(), g.events.size());
  for (size_t k = 0; k < a.events.size(); ++k) {
    EXPECT_EQ(a.events[k].type, g.events[k].type);
    EXPECT_EQ(a.events[k].t, g.events[k].t) << a.events[k].type;
  }
  EXPECT_LT(a.ledger.size(), g.ledger.size() / 10) << "no ledger point per step";
  EXPECT_EQ(a.stats.rhs_evaluations, g.stats.rhs_evaluations) << "the same steps";
}
