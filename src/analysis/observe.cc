#include "analysis/observe.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace recoil::analysis {
namespace {

// Finest grid step used when values must be interpolated (s): the breech phase lasts
// ~0.4 ms, so it keeps tens of grid points there.
constexpr double kMaxInterpolatedStep = 1e-5;

// Mean step of the data, and whether every t_i lies on the grid i * step from t = 0.
struct DataGrid {
  double step = kMaxInterpolatedStep;
  bool on_grid = false;
};

DataGrid data_grid(const std::vector<double>& t) {
  DataGrid g;
  if (t.size() < 2) return g;
  g.step = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  g.on_grid = std::all_of(t.begin(), t.end(), [&](double ti) {
    const double k = ti / g.step;
    return std::abs(k - std::round(k)) < 1e-6;
  });
  return g;
}

// The state at time tau from grid samples of step h (sample k at k * h).
sim::State state_at(const std::vector<sim::Sample>& s, double h, double tau) {
  if (tau <= 0.0) return s.front().x;
  const double u = tau / h;
  auto k = static_cast<size_t>(std::floor(u));
  double f = u - static_cast<double>(k);
  // On a grid point (to rounding): the simulator's dense output there, exactly.
  if (f > 1.0 - 1e-9) ++k, f = 0.0;
  if (k + 1 >= s.size()) return s.back().x;
  if (f < 1e-9) return s[k].x;

  const sim::State& a = s[k].x;
  const sim::State& b = s[k + 1].x;
  const double h00 = (1 + 2 * f) * (1 - f) * (1 - f), h10 = f * (1 - f) * (1 - f);
  const double h01 = f * f * (3 - 2 * f), h11 = f * f * (f - 1);
  sim::State x{};
  for (int i = 0; i < 4; ++i) {
    // Positions: cubic Hermite with the exact rates as slopes.
    x[i] = h00 * a[i] + h10 * h * a[i + 4] + h01 * b[i] + h11 * h * b[i + 4];
    // Rates: cubic Hermite with central-difference slopes (one-sided at the ends).
    const int j = i + 4;
    const double da = k > 0 ? (b[j] - s[k - 1].x[j]) / 2 : b[j] - a[j];
    const double db = k + 2 < s.size() ? (s[k + 2].x[j] - a[j]) / 2 : b[j] - a[j];
    x[j] = h00 * a[j] + h10 * da + h01 * b[j] + h11 * db;
  }
  return x;
}

}  // namespace

double channel_value(const model::Params& p, const sim::State& x, std::string_view channel) {
  if (channel == "phi") return x[0];
  if (channel == "x_r") return x[1];
  if (channel == "y_r") return x[2];
  if (channel == "s") return x[3];
  const sim::Derived d = sim::derive(p, x);
  if (channel == "x_s") return d.x_s;
  if (channel == "F_h") return d.F_h;
  if (channel == "F_v") return d.F_v;
  if (channel == "M_h") return d.M_h;
  return std::numeric_limits<double>::quiet_NaN();
}

Observation observe(const model::Model& m, const config::Measurement& d, double offset, const ObserveOptions& oo,
                    sim::Options o) {
  const DataGrid g = data_grid(d.t);
  const bool exact = g.on_grid && oo.subdivisions <= 1 && oo.max_offset == 0.0;
  o.dt_out = exact ? g.step : std::min(g.step / std::max(1, oo.subdivisions), kMaxInterpolatedStep);
  const double t_last = d.t.empty() ? 0.0 : d.t.back();
  o.t_end = t_last + std::max(std::abs(offset), oo.max_offset) + 2.0 * o.dt_out;

  // Shot k fires at k * interval on the data's clock: a record longer than the configured
  // series is taken to show the series continuing.
  model::Model run = m;
  const double t_model_end = t_last + std::max(std::abs(offset), oo.max_offset);
  if (run.params.shots * run.params.interval < t_model_end)
    run.params.shots = static_cast<int>(std::floor(t_model_end / run.params.interval)) + 1;

  Observation obs;
  obs.result = sim::simulate(run, o);
  const auto& samples = obs.result.samples;
  obs.values.assign(d.channels.size(), std::vector<double>(d.t.size()));
  for (size_t i = 0; i < d.t.size(); ++i) {
    const sim::State x = state_at(samples, o.dt_out, d.t[i] + offset);
    for (size_t c = 0; c < d.channels.size(); ++c) obs.values[c][i] = channel_value(m.params, x, d.channels[c]);
  }
  return obs;
}

}  // namespace recoil::analysis
