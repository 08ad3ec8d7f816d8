#include "analysis/diagnose.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

#include <Eigen/SVD>

#include "analysis/observe.h"
#include "analysis/parallel.h"
#include "common/error.h"
#include "common/units.h"
#include "config/schema.h"
#include "model/breech.h"
#include "model/effect_library.h"
#include "results/phases.h"

namespace recoil::analysis {
namespace {

constexpr double kZ95 = 1.959963984540054;
const std::vector<std::string> kCoordinates{"phi", "x_r", "y_r", "s"};

// ---------------------------------------------------------------------------------------
// The phase of the firing cycle an effect sees (INTERFACE.md phase names), decided from the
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
  ObserveOptions oo;
  oo.subdivisions = 4;
  oo.max_offset = max_offset;
  return observe(m, e.data, offset, oo);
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

// The gap of `e` (configurations as given) with only each file's time offset refitted:
// the held-out score.
Score score(const std::vector<Experiment>& e, const BuildFn& build, const DiagnoseOptions& o) {
  CalibrationOptions co;
  co.fit.clear();
  co.fit_time_offset = true;
  co.max_time_offset = o.max_time_offset;
  co.threads = o.threads;
  co.build_model = build;
  co.solver.max_iterations = 8;
  const CalibrationResult r = calibrate(e, co);
  Score s;
  s.gap = gap_of(2.0 * r.cost, r.residuals);
  s.n = r.residuals;
  for (const auto& f : r.files) s.offsets.push_back(f.time_offset.value_or(0.0));
  for (size_t f = 0; f < e.size(); ++f)
    s.values.push_back(observe_at(e[f], e[f].config, s.offsets[f], o.max_time_offset, build).values);
  return s;
}

double main_value_ci(const CandidateFit& c, const std::string& param, double& lo, double& hi) {
  const auto it = c.ci95.find(param);
  lo = it != c.ci95.end() ? it->second.first : std::numeric_limits<double>::quiet_NaN();
  hi = it != c.ci95.end() ? it->second.second : std::numeric_limits<double>::quiet_NaN();
  return c.params.at(param);
}

std::string human(const std::string& effect) {
  std::string s = effect;
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}

std::string number(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string quantity(double si, units::Dim dim) {
  const auto& d = units::display(dim);
  std::string s = number(si * d.scale);
  if (!d.symbol.empty() && d.symbol != "-") s += " " + std::string(d.symbol);
  return s;
}

// "feed resistance of 28 N (22-34 N)"
std::string effect_phrase(const CandidateFit& c) {
  const auto& spec = model::effect_spec(c.effect);
  std::string s = human(c.effect);
  std::string parts;
  for (const auto& p : spec.params) {
    if (!p.fitted || !c.params.count(p.name)) continue;
    double lo, hi;
    const double v = main_value_ci(c, p.name, lo, hi);
    std::string part = p.name + " = " + quantity(v, p.dim);
    if (std::isfinite(lo)) {
      // As many digits as it takes for the interval's ends to differ (at most 6).
      const auto& d = units::display(p.dim);
      int digits = 3;
      while (digits < 6 && number(lo * d.scale, digits) == number(hi * d.scale, digits)) ++digits;
      part += " (95 %: " + number(lo * d.scale, digits) + " to " + number(hi * d.scale, digits) + ")";
    }
    parts += (parts.empty() ? "" : ", ") + part;
  }
  return parts.empty() ? s : s + " with " + parts;
}

// What would tell two effects apart (GAP.md, "ambiguous").
std::string separating_experiment(const std::string& a, const std::string& b) {
  auto has = [&](const char* n) { return a == n || b == n; };
  if (has("feed_resistance")) return "firing with an empty magazine (no cartridge to strip and chamber)";
  if (has("hammer_cocking")) return "a cycle with the hammer already cocked (single action)";
  if (has("gas_aftereffect")) return "a load with another pressure at bullet exit (e.g. a longer barrel)";
  if (has("muscle_reaction")) return "a shot from a machine rest, without the hand's reaction";
  if (has("hand_hardening")) return "a lighter load, with smaller hand deflections";
  if (has("return_bounce")) return "a record of the slide at lock-up at a higher frame rate";
  if (has("rail_friction") || has("spring_preload"))
    return "a slow hand-cycled stroke measured both ways (friction reverses with the stroke, a preload does not)";
  return "an experiment with another load or spring";
}

// Whether the control's window (a coordinate in a phase) lies inside the candidate's declared
// signature. Then the control is the generic form of that very effect in its main phase (a
// constant force where the effect acts), not a rival explanation: a tie with it cannot count
// against the effect, whose form also says what happens outside that window. A control
// outside the signature that does as well shows that the gap is not that effect's.
bool covers(const CandidateFit& candidate, const CandidateFit& control) {
  const auto* spec = model::find_effect_spec(candidate.effect);
  const std::string w = control.effect.substr(control.effect.find(':') + 1);  // "s@counter_recoil"
  const size_t at = w.find('@');
  if (!spec || at == std::string::npos) return false;
  const auto& sig = spec->signature;
  return std::find(sig.coordinates.begin(), sig.coordinates.end(), w.substr(0, at)) != sig.coordinates.end() &&
         std::find(sig.phases.begin(), sig.phases.end(), w.substr(at + 1)) != sig.phases.end();
}

}  // namespace

double gap_of(double ss, std::size_t n) {
  if (n == 0) return 0.0;
  return std::sqrt(std::max(0.0, ss / static_cast<double>(n) - 1.0));
}

Diagnosis diagnose(const std::vector<Experiment>& fit, const std::vector<Experiment>& holdout,
                   const DiagnoseOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  if (fit.empty()) throw InputError("diagnose: no --data file given");
  // The candidates are switched on in the configuration, so the model must honour its effects.
  const BuildFn build = o.build_model ? o.build_model : BuildFn(config::build_model);
  auto say = [&](const std::string& m) {
    if (o.progress) o.progress(m);
  };
  for (const auto& c : o.candidates) model::effect_spec(c);  // unknown names: InputError
  const std::vector<std::string> candidates = o.candidates.empty() ? model::effect_names() : o.candidates;

  Diagnosis out;
  for (const auto& e : fit) out.fit_files.push_back(e.data.name);
  const bool has_holdout = !holdout.empty();
  const std::vector<Experiment>& scoring = has_holdout ? holdout : fit;
  for (const auto& e : scoring) out.scoring_files.push_back(e.data.name);
  out.scoring = has_holdout ? "holdout" : "in-sample (no --holdout files)";
  {
    std::vector<std::string> all;
    for (const auto& e : fit) all.insert(all.end(), e.data.channels.begin(), e.data.channels.end());
    out.channels = model::ordered_channels(all);
  }

  CalibrationOptions base;
  base.fit_time_offset = true;
  base.max_time_offset = o.max_time_offset;
  base.threads = o.threads;
  base.build_model = build;
  base.solver.max_iterations = o.max_iterations;

  // 1-2: align and calibrate the nominal model.
  say("calibrating the nominal model on " + std::to_string(fit.size()) + " file(s)");
  {
    std::vector<FileResiduals> before;
    for (const auto& e : fit) before.push_back(residuals_of(e, e.config, 0.0, 0.0, build));
    size_t n = 0;
    const double ss = sum_of_squares(before, n);
    out.start_gap = gap_of(ss, n);
    out.gap_before = gap_map(fit, before, out.channels);
  }
  out.calibration = calibrate(fit, base);
  const CalibrationResult& cal = out.calibration;
  out.recalibrated_gap = gap_of(2.0 * cal.cost, cal.residuals);
  const auto recal = with_config(fit, [&](const config::Config& c) { return apply_fit(c, cal); });

  // 3: localise.
  say("localising the gap (channel x phase)");
  std::vector<FileResiduals> after;
  for (size_t f = 0; f < fit.size(); ++f) {
    const double offset = cal.files[f].time_offset.value_or(0.0);
    after.push_back(residuals_of(recal[f], recal[f].config, offset, std::abs(offset), build));
  }
  out.gap_after = gap_map(fit, after, out.channels);
  out.localization = out.gap_after;
  std::stable_sort(out.localization.begin(), out.localization.end(),
                   [](const GapCell& a, const GapCell& b) { return a.share > b.share; });
  out.localization.erase(
      std::remove_if(out.localization.begin(), out.localization.end(), [](const GapCell& c) { return c.n == 0; }),
      out.localization.end());
  for (const auto& c : out.gap_after) out.max_z = std::max(out.max_z, c.z);
  for (size_t f = 0; f < fit.size(); ++f) add_features(recal[f], after[f].model, out.features);
  for (const auto& s : after.front().spans)
    if (s.shot == 0) out.phase_spans.push_back({s.name, {s.t0, s.t1}});

  // Scoring of the nominal and recalibrated models.
  say("scoring the nominal model on " + std::string(has_holdout ? "the held-out files" : "the fitting files"));
  const Score nominal_score = score(scoring, build, o);
  const auto scoring_recal = with_config(scoring, [&](const config::Config& c) { return apply_fit(c, cal); });
  const Score recal_score = score(scoring_recal, build, o);
  out.nominal_heldout_gap = nominal_score.gap;
  out.recalibrated_heldout_gap = recal_score.gap;

  const auto& T = o.thresholds;
  // A gap at the noise level: g below the threshold, or mean(r^2) - 1 within four of its own
  // standard deviations under pure noise (sqrt(2 / n)), so the test does not tighten as a
  // record grows shorter; and no cell stands out.
  auto at_noise = [&](double g, std::size_t n) {
    return g < T.no_gap || g * g < 4.0 * std::sqrt(2.0 / static_cast<double>(std::max<std::size_t>(n, 1)));
  };
  const bool no_gap = at_noise(out.recalibrated_gap, cal.residuals) &&
                      at_noise(out.recalibrated_heldout_gap, recal_score.n) && out.max_z < T.no_gap_z;

  // 4: reconstruct the missing generalized force: a constant force per coordinate x phase
  // window, by linear least squares on the output sensitivities at the recalibrated point,
  // together with the calibration directions (so that no force is credited with what the
  // calibration parameters already explain). No derivative of the data is taken.
  say("reconstructing the missing generalized force");
  const auto windows = all_windows();
  {
    std::vector<double> offsets;
    for (const auto& f : cal.files) offsets.push_back(f.time_offset.value_or(0.0));
    const auto stack = [&](const std::function<config::Config(size_t)>& cfg, const std::vector<double>& off,
                           const std::shared_ptr<const model::Effect>& extra) {
      std::vector<double> r;
      for (size_t f = 0; f < recal.size(); ++f)
        for (const auto& ch : residuals_of(recal[f], cfg(f), off[f], o.max_time_offset, build, extra).r)
          r.insert(r.end(), ch.begin(), ch.end());
      return Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size())).eval();
    };
    const auto base_cfg = [&](size_t f) { return recal[f].config; };
    const Eigen::VectorXd r0 = stack(base_cfg, offsets, nullptr);
    const auto& keys = default_fit_keys();
    const size_t nw = windows.size(), nk = keys.size(), nf = offsets.size();
    const size_t ncol = nw + nk + nf;
    Eigen::MatrixXd J(r0.size(), static_cast<Eigen::Index>(ncol));
    std::vector<char> ok(ncol, 1);
    parallel_for(ncol, thread_count(o.threads), [&](size_t j) {
      try {
        Eigen::VectorXd rj;
        double h = 1.0;
        if (j < nw) {
          h = force_scale(windows[j].coordinate);
          rj = stack(base_cfg, offsets, std::make_shared<WindowForce>(windows[j].coordinate, windows[j].phase, h));
        } else if (j < nw + nk) {
          const std::string& path = keys[j - nw];
          const config::Key* k = config::find_key(path.substr(0, path.rfind('.')), path.substr(path.rfind('.') + 1));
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
      } catch (const SimulationError&) {
        ok[j] = 0;
      }
    });
    for (size_t j = 0; j < ncol; ++j)
      if (!ok[j]) J.col(static_cast<Eigen::Index>(j)).setZero();
    // Per coordinate (its windows are far less collinear with each other than with the other
    // coordinates' windows in the same short phase): solve min |r0 + J_c x| by SVD over its
    // windows and the calibration directions (rank-revealing: windows the data do not see get
    // no force), standard errors from s^2 (J_c^T J_c)^-1.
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
      const Eigen::VectorXd x = -svd.solve(r0);
      const Eigen::VectorXd r1 = r0 + Jc * x;
      const double dof = std::max(1.0, static_cast<double>(r0.size()) - static_cast<double>(svd.rank()));
      const double s2 = r1.squaredNorm() / dof;
      const Eigen::VectorXd& sv = svd.singularValues();
      const Eigen::MatrixXd& V = svd.matrixV();
      say("  " + kCoordinates[static_cast<size_t>(coord)] + " windows: cost " + number(0.5 * r0.squaredNorm()) +
          " -> " + number(0.5 * r1.squaredNorm()));
      for (size_t k = 0; k < nc; ++k) {
        const size_t j = cols[k];
        ForceWindow fw;
        fw.coordinate = kCoordinates[static_cast<size_t>(coord)];
        fw.phase = results::phase_names()[static_cast<size_t>(windows[j].phase)];
        const bool seen = ok[j] && J.col(static_cast<Eigen::Index>(j)).norm() > 0.0;
        double var = 0.0;
        for (Eigen::Index i = 0; i < svd.rank(); ++i)
          var += V(static_cast<Eigen::Index>(k), i) * V(static_cast<Eigen::Index>(k), i) / (sv[i] * sv[i]);
        fw.force = seen ? x[static_cast<Eigen::Index>(k)] : 0.0;
        fw.se = seen ? std::sqrt(s2 * var) : std::numeric_limits<double>::infinity();
        fw.reduction = r0.squaredNorm() > 0.0 ? 1.0 - r1.squaredNorm() / r0.squaredNorm() : 0.0;
        for (const auto& [name, span] : out.phase_spans)
          if (name == fw.phase) {
            fw.t0 = span.first;
            fw.t1 = span.second;
            fw.duration = span.second - span.first;
          }
        fw.impulse = fw.force * fw.duration;
        out.forces.push_back(fw);
      }
    }
  }

  // 5: screen every candidate: its own parameters only, on top of the recalibrated model.
  size_t n_fit = 0;
  for (const auto& e : fit)
    for (const auto& col : e.data.values) n_fit += col.size();
  const double log_n = std::log(static_cast<double>(n_fit));
  for (const auto& name : candidates) {
    say("screening " + name);
    CandidateFit c;
    c.effect = name;
    CalibrationOptions co = base;
    co.fit = fitted_keys(name);
    co.solver.max_iterations = std::min(o.max_iterations, 8);
    try {
      const auto exps = with_config(recal, [&](const config::Config& x) { return with_effect(x, name); });
      const CalibrationResult r = calibrate(exps, co);
      c.screen_reduction = cal.cost > 0.0 ? 1.0 - r.cost / cal.cost : 0.0;
      c.config = apply_fit(exps.front().config, r);
      for (const auto& p : r.params) c.params[p.key.substr(p.key.rfind('.') + 1)] = p.value;
    } catch (const SimulationError&) {
      c.screen_reduction = 0.0;
    }
    out.candidates.push_back(std::move(c));
  }
  std::stable_sort(out.candidates.begin(), out.candidates.end(), [](const CandidateFit& a, const CandidateFit& b) {
    return a.screen_reduction > b.screen_reduction;
  });

  // 6: refit the best screened candidates jointly with the calibration parameters; score them.
  // `starts`: the same experiments from different start points (multi-start); the fit of
  // the lowest cost is kept. A start where the model fails is skipped.
  auto refit = [&](CandidateFit& c, const std::vector<std::vector<Experiment>>& starts, CalibrationOptions co,
                   const std::function<std::vector<Experiment>(const CalibrationResult&)>& scoring_of,
                   const BuildFn& scoring_build, size_t k_extra) {
    std::optional<CalibrationResult> best_fit;
    std::string failure;
    for (const auto& exps : starts) {
      try {
        CalibrationResult r = calibrate(exps, co);
        if (!best_fit || r.cost < best_fit->cost) best_fit = std::move(r);
      } catch (const SimulationError& e) {
        failure = e.what();
      }
    }
    if (!best_fit) throw SimulationError(failure);
    const CalibrationResult& r = *best_fit;
    c.refitted = true;
    c.fit_gap = gap_of(2.0 * r.cost, r.residuals);
    c.delta_bic = 2.0 * (r.cost - cal.cost) + static_cast<double>(k_extra) * log_n;
    c.params.clear();
    for (const auto& p : r.params) {
      if (std::find(default_fit_keys().begin(), default_fit_keys().end(), p.key) != default_fit_keys().end()) continue;
      const std::string pname = p.key.substr(p.key.rfind('.') + 1);
      c.params[pname] = p.value;
      if (p.lo95) c.ci95[pname] = {*p.lo95, *p.hi95};
      if (p.at_bound) c.at_bound.push_back(pname);
    }
    const Score s = score(scoring_of(r), scoring_build, o);
    c.heldout_gap = s.gap;
    c.heldout_values = s.values;
    c.heldout_shrink = out.recalibrated_heldout_gap > 0.0 ? 1.0 - s.gap / out.recalibrated_heldout_gap : 0.0;
    return r;
  };
  const int n_refit = std::min<int>(o.refit, static_cast<int>(out.candidates.size()));
  for (int i = 0; i < n_refit && !no_gap; ++i) {
    CandidateFit& c = out.candidates[static_cast<size_t>(i)];
    say("refitting " + c.effect + " with the calibration parameters");
    CalibrationOptions co = base;
    co.fit = default_fit_keys();
    const auto keys = fitted_keys(c.effect);
    co.fit.insert(co.fit.end(), keys.begin(), keys.end());
    // Two starts, the effect where the screen left it in both: the calibration parameters
    // where the nominal fit left them, and at their nominal values (the nominal fit may have
    // bent them to mimic the effect, e.g. a stiffer, more damped backstop for a rail
    // friction: a basin the joint fit should also be tried outside of).
    const std::map<std::string, double> start = c.params;
    const auto from_recal =
        with_config(recal, [&](const config::Config& x) { return with_effect(x, c.effect, start); });
    const auto from_nominal =
        with_config(fit, [&](const config::Config& x) { return with_effect(x, c.effect, start); });
    try {
      const auto r = refit(
          c, {from_recal, from_nominal}, co,
          [&](const CalibrationResult& rr) {
            return with_config(scoring, [&](const config::Config& x) {
              return apply_fit(with_effect(apply_fit(x, cal), c.effect, start), rr);
            });
          },
          build, keys.size());
      c.config = apply_fit(from_recal.front().config, r);
    } catch (const SimulationError& e) {
      c.refitted = false;
      say("  " + c.effect + ": the refit failed (" + std::string(e.what()) + ")");
    }
  }
  // Refitted first, by held-out gap; then the screened ones, by screen.
  std::stable_sort(out.candidates.begin(), out.candidates.end(), [](const CandidateFit& a, const CandidateFit& b) {
    if (a.refitted != b.refitted) return a.refitted;
    if (a.refitted) return a.heldout_gap < b.heldout_gap;
    return a.screen_reduction > b.screen_reduction;
  });

  // The generic control: one constant force on the window of the largest reconstructed gap.
  if (!no_gap) {
    // The coordinate whose windows explain most, and in it the window of the largest z.
    double best_red = -1.0;
    for (const auto& f : out.forces) best_red = std::max(best_red, f.reduction);
    size_t best = 0;
    double best_z = -1.0;
    for (size_t j = 0; j < out.forces.size(); ++j) {
      if (out.forces[j].reduction < best_red) continue;
      const double z = std::isfinite(out.forces[j].se) && out.forces[j].se > 0.0
                           ? std::abs(out.forces[j].force) / out.forces[j].se
                           : 0.0;
      if (z > best_z) best_z = z, best = j;
    }
    const Window w = windows[best];
    CandidateFit& c = out.control;
    c.effect = "control:" + w.name();
    say("refitting the generic control (" + w.name() + ")");
    CalibrationOptions co = base;
    co.fit = default_fit_keys();
    const double sc = force_scale(w.coordinate);
    co.extra.push_back({"F", out.forces[best].force, -1e4 * sc, 1e4 * sc, sc});
    co.add_extra = [w](model::Model& m, const std::vector<double>& v) {
      m.effects.push_back(std::make_shared<WindowForce>(w.coordinate, w.phase, v[0]));
    };
    double fitted_force = 0.0;
    BuildFn control_build = [&](const config::Config& x) {
      model::Model m = build(x);
      m.effects.push_back(std::make_shared<WindowForce>(w.coordinate, w.phase, fitted_force));
      return m;
    };
    try {
      refit(
          c, {recal}, co,
          [&](const CalibrationResult& rr) {
            fitted_force = rr.params.back().value;
            return with_config(scoring, [&](const config::Config& x) { return apply_fit(apply_fit(x, cal), rr); });
          },
          control_build, 1);
    } catch (const SimulationError&) {
      c.refitted = false;
    }
  }

  // Overlays of nominal, recalibrated and best candidate on the scoring files.
  const CandidateFit* best =
      !out.candidates.empty() && out.candidates.front().refitted ? &out.candidates.front() : nullptr;
  for (size_t f = 0; f < scoring.size(); ++f) {
    Overlay ov;
    ov.file = scoring[f].data.name;
    ov.channels = scoring[f].data.channels;
    ov.t = scoring[f].data.t;
    ov.data = scoring[f].data.values;
    ov.nominal = nominal_score.values[f];
    ov.recalibrated = recal_score.values[f];
    if (best && f < best->heldout_values.size()) ov.best = best->heldout_values[f];
    out.overlays.push_back(std::move(ov));
  }

  // 7: the verdict.
  Verdict& v = out.verdict;
  if (!out.localization.empty()) {
    const GapCell& top = out.localization.front();
    v.where = results::phase_label(top.phase) + ", in " + top.channel;
  }
  const std::string shrink_text = [](double s) { return number(100.0 * s) + " %"; }(best ? best->heldout_shrink : 0.0);
  if (no_gap) {
    v.status = "no_gap";
    v.sentence = "No gap: the recalibrated nominal model explains the " +
                 std::string(has_holdout ? "fitting and the held-out data" : "data") + " to their noise (gap " +
                 number(std::max(out.recalibrated_gap, out.recalibrated_heldout_gap)) +
                 " noise RMS); no unmodelled effect is needed.";
  } else if (!best || best->heldout_shrink < T.partial_shrink ||
             (!covers(*best, out.control) && best->heldout_shrink < out.control.heldout_shrink + T.control_margin)) {
    v.status = "not_explained";
    v.sentence = "The gap lies in " + v.where + "; no library effect explains it better than a generic " +
                 out.control.effect.substr(8) + " force (best: " + (best ? human(best->effect) : std::string("none")) +
                 ", held-out shrink " + shrink_text + "; control " + number(100.0 * out.control.heldout_shrink) +
                 " %); see the reconstructed force.";
  } else {
    v.effect = best->effect;
    v.params = best->params;
    v.ci95 = best->ci95;
    v.heldout_shrink = best->heldout_shrink;
    // Within scatter: a second effect predicts the held-out data about as well; or the two
    // rank the other way round in sample (the second fits the fitting files better) while
    // the second still explains a real part of the held-out gap.
    const CandidateFit* rival = nullptr;
    bool reversed = false;
    for (size_t i = 1; i < out.candidates.size() && !rival; ++i) {
      const CandidateFit& c = out.candidates[i];
      if (!c.refitted) continue;
      if (c.heldout_shrink >= best->heldout_shrink - T.ambiguous_margin && c.heldout_shrink >= T.attributed_shrink) {
        rival = &c;
      } else if (has_holdout && c.fit_gap < best->fit_gap && c.heldout_shrink >= T.partial_shrink) {
        rival = &c;
        reversed = true;
      }
    }
    if (rival) {
      v.status = "ambiguous";
      v.alternatives.push_back(rival->effect);
      for (size_t i = 1; i < out.candidates.size(); ++i)
        if (&out.candidates[i] != rival && out.candidates[i].refitted &&
            out.candidates[i].heldout_shrink >= best->heldout_shrink - T.ambiguous_margin)
          v.alternatives.push_back(out.candidates[i].effect);
      v.separating_experiment = separating_experiment(best->effect, rival->effect);
      v.sentence =
          "The gap lies in " + v.where + "; " + human(best->effect) + " and " + human(rival->effect) +
          (reversed ? " rank differently in and out of sample (held-out shrink " + shrink_text + " and " +
                          number(100.0 * rival->heldout_shrink) + " %, the second fitting the fitting files better)"
                    : " explain it about equally well (held-out shrink " + shrink_text + " and " +
                          number(100.0 * rival->heldout_shrink) + " %)") +
          "; " + v.separating_experiment + " would tell them apart.";
    } else if (best->heldout_shrink >= T.attributed_shrink && best->at_bound.empty()) {
      v.status = "attributed";
      v.sentence = "The gap lies in " + v.where + "; " + effect_phrase(*best) + " explains it; adding it shrinks the " +
                   (has_holdout ? "held-out" : "in-sample") + " gap by " + shrink_text + ".";
    } else {
      v.status = "partial";
      v.sentence = "The gap lies in " + v.where + "; " + effect_phrase(*best) +
                   " explains part of it: adding it shrinks the " + (has_holdout ? "held-out" : "in-sample") +
                   " gap by " + shrink_text + ", and " + number(best->heldout_gap) + " noise RMS remain" +
                   (best->at_bound.empty() ? "" : " (a parameter ends on its bound)") + ".";
    }
  }
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

}  // namespace recoil::analysis
