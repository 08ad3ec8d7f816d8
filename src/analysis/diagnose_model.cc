// The models, residuals and scores every step of the diagnosis evaluates (diagnose_steps.h).
#include "analysis/diagnose_steps.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <optional>

#include <Eigen/SVD>

#include "analysis/parallel.h"
#include "common/error.h"
#include "config/schema.h"
#include "model/breech.h"
#include "model/channels.h"
#include "model/effect_library.h"

namespace recoil::analysis::detail {
namespace {

/// A constant generalized force on one coordinate during one phase: the basis of the
/// reconstructed force and of the generic control. The phase is the one an effect sees
/// (model::phase_of), decided from the simulator's own state, so the force switches exactly at
/// the switching surfaces and breakpoints, where the integrator restarts: smooth within a phase.
class WindowForce : public model::Effect {
 public:
  WindowForce(Window w, double value) : window_(w), value_(value) {}
  std::string name() const override { return "window:" + window_.name(); }
  model::Vec4 force(const model::Params& p, const model::Vec4&, const model::Vec4&,
                    const model::EffectContext& c) const override {
    model::Vec4 f = model::Vec4::Zero();
    if (model::phase_of(p, c) == window_.phase) f[static_cast<Eigen::Index>(model::index(window_.coordinate))] = value_;
    return f;
  }

 private:
  Window window_;
  double value_;
};

}  // namespace

std::shared_ptr<const model::Effect> window_force(model::Coordinate coordinate, model::Phase phase, double value) {
  return std::make_shared<WindowForce>(Window{coordinate, phase}, value);
}

std::vector<Window> all_windows() {
  std::vector<Window> w;
  for (const auto c : model::all<model::Coordinate>())
    for (const auto ph : model::all<model::Phase>())
      if (!(c == model::Coordinate::s && ph == model::Phase::recovery)) w.push_back({c, ph});
  return w;
}

double force_scale(model::Coordinate coordinate) { return coordinate == model::Coordinate::phi ? 0.1 : 1.0; }

// ---------------------------------------------------------------------------------------
// Residuals of one experiment in noise units, with the phase of every sample.
// ---------------------------------------------------------------------------------------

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
                       const BuildFn& build, const std::shared_ptr<const model::Effect>& extra) {
  config::Config cc = c;
  cc.params.rtol = CalibrationOptions{}.rtol;
  cc.params.atol = CalibrationOptions{}.atol;
  model::Model m = build(cc);
  if (extra) m.effects.push_back(extra);
  return observe(m, e.data, offset, scoring_observation(max_offset));
}

FileResiduals residuals_of(const Experiment& e, const config::Config& c, double offset, double max_offset,
                           const BuildFn& build, const std::shared_ptr<const model::Effect>& extra) {
  const Observation obs = observe_at(e, c, offset, max_offset, build, extra);
  const auto sigma = noise_sigma(e.data);
  FileResiduals out;
  out.spans = results::phases(obs.result, e.data.t.back() + offset);
  for (double t : e.data.t)  // before the first shot: at rest, as in recovery
    out.phase.push_back(results::phase_of(out.spans, t + offset).value_or(model::Phase::recovery));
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
  constexpr auto phases = model::all<model::Phase>();
  std::vector<GapCell> cells;
  for (const auto& ch : channels)
    for (const auto ph : phases) cells.push_back({ch, ph, 0, 0, 0, 0});
  std::vector<double> ss(cells.size(), 0.0);
  for (size_t f = 0; f < e.size(); ++f)
    for (size_t c = 0; c < e[f].data.channels.size(); ++c) {
      const size_t row =
          static_cast<size_t>(std::find(channels.begin(), channels.end(), e[f].data.channels[c]) - channels.begin());
      for (size_t i = 0; i < res[f].r[c].size(); ++i) {
        const size_t k = row * phases.size() + model::index(res[f].phase[i]);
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
config::Config with_effect(config::Config c, const std::string& name, const std::map<std::string, double>& values) {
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

// The gap of `e` (configurations as given) with only each file's time offset refitted:
// the held-out score. `obs`: the measurement chain of a sensor candidate (unset: observe()).
// `threads`: <= 0, the diagnosis' own (o.threads).
Score score(const std::vector<Experiment>& e, const BuildFn& build, const DiagnoseOptions& o, const ObserveFn& obs,
            int threads, const std::vector<double>* offsets_from) {
  CalibrationOptions co;
  co.fit.clear();
  co.fit_time_offset = true;
  co.max_time_offset = o.max_time_offset;
  co.threads = threads > 0 ? threads : o.threads;
  if (offsets_from) co.time_offset_start = *offsets_from;  // else calibrate() scans them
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

std::vector<ExtraCause> extra_causes(const std::vector<std::string>& channels, const DiagnoseOptions& o,
                                     const model::Params& nominal) {
  std::vector<ExtraCause> out;
  std::vector<std::string> parameters = parameter_candidates();
  // A locked breech's own: the cam friction, and the locked travel (a lug or cam machined off
  // drawing moves the unlock). The barrel stop's coefficients are left out: a camera barely sees
  // them (docs/model.md, "Calibrating the locked breech").
  if (nominal.action == model::Action::ShortRecoil)
    parameters.insert(parameters.end(), {"barrel.b_cam", "barrel.d_free"});
  if (o.parameters)
    for (const auto& path : parameters) {
      ExtraCause c;
      c.key = config::find_key_path(path);
      if (!c.key) throw InputError("diagnose: no configuration key " + path);
      c.id = CauseId::of_parameter(path);
      c.relative = c.key->rule.lo >= 0.0;
      // A factor within -25 % .. +33 %, or a difference of +-10 mm (the offsets are lengths); a
      // friction coefficient, known to a factor at best, within a factor 4 either way.
      const bool friction = path == "barrel.b_cam";
      c.var = friction     ? ExtraVariable{"factor", 1.0, 0.25, 4.0, 0.1}
              : c.relative ? ExtraVariable{"factor", 1.0, 0.75, 4.0 / 3.0, 0.1}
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
  return std::find(sig.acts_on.begin(), sig.acts_on.end(), w.coordinate) != sig.acts_on.end() &&
         std::find(sig.acts_in.begin(), sig.acts_in.end(), w.phase) != sig.acts_in.end();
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

}  // namespace recoil::analysis::detail
