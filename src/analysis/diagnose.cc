#include "analysis/diagnose.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <numeric>
#include <optional>

#include <Eigen/SVD>

#include "analysis/observe.h"
#include "analysis/parallel.h"
#include "common/error.h"
#include "common/text.h"
#include "config/schema.h"
#include "model/breech.h"
#include "model/channels.h"
#include "model/effect_library.h"
#include "results/phases.h"

namespace recoil::analysis {
namespace {

const std::vector<std::string> kCoordinates{"phi", "x_r", "y_r", "s"};

// ---------------------------------------------------------------------------------------
// The phase of the firing cycle an effect sees (docs/interface.md phase names), decided from the
// simulator's own state so that a window force switches exactly at the switching surfaces
// and breakpoints, where the integrator restarts: smooth within every phase.
// ---------------------------------------------------------------------------------------
int phase_index(const model::Params& p, const model::EffectContext& c) {
  if (c.tau < 0.0) return -1;
  if (c.tau < model::breech_end(p)) return 0;  // breech
  if (!c.slide_free) return 5;                 // recovery (locked)
  if (c.regions.backstop) return 2;            // backstop
  if (!c.counter_recoil) return 1;             // free_recoil
  if (c.regions.front) return 4;               // battery
  return 3;                                    // counter_recoil
}

/// A constant generalized force on one coordinate during one phase: the basis of the
/// reconstructed force and of the generic control.
class WindowForce : public model::Effect {
 public:
  WindowForce(int coordinate, int phase, double value) : coordinate_(coordinate), phase_(phase), value_(value) {}
  std::string name() const override {
    return "window:" + kCoordinates[coordinate_] + "@" + results::phase_names()[phase_];
  }
  model::Vec4 force(const model::Params& p, const model::Vec4&, const model::Vec4&,
                    const model::EffectContext& c) const override {
    model::Vec4 f = model::Vec4::Zero();
    if (phase_index(p, c) == phase_) f[coordinate_] = value_;
    return f;
  }

 private:
  int coordinate_, phase_;
  double value_;
};

struct Window {
  int coordinate, phase;
  std::string name() const { return kCoordinates[coordinate] + "@" + results::phase_names()[phase]; }
};

// Windows that can act: a force on s while the slide is locked does nothing.
std::vector<Window> all_windows() {
  std::vector<Window> w;
  for (int c = 0; c < 4; ++c)
    for (int ph = 0; ph < 6; ++ph)
      if (!(c == 3 && ph == 5)) w.push_back({c, ph});
  return w;
}

// Force scale of a window's coordinate (fit variable u = force / scale).
double force_scale(int coordinate) { return coordinate == 0 ? 0.1 : 1.0; }

// ---------------------------------------------------------------------------------------
// Residuals of one experiment in noise units, with the phase of every sample.
// ---------------------------------------------------------------------------------------
struct FileResiduals {
  std::vector<std::vector<double>> r;      // [channel][sample]
  std::vector<std::vector<double>> model;  // [channel][sample] (SI)
  std::vector<int> phase;                  // [sample]: index into phase_names()
  std::vector<results::PhaseSpan> spans;
};

using BuildFn = std::function<model::Model(const config::Config&)>;

// How every evaluation of the diagnosis observes a file: offset-capable interpolation up to
// `max_offset`, at the samples.
ObserveOptions scoring_observation(double max_offset) {
  ObserveOptions oo;
  oo.subdivisions = 4;
  oo.max_offset = max_offset;
  oo.at_samples = true;
  return oo;
}

// The model of configuration `c` (plus an optional extra force) observed at e's samples read
// `offset` late, at the calibration's tolerance and with the offset-capable interpolation:
// every evaluation of the diagnosis goes through here, as calibrate's own do.
Observation observe_at(const Experiment& e, const config::Config& c, double offset, double max_offset,
                       const BuildFn& build, const std::shared_ptr<const model::Effect>& extra = nullptr) {
  config::Config cc = c;
  cc.params.rtol = CalibrationOptions{}.rtol;
  cc.params.atol = CalibrationOptions{}.atol;
  model::Model m = build(cc);
  if (extra) m.effects.push_back(extra);
  return observe(m, e.data, offset, scoring_observation(max_offset));
}

FileResiduals residuals_of(const Experiment& e, const config::Config& c, double offset, double max_offset,
                           const BuildFn& build, const std::shared_ptr<const model::Effect>& extra = nullptr) {
  const Observation obs = observe_at(e, c, offset, max_offset, build, extra);
  const auto sigma = noise_sigma(e.data);
  FileResiduals out;
  out.spans = results::phases(obs.result, e.data.t.back() + offset);
  const auto& names = results::phase_names();
  for (double t : e.data.t) {
    const std::string ph = results::phase_at(out.spans, t + offset);
    const auto it = std::find(names.begin(), names.end(), ph);
    out.phase.push_back(it == names.end() ? 5 : static_cast<int>(it - names.begin()));
  }
  for (size_t ch = 0; ch < e.data.channels.size(); ++ch) {
    std::vector<double> r(e.data.t.size());
    for (size_t i = 0; i < r.size(); ++i) r[i] = (obs.values[ch][i] - e.data.values[ch][i]) / sigma[ch];
    out.r.push_back(std::move(r));
    out.model.push_back(obs.values[ch]);
  }
  return out;
}

// Channel x phase cells over several files, channel-major in canonical channel order.
std::vector<GapCell> gap_map(const std::vector<Experiment>& e, const std::vector<FileResiduals>& res,
                             const std::vector<std::string>& channels) {
  const auto& phases = results::phase_names();
  std::vector<GapCell> cells;
  for (const auto& ch : channels)
    for (const auto& ph : phases) cells.push_back({ch, ph, 0, 0, 0, 0});
  std::vector<double> ss(cells.size(), 0.0);
  for (size_t f = 0; f < e.size(); ++f)
    for (size_t c = 0; c < e[f].data.channels.size(); ++c) {
      const size_t row =
          static_cast<size_t>(std::find(channels.begin(), channels.end(), e[f].data.channels[c]) - channels.begin());
      for (size_t i = 0; i < res[f].r[c].size(); ++i) {
        const size_t k = row * phases.size() + static_cast<size_t>(res[f].phase[i]);
        ss[k] += res[f].r[c][i] * res[f].r[c][i];
        cells[k].n += 1;
      }
    }
  double excess = 0.0;
  for (size_t k = 0; k < cells.size(); ++k) excess += std::max(0.0, ss[k] - static_cast<double>(cells[k].n));
  for (size_t k = 0; k < cells.size(); ++k) {
    const double n = static_cast<double>(cells[k].n);
    if (cells[k].n == 0) continue;
    cells[k].z = (ss[k] - n) / std::sqrt(2.0 * n);
    cells[k].nrmse = std::sqrt(ss[k] / n);
    cells[k].share = excess > 0.0 ? std::max(0.0, ss[k] - n) / excess : 0.0;
  }
  return cells;
}

double sum_of_squares(const std::vector<FileResiduals>& res, size_t& n) {
  double ss = 0.0;
  n = 0;
  for (const auto& f : res)
    for (const auto& ch : f.r) {
      for (double x : ch) ss += x * x;
      n += ch.size();
    }
  return ss;
}

// ---------------------------------------------------------------------------------------
// Features: the same scalar measured on the data and on the model's samples.
// ---------------------------------------------------------------------------------------
void add_features(const Experiment& e, const std::vector<std::vector<double>>& model,
                  std::vector<FeatureResidual>& out) {
  const auto& d = e.data;
  const auto sigma = noise_sigma(d);
  const double interval = e.config.params.interval;
  const double dt = d.t.size() > 1 ? d.t[1] - d.t[0] : 0.0;
  size_t first_end = 0;  // samples of the first shot: t < interval
  while (first_end < d.t.size() && d.t[first_end] < interval) ++first_end;
  if (first_end < 3) return;
  auto add = [&](const std::string& name, const char* dim, double data, double mod, double sig) {
    out.push_back({name, d.name, dim, data, mod, mod - data, sig});
  };
  if (const int c = d.column("s"); c >= 0) {
    auto peak = [&](const std::vector<double>& y) {
      return static_cast<size_t>(std::max_element(y.begin(), y.begin() + static_cast<long>(first_end)) - y.begin());
    };
    auto battery = [&](const std::vector<double>& y, size_t from) {
      for (size_t i = from; i < first_end; ++i)
        if (y[i] - y[0] < 0.5e-3) return d.t[i];
      return std::numeric_limits<double>::quiet_NaN();
    };
    const auto& y = d.values[static_cast<size_t>(c)];
    const auto& m = model[static_cast<size_t>(c)];
    const size_t iy = peak(y), im = peak(m);
    add("s_peak", "length", y[iy] - y[0], m[im] - m[0], sigma[static_cast<size_t>(c)]);
    add("t_s_peak", "time", d.t[iy], d.t[im], dt);
    const double by = battery(y, iy), bm = battery(m, im);
    if (std::isfinite(by) && std::isfinite(bm)) add("t_battery", "time", by, bm, dt);
  }
  if (const int c = d.column("phi"); c >= 0) {
    const auto& y = d.values[static_cast<size_t>(c)];
    const auto& m = model[static_cast<size_t>(c)];
    add("phi_max", "angle", *std::max_element(y.begin(), y.begin() + static_cast<long>(first_end)) - y[0],
        *std::max_element(m.begin(), m.begin() + static_cast<long>(first_end)) - m[0], sigma[static_cast<size_t>(c)]);
  }
  if (const int c = d.column("x_r"); c >= 0 && first_end < d.t.size()) {
    const auto& y = d.values[static_cast<size_t>(c)];
    const auto& m = model[static_cast<size_t>(c)];
    add("x_r_before_shot", "length", y[first_end - 1] - y[0], m[first_end - 1] - m[0], sigma[static_cast<size_t>(c)]);
  }
}

// ---------------------------------------------------------------------------------------
// Fits.
// ---------------------------------------------------------------------------------------
std::vector<Experiment> with_config(const std::vector<Experiment>& e,
                                    const std::function<config::Config(const config::Config&)>& f) {
  std::vector<Experiment> out = e;
  for (auto& x : out) x.config = f(x.config);
  return out;
}

// The configuration with effect `name` switched on at its defaults (or the given values).
config::Config with_effect(config::Config c, const std::string& name,
                           const std::map<std::string, double>& values = {}) {
  const auto& spec = model::effect_spec(name);
  for (const auto& p : spec.params) {
    const config::Key* k = config::find_key("effects." + name, p.name);
    if (!k) throw InputError("diagnose: effect " + name + " has no configuration key " + p.name);
    const auto it = values.find(p.name);
    k->set(c, config::Value{it != values.end() ? it->second : p.default_value});
  }
  return c;
}

std::vector<std::string> fitted_keys(const std::string& effect) {
  std::vector<std::string> keys;
  for (const auto& p : model::effect_spec(effect).params)
    if (p.fitted) keys.push_back("effects." + effect + "." + p.name);
  return keys;
}

struct Score {
  double gap = 0;
  std::size_t n = 0;                                     // residuals
  std::vector<std::vector<std::vector<double>>> values;  // [file][channel][sample]
  std::vector<double> offsets;
};

using ObserveFn = decltype(CalibrationOptions::observe_extra);

// The gap of `e` (configurations as given) with only each file's time offset refitted:
// the held-out score. `obs`: the measurement chain of a sensor candidate (unset: observe()).
// `threads`: <= 0, the diagnosis' own (o.threads).
Score score(const std::vector<Experiment>& e, const BuildFn& build, const DiagnoseOptions& o, const ObserveFn& obs = {},
            int threads = 0) {
  CalibrationOptions co;
  co.fit.clear();
  co.fit_time_offset = true;
  co.max_time_offset = o.max_time_offset;
  co.threads = threads > 0 ? threads : o.threads;
  co.build_model = build;
  co.observe_extra = obs;
  co.solver.max_iterations = 8;
  const CalibrationResult r = calibrate(e, co);
  Score s;
  s.gap = gap_of(2.0 * r.cost, r.residuals);
  s.n = r.residuals;
  for (const auto& f : r.files) s.offsets.push_back(f.time_offset.value_or(0.0));
  for (size_t f = 0; f < e.size(); ++f) {
    if (!obs) {
      s.values.push_back(observe_at(e[f], e[f].config, s.offsets[f], o.max_time_offset, build).values);
      continue;
    }
    config::Config cc = e[f].config;
    cc.params.rtol = co.rtol;
    cc.params.atol = co.atol;
    s.values.push_back(obs(build(cc), e[f].data, s.offsets[f], scoring_observation(o.max_time_offset), {}).values);
  }
  return s;
}

// ---------------------------------------------------------------------------------------
// Parameter and sensor candidates: one extra fit variable each, acting on the model's
// parameters (a wrong fixed parameter) or on one channel's measurement chain (a sensor fault).
// ---------------------------------------------------------------------------------------
struct ExtraCause {
  CauseId id;                        // a parameter or a sensor fault
  const config::Key* key = nullptr;  // parameter
  bool relative = true;              // parameter: a factor (else a difference)
  ExtraVariable var;                 // its fit variable (start: no error)
};

const ExtraCause* extra_named(const std::vector<ExtraCause>& causes, const CauseId& id) {
  const auto it = std::find_if(causes.begin(), causes.end(), [&](const ExtraCause& c) { return c.id == id; });
  return it == causes.end() ? nullptr : &*it;
}

// The model with parameter cause c at value v (a factor or a difference on the configured value).
void apply_parameter(model::Model& m, const ExtraCause& c, double v) {
  config::Config cfg;
  cfg.params = m.params;
  const double x = std::get<double>(*c.key->get(cfg));
  c.key->set(cfg, config::Value{c.relative ? x * v : x + v});
  m.params = cfg.params;
}

SensorFault fault_of(const ExtraCause& c, double v) {
  SensorFault f;
  f.channel = c.id.channel;
  f.*(c.id.fault->field) = v;
  return f;
}

std::vector<ExtraCause> extra_causes(const std::vector<std::string>& channels, const DiagnoseOptions& o) {
  std::vector<ExtraCause> out;
  if (o.parameters)
    for (const auto& path : parameter_candidates()) {
      ExtraCause c;
      c.key = config::find_key_path(path);
      if (!c.key) throw InputError("diagnose: no configuration key " + path);
      c.id = CauseId::of_parameter(path);
      c.relative = c.key->rule.lo >= 0.0;
      // A factor within -25 % .. +33 %, or a difference of +-10 mm (the offsets are lengths).
      c.var = c.relative ? ExtraVariable{"factor", 1.0, 0.75, 4.0 / 3.0, 0.1}
                         : ExtraVariable{"delta", 0.0, -0.01, 0.01, 1e-3};
      out.push_back(std::move(c));
    }
  if (o.sensors)
    for (const auto& ch : channels) {
      const auto ref = model::find_channel(ch);
      const double sigma = ref ? ref->row->default_sigma : 1.0;
      for (const auto& row : sensor_fault_table()) {
        ExtraCause c;
        c.id = CauseId::of_sensor(row, ch);
        const double u = row.in_sigma ? sigma : 1.0;  // the offset's bounds: in noise units
        c.var = {row.param, row.start * u, row.lower * u, row.upper * u, row.scale * u};
        out.push_back(std::move(c));
      }
    }
  return out;
}

// The measurement chain of one or more sensor causes (observe() with all their faults): each
// at a fit variable (`var`, an index into the fit's extra variables) or at a value held
// elsewhere (`value`, read at each call: a refit updates it before scoring).
struct SensorChain {
  struct Link {
    const ExtraCause* cause;
    size_t var;
    const double* value;  // set: the fault's value is *value, not e[var]
  };
  std::vector<Link> links;
  Observation operator()(const model::Model& m, const config::Measurement& d, double offset, const ObserveOptions& oo,
                         const std::vector<double>& e) const {
    std::vector<SensorFault> faults;
    for (const auto& l : links) faults.push_back(fault_of(*l.cause, l.value ? *l.value : e[l.var]));
    return observe(m, d, offset, oo, faults);
  }
};

// `fn` with `link` added to its sensor chain (a new chain when `fn` holds none).
void chain_sensor(ObserveFn& fn, SensorChain::Link link) {
  if (auto* chain = fn.target<SensorChain>()) {
    chain->links.push_back(link);
    return;
  }
  fn = SensorChain{{link}};
}

// Cause c as a free variable of a fit, from `start` (after any extra variables co has: a
// second cause chains onto the first's hooks).
void attach(CalibrationOptions& co, const ExtraCause& c, double start) {
  const size_t i = co.extra.size();
  co.extra.push_back({c.var.name, start, c.var.lower, c.var.upper, c.var.scale});
  if (c.id.kind == CauseKind::Parameter) {
    co.add_extra = [&c, i, before = co.add_extra](model::Model& m, const std::vector<double>& e) {
      if (before) before(m, e);
      apply_parameter(m, c, e[i]);
    };
  } else {
    chain_sensor(co.observe_extra, {&c, i, nullptr});
  }
}

// Whether the control's window (a coordinate in a phase) lies inside the candidate's declared
// signature. Then the control is the generic form of that very effect in its main phase (a
// constant force where the effect acts), not a rival explanation: a tie with it cannot count
// against the effect, whose form also says what happens outside that window. A control
// outside the signature that does as well shows that the gap is not that effect's.
bool covers(const CandidateFit& candidate, const CandidateFit& control) {
  const auto* spec = model::find_effect_spec(candidate.cause.effect);
  if (!spec || !control.cause.window) return false;
  const auto& sig = spec->signature;
  const auto& w = *control.cause.window;
  return std::find(sig.coordinates.begin(), sig.coordinates.end(), w.coordinate) != sig.coordinates.end() &&
         std::find(sig.phases.begin(), sig.phases.end(), w.phase) != sig.phases.end();
}

// The parameters of c that end on a search bound other than their declared "off" value (the
// bound where that term vanishes: a physical answer, e.g. no hardening in phi).
std::vector<std::string> caged(const CandidateFit& c) {
  std::vector<std::string> out;
  const auto* spec = model::find_effect_spec(c.cause.effect);
  for (const auto& name : c.at_bound) {
    const auto* p = spec ? spec->param(name) : nullptr;
    const auto it = c.params.find(name);
    bool off = p && std::isfinite(p->off) && it != c.params.end() &&
               std::abs(it->second - p->off) <= 1e-6 * std::max(1.0, std::abs(p->off));
    // A delay or lag of 0: the fault's own "off" value.
    off = off || (c.cause.kind == CauseKind::Sensor && it != c.params.end() && it->second == 0.0);
    if (!off) out.push_back(name);
  }
  return out;
}

// "%.3g" for the progress messages.
std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// ---------------------------------------------------------------------------------------
// The steps. Context: what every step reads.
// ---------------------------------------------------------------------------------------
struct Context {
  const std::vector<Experiment>& fit;
  const std::vector<Experiment>& scoring;  // the held-out files, or the fitting files
  bool has_holdout = false;
  const DiagnoseOptions& o;
  BuildFn build;
  CalibrationOptions base;  // every fit's settings (offsets fitted, threads, iterations)
  std::vector<std::string> candidates;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  TimeBudget* budget = nullptr;  // where what the budget leaves out is recorded
  // Progress lines and the budget's records come from jobs side by side (side_by_side): one
  // at a time. Recursive: out_of_time says why it stops.
  mutable std::recursive_mutex lock{};

  void say(const std::string& m) const {
    const std::lock_guard<std::recursive_mutex> hold(lock);
    if (o.progress) o.progress(m);
  }
  double elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(); }
  // Records what the budget left out; the first record marks the budget spent.
  void record(NotTried n) const {
    const std::lock_guard<std::recursive_mutex> hold(lock);
    if (!budget->stopped) {
      budget->stopped = true;
      budget->stopped_after_s = elapsed();
    }
    budget->not_tried.push_back(std::move(n));
  }
  // Is the time budget spent? If so, `subject` of `step` is recorded as not tried.
  bool out_of_time(const std::string& step, const std::string& subject) const {
    const std::lock_guard<std::recursive_mutex> hold(lock);
    if (!(o.wall_budget_s > 0.0)) return false;
    if (!budget->stopped && elapsed() < o.wall_budget_s) return false;
    if (!budget->stopped)
      say("the time budget of " + text::shortest(o.wall_budget_s) + " s is spent: the remaining steps are left out");
    record({step, subject});
    return true;
  }
  // A fit the budget stopped at its best point before it converged: recorded ("unfinished").
  void unfinished(const CalibrationResult& r, const std::string& subject) const {
    const std::lock_guard<std::recursive_mutex> hold(lock);
    if (r.budget_exhausted && o.wall_budget_s > 0.0) record({"unfinished", subject});
  }
  // n independent fits side by side, the cores shared among them: a fit of few variables keeps
  // about 1.4 of 2 cores busy (its line search and its base point are serial), two at once
  // both. start(i) is job i's progress line and budget check, made in job order (so what the
  // budget leaves out is recorded in that order, whatever the threads); false leaves the job
  // out. run(i, threads) fits it with `threads` threads and writes only job i's own slot. The
  // results do not depend on the threads: a fit's do not, and each job is a fit of its own.
  void side_by_side(std::size_t n, const std::function<bool(std::size_t)>& start,
                    const std::function<void(std::size_t, int)>& run) const {
    const int cores = thread_count(o.threads);
    const int workers = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(cores), n));
    const int each = std::max(1, cores / std::max(1, workers));
    parallel_for_ordered(n, workers, start, [&](std::size_t i) { run(i, each); });
  }
};

/// Steps 1-2: the nominal model recalibrated (offsets aligned) on the fitting files.
struct Recalibration {
  CalibrationResult cal;
  GlobalRecalibration global;
  std::vector<Experiment> recal;  // the fitting files at the recalibrated point
  std::vector<double> offsets;    // fitted time offsets, per fitting file
  double gap = 0;                 // on the fitting files
};

/// The gap of the nominal model before calibration (fitting files): its value and its map.
std::pair<double, std::vector<GapCell>> gap_before_calibration(const Context& x,
                                                               const std::vector<std::string>& channels) {
  std::vector<FileResiduals> before;
  for (const auto& e : x.fit) before.push_back(residuals_of(e, e.config, 0.0, 0.0, x.build));
  size_t n = 0;
  const double ss = sum_of_squares(before, n);
  return {gap_of(ss, n), gap_map(x.fit, before, channels)};
}

// The gap, the recalibrated configurations and the offsets of r.cal.
void settle(const Context& x, Recalibration& r) {
  r.gap = gap_of(2.0 * r.cal.cost, r.cal.residuals);
  r.recal = with_config(x.fit, [&](const config::Config& c) { return apply_fit(c, r.cal); });
  r.offsets.clear();
  for (const auto& f : r.cal.files) r.offsets.push_back(f.time_offset.value_or(0.0));
}

// A misfit from one start may be a wrong basin (a soft backstop absorbing a firm grip's and an
// effect's signature): the global search from r's one-start fit, the better kept.
void search_globally(const Context& x, Recalibration& r) {
  if (!r.cal.misfit || x.o.recalibration_starts <= 1 ||
      x.out_of_time("recalibration", "the global search of the nominal recalibration"))
    return;
  x.say("the nominal recalibration is a misfit: again from " + std::to_string(x.o.recalibration_starts) +
        " starts (global search)");
  CalibrationOptions g = x.base;
  g.starts = x.o.recalibration_starts;
  g.first_start = 1;  // start 0 is the fit just made
  CalibrationResult global = calibrate(x.fit, g);
  r.global.tried = true;
  r.global.starts_run = g.starts;
  r.global.global_cost = global.cost;
  r.global.wall_time_s = global.wall_time_s;
  if (global.cost < r.cal.cost - std::max(1.0, 1e-3 * r.cal.cost)) {
    r.global.changed = true;
    r.global.starts = g.starts;
    r.cal = std::move(global);
    settle(x, r);
  }
}

// The nominal recalibration from one start (`global`: then the global search where it is a misfit).
Recalibration align_and_calibrate(const Context& x, bool global) {
  x.say("calibrating the nominal model on " + std::to_string(x.fit.size()) + " file(s)");
  Recalibration r;
  r.cal = calibrate(x.fit, x.base);
  r.global.one_start_cost = r.cal.cost;
  settle(x, r);
  if (global) search_globally(x, r);
  return r;
}

/// Step 1b: the calibration keys the present channels can see. A key whose change by a factor
/// e moves the fitting residuals by less than one noise unit (norm, at the configured point)
/// is invisible to them: it is held at its configured value (its prior) instead of being run
/// to a stiff bound by what little the data say (e.g. the vertical hand coefficients without
/// y_r). Later, keys the calibration still leaves on a bound inside a direction the data do
/// not pin down are held too (held_after_calibration).
std::vector<std::string> visible_keys(const Context& x, std::vector<std::string>& held) {
  const auto& keys = default_fit_keys();
  const auto stack = [&](const std::function<config::Config(const config::Config&)>& f) {
    std::vector<double> r;
    for (const auto& e : x.fit)
      for (const auto& ch : residuals_of(e, f(e.config), 0.0, 0.0, x.build).r) r.insert(r.end(), ch.begin(), ch.end());
    return Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size())).eval();
  };
  const Eigen::VectorXd r0 = stack([](const config::Config& c) { return c; });
  std::vector<double> norm(keys.size(), 1e300);
  constexpr double h = 0.05;  // in log units
  parallel_for(keys.size(), thread_count(x.o.threads), [&](size_t j) {
    const config::Key* k = config::find_key_path(keys[j]);
    try {
      norm[j] = (stack([&](const config::Config& c) {
                   config::Config cc = c;
                   k->set(cc, config::Value{std::get<double>(*k->get(cc)) * std::exp(h)});
                   return cc;
                 }) -
                 r0)
                    .norm() /
                h;
    } catch (const SimulationError&) {
      // cannot tell: keep it fitted
    }
  });
  std::vector<std::string> out;
  for (size_t j = 0; j < keys.size(); ++j) (norm[j] >= 1.0 ? out : held).push_back(keys[j]);
  return out;
}

// Keys the calibration left on a search bound inside a direction the data do not pin down, and
// hand coefficients on or next to a bound at all (within 10 %: two decades from the configured
// value). Such a hand is not a measurement: the fit bends a coefficient the present channels
// barely see (without y_r, the vertical hand stiffness runs to 5e5 N/m and its damping to
// 1.5 N s/m, phi alone feeling them), the model turns stiff and every later fit slows down (a
// phi + s diagnosis took 52 s instead of 16). Held at their configured values, the gap they would
// have absorbed stays for the candidates to explain. The contact's stiffness is not held there:
// its upper bound is the rigid backstop, a physical limit (a wrong slide mass-centre height is
// fitted with k_c1 on it and named right). Also held: both coefficients of a hand direction the
// fit left nearly undamped (below).
constexpr double kMinHandDampingRatio = 0.05;

std::vector<std::pair<std::string, std::string>> held_after_calibration(const CalibrationResult& cal,
                                                                        const model::Params& configured) {
  std::vector<std::pair<std::string, std::string>> out;  // key, why
  const auto has = [&](const std::string& key) {
    return std::any_of(out.begin(), out.end(), [&](const auto& o) { return o.first == key; });
  };
  // A hand direction the fit left nearly undamped (damping ratio below kMinHandDampingRatio,
  // with the mass or inertia it carries): not a hand, which is soft and heavily damped (the
  // configured P-64 grip: 1.3-3.8 in its three directions), but a direction the channels barely
  // see bent to absorb a gap (x_r and phi alone: k_hy 3.2e5 N/m and b_hy 2.7 N s/m, 0.003, and
  // every simulation then steps through its ringing). Both coefficients held.
  const auto fitted = [&](const std::string& key) {
    const auto it = std::find_if(cal.params.begin(), cal.params.end(), [&](const auto& p) { return p.key == key; });
    return it == cal.params.end() ? nullptr : &*it;
  };
  const double m = configured.m_r + configured.m_s;
  const double J = configured.J_r + configured.J_s +
                   configured.m_r * configured.m_s / m * (configured.a * configured.a + configured.b * configured.b);
  const struct {
    const char *k, *b;
    double kv, bv, inertia;
  } directions[] = {{"hand.k_hx", "hand.b_hx", configured.k_hx, configured.b_hx, m},
                    {"hand.k_hy", "hand.b_hy", configured.k_hy, configured.b_hy, m},
                    {"hand.k_hphi", "hand.b_hphi", configured.k_hphi, configured.b_hphi, J}};
  for (const auto& d : directions) {
    const auto *pk = fitted(d.k), *pb = fitted(d.b);
    const double k = pk ? pk->value : d.kv, b = pb ? pb->value : d.bv;
    if (k > 0.0 && b / (2.0 * std::sqrt(k * d.inertia)) < kMinHandDampingRatio)
      for (const auto* p : {pk, pb})
        if (p) out.emplace_back(p->key, "its hand direction was left nearly undamped (damping ratio under 0.05)");
  }
  for (const auto& p : cal.params) {
    if (has(p.key)) continue;
    const bool next_to_bound = p.key.starts_with("hand.") && p.log_space && p.value > 0.0 && p.lower > 0.0 &&
                               std::min(std::log(p.value / p.lower), std::log(p.upper / p.value)) <= std::log(1.1);
    bool unseen = false;
    for (const auto& d : cal.unidentifiable)
      unseen = unseen ||
               std::any_of(d.components.begin(), d.components.end(), [&](const auto& c) { return c.first == p.key; });
    if (next_to_bound || (p.at_bound && unseen))
      out.emplace_back(p.key, next_to_bound ? "a hand coefficient left on or next to a search bound"
                                            : "left on a search bound in a direction the data do not pin down");
  }
  return out;
}

/// Step 3: where the gap that calibration leaves lies.
struct Localisation {
  std::vector<GapCell> gap_after, ranked;  // ranked: by share, empty cells dropped
  double max_z = 0;
  std::vector<FeatureResidual> features;
  std::vector<std::pair<std::string, std::pair<double, double>>> phase_spans;
};

Localisation localise(const Context& x, const Recalibration& rc, const std::vector<std::string>& channels) {
  x.say("localising the gap (channel x phase)");
  Localisation l;
  std::vector<FileResiduals> after;
  for (size_t f = 0; f < x.fit.size(); ++f) {
    const double offset = rc.offsets[f];
    after.push_back(residuals_of(rc.recal[f], rc.recal[f].config, offset, std::abs(offset), x.build));
  }
  l.gap_after = gap_map(x.fit, after, channels);
  l.ranked = l.gap_after;
  std::stable_sort(l.ranked.begin(), l.ranked.end(),
                   [](const GapCell& a, const GapCell& b) { return a.share > b.share; });
  l.ranked.erase(std::remove_if(l.ranked.begin(), l.ranked.end(), [](const GapCell& c) { return c.n == 0; }),
                 l.ranked.end());
  for (const auto& c : l.gap_after) l.max_z = std::max(l.max_z, c.z);
  for (size_t f = 0; f < x.fit.size(); ++f) add_features(rc.recal[f], after[f].model, l.features);
  for (const auto& s : after.front().spans)
    if (s.shot == 0) l.phase_spans.push_back({s.name, {s.t0, s.t1}});
  return l;
}

/// The reference scores on the scoring files: the nominal and the recalibrated nominal model.
struct Reference {
  Score nominal, recalibrated;
};

Reference score_reference(const Context& x, const Recalibration& rc) {
  x.say("scoring the nominal model on " + std::string(x.has_holdout ? "the held-out files" : "the fitting files"));
  Reference ref;
  ref.nominal = score(x.scoring, x.build, x.o);
  ref.recalibrated =
      score(with_config(x.scoring, [&](const config::Config& c) { return apply_fit(c, rc.cal); }), x.build, x.o);
  return ref;
}

// A gap at the noise level: g below the threshold, or mean(r^2) - 1 within four of its own
// standard deviations under pure noise (sqrt(2 / n)), so the test does not tighten as a
// record grows shorter; and no cell stands out.
bool is_no_gap(const Thresholds& T, const Recalibration& rc, const Reference& ref, double max_z) {
  auto at_noise = [&](double g, std::size_t n) {
    return g < T.no_gap || g * g < 4.0 * std::sqrt(2.0 / static_cast<double>(std::max<std::size_t>(n, 1)));
  };
  return at_noise(rc.gap, rc.cal.residuals) && at_noise(ref.recalibrated.gap, ref.recalibrated.n) && max_z < T.no_gap_z;
}

// Step 4: the missing generalized force, a constant force per coordinate x phase window, by
// linear least squares on the output sensitivities at the recalibrated point, together with
// the calibration directions (so that no force is credited with what the calibration
// parameters already explain). No derivative of the data is taken. A sensitivity that
// cannot be computed (the model fails there) is a Failure, its window gets no force.
std::vector<ForceWindow> reconstruct(const Context& x, const Recalibration& rc,
                                     const std::vector<std::pair<std::string, std::pair<double, double>>>& phase_spans,
                                     std::vector<Failure>& failures) {
  x.say("reconstructing the missing generalized force");
  const auto windows = all_windows();
  const auto& recal = rc.recal;
  const auto& offsets = rc.offsets;
  const auto stack = [&](const std::function<config::Config(size_t)>& cfg, const std::vector<double>& off,
                         const std::shared_ptr<const model::Effect>& extra) {
    std::vector<double> r;
    for (size_t f = 0; f < recal.size(); ++f)
      for (const auto& ch : residuals_of(recal[f], cfg(f), off[f], x.o.max_time_offset, x.build, extra).r)
        r.insert(r.end(), ch.begin(), ch.end());
    return Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size())).eval();
  };
  const auto base_cfg = [&](size_t f) { return recal[f].config; };
  const Eigen::VectorXd r0 = stack(base_cfg, offsets, nullptr);
  const auto& keys = x.base.fit;
  const size_t nw = windows.size(), nk = keys.size(), nf = offsets.size();
  const size_t ncol = nw + nk + nf;
  auto column_name = [&](size_t j) {
    return j < nw ? windows[j].name() : j < nw + nk ? keys[j - nw] : "offset:" + recal[j - nw - nk].data.name;
  };
  Eigen::MatrixXd J(r0.size(), static_cast<Eigen::Index>(ncol));
  std::vector<std::string> error(ncol);
  parallel_for(ncol, thread_count(x.o.threads), [&](size_t j) {
    try {
      Eigen::VectorXd rj;
      double h = 1.0;
      if (j < nw) {
        h = force_scale(windows[j].coordinate);
        rj = stack(base_cfg, offsets, std::make_shared<WindowForce>(windows[j].coordinate, windows[j].phase, h));
      } else if (j < nw + nk) {
        const config::Key* k = config::find_key_path(keys[j - nw]);
        h = 1e-3;  // in log units
        rj = stack(
            [&](size_t f) {
              config::Config c = recal[f].config;
              k->set(c, config::Value{std::get<double>(*k->get(c)) * std::exp(h)});
              return c;
            },
            offsets, nullptr);
      } else {
        auto off = offsets;
        h = 1e-6;
        off[j - nw - nk] += h;
        rj = stack(base_cfg, off, nullptr);
      }
      J.col(static_cast<Eigen::Index>(j)) = (rj - r0) / h;
    } catch (const SimulationError& e) {
      error[j] = e.what();
    }
  });
  for (size_t j = 0; j < ncol; ++j)
    if (!error[j].empty()) {
      J.col(static_cast<Eigen::Index>(j)).setZero();
      failures.push_back({"reconstruct", column_name(j), error[j]});
    }
  // Per coordinate (its windows are far less collinear with each other than with the other
  // coordinates' windows in the same short phase): solve min |r0 + J_c x| by SVD over its
  // windows and the calibration directions (rank-revealing: windows the data do not see get
  // no force), standard errors from s^2 (J_c^T J_c)^-1.
  std::vector<ForceWindow> forces;
  for (int coord = 0; coord < 4; ++coord) {
    std::vector<size_t> cols;
    for (size_t j = 0; j < nw; ++j)
      if (windows[j].coordinate == coord) cols.push_back(j);
    const size_t nc = cols.size();
    for (size_t j = nw; j < ncol; ++j) cols.push_back(j);
    Eigen::MatrixXd Jc(J.rows(), static_cast<Eigen::Index>(cols.size()));
    for (size_t k = 0; k < cols.size(); ++k)
      Jc.col(static_cast<Eigen::Index>(k)) = J.col(static_cast<Eigen::Index>(cols[k]));
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jc, Eigen::ComputeThinU | Eigen::ComputeThinV);
    svd.setThreshold(1e-9);
    const Eigen::VectorXd u = -svd.solve(r0);
    const Eigen::VectorXd r1 = r0 + Jc * u;
    const double dof = std::max(1.0, static_cast<double>(r0.size()) - static_cast<double>(svd.rank()));
    const double s2 = r1.squaredNorm() / dof;
    const Eigen::VectorXd& sv = svd.singularValues();
    const Eigen::MatrixXd& V = svd.matrixV();
    x.say("  " + kCoordinates[static_cast<size_t>(coord)] + " windows: cost " + short_number(0.5 * r0.squaredNorm()) +
          " -> " + short_number(0.5 * r1.squaredNorm()));
    for (size_t k = 0; k < nc; ++k) {
      const size_t j = cols[k];
      ForceWindow fw;
      fw.coordinate = kCoordinates[static_cast<size_t>(coord)];
      fw.phase = results::phase_names()[static_cast<size_t>(windows[j].phase)];
      const bool seen = error[j].empty() && J.col(static_cast<Eigen::Index>(j)).norm() > 0.0;
      double var = 0.0;
      for (Eigen::Index i = 0; i < svd.rank(); ++i)
        var += V(static_cast<Eigen::Index>(k), i) * V(static_cast<Eigen::Index>(k), i) / (sv[i] * sv[i]);
      fw.force = seen ? u[static_cast<Eigen::Index>(k)] : 0.0;
      fw.se = seen ? std::sqrt(s2 * var) : std::numeric_limits<double>::infinity();
      fw.reduction = r0.squaredNorm() > 0.0 ? 1.0 - r1.squaredNorm() / r0.squaredNorm() : 0.0;
      for (const auto& [name, span] : phase_spans)
        if (name == fw.phase) {
          fw.t0 = span.first;
          fw.t1 = span.second;
          fw.duration = span.second - span.first;
        }
      fw.impulse = fw.force * fw.duration;
      forces.push_back(fw);
    }
  }
  return forces;
}

// Step 5: every candidate's own parameters fitted on top of the recalibrated model. A
// candidate whose screen fails is recorded as failed and ranks last.
std::vector<CandidateFit> screen(const Context& x, const Recalibration& rc, const std::vector<ExtraCause>& causes) {
  // The parameter and sensor candidates first, then the library's effects: one job each.
  const std::size_t n_extra = causes.size();
  const auto id_of = [&](std::size_t i) {
    return i < n_extra ? causes[i].id : CauseId::of_effect(x.candidates[i - n_extra]);
  };
  const auto name_of = [&](std::size_t i) { return to_string(id_of(i)); };
  std::vector<std::optional<CandidateFit>> slots(n_extra + x.candidates.size());
  if (n_extra > 0) x.say("screening " + std::to_string(n_extra) + " parameter and sensor candidates");
  x.side_by_side(
      slots.size(),
      [&](std::size_t i) {
        if (x.out_of_time("screen", name_of(i))) return false;
        if (i >= n_extra) x.say("screening " + name_of(i));
        return true;
      },
      [&](std::size_t i, int threads) {
        CandidateFit c;
        c.cause = id_of(i);
        CalibrationOptions co = x.base;
        co.threads = threads;
        try {
          if (i < n_extra) {
            const ExtraCause& cause = causes[i];
            co.fit.clear();
            attach(co, cause, cause.var.start);
            // One variable (and the offsets), nearly linear near "no error": a few iterations rank it.
            co.solver.max_iterations = std::min(x.o.max_iterations, 3);
            const CalibrationResult r = calibrate(rc.recal, co);
            c.screen_reduction = rc.cal.cost > 0.0 ? 1.0 - r.cost / rc.cal.cost : 0.0;
            c.config = rc.recal.front().config;
            c.params[cause.var.name] = r.params.back().value;
          } else {
            co.fit = fitted_keys(c.cause.effect);
            co.solver.max_iterations = std::min(x.o.max_iterations, 8);
            const auto exps =
                with_config(rc.recal, [&](const config::Config& cc) { return with_effect(cc, c.cause.effect); });
            const CalibrationResult r = calibrate(exps, co);
            c.screen_reduction = rc.cal.cost > 0.0 ? 1.0 - r.cost / rc.cal.cost : 0.0;
            c.config = apply_fit(exps.front().config, r);
            for (const auto& p : r.params) c.params[p.key.substr(p.key.rfind('.') + 1)] = p.value;
          }
        } catch (const SimulationError& e) {
          c.failure = Failure{"screen", to_string(c.cause), e.what()};
        }
        slots[i] = std::move(c);
      });
  std::vector<CandidateFit> out;
  for (auto& c : slots)
    if (c) out.push_back(std::move(*c));
  std::stable_sort(out.begin(), out.end(), [](const CandidateFit& a, const CandidateFit& b) {
    if (a.failure.has_value() != b.failure.has_value()) return !a.failure;
    return a.screen_reduction > b.screen_reduction;
  });
  return out;
}

// Step 6: a joint refit with the calibration parameters from one or more starts (the lowest
// cost kept; a start where the model fails is skipped), scored on the scoring files.
class Refitter {
 public:
  Refitter(const Context& x, const Recalibration& rc, const Reference& ref) : x_(x), rc_(rc), ref_(ref) {
    size_t n_fit = 0;
    for (const auto& e : x.fit)
      for (const auto& col : e.data.values) n_fit += col.size();
    log_n_ = std::log(static_cast<double>(n_fit));
  }

  CalibrationResult operator()(CandidateFit& c, const std::vector<std::vector<Experiment>>& starts,
                               const CalibrationOptions& co,
                               const std::function<std::vector<Experiment>(const CalibrationResult&)>& scoring_of,
                               const BuildFn& scoring_build, size_t k_extra,
                               const ObserveFn& scoring_observe = {}) const {
    // The starts side by side, co's threads shared among them (a fit's Jacobian keeps about 1.4
    // of 2 cores busy; two fits at once, both): the same results, since neither a fit nor the
    // pick of the lowest cost depends on the threads or their order. Each start has a thread of
    // its own even where co has one (a refit among others side by side): when the step's last
    // refit runs alone, its starts still fill both cores (3-5 % less wall time, measured).
    const int cores = thread_count(co.threads);
    const int side_by_side = static_cast<int>(starts.size());
    CalibrationOptions each = co;
    each.threads = std::max(1, cores / std::max(1, side_by_side));
    std::vector<std::optional<CalibrationResult>> fits(starts.size());
    std::vector<std::string> failures(starts.size());
    parallel_for(starts.size(), side_by_side, [&](std::size_t i) {
      try {
        fits[i] = calibrate(starts[i], each);
      } catch (const SimulationError& e) {
        failures[i] = e.what();
      }
    });
    std::optional<CalibrationResult> best_fit;
    std::string failure;
    for (std::size_t i = 0; i < starts.size(); ++i) {
      if (!fits[i])
        failure = failures[i];
      else if (!best_fit || fits[i]->cost < best_fit->cost)
        best_fit = std::move(fits[i]);
    }
    if (!best_fit) throw SimulationError(failure);
    const CalibrationResult& r = *best_fit;
    x_.unfinished(r, to_string(c.cause));
    c.refitted = true;
    c.fit_gap = gap_of(2.0 * r.cost, r.residuals);
    c.delta_bic = 2.0 * (r.cost - rc_.cal.cost) + static_cast<double>(k_extra) * log_n_;
    c.params.clear();
    for (const auto& p : r.params) {
      if (std::find(default_fit_keys().begin(), default_fit_keys().end(), p.key) != default_fit_keys().end()) continue;
      const std::string pname = p.key.substr(p.key.rfind('.') + 1);
      c.params[pname] = p.value;
      if ((p.lo95 || p.hi95) && !r.budget_exhausted) c.ci95[pname] = interval_of(p);  // none before convergence
      if (p.at_bound) c.at_bound.push_back(pname);
    }
    const Score s = score(scoring_of(r), scoring_build, x_.o, scoring_observe, co.threads);
    c.heldout_gap = s.gap;
    c.heldout_values = s.values;
    const double reference = ref_.recalibrated.gap;
    c.heldout_shrink = reference > 0.0 ? 1.0 - s.gap / reference : 0.0;
    return r;
  }

 private:
  const Context& x_;
  const Recalibration& rc_;
  const Reference& ref_;
  double log_n_ = 0;
};

// The joint refit of a parameter or sensor candidate, from the recalibrated and the nominal
// calibration parameters (its variable where the screen left it), scored with its value fixed.
void refit_extra(const Context& x, const Recalibration& rc, const Refitter& refit, const ExtraCause& cause, int threads,
                 CandidateFit& c) {
  CalibrationOptions co = x.base;
  co.fit = x.base.fit;
  co.threads = threads;
  attach(co, cause, c.params.at(cause.var.name));
  double fitted = c.params.at(cause.var.name);
  const BuildFn build = cause.id.kind != CauseKind::Parameter ? x.build : BuildFn([&](const config::Config& cc) {
    model::Model m = x.build(cc);
    apply_parameter(m, cause, fitted);
    return m;
  });
  ObserveFn obs;
  if (cause.id.kind == CauseKind::Sensor) chain_sensor(obs, {&cause, 0, &fitted});
  const auto r = refit(
      c, {rc.recal, x.fit}, co,
      [&](const CalibrationResult& rr) {
        fitted = rr.params.back().value;
        return with_config(x.scoring, [&](const config::Config& cc) { return apply_fit(apply_fit(cc, rc.cal), rr); });
      },
      build, 1, obs);
  c.config = apply_fit(rc.recal.front().config, r);
}

// The generic control: one constant force on the window of the largest reconstructed gap
// (the coordinate whose windows explain most, and in it the window of the largest z).
// Its index in `forces` (which are in all_windows() order).
size_t control_window(const std::vector<ForceWindow>& forces) {
  double best_red = -1.0;
  for (const auto& f : forces) best_red = std::max(best_red, f.reduction);
  size_t best = 0;
  double best_z = -1.0;
  for (size_t j = 0; j < forces.size(); ++j) {
    if (forces[j].reduction < best_red) continue;
    const double z = std::isfinite(forces[j].se) && forces[j].se > 0.0 ? std::abs(forces[j].force) / forces[j].se : 0.0;
    if (z > best_z) best_z = z, best = j;
  }
  return best;
}

// The control's refit on window `at` of forces (c: its effect and window set), from the
// reconstructed force there.
void refit_control(const Context& x, const Recalibration& rc, const Refitter& refit,
                   const std::vector<ForceWindow>& forces, size_t at, int threads, CandidateFit& c) {
  const Window w = all_windows()[at];
  CalibrationOptions co = x.base;
  co.fit = x.base.fit;
  co.threads = threads;
  const double sc = force_scale(w.coordinate);
  co.extra.push_back({"F", forces[at].force, -1e4 * sc, 1e4 * sc, sc});
  co.add_extra = [w](model::Model& m, const std::vector<double>& v) {
    m.effects.push_back(std::make_shared<WindowForce>(w.coordinate, w.phase, v[0]));
  };
  double fitted_force = 0.0;
  BuildFn control_build = [&](const config::Config& cc) {
    model::Model m = x.build(cc);
    m.effects.push_back(std::make_shared<WindowForce>(w.coordinate, w.phase, fitted_force));
    return m;
  };
  try {
    refit(
        c, {rc.recal}, co,
        [&](const CalibrationResult& rr) {
          fitted_force = rr.params.back().value;
          return with_config(x.scoring, [&](const config::Config& cc) { return apply_fit(apply_fit(cc, rc.cal), rr); });
        },
        control_build, 1);
  } catch (const SimulationError& e) {
    c.refitted = false;
    c.failure = Failure{"control", to_string(c.cause), e.what()};
  }
}

// The refit of effect candidate c with the calibration parameters (`threads` threads).
void refit_effect(const Context& x, const Recalibration& rc, const Refitter& refit, int threads, CandidateFit& c) {
  CalibrationOptions co = x.base;
  co.fit = x.base.fit;
  co.threads = threads;
  const std::string& effect = c.cause.effect;
  const auto keys = fitted_keys(effect);
  co.fit.insert(co.fit.end(), keys.begin(), keys.end());
  // Two starts, the effect where the screen left it in both: the calibration parameters
  // where the nominal fit left them, and at their nominal values (the nominal fit may have
  // bent them to mimic the effect, e.g. a stiffer, more damped backstop for a rail
  // friction: a basin the joint fit should also be tried outside of).
  const std::map<std::string, double> start = c.params;
  const auto from_recal =
      with_config(rc.recal, [&](const config::Config& cc) { return with_effect(cc, effect, start); });
  const auto from_nominal =
      with_config(x.fit, [&](const config::Config& cc) { return with_effect(cc, effect, start); });
  try {
    const auto r = refit(
        c, {from_recal, from_nominal}, co,
        [&](const CalibrationResult& rr) {
          return with_config(x.scoring, [&](const config::Config& cc) {
            return apply_fit(with_effect(apply_fit(cc, rc.cal), effect, start), rr);
          });
        },
        x.build, keys.size());
    c.config = apply_fit(from_recal.front().config, r);
  } catch (const SimulationError& e) {
    c.refitted = false;
    c.failure = Failure{"refit", effect, e.what()};
    x.say("  " + effect + ": the refit failed (" + std::string(e.what()) + ")");
  }
}

// Step 6: the best screened candidates refitted, and the generic control, side by side.
void refit_candidates(const Context& x, const Recalibration& rc, const Refitter& refit,
                      const std::vector<ExtraCause>& causes, const std::vector<ForceWindow>& forces,
                      std::vector<CandidateFit>& candidates, CandidateFit& control) {
  const auto start_one = [&](const CandidateFit& c) {
    if (c.failure) return false;                                   // its screen failed: nothing to start from
    if (x.out_of_time("refit", to_string(c.cause))) return false;  // stays screened only
    x.say("refitting " + to_string(c.cause) + " with the calibration parameters");
    return true;
  };
  const auto refit_one = [&](CandidateFit& c, int threads) {
    if (c.cause.kind == CauseKind::Effect) return refit_effect(x, rc, refit, threads, c);
    try {
      refit_extra(x, rc, refit, *extra_named(causes, c.cause), threads, c);
    } catch (const SimulationError& e) {
      c.refitted = false;
      c.failure = Failure{"refit", to_string(c.cause), e.what()};
    }
  };
  // The best n_refit, then the control (last, so that a spent budget lists it after them).
  control = CandidateFit{};
  control.cause = CauseId::of_control(std::nullopt);
  const size_t n_refit = std::min<size_t>(static_cast<size_t>(std::max(0, x.o.refit)), candidates.size());
  const size_t window = forces.empty() ? 0 : control_window(forces);
  x.side_by_side(
      n_refit + 1,
      [&](size_t i) {
        if (i < n_refit) return start_one(candidates[i]);
        if (x.out_of_time("control", "the generic control") || forces.empty()) return false;  // not refitted
        const Window w = all_windows()[window];
        control.cause = CauseId::of_control(ControlWindow{kCoordinates[static_cast<size_t>(w.coordinate)],
                                                          results::phase_names()[static_cast<size_t>(w.phase)]});
        x.say("refitting the generic control (" + w.name() + ")");
        return true;
      },
      [&](size_t i, int threads) {
        if (i < n_refit) return refit_one(candidates[i], threads);
        refit_control(x, rc, refit, forces, window, threads, control);
      });
  // The two lag forms of one channel (a pure delay and a first-order low-pass of the same time
  // constant) look alike on slow signals and differ only in the impacts' transients, where the
  // screen from no lag sees little: a refitted lag brings the other form of its channel, started
  // at its fitted time, so that the joint fits tell them apart.
  std::vector<CandidateFit*> siblings;
  for (size_t i = 0; i < n_refit; ++i) {
    const CandidateFit& c = candidates[i];
    if (!c.refitted || c.cause.kind != CauseKind::Sensor || !c.cause.fault->lag_sibling) continue;
    const ExtraCause* cause = extra_named(causes, c.cause);
    const SensorFaultRow* other = find_sensor_fault(c.cause.fault->lag_sibling);
    const ExtraCause* sibling =
        cause && other ? extra_named(causes, CauseId::of_sensor(*other, c.cause.channel)) : nullptr;
    if (!sibling) continue;
    const auto it = std::find_if(candidates.begin() + static_cast<std::ptrdiff_t>(n_refit), candidates.end(),
                                 [&](const CandidateFit& f) { return f.cause == sibling->id; });
    if (it == candidates.end() || it->refitted || std::find(siblings.begin(), siblings.end(), &*it) != siblings.end())
      continue;
    const double lag = c.params.at(cause->var.name);
    it->params[sibling->var.name] = std::clamp(lag, sibling->var.lower, sibling->var.upper);
    siblings.push_back(&*it);
  }
  x.side_by_side(
      siblings.size(), [&](size_t i) { return start_one(*siblings[i]); },
      [&](size_t i, int threads) { refit_one(*siblings[i], threads); });
  // Refitted first, by held-out gap; then the screened ones, by screen; failed screens last.
  std::stable_sort(candidates.begin(), candidates.end(), [](const CandidateFit& a, const CandidateFit& b) {
    if (a.refitted != b.refitted) return a.refitted;
    if (a.refitted) return a.heldout_gap < b.heldout_gap;
    const bool screened_a = !a.failure || a.failure->step != "screen";
    const bool screened_b = !b.failure || b.failure->step != "screen";
    if (screened_a != screened_b) return screened_a;
    return a.screen_reduction > b.screen_reduction;
  });
}

// ---------------------------------------------------------------------------------------
// Step 6b: a compound gap. The gap the first cause leaves is localised again (the best other
// candidates re-screened on top of its refitted model); the best of those refitted jointly with
// it and the calibration parameters, scored on the held-out files; kept if the gap shrinks.
// ---------------------------------------------------------------------------------------

// `to` with the calibration parameters of `from`.
config::Config with_calibration_of(const config::Config& from, config::Config to) {
  for (const auto& path : default_fit_keys()) {
    const config::Key* k = config::find_key_path(path);
    if (const auto v = k ? k->get(from) : std::nullopt) k->set(to, *v);
  }
  return to;
}

// A configuration with the library effects among `fits` switched on at their values.
config::Config with_effects(config::Config c, const std::vector<const CandidateFit*>& fits) {
  for (const auto* f : fits)
    if (f->cause.kind == CauseKind::Effect) c = with_effect(c, f->cause.effect, f->params);
  return c;
}

void second_cause(const Context& x, const Recalibration& rc, const Refitter& refit,
                  const std::vector<ExtraCause>& causes, Diagnosis& out) {
  const Thresholds& T = x.o.thresholds;
  const CandidateFit* first =
      !out.candidates.empty() && out.candidates.front().refitted ? &out.candidates.front() : nullptr;
  if (!first || first->heldout_shrink < T.partial_shrink || first->heldout_gap <= T.attributed_gap) return;
  const std::string first_name = to_string(first->cause);
  if (x.out_of_time("second", "on top of " + first_name)) return;
  const ExtraCause* first_extra = extra_named(causes, first->cause);
  const double first_value = first_extra ? first->params.at(first_extra->var.name) : 0.0;
  // The first cause fixed where its refit left it, on every fitting file.
  const auto first_fixed = with_config(
      x.fit, [&](const config::Config& cc) { return with_effects(with_calibration_of(first->config, cc), {first}); });
  BuildFn first_build = x.build;
  if (first_extra && first_extra->id.kind == CauseKind::Parameter)
    first_build = [&](const config::Config& cc) {
      model::Model m = x.build(cc);
      apply_parameter(m, *first_extra, first_value);
      return m;
    };
  ObserveFn first_observe;
  if (first_extra && first_extra->id.kind == CauseKind::Sensor)
    chain_sensor(first_observe, {first_extra, 0, &first_value});
  double first_cost = 0.0;
  {
    CalibrationOptions co = x.base;
    co.fit.clear();
    co.build_model = first_build;
    co.observe_extra = first_observe;
    co.solver.max_iterations = 1;
    first_cost = calibrate(first_fixed, co).cost;
  }
  // Re-screen: the pool's own parameters on top of the first, side by side.
  struct Pick {
    CandidateFit fit;
    double reduction = 0;
  };
  std::vector<const CandidateFit*> pool;
  for (const auto& c : out.candidates) {
    if (x.o.second_pool > 0 && static_cast<int>(pool.size()) >= x.o.second_pool) break;
    if (&c == first || c.failure || c.cause.kind == CauseKind::Control || c.cause == first->cause) continue;
    pool.push_back(&c);
  }
  std::vector<std::optional<Pick>> screened(pool.size());
  std::vector<std::optional<Failure>> screen_failed(pool.size());
  x.side_by_side(
      pool.size(),
      [&](size_t i) {
        const std::string what = to_string(pool[i]->cause) + " on top of " + first_name;
        if (x.out_of_time("second", what)) return false;
        x.say("re-screening " + what);
        return true;
      },
      [&](size_t i, int threads) {
        const CandidateFit& c = *pool[i];
        const ExtraCause* extra = extra_named(causes, c.cause);
        CalibrationOptions co = x.base;
        co.fit.clear();
        co.threads = threads;
        co.build_model = first_build;
        co.observe_extra = first_observe;
        co.solver.max_iterations = std::min(x.o.max_iterations, 6);
        Pick p{c, 0.0};
        try {
          std::vector<Experiment> exps = first_fixed;
          if (extra) {
            attach(co, *extra, extra->var.start);
          } else {
            co.fit = fitted_keys(c.cause.effect);
            exps = with_config(first_fixed, [&](const config::Config& cc) { return with_effect(cc, c.cause.effect); });
          }
          const CalibrationResult r = calibrate(exps, co);
          p.reduction = first_cost > 0.0 ? 1.0 - r.cost / first_cost : 0.0;
          p.fit.params.clear();
          for (const auto& fp : r.params) p.fit.params[fp.key.substr(fp.key.rfind('.') + 1)] = fp.value;
          screened[i] = std::move(p);
        } catch (const SimulationError& e) {
          screen_failed[i] = Failure{"second", to_string(c.cause), e.what()};
        }
      });
  std::vector<Pick> picks;
  for (size_t i = 0; i < pool.size(); ++i) {
    if (screen_failed[i]) out.failures.push_back(*screen_failed[i]);
    if (screened[i]) picks.push_back(std::move(*screened[i]));
  }
  std::stable_sort(picks.begin(), picks.end(), [](const Pick& a, const Pick& b) { return a.reduction > b.reduction; });
  // The joint refits: the second_refit best picks, and any further one that the re-screen ranks
  // near the best (at least half its reduction, up to second_refit_max): look-alikes of the
  // true second (a P_max scale, t_m and a gas after-effect on top of a spring preload) re-screen
  // within a few percent of each other, and only the joint fit tells them apart.
  int n_joint = std::min<int>(x.o.second_refit, static_cast<int>(picks.size()));
  while (n_joint < std::min<int>(x.o.second_refit_max, static_cast<int>(picks.size())) &&
         picks[static_cast<size_t>(n_joint)].reduction >= 0.5 * picks.front().reduction)
    ++n_joint;
  // The joint fit of causes a and b with the calibration parameters, from a's refitted point:
  // both as fitted jointly (their params, ci95, at_bound), b's heldout_gap that of both and its
  // heldout_shrink its own (1 - gap of both / gap of a alone); `joint` the pair's own record
  // (second_tried). No pair where the model fails (`failure`).
  struct Pair {
    CandidateFit first, second;
  };
  struct Joint {
    std::optional<Pair> pair;
    CandidateFit joint;
    std::optional<Failure> failure;
  };
  const auto joint_fit = [&](const CandidateFit& a, const CandidateFit& b, int threads) {
    const ExtraCause* a_extra = extra_named(causes, a.cause);
    const ExtraCause* b_extra = extra_named(causes, b.cause);
    Joint out_j;
    CandidateFit& joint = out_j.joint;
    joint.cause = CauseId::of_pair(a.cause, b.cause);
    CalibrationOptions co = x.base;
    co.fit = x.base.fit;
    co.threads = threads;
    size_t k_extra = 0;
    for (const auto* c : {&a, &b}) {
      if (c->cause.kind != CauseKind::Effect) continue;
      const auto keys = fitted_keys(c->cause.effect);
      co.fit.insert(co.fit.end(), keys.begin(), keys.end());
      k_extra += keys.size();
    }
    std::vector<const ExtraCause*> extras;
    std::vector<double> fitted;
    for (const auto& [c, e] : {std::pair{&a, a_extra}, std::pair{&b, b_extra}})
      if (e) {
        extras.push_back(e);
        fitted.push_back(c->params.at(e->var.name));
        attach(co, *e, fitted.back());
        ++k_extra;
      }
    const BuildFn build = [&](const config::Config& cc) {
      model::Model m = x.build(cc);
      for (size_t j = 0; j < extras.size(); ++j)
        if (extras[j]->id.kind == CauseKind::Parameter) apply_parameter(m, *extras[j], fitted[j]);
      return m;
    };
    ObserveFn obs;
    for (size_t j = 0; j < extras.size(); ++j)
      if (extras[j]->id.kind == CauseKind::Sensor) chain_sensor(obs, {extras[j], 0, &fitted[j]});
    const std::vector<const CandidateFit*> both{&a, &b};
    const auto start = with_config(
        x.fit, [&](const config::Config& cc) { return with_effects(with_calibration_of(a.config, cc), both); });
    try {
      const CalibrationResult r = refit(
          joint, {start}, co,
          [&](const CalibrationResult& rr) {
            for (size_t j = 0; j < extras.size(); ++j)
              fitted[j] = rr.params[rr.params.size() - extras.size() + j].value;
            return with_config(x.scoring, [&](const config::Config& cc) {
              return apply_fit(with_effects(apply_fit(cc, rc.cal), both), rr);
            });
          },
          build, k_extra, obs);
      // Each cause's own parameters from the joint fit (the extra variables come last, a's
      // before b's).
      const auto own = [&](const CandidateFit& c, const ExtraCause* extra, size_t from_end) {
        CandidateFit f = c;
        f.refitted = true;
        f.params.clear();
        f.ci95.clear();
        f.at_bound.clear();
        for (size_t j = 0; j < r.params.size(); ++j) {
          const auto& fp = r.params[j];
          const bool mine =
              extra ? j == r.params.size() - from_end : fp.key.starts_with("effects." + c.cause.effect + ".");
          if (!mine) continue;
          const std::string pname = fp.key.substr(fp.key.rfind('.') + 1);
          f.params[pname] = fp.value;
          if ((fp.lo95 || fp.hi95) && !r.budget_exhausted) f.ci95[pname] = interval_of(fp);
          if (fp.at_bound) f.at_bound.push_back(pname);
        }
        return f;
      };
      CandidateFit s2 = own(b, b_extra, 1);
      CandidateFit s1 = own(a, a_extra, b_extra ? 2 : 1);
      s2.fit_gap = joint.fit_gap;
      s2.heldout_gap = joint.heldout_gap;
      s2.delta_bic = joint.delta_bic;
      s2.heldout_values = joint.heldout_values;
      s2.heldout_shrink = a.heldout_gap > 0.0 ? 1.0 - joint.heldout_gap / a.heldout_gap : 0.0;
      joint.heldout_shrink = s2.heldout_shrink;
      out_j.pair = Pair{std::move(s1), std::move(s2)};
    } catch (const SimulationError& e) {
      out_j.failure = Failure{"second", to_string(joint.cause), e.what()};
    }
    return out_j;
  };
  // The pairs (a, b) fitted side by side; each tried one recorded in order (second_tried, or a
  // failure). None where the budget is spent.
  const auto joint_fits = [&](const std::vector<std::pair<const CandidateFit*, const CandidateFit*>>& ab) {
    std::vector<std::optional<Joint>> done(ab.size());
    x.side_by_side(
        ab.size(),
        [&](size_t i) {
          const std::string what = to_string(ab[i].first->cause) + " and " + to_string(ab[i].second->cause);
          if (x.out_of_time("second", what + " jointly")) return false;
          x.say("refitting " + what + " jointly");
          return true;
        },
        [&](size_t i, int threads) { done[i] = joint_fit(*ab[i].first, *ab[i].second, threads); });
    std::vector<std::optional<Pair>> pairs(ab.size());
    for (size_t i = 0; i < ab.size(); ++i) {
      if (!done[i]) continue;
      if (done[i]->failure) {
        out.failures.push_back(*done[i]->failure);
        continue;
      }
      out.second_tried.push_back(done[i]->joint);
      pairs[i] = std::move(done[i]->pair);
    }
    return pairs;
  };
  std::vector<std::pair<const CandidateFit*, const CandidateFit*>> tries;
  for (int i = 0; i < n_joint && picks[static_cast<size_t>(i)].reduction > 0.0; ++i)
    tries.emplace_back(first, &picks[static_cast<size_t>(i)].fit);
  std::vector<Pair> pairs;  // each joint fit, as fitted
  for (auto& p : joint_fits(tries))
    if (p) pairs.push_back(std::move(*p));
  const Pair* kept_pair = nullptr;
  for (const auto& p : pairs)
    if (p.second.heldout_shrink >= T.second_shrink &&
        (!kept_pair || p.second.heldout_gap < kept_pair->second.heldout_gap))
      kept_pair = &p;
  if (!kept_pair) return;
  const CandidateFit* kept = &kept_pair->second;
  out.second = *kept;
  out.first_in_pair = kept_pair->first;
  // Seconds that explain what remains about as well (within ambiguous_margin of the kept one's
  // own shrink, none caged): named beside it, as the first's rivals are.
  for (const auto& p : pairs)
    if (const CandidateFit& s2 = p.second; &s2 != kept && s2.heldout_shrink >= T.second_shrink &&
                                           s2.heldout_shrink >= kept->heldout_shrink - T.ambiguous_margin &&
                                           caged(s2).empty())
      out.second_alternatives.push_back(s2.cause);
  // The first's look-alikes (alone within ambiguous_margin of its shrink: a rail friction beside
  // a spring preload) refitted jointly with the kept second: one that explains as much with it
  // is named beside the first, since the data cannot tell which of the two it is.
  const double pair_gap = kept->heldout_gap;
  const CauseId second_name = kept->cause;
  const CandidateFit second_fit = *kept;
  std::vector<const CandidateFit*> rivals;
  for (size_t i = 1; i < out.candidates.size() && rivals.size() < 2; ++i) {
    const CandidateFit& c = out.candidates[i];
    if (!c.refitted || c.failure || c.cause == second_name ||
        c.heldout_shrink < first->heldout_shrink - T.ambiguous_margin || c.heldout_shrink < T.partial_shrink)
      continue;
    rivals.push_back(&c);
  }
  tries.clear();
  for (const auto* c : rivals) tries.emplace_back(c, &second_fit);
  const auto with_rivals = joint_fits(tries);
  const double reference = out.recalibrated_heldout_gap;
  for (size_t i = 0; i < rivals.size(); ++i)
    if (with_rivals[i] && reference > 0.0 &&
        with_rivals[i]->second.heldout_gap <= pair_gap + T.ambiguous_margin * reference)
      out.first_alternatives.push_back(rivals[i]->cause);
}

// Overlays of nominal, recalibrated and best candidate on the scoring files.
std::vector<Overlay> overlays(const Context& x, const Reference& ref, const std::vector<CandidateFit>& candidates) {
  const CandidateFit* best = !candidates.empty() && candidates.front().refitted ? &candidates.front() : nullptr;
  std::vector<Overlay> out;
  for (size_t f = 0; f < x.scoring.size(); ++f) {
    Overlay ov;
    ov.file = x.scoring[f].data.name;
    ov.channels = x.scoring[f].data.channels;
    ov.t = x.scoring[f].data.t;
    ov.data = x.scoring[f].data.values;
    ov.nominal = ref.nominal.values[f];
    ov.recalibrated = ref.recalibrated.values[f];
    if (best && f < best->heldout_values.size()) ov.best = best->heldout_values[f];
    out.push_back(std::move(ov));
  }
  return out;
}

}  // namespace

// Step 7: the verdict, from the ranked candidates and the control.
Verdict decide(const Diagnosis& d, const Thresholds& T, bool no_gap, bool has_holdout) {
  Verdict v;
  if (!d.localization.empty()) v.where = d.localization.front();
  if (no_gap) {
    v.status = VerdictStatus::NoGap;
    return v;
  }
  const CandidateFit* best = !d.candidates.empty() && d.candidates.front().refitted ? &d.candidates.front() : nullptr;
  // Both at the noise floor, the shrink (capped at 1) cannot separate the best from the
  // control: the tie goes to the named explanation, never against it.
  const auto at_noise = [&](const CandidateFit& c) { return c.refitted && c.heldout_gap <= T.attributed_gap; };
  const bool tie_at_noise = best && at_noise(*best) && at_noise(d.control);
  if (!best || best->heldout_shrink < T.partial_shrink ||
      (!covers(*best, d.control) && !tie_at_noise &&
       best->heldout_shrink < d.control.heldout_shrink + T.control_margin)) {
    v.status = VerdictStatus::NotExplained;
    return v;
  }
  v.cause = best->cause;
  v.params = best->params;
  v.ci95 = best->ci95;
  v.heldout_shrink = best->heldout_shrink;
  // Within scatter: a second effect predicts the held-out data about as well; or the two
  // rank the other way round in sample (the second fits the fitting files better) while
  // the second still explains a real part of the held-out gap.
  const CandidateFit* rival = nullptr;
  for (size_t i = 1; i < d.candidates.size() && !rival; ++i) {
    const CandidateFit& c = d.candidates[i];
    if (!c.refitted || (d.second && c.cause == d.second->cause)) continue;  // a co-cause is no rival
    if (c.heldout_shrink >= best->heldout_shrink - T.ambiguous_margin && c.heldout_shrink >= T.attributed_shrink) {
      rival = &c;
    } else if (has_holdout && c.fit_gap < best->fit_gap && c.heldout_shrink >= T.partial_shrink) {
      rival = &c;
      v.ranking_reversed = true;
    }
  }
  if (rival) {
    v.status = VerdictStatus::Ambiguous;
    v.alternatives.push_back(rival->cause);
    for (size_t i = 1; i < d.candidates.size(); ++i)
      if (&d.candidates[i] != rival && d.candidates[i].refitted &&
          d.candidates[i].heldout_shrink >= best->heldout_shrink - T.ambiguous_margin)
        v.alternatives.push_back(d.candidates[i].cause);
    v.separate = {best->cause, rival->cause};
    return v;
  }
  // The causes kept: the best, and a second where a compound gap was found.
  const auto cause_of = [](const CandidateFit& c) { return Cause{c.cause, c.params, c.ci95, c.heldout_shrink}; };
  const CandidateFit* second = d.second ? &*d.second : nullptr;
  // With a second cause, the first's parameters are those of the joint fit (alone, it also
  // absorbed some of the second's signature).
  if (second && d.first_in_pair) {
    v.params = d.first_in_pair->params;
    v.ci95 = d.first_in_pair->ci95;
    v.effects.push_back(cause_of(*d.first_in_pair));
    v.effects.back().heldout_shrink = best->heldout_shrink;
  } else {
    v.effects.push_back(cause_of(*best));
  }
  if (second) v.effects.push_back(cause_of(*second));
  if (second) v.second_alternatives = d.second_alternatives;
  if (second) v.first_alternatives = d.first_alternatives;
  // What remains after every cause kept, and whether any of them is caged.
  const double left = second ? second->heldout_gap : best->heldout_gap;
  const CandidateFit& first = second && d.first_in_pair ? *d.first_in_pair : *best;
  const bool any_caged = !caged(first).empty() || (second && !caged(*second).empty());
  const double shrink =
      second && d.recalibrated_heldout_gap > 0.0 ? 1.0 - left / d.recalibrated_heldout_gap : best->heldout_shrink;
  const bool near_noise = left <= T.attributed_gap || shrink >= T.dominant_shrink;
  v.status =
      shrink >= T.attributed_shrink && near_noise && !any_caged ? VerdictStatus::Attributed : VerdictStatus::Partial;
  return v;
}

const char* to_string(VerdictStatus s) {
  switch (s) {
    case VerdictStatus::NoGap:
      return "no_gap";
    case VerdictStatus::Attributed:
      return "attributed";
    case VerdictStatus::Ambiguous:
      return "ambiguous";
    case VerdictStatus::Partial:
      return "partial";
    case VerdictStatus::NotExplained:
      return "not_explained";
  }
  return "not_explained";
}

double gap_of(double ss, std::size_t n) {
  if (n == 0) return 0.0;
  return std::sqrt(std::max(0.0, ss / static_cast<double>(n) - 1.0));
}

Diagnosis diagnose(const std::vector<Experiment>& fit, const std::vector<Experiment>& holdout,
                   const DiagnoseOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  if (fit.empty()) throw InputError("diagnose: no --data file given");
  for (const auto& c : o.candidates) model::effect_spec(c);  // unknown names: InputError
  const bool has_holdout = !holdout.empty();
  // Every file's grid within the limits before any fit (the fits check theirs again).
  for (const auto* files : {&fit, &holdout})
    for (const auto& e : *files)
      check_observation_size(e.config.run_limits, e.data, scoring_observation(o.max_time_offset));
  Context x{fit, has_holdout ? holdout : fit, has_holdout, o, {}, {}, {}};
  // The candidates are switched on in the configuration, so the model must honour its effects.
  x.build = o.build_model ? o.build_model : BuildFn(config::build_model);
  x.candidates = !o.effects ? std::vector<std::string>{} : o.candidates.empty() ? model::effect_names() : o.candidates;
  x.base.fit_time_offset = true;
  x.base.max_time_offset = o.max_time_offset;
  x.base.threads = o.threads;
  x.base.build_model = x.build;
  x.base.solver.max_iterations = o.max_iterations;
  if (o.wall_budget_s > 0.0)  // every fit stops at its best point when the budget is spent
    x.base.solver.deadline = wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                         std::chrono::duration<double>(o.wall_budget_s));

  Diagnosis out;
  out.budget.limit_s = o.wall_budget_s > 0.0 ? o.wall_budget_s : 0.0;
  x.started = wall0;
  x.budget = &out.budget;
  for (const auto& e : fit) out.fit_files.push_back(e.data.name);
  for (const auto& e : x.scoring) out.scoring_files.push_back(e.data.name);
  out.scoring = has_holdout ? "holdout" : "in-sample (no --holdout files)";
  {
    std::vector<std::string> all;
    for (const auto& e : fit) all.insert(all.end(), e.data.channels.begin(), e.data.channels.end());
    out.channels = model::ordered_channels(all);
  }

  auto lap0 = wall0;
  const auto lap = [&](const char* step) {
    const auto now = std::chrono::steady_clock::now();
    out.step_times.emplace_back(step, std::chrono::duration<double>(now - lap0).count());
    lap0 = now;
  };
  // 1-2: align and calibrate.
  std::tie(out.start_gap, out.gap_before) = gap_before_calibration(x, out.channels);
  std::vector<std::string> unseen;
  x.base.fit = visible_keys(x, unseen);
  std::vector<std::pair<std::string, std::string>> held;  // key, why
  for (const auto& k : unseen) held.emplace_back(k, "the channels barely see it (under one noise unit per e-fold)");
  // One start first: the keys it leaves on a bound are held before any global search is spent.
  Recalibration rc = align_and_calibrate(x, false);
  if (const auto more = held_after_calibration(rc.cal, fit.front().config.params); !more.empty()) {
    std::vector<std::string> keep;
    for (const auto& k : x.base.fit)
      if (std::none_of(more.begin(), more.end(), [&](const auto& m) { return m.first == k; })) keep.push_back(k);
    x.base.fit = keep;
    held.insert(held.end(), more.begin(), more.end());
    x.say("holding " + std::to_string(more.size()) + " key(s) the data cannot pin down at their configured values");
    rc = align_and_calibrate(x, true);
  } else {
    search_globally(x, rc);
  }
  for (const auto& [k, why] : held) {
    x.say("held at its configured value (" + why + "): " + k);
    const config::Key* key = config::find_key_path(k);
    out.held.push_back({k, key ? std::get<double>(*key->get(fit.front().config)) : 0.0, why});
  }
  x.unfinished(rc.cal, "the nominal recalibration");
  out.calibration = rc.cal;
  out.global_recalibration = rc.global;
  out.recalibrated_gap = rc.gap;
  lap("calibration");
  // 3: localise.
  Localisation loc = localise(x, rc, out.channels);
  out.gap_after = std::move(loc.gap_after);
  out.localization = std::move(loc.ranked);
  out.max_z = loc.max_z;
  out.features = std::move(loc.features);
  out.phase_spans = std::move(loc.phase_spans);
  const Reference ref = score_reference(x, rc);
  out.nominal_heldout_gap = ref.nominal.gap;
  out.recalibrated_heldout_gap = ref.recalibrated.gap;
  const bool no_gap = is_no_gap(o.thresholds, rc, ref, out.max_z);
  lap("localise");
  // 4: reconstruct.
  if (!x.out_of_time("reconstruct", "the missing generalized force"))
    out.forces = reconstruct(x, rc, out.phase_spans, out.failures);
  lap("reconstruct");
  // 5: screen (library effects, then the parameter and sensor candidates).
  const std::vector<ExtraCause> causes = extra_causes(out.channels, o);
  out.candidates = screen(x, rc, causes);
  lap("screen");
  // 6: refit the best screened candidates and the generic control; score them.
  if (!no_gap) {
    const Refitter refit(x, rc, ref);
    refit_candidates(x, rc, refit, causes, out.forces, out.candidates, out.control);
    lap("refit");
    second_cause(x, rc, refit, causes, out);
    lap("second");
  }
  for (const auto& c : out.candidates)
    if (c.failure) out.failures.push_back(*c.failure);
  if (out.control.failure) out.failures.push_back(*out.control.failure);
  out.overlays = overlays(x, ref, out.candidates);
  // 7: the verdict.
  out.verdict = decide(out, o.thresholds, no_gap, has_holdout);
  lap("verdict");
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

}  // namespace recoil::analysis
