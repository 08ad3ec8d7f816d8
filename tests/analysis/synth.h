// Synthetic measurements for the analysis tests: a "truth" configuration simulated with a
// tighter tolerance than the fit uses, sampled like a high-speed camera, plus seeded noise.
#pragma once
#include <random>
#include <string>
#include <vector>

#include "analysis/observe.h"
#include "config/loader.h"
#include "config/measurement.h"
#include "sim/simulator.h"

namespace recoil::testdata {

struct SynthSpec {
  std::vector<std::string> truth_sets;  ///< --set overrides making the truth
  std::vector<std::string> file_sets;   ///< "# set:" lines of the file (also applied to the truth)
  std::vector<std::string> channels{"phi", "x_r", "y_r", "s"};
  std::vector<double> sigma{2e-4, 1e-5, 1e-5, 2e-5};  ///< per channel (SI)
  double t_end = 0.04;                                ///< last sample (s)
  double dt = 5e-5;                                   ///< 20 kHz
  double lag = 0.0;  ///< sensor lag: the file's clock reads t + lag when the truth is at t (s)
  unsigned seed = 1;
};

inline config::Measurement synthesize(const SynthSpec& s) {
  auto sets = s.truth_sets;
  sets.insert(sets.end(), s.file_sets.begin(), s.file_sets.end());
  sets.push_back("solver.rtol=1e-12");
  sets.push_back("solver.atol=1e-12");
  const config::Config truth = config::load_default(sets);
  config::Measurement m;
  m.name = "synth-" + std::to_string(s.seed) + ".csv";
  m.sets = s.file_sets;
  m.channels = s.channels;
  const auto n = static_cast<size_t>(std::llround(s.t_end / s.dt)) + 1;
  for (size_t i = 0; i < n; ++i) m.t.push_back(static_cast<double>(i) * s.dt);
  m.values.assign(m.channels.size(), std::vector<double>(n, 0.0));
  for (size_t c = 0; c < m.channels.size(); ++c) m.sigma[m.channels[c]] = s.sigma[c];
  // The truth's values at the file's times: the file reads t_i when the truth is at t_i - lag.
  const auto obs = analysis::observe(model::Model{truth.params, {}}, m, -s.lag,
                                     {.subdivisions = s.lag != 0.0 ? 8 : 1, .max_offset = std::abs(s.lag)});
  std::mt19937 rng(s.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (size_t c = 0; c < m.channels.size(); ++c)
    for (size_t i = 0; i < n; ++i) m.values[c][i] = obs.values[c][i] + s.sigma[c] * noise(rng);
  return m;
}

}  // namespace recoil::testdata
