// The fit behind calibrate(): its variables, the files' weights, and the least-squares problem
// over every experiment (residuals in noise units, the Jacobian by parallel forward differences).
#include "analysis/calibration_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "analysis/parallel.h"
#include "common/budget_clock.h"
#include "common/error.h"
#include "common/limits.h"
#include "common/text.h"
#include "config/loader.h"
#include "results/phases.h"

namespace recoil::analysis::calibration {

Variable make_variable(const config::Key& k, double start, double factor) {
  Variable v;
  v.key = &k;
  v.name = k.path();
  v.start = start;
  if (k.rule.lo >= 0.0 && start > 0.0) {
    v.lower = start / factor;
    v.upper = start * factor;
  } else if (std::isfinite(k.rule.lo) && std::isfinite(k.rule.hi) && k.rule.hi > k.rule.lo) {
    // Signed with a declared range (an effect's parameter): linear within that range, the
    // physics' bounds, never a cage of +-factor around wherever the start happens to be.
    v.log_space = false;
    v.scale = std::max(std::abs(start), 0.01 * (k.rule.hi - k.rule.lo));
    v.lower = k.rule.lo;
    v.upper = k.rule.hi;
  } else {
    // Signed (or zero) start: linear, within +-factor of its magnitude (or of 1 SI unit).
    v.log_space = false;
    v.scale = start != 0.0 ? std::abs(start) : 1.0;
    v.lower = start - factor * v.scale;
    v.upper = start + factor * v.scale;
  }
  v.lower = std::max(v.lower, k.rule.lo);
  v.upper = std::min(v.upper, k.rule.hi);
  return v;
}

FileWeights weights(const config::Measurement& d) {
  FileWeights w;
  for (size_t c = 0; c < d.channels.size(); ++c) {
    if (auto it = d.sigma.find(d.channels[c]); it != d.sigma.end()) {
      w.sigma.push_back(it->second);
      w.given.push_back(true);
      continue;
    }
    const auto [lo, hi] = std::minmax_element(d.values[c].begin(), d.values[c].end());
    const double range = *hi - *lo;
    if (!(range > 0.0))
      throw InputError(d.name + ": channel " + d.channels[c] +
                       " is constant, so its default noise (1 % of its range) is zero: give '# sigma." + d.channels[c] +
                       ": <value>'");
    w.sigma.push_back(0.01 * range);
    w.given.push_back(false);
  }
  return w;
}

Fit::Fit(const std::vector<Experiment>& e, const CalibrationOptions& o) : e_(e), o_(o) {
  if (e_.empty()) throw InputError("calibrate: no measurement file given");
  build_ = o_.build_model ? o_.build_model : [](const config::Config& c) { return model::Model{c.params, {}}; };
  if (o_.fit.empty() && o_.extra.empty() && !o_.fit_time_offset) throw InputError("--fit: no parameter to fit");
  for (const auto& path : o_.fit.empty() ? std::vector<std::string>{} : resolve_fit_keys(o_.fit)) {
    const config::Key& k = key_of(path);
    // A key the experiments set themselves cannot also be one shared fitted value.
    for (const auto& x : e_)
      for (size_t i = 0; i < x.data.sets.size(); ++i)
        if (x.data.sets[i].starts_with(path + "="))
          throw InputError(x.data.name + ":" + std::to_string(x.data.set_lines[i]) + ": set: " + path +
                           " is fitted (--fit), so a file may not set it");
    const auto value = k.get(e_.front().config);
    if (!value)
      throw InputError("--fit " + path +
                       ": the effect is off in the configuration (give one of its "
                       "parameters in [" +
                       k.section + "] to switch it on)");
    const double start = std::get<double>(*value);
    vars_.push_back(make_variable(k, start, o_.bound_factor));
  }
  keyed_ = vars_.size();
  if (!o_.extra.empty() && !o_.add_extra && !o_.observe_extra)
    throw InputError("calibrate: extra fit variables need add_extra or observe_extra");
  for (const auto& x : o_.extra) {
    Variable v;
    v.name = x.name;
    v.start = x.start;
    v.lower = x.lower;
    v.upper = x.upper;
    v.log_space = false;
    v.scale = x.scale;
    vars_.push_back(v);
  }
  for (const auto& x : e_) {
    w_.push_back(weights(x.data));
    size_t n = 0;
    for (const auto& col : x.data.values) n += col.size();
    offsets_.push_back(m_);
    m_ += n;
  }
  n_ = vars_.size() + (o_.fit_time_offset ? e_.size() : 0);
  if (m_ < n_)
    throw InputError("calibrate: " + std::to_string(m_) + " samples cannot determine " + std::to_string(n_) +
                     " unknowns");
  oo_.subdivisions = o_.fit_time_offset ? 4 : 1;
  oo_.max_offset = o_.fit_time_offset ? o_.max_time_offset : 0.0;
  // The grids the fit will allocate, before it starts (docs/limits.md, "Memory model"): each
  // file's observation, and the fit's residuals and Jacobian over every data sample.
  for (const auto& x : e_) check_observation_size(x.config.run_limits, x.data, oo_);
  enforce("the fit's data: rows x channels of every --data file", static_cast<double>(m_), "data samples",
          "max_samples", e_.front().config.run_limits.max_samples);
  double grid = 0;
  for (const auto& x : e_) {
    const ObservationGrid g = observation_grid(x.data, oo_.max_offset, oo_);
    grid = std::max(grid, config::grid_samples(g.t_end, g.dt_out));
  }
  config::check_memory(e_.front().config.run_limits,
                       "the fit: " + std::to_string(m_) + " data samples x " + std::to_string(n_) + " unknowns, " +
                           text::shortest(grid) + " grid samples on " + std::to_string(threads()) + " threads",
                       fit_memory(static_cast<double>(m_), static_cast<double>(n_), grid, threads()));
  if (o_.fit_time_offset && o_.time_offset_start.size() == e_.size())
    offset_start_ = o_.time_offset_start;
  else if (o_.fit_time_offset && o_.scan_time_offsets && o_.max_time_offset > 0.0)
    offset_start_ = scanned_offsets();
}

int Fit::threads() const { return thread_count(o_.threads); }

const config::Key& Fit::key_of(const std::string& path) {
  const size_t dot = path.rfind('.');
  return *config::find_key(path.substr(0, dot), path.substr(dot + 1));
}

LeastSquaresProblem Fit::problem() const {
  std::vector<size_t> all(n_);
  std::iota(all.begin(), all.end(), size_t{0});
  return problem(all, start());
}

LeastSquaresProblem Fit::problem(const std::vector<size_t>& free, const VectorXd& held) const {
  LeastSquaresProblem p;
  const auto nf = static_cast<Eigen::Index>(free.size());
  p.lower.resize(nf);
  p.upper.resize(nf);
  for (Eigen::Index i = 0; i < nf; ++i) {
    const size_t j = free[static_cast<size_t>(i)];
    p.lower[i] = lower(j);
    p.upper[i] = upper(j);
  }
  const auto full = [free, held](const VectorXd& v) {
    VectorXd u = held;
    for (size_t i = 0; i < free.size(); ++i) u[static_cast<Eigen::Index>(free[i])] = v[static_cast<Eigen::Index>(i)];
    return u;
  };
  // Residuals: the files in parallel. Jacobian: the columns in parallel (each column
  // evaluates every file serially), so both cores are busy in either phase.
  p.residuals = [this, full](const VectorXd& v, VectorXd& r) { return residuals(full(v), r, threads()); };
  const VectorXd ub = p.upper;
  p.jacobian = [this, full, nf, ub](const VectorXd& v, const VectorXd& r, MatrixXd& J) {
    J.resize(static_cast<Eigen::Index>(m_), nf);
    std::vector<char> ok(static_cast<size_t>(nf), 0);
    parallel_for(static_cast<size_t>(nf), threads(), [&](size_t i) {
      VectorXd vp = v;
      // Step inwards at an upper bound, so the point stays in the box.
      double h = o_.fd_step;
      const auto ii = static_cast<Eigen::Index>(i);
      if (vp[ii] + h > ub[ii]) h = -h;
      vp[ii] += h;
      VectorXd rp;
      ok[i] = residuals(full(vp), rp, 1);
      if (ok[i]) J.col(ii) = (rp - r) / h;
    });
    return std::all_of(ok.begin(), ok.end(), [](char c) { return c != 0; });
  };
  return p;
}

VectorXd Fit::start() const {
  VectorXd u = VectorXd::Zero(static_cast<Eigen::Index>(n_));
  for (size_t j = 0; j < vars_.size(); ++j) u[j] = vars_[j].u_of(vars_[j].start);
  if (o_.fit_time_offset)
    for (size_t f = 0; f < e_.size() && f < offset_start_.size(); ++f)
      u[static_cast<Eigen::Index>(vars_.size() + f)] =
          std::clamp(offset_start_[f], -o_.max_time_offset, o_.max_time_offset) / kOffsetScale;
  return u;
}

// Each file's offset scanned over its range at the configuration's values (kOffsetScanPoints
// evenly spaced, the best refined by the parabola through it and its neighbours). Started at 0,
// a file whose clock is off by 18 us and that holds an accelerometer (the impacts' jumps of
// 1000 g and more move by 18 us) runs the search into a soft-backstop basin before the offset
// has moved (issue 26); started at the scan's best it does not.
std::vector<double> Fit::scanned_offsets() const {
  constexpr int kPoints = kOffsetScanPoints;
  std::vector<double> best(e_.size(), 0.0);
  VectorXd u0 = VectorXd::Zero(static_cast<Eigen::Index>(n_));
  for (size_t j = 0; j < vars_.size(); ++j) u0[j] = vars_[j].u_of(vars_[j].start);
  const auto offset_of = [&](double k) { return o_.max_time_offset * (2.0 * k / (kPoints - 1) - 1.0); };
  std::vector<double> cost(e_.size() * kPoints, std::numeric_limits<double>::infinity());
  parallel_for(cost.size(), threads(), [&](size_t i) {
    const size_t f = i / kPoints;
    VectorXd u = u0;
    u[static_cast<Eigen::Index>(vars_.size() + f)] = offset_of(static_cast<double>(i % kPoints)) / kOffsetScale;
    try {
      const Observation obs = observe_at(f, u);
      const auto& d = e_[f].data;
      double c = 0.0;
      for (size_t ch = 0; ch < d.channels.size(); ++ch)
        for (size_t s = 0; s < d.t.size(); ++s) {
          const double r = (obs.values[ch][s] - d.values[ch][s]) / w_[f].sigma[ch];
          c += r * r;
        }
      if (std::isfinite(c)) cost[i] = c;
    } catch (const SimulationError&) {  // an offset where the model fails: not a start
    }
  });
  for (size_t f = 0; f < e_.size(); ++f) {
    const double* c = cost.data() + f * kPoints;
    const auto k = static_cast<int>(std::min_element(c, c + kPoints) - c);
    if (!std::isfinite(c[k])) continue;
    double at = k;
    if (k > 0 && k < kPoints - 1 && std::isfinite(c[k - 1]) && std::isfinite(c[k + 1])) {
      const double curvature = c[k - 1] - 2.0 * c[k] + c[k + 1];
      if (curvature > 0.0) at += std::clamp(0.5 * (c[k - 1] - c[k + 1]) / curvature, -0.5, 0.5);
    }
    best[f] = offset_of(at);
  }
  return best;
}

VectorXd Fit::start_point(int k, double spread) const {
  VectorXd u = start();
  if (k == 0) return u;
  static const int primes[] = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71, 73, 79};
  const double half = std::log(std::max(spread, 1.0));
  for (size_t j = 0; j < keyed_; ++j) {
    const int base = primes[j % (sizeof primes / sizeof primes[0])];
    double h = 0.0, f = 1.0;
    for (int i = k; i > 0; i /= base) h += (f /= base) * (i % base);
    const auto jj = static_cast<Eigen::Index>(j);
    u[jj] = std::clamp(u[jj] + (2.0 * h - 1.0) * half, vars_[j].u_of(vars_[j].lower), vars_[j].u_of(vars_[j].upper));
  }
  return u;
}

std::optional<config::Config> Fit::config_at(size_t f, const VectorXd& u) const {
  config::Config c = e_[f].config;
  for (size_t j = 0; j < keyed_; ++j) {
    const double x = vars_[j].value(u[j]);
    if (!vars_[j].key->rule.admits(x)) return std::nullopt;
    vars_[j].key->set(c, config::Value{x});
  }
  for (const auto& rule : config::cross_rules())
    if (rule.check(c)) return std::nullopt;
  c.params.rtol = o_.rtol;
  c.params.atol = o_.atol;
  return c;
}

double Fit::offset_at(size_t f, const VectorXd& u) const {
  return o_.fit_time_offset ? u[static_cast<Eigen::Index>(vars_.size() + f)] * kOffsetScale : 0.0;
}

Observation Fit::observe_at(size_t f, const VectorXd& u, bool grid) const {
  const auto c = config_at(f, u);
  if (!c) throw SimulationError("parameters outside the schema's rules");
  model::Model m = build_(*c);
  std::vector<double> extra;
  for (size_t j = keyed_; j < vars_.size(); ++j) extra.push_back(vars_[j].value(u[static_cast<Eigen::Index>(j)]));
  if (!extra.empty() && o_.add_extra) o_.add_extra(m, extra);
  ObserveOptions oo = oo_;
  oo.at_samples = !grid;
  oo.trace = grid;
  budget::evaluation_done();
  if (o_.observe_extra) return o_.observe_extra(m, e_[f].data, offset_at(f, u), oo, extra);
  return observe(m, e_[f].data, offset_at(f, u), oo);
}

bool Fit::residuals(const VectorXd& u, VectorXd& r, int threads) const {
  r.resize(static_cast<Eigen::Index>(m_));
  std::vector<char> ok(e_.size(), 0);
  parallel_for(e_.size(), threads, [&](size_t f) {
    try {
      const Observation obs = observe_at(f, u);
      const auto& d = e_[f].data;
      Eigen::Index k = static_cast<Eigen::Index>(offsets_[f]);
      for (size_t c = 0; c < d.channels.size(); ++c)
        for (size_t i = 0; i < d.t.size(); ++i) r[k++] = (obs.values[c][i] - d.values[c][i]) / w_[f].sigma[c];
      ok[f] = r.segment(static_cast<Eigen::Index>(offsets_[f]), k - static_cast<Eigen::Index>(offsets_[f])).allFinite();
    } catch (const SimulationError&) {
      ok[f] = 0;  // a trial point where the model fails: an infinite cost for the solver
    }
  });
  return std::all_of(ok.begin(), ok.end(), [](char c) { return c != 0; });
}

std::vector<model::Phase> Fit::sample_phases(size_t f, const Observation& obs, const VectorXd& u) const {
  const auto& d = e_[f].data;
  const auto spans = results::phases(obs.result, d.t.back() + offset_at(f, u));
  std::vector<model::Phase> out(d.t.size());
  for (size_t i = 0; i < d.t.size(); ++i)  // before the first shot: at rest, as in recovery
    out[i] = results::phase_of(spans, d.t[i] + offset_at(f, u)).value_or(model::Phase::recovery);
  return out;
}

std::vector<size_t> Fit::group(config::Group g) const {
  std::vector<size_t> out;
  for (size_t j = 0; j < keyed_; ++j)
    if (vars_[j].key->group == g) out.push_back(j);
  return out;
}

}  // namespace recoil::analysis::calibration
