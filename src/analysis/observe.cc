#include "analysis/observe.h"

#include "analysis/sensor_chain.h"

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

bool Probe::chained() const { return row->needs == model::Needs::Accelerometer || !(sensor == config::SensorSpec{}); }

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

std::vector<double> read_times(const std::vector<double>& t, double offset, const config::SensorSpec& s) {
  std::vector<double> out(t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    const double held = s.rate > 0.0 ? std::floor(t[i] * s.rate + 1e-9) / s.rate : t[i];
    out[i] = held + offset - s.delay;
  }
  return out;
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

int shots_until(const model::Params& p, double t) {
  return t < 0.0 ? 1 : static_cast<int>(std::floor(t / p.interval)) + 1;
}

void continue_series(model::Params& p, double t_end) {
  if (p.shots * p.interval < t_end) p.shots = shots_until(p, t_end);
}

int shots_spanned(const model::Params& p, const config::Measurement& d) {
  return shots_until(p, d.t.empty() ? 0.0 : d.t.back());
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
  continue_series(run.params, t_last + std::max(std::abs(offset), oo.max_offset));  // the offset's reach too

  // The chained channels at their read times, and with a trace every channel on the grid.
  std::vector<Reading> readings;
  std::vector<size_t> chained;
  for (size_t c = 0; c < pr.size(); ++c)
    if (pr[c].chained()) {
      readings.push_back({pr[c], read_times(d.t, offset, pr[c].sensor), sensor_filter(pr[c].sensor), {}});
      chained.push_back(c);
    }
  std::vector<double> trace_t;
  if (oo.trace) {
    for (size_t j = 0; static_cast<double>(j) * o.dt_out <= o.t_end; ++j)
      trace_t.push_back(static_cast<double>(j) * o.dt_out);
    for (const auto& p : pr) {
      std::vector<double> times = trace_t;
      for (double& t : times) t -= p.sensor.delay;
      readings.push_back({p, std::move(times), sensor_filter(p.sensor), {}});
    }
  }
  SensorChain chain(m.params, std::move(readings));
  o.observer = &chain;

  // A fit's evaluation: the dense output at the data's times themselves (ObserveOptions::at_samples).
  std::vector<double> at;
  if (oo.at_samples) {
    at.resize(d.t.size());
    for (size_t i = 0; i < at.size(); ++i) at[i] = d.t[i] + offset;
    o.at = &at;
    o.ledger = false;
  }

  Observation obs;
  obs.result = sim::simulate(run, o);
  const auto& samples = obs.result.samples;
  obs.values.assign(d.channels.size(), std::vector<double>(d.t.size()));
  const auto& read = chain.values();
  for (size_t k = 0; k < chained.size(); ++k) obs.values[chained[k]] = read[k];
  if (oo.trace) {
    obs.trace_t = std::move(trace_t);
    obs.trace.assign(read.begin() + static_cast<std::ptrdiff_t>(chained.size()), read.end());
  }
  // Channels of one instant from the state at t_i + offset.
  for (size_t i = 0; i < d.t.size(); ++i) {
    // At the samples, one past the run's end (not asked for by observe's t_end) reads its last state, as on the grid.
    const model::Kinematics k = kinematics(oo.at_samples ? samples[std::min(i, samples.size() - 1)].x
                                                         : state_at(samples, o.dt_out, d.t[i] + offset));
    for (size_t c = 0; c < pr.size(); ++c)
      if (!pr[c].chained()) obs.values[c][i] = channel_value(m.params, k, pr[c]);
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
