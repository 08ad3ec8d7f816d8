#include "analysis/observe.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "common/error.h"
#include "common/text.h"
#include "config/loader.h"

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

bool Probe::on_grid() const { return row->needs == model::Needs::Accelerometer || !(sensor == config::SensorSpec{}); }

std::vector<Probe> probes(const config::Measurement& d) {
  std::vector<Probe> out;
  for (const auto& c : d.channels) {
    Probe pr = probe(c);
    pr.point = d.point(c);
    pr.sensor = d.sensor(c);
    out.push_back(std::move(pr));
  }
  return out;
}

Probe probe(std::string_view channel) {
  const auto ref = model::find_channel(channel);
  if (!ref) throw InputError("unknown channel '" + text::echo(channel) + "' (channels: " + model::channel_list() + ")");
  Probe pr;
  pr.name = std::string(channel);
  pr.row = ref->row;
  return pr;
}

model::Kinematics kinematics(const sim::State& x) {
  model::Kinematics k;
  k.q = {x[0], x[1], x[2], x[3]};
  k.qd = {x[4], x[5], x[6], x[7]};
  return k;
}

model::Kinematics kinematics(const sim::Result& r, size_t j) {
  model::Kinematics k = kinematics(r.samples[j].x);
  if (j < r.accelerations.size()) {
    const auto& a = r.accelerations[j];
    k.qdd = {a[0], a[1], a[2], a[3]};
  }
  return k;
}

double channel_value(const model::Params& p, const model::Kinematics& k, const Probe& probe) {
  return probe.row->get(p, k, probe.point);
}

std::vector<double> grid_series(const model::Params& p, const sim::Result& r, double h, const Probe& probe) {
  std::vector<double> y(r.samples.size());
  for (size_t j = 0; j < y.size(); ++j) y[j] = channel_value(p, kinematics(r, j), probe);
  if (probe.sensor.lowpass > 0.0) lowpass_filter(y, h, probe.sensor.lowpass, probe.sensor.order);
  return y;
}

double read_series(const std::vector<double>& y, double h, double t, double offset, const config::SensorSpec& s) {
  if (s.rate > 0.0) t = std::floor(t * s.rate + 1e-9) / s.rate;
  return interpolate(y, h, t + offset - s.delay);
}

void lag_filter(std::vector<double>& y, double h, double tau) {
  if (tau <= 0.0 || y.empty()) return;
  const double a = std::exp(-h / tau), c = tau / h * (1.0 - a);
  double x_prev = y[0], out = y[0];
  for (size_t j = 1; j < y.size(); ++j) {
    const double x = y[j];
    out = a * out + x - a * x_prev - c * (x - x_prev);
    x_prev = x;
    y[j] = out;
  }
}

void lowpass_filter(std::vector<double>& y, double h, double cutoff, int order) {
  if (cutoff <= 0.0 || y.empty()) return;
  if (order <= 1) return lag_filter(y, h, 1.0 / (2.0 * std::numbers::pi * cutoff));
  // Analog Butterworth prototype at the prewarped cutoff W: conjugate pole pairs
  // s^2 + 2 sin(theta_k) W s + W^2 and, for odd n, s + W; each section by the bilinear
  // transform s = c (1 - z^-1) / (1 + z^-1), c = 2 / h, with unit DC gain.
  const double c = 2.0 / h, W = c * std::tan(std::numbers::pi * cutoff * h);
  auto section = [&](double b0, double b1, double b2, double a0, double a1, double a2) {
    double x1 = y[0], x2 = y[0], y1 = y[0], y2 = y[0];  // settled at the first value
    for (auto& v : y) {
      const double x = v;
      const double out = (b0 * x + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2) / a0;
      x2 = x1, x1 = x, y2 = y1, y1 = out;
      v = out;
    }
  };
  for (int k = 0; k < order / 2; ++k) {
    const double theta = std::numbers::pi * (2.0 * k + 1.0) / (2.0 * order);
    const double a1s = 2.0 * std::sin(theta) * W, a0s = W * W;
    section(a0s, 2 * a0s, a0s, c * c + a1s * c + a0s, 2 * a0s - 2 * c * c, c * c - a1s * c + a0s);
  }
  if (order % 2 == 1) section(W, W, 0.0, c + W, W - c, 0.0);
}

double interpolate(const std::vector<double>& y, double h, double t) {
  if (y.empty()) return 0.0;
  if (t <= 0.0) return y.front();
  const double u = t / h;
  auto k = static_cast<size_t>(std::floor(u));
  double f = u - static_cast<double>(k);
  if (f > 1.0 - 1e-9) ++k, f = 0.0;
  if (k + 1 >= y.size()) return y.back();
  if (f < 1e-9) return y[k];
  const double p0 = k > 0 ? y[k - 1] : y[k], p1 = y[k], p2 = y[k + 1];
  const double p3 = k + 2 < y.size() ? y[k + 2] : y[k + 1];
  return p1 + 0.5 * f * (p2 - p0 + f * (2 * p0 - 5 * p1 + 4 * p2 - p3 + f * (3 * (p1 - p2) + p3 - p0)));
}

ObservationGrid observation_grid(const config::Measurement& d, double offset_bound, const ObserveOptions& oo) {
  const DataGrid g = data_grid(d.t);
  const bool exact = g.on_grid && oo.subdivisions <= 1 && oo.max_offset == 0.0;
  ObservationGrid out;
  out.dt_out = exact ? g.step : std::min(g.step / std::max(1, oo.subdivisions), kMaxInterpolatedStep);
  const double t_last = d.t.empty() ? 0.0 : d.t.back();
  out.t_end = t_last + std::max(std::abs(offset_bound), oo.max_offset) + 2.0 * out.dt_out;
  return out;
}

void check_observation_size(const RunLimits& limits, const config::Measurement& d, const ObserveOptions& oo) {
  const ObservationGrid g = observation_grid(d, oo.max_offset, oo);
  config::check_grid_size(limits, d.name + ": the model's grid for its samples", g.t_end, g.dt_out);
}

int shots_spanned(const model::Params& p, const config::Measurement& d) {
  const double t_last = d.t.empty() ? 0.0 : d.t.back();
  return t_last < 0.0 ? 1 : static_cast<int>(std::floor(t_last / p.interval)) + 1;
}

namespace {

Observation observe_probes(const model::Model& m, const config::Measurement& d, const std::vector<Probe>& pr,
                           double offset, const ObserveOptions& oo, sim::Options o) {
  const ObservationGrid grid = observation_grid(d, offset, oo);
  o.dt_out = grid.dt_out;
  o.t_end = grid.t_end;
  o.ledger_points = false;  // nothing reads an observation's ledger: its memory stays that of the grid
  const double t_last = d.t.empty() ? 0.0 : d.t.back();

  // Shot k fires at k * interval on the data's clock: a record longer than the configured
  // series is taken to show the series continuing.
  model::Model run = m;
  const double t_model_end = t_last + std::max(std::abs(offset), oo.max_offset);
  if (run.params.shots * run.params.interval < t_model_end)
    run.params.shots = static_cast<int>(std::floor(t_model_end / run.params.interval)) + 1;  // the offset's reach too

  for (const auto& p : pr) o.accelerations = o.accelerations || p.row->needs == model::Needs::Accelerometer;

  // A fit's evaluation: the dense output at the data's times themselves, where no channel needs
  // the grid (ObserveOptions::at_samples).
  const bool at_samples =
      oo.at_samples && std::none_of(pr.begin(), pr.end(), [](const Probe& p) { return p.on_grid(); });
  std::vector<double> at;
  if (at_samples) {
    at.resize(d.t.size());
    for (size_t i = 0; i < at.size(); ++i) at[i] = d.t[i] + offset;
    o.at = &at;
    o.ledger = false;
  }

  Observation obs;
  obs.result = sim::simulate(run, o);
  const auto& samples = obs.result.samples;
  obs.values.assign(d.channels.size(), std::vector<double>(d.t.size()));
  // Channels of one instant from the state at t_i + offset; the others from their grid series.
  for (size_t c = 0; c < pr.size(); ++c) {
    if (!pr[c].on_grid()) continue;
    const std::vector<double> y = grid_series(m.params, obs.result, o.dt_out, pr[c]);
    for (size_t i = 0; i < d.t.size(); ++i) obs.values[c][i] = read_series(y, o.dt_out, d.t[i], offset, pr[c].sensor);
  }
  for (size_t i = 0; i < d.t.size(); ++i) {
    // At the samples, one past the run's end (not asked for by observe's t_end) reads its last state, as on the grid.
    const model::Kinematics k = kinematics(at_samples ? samples[std::min(i, samples.size() - 1)].x
                                                      : state_at(samples, o.dt_out, d.t[i] + offset));
    for (size_t c = 0; c < pr.size(); ++c)
      if (!pr[c].on_grid()) obs.values[c][i] = channel_value(m.params, k, pr[c]);
  }
  return obs;
}

}  // namespace

Observation observe(const model::Model& m, const config::Measurement& d, double offset, const ObserveOptions& oo,
                    sim::Options o) {
  return observe_probes(m, d, probes(d), offset, oo, o);
}

Observation observe(const model::Model& m, const config::Measurement& d, double offset, const ObserveOptions& oo,
                    const std::vector<SensorFault>& faults, sim::Options o) {
  std::vector<Probe> pr = probes(d);
  for (const auto& fault : faults) {
    const auto it = std::find_if(pr.begin(), pr.end(), [&](const Probe& p) { return p.name == fault.channel; });
    if (it == pr.end()) continue;
    it->sensor.delay += std::max(0.0, fault.delay);
    // A lag on a channel without a filter of its own (a declared filter stays as declared).
    if (fault.tau > kMinFaultTau && it->sensor.lowpass == 0.0) {
      it->sensor.lowpass = 1.0 / (2.0 * std::numbers::pi * fault.tau);
      it->sensor.order = 1;
    }
  }
  Observation obs = observe_probes(m, d, pr, offset, oo, o);
  for (const auto& fault : faults) {
    const auto it = std::find_if(pr.begin(), pr.end(), [&](const Probe& p) { return p.name == fault.channel; });
    if (it == pr.end()) continue;
    for (double& v : obs.values[static_cast<size_t>(it - pr.begin())]) v = fault.gain * v + fault.offset;
  }
  return obs;
}

}  // namespace recoil::analysis
