#include "analysis/sweep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>

#include "analysis/parallel.h"
#include "common/error.h"
#include "common/limits.h"
#include "common/text.h"
#include "config/loader.h"
#include "config/schema.h"
#include "sim/simulator.h"

namespace recoil::analysis {
namespace {

model::Model build(const SweepOptions& o, const config::Config& c) {
  return o.build_model ? o.build_model(c) : model::Model{c.params, {}};
}

// Why a run whose simulation ended is still no complete firing cycle: the slide did not return
// to battery after some shot (t_battery undefined), or "".
std::string not_back_in_battery(const results::RunMetrics& m) {
  for (size_t i = 0; i < m.shots.size(); ++i)
    if (!m.shots[i].t_battery)
      return "out of battery: the slide did not return to battery after shot " + std::to_string(i + 1) +
             " within series.interval (t_battery undefined)";
  return "";
}

// One simulated point: its metrics and traces, or the reason it failed (a simulation error, or
// a cycle that never returned to battery).
void run_point(const config::Config& c, const SweepOptions& o, SweepPoint& p) {
  try {
    sim::Options so;
    so.dt_out = o.dt_trace;
    so.ledger_points = false;  // metrics and traces only: a stalled point does not grow with its steps
    const sim::Result r = sim::simulate(build(o, c), so);
    p.metrics = results::compute_metrics(c.params, r);
    if (const std::string why = not_back_in_battery(p.metrics); !why.empty()) {
      p.reason = why;  // metrics of a cycle that never closed: not a result to compare
      return;
    }
    p.t.reserve(r.samples.size());
    p.phi.reserve(r.samples.size());
    p.x_r.reserve(r.samples.size());
    for (const auto& s : r.samples) {
      p.t.push_back(s.t);
      p.phi.push_back(s.x[0]);
      p.x_r.push_back(s.x[1]);
    }
    p.ok = true;
  } catch (const SimulationError& e) {
    p.ok = false;
    p.reason = e.what();
  }
}

const config::Key& key_at(const std::string& path) {
  const config::Key* k = config::find_key_path(path);
  if (!k) throw InputError("unknown key '" + path + "'");
  return *k;
}

}  // namespace

SweepAxis parse_vary(const std::string& text) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos) throw InputError("--vary " + text + ": expected section.key=V1,V2,...");
  SweepAxis a;
  a.key = std::string(text::trim(std::string_view(text).substr(0, eq)));
  // An unknown key is reported by its --set, with the nearest valid key.
  if (const config::Key* k = config::find_key_path(a.key))
    if (const auto why = config::setting_refused(*k, "varied")) throw InputError("--vary " + a.key + ": " + *why);
  const std::string_view list = std::string_view(text).substr(eq + 1);
  for (size_t start = 0;;) {
    const size_t end = list.find(',', start);
    const std::string_view v = text::trim(list.substr(start, end - start));
    if (v.empty()) throw InputError("--vary " + text + ": empty value in the list");
    a.values.emplace_back(v);
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  return a;
}

SweepResult sweep(const std::vector<SweepAxis>& axes, const ConfigMaker& make_config, const SweepOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  SweepResult out;
  if (axes.empty()) throw InputError("sweep: no --vary given");
  size_t total = 1;
  for (const auto& a : axes) {
    for (const auto& k : out.keys)
      if (k == a.key) throw InputError("--vary " + a.key + ": given twice");
    out.keys.push_back(a.key);
    total *= a.values.size();
  }
  if (total > 100000) throw InputError("sweep: " + std::to_string(total) + " points is too many (at most 100000)");

  // Every point's configuration first (each a parse of the configuration with its --set
  // overrides, as costly as a run: in parallel too): a bad value is an input error before any
  // run, and parallel_for rethrows the one of the first bad point, as a serial loop would.
  out.total = total;
  out.first = std::min(o.first, total);
  const size_t last = std::max(out.first, std::min(o.last, total));
  const size_t count = last - out.first;
  std::vector<config::Config> configs(count);
  out.points.resize(count);
  parallel_for(count, thread_count(o.threads), [&](size_t i) {
    std::vector<std::string> sets;
    size_t rest = out.first + i;
    SweepPoint& p = out.points[i];
    p.text.resize(axes.size());
    for (size_t a = axes.size(); a-- > 0;) {
      p.text[a] = axes[a].values[rest % axes[a].values.size()];
      rest /= axes[a].values.size();
    }
    for (size_t a = 0; a < axes.size(); ++a) sets.push_back(axes[a].key + "=" + p.text[a]);
    try {
      configs[i] = make_config(sets);
    } catch (const InputError& e) {
      throw InputError("--vary " + axes.front().key + (axes.size() > 1 ? " ..." : "") + ": " + e.what());
    }
    for (const auto& key : out.keys) {
      const config::Key& k = key_at(key);
      const auto v = k.get(configs[i]);
      if (!v || !std::holds_alternative<double>(*v)) throw InputError("--vary " + key + ": not a numeric key");
      p.values.push_back(std::get<double>(*v));
    }
  });
  out.shots = configs.empty() ? 0 : configs.front().params.shots;
  if (!configs.empty()) {
    double traces = 0, longest = 0;
    for (const auto& c : configs) {
      const double n = config::grid_samples(c.params.shots * c.params.interval, o.dt_trace);
      traces += n;
      longest = std::max(longest, n);
    }
    const double drawn = static_cast<double>(std::min(o.drawn_traces, count));
    config::check_memory(configs.front().run_limits,
                         "sweep: " + std::to_string(count) + " points keeping " + text::shortest(traces) +
                             " trace samples (series.shots x series.interval / " + text::shortest(o.dt_trace) +
                             " s each; --shard splits them)",
                         sweep_memory(static_cast<double>(count), traces, longest, drawn));
  }

  out.threads = thread_count(o.threads);
  std::mutex m;
  size_t done = 0;
  parallel_for(count, out.threads, [&](size_t i) {
    run_point(configs[i], o, out.points[i]);
    if (o.progress) {
      std::lock_guard<std::mutex> lock(m);
      o.progress(++done, count);
    }
  });
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

double sweep_memory(double points, double trace_samples, double longest, double drawn) {
  namespace mm = memory_model;
  return mm::kBaseline + points * mm::kSweepPoint + trace_samples * mm::kTraceSample +
         drawn * longest * mm::kDrawnSample;
}

const std::vector<std::string>& sensitivity_metrics() {
  static const std::vector<std::string> m{"phi_max", "x_r_max", "F_h_max", "t_battery", "drift"};
  return m;
}

std::optional<double> study_metric(const results::RunMetrics& m, const std::string& name) {
  if (name == "drift") return m.drift;
  return results::metric_value(m.run, name);
}

SensitivityResult sensitivities(const config::Config& c, const SweepOptions& o, double rel_step) {
  const auto wall0 = std::chrono::steady_clock::now();
  SensitivityResult out;
  out.metrics = sensitivity_metrics();
  out.rel_step = rel_step;
  out.shots = c.params.shots;

  // The parameters: real numbers that are not settings (not series, solver, study, ...).
  std::vector<const config::Key*> keys;
  for (const auto& k : config::schema())
    if (k.kind == config::Kind::Number && k.role != config::Role::Setting &&
        k.get(c))  // an effect that is off has no value to perturb
      keys.push_back(&k);

  // Runs: the nominal one, then (low, high) per parameter; each writes its own slot.
  struct Run {
    std::optional<results::RunMetrics> metrics;
    std::string failure;
  };
  std::vector<Run> runs(1 + 2 * keys.size());
  std::vector<std::string> skip(keys.size());
  parallel_for(runs.size(), thread_count(o.threads), [&](size_t i) {
    config::Config ci = c;
    if (i > 0) {
      const config::Key& k = *keys[(i - 1) / 2];
      const double v0 = std::get<double>(*k.get(c));
      const double v = v0 * (i % 2 == 1 ? 1.0 - rel_step : 1.0 + rel_step);
      if (v0 == 0.0) return;
      k.set(ci, config::Value{v});
      if (!k.rule.admits(v)) {
        runs[i].failure = k.path() + " = " + text::shortest(v) + " " + k.rule.text();
        return;
      }
      for (const auto& rule : config::cross_rules())
        if (auto why = rule.check(ci)) {
          runs[i].failure = rule.key + ": " + *why;
          return;
        }
    }
    try {
      sim::Options so;
      so.dt_out = 0.0;  // metrics only
      so.ledger_points = false;
      runs[i].metrics = results::compute_metrics(ci.params, sim::simulate(build(o, ci), so));
    } catch (const SimulationError& e) {
      runs[i].failure = e.what();
    }
  });

  // A nominal run that fails leaves every sensitivity undefined; the study is still written.
  out.failure = runs[0].failure;
  for (const auto& name : out.metrics)
    out.nominal.push_back(runs[0].metrics ? study_metric(*runs[0].metrics, name) : std::nullopt);
  const double dlog = std::log(1.0 + rel_step) - std::log(1.0 - rel_step);
  for (size_t j = 0; j < keys.size(); ++j) {
    SensitivityRow row;
    row.key = keys[j]->path();
    row.value = std::get<double>(*keys[j]->get(c));
    const Run& lo = runs[1 + 2 * j];
    const Run& hi = runs[2 + 2 * j];
    if (!out.failure.empty())
      row.note = "the nominal run failed: " + out.failure;
    else if (row.value == 0.0)
      row.note = "nominal value is 0: no relative change";
    else if (!lo.failure.empty())
      row.note = "low setting: " + lo.failure;
    else if (!hi.failure.empty())
      row.note = "high setting: " + hi.failure;
    for (size_t q = 0; q < out.metrics.size(); ++q) {
      std::optional<double> ml, mh;
      if (lo.metrics) ml = study_metric(*lo.metrics, out.metrics[q]);
      if (hi.metrics) mh = study_metric(*hi.metrics, out.metrics[q]);
      row.low.push_back(ml);
      row.high.push_back(mh);
      const auto m0 = out.nominal[q];
      if (ml && mh && m0 && *m0 != 0.0)
        row.s.push_back((*mh - *ml) / (*m0 * dlog));
      else
        row.s.push_back(std::nullopt);
    }
    out.rows.push_back(std::move(row));
  }
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

}  // namespace recoil::analysis
