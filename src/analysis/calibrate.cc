#include "analysis/calibrate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/SVD>

#include "analysis/observe.h"
#include "analysis/parallel.h"
#include "common/error.h"
#include "common/text.h"
#include "config/schema.h"
#include "results/phases.h"

namespace recoil::analysis {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Sections whose keys do not describe the pistol: never fitted.
bool is_model_section(const std::string& section) {
  for (const char* s : {"", "series", "solver", "study", "report", "limits"})
    if (section == s) return false;
  return true;
}

// How a fitted key maps to its fit variable u.
struct Variable {
  const config::Key* key = nullptr;        // null: an extra variable
  std::string name;                        // the key path or the extra's name
  double start = 0, lower = 0, upper = 0;  // SI
  bool log_space = true;
  double scale = 1;  // linear: u = x / scale

  double value(double u) const { return log_space ? std::exp(u) : u * scale; }
  double u_of(double x) const { return log_space ? std::log(x) : x / scale; }
};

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

// Scale of the offset fit variable (s): u = delta / kOffsetScale keeps u of order 1.
constexpr double kOffsetScale = 1e-5;

// The weights of one file: 1 / sigma per channel.
struct FileWeights {
  std::vector<double> sigma;
  std::vector<bool> given;
};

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

class Fit {
 public:
  Fit(const std::vector<Experiment>& e, const CalibrationOptions& o) : e_(e), o_(o) {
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
  }

  size_t unknowns() const { return n_; }
  const std::vector<Variable>& vars() const { return vars_; }

  LeastSquaresProblem problem() const {
    LeastSquaresProblem p;
    p.lower.resize(static_cast<Eigen::Index>(n_));
    p.upper.resize(static_cast<Eigen::Index>(n_));
    for (size_t j = 0; j < n_; ++j) {
      if (j < vars_.size()) {
        p.lower[j] = vars_[j].u_of(vars_[j].lower);
        p.upper[j] = vars_[j].u_of(vars_[j].upper);
      } else {
        p.lower[j] = -o_.max_time_offset / kOffsetScale;
        p.upper[j] = o_.max_time_offset / kOffsetScale;
      }
    }
    // Residuals: the files in parallel. Jacobian: the columns in parallel (each column
    // evaluates every file serially), so both cores are busy in either phase.
    p.residuals = [this](const VectorXd& u, VectorXd& r) { return residuals(u, r, threads()); };
    p.jacobian = [this](const VectorXd& u, const VectorXd& r, MatrixXd& J) {
      J.resize(static_cast<Eigen::Index>(m_), static_cast<Eigen::Index>(n_));
      std::vector<char> ok(n_, 0);
      parallel_for(n_, threads(), [&](size_t j) {
        VectorXd up = u;
        // Step inwards at an upper bound, so the point stays in the box.
        double h = o_.fd_step;
        if (up[j] + h > upper(j)) h = -h;
        up[j] += h;
        VectorXd rp;
        ok[j] = residuals(up, rp, 1);
        if (ok[j]) J.col(static_cast<Eigen::Index>(j)) = (rp - r) / h;
      });
      return std::all_of(ok.begin(), ok.end(), [](char c) { return c != 0; });
    };
    return p;
  }

  VectorXd start() const {
    VectorXd u = VectorXd::Zero(static_cast<Eigen::Index>(n_));
    for (size_t j = 0; j < vars_.size(); ++j) u[j] = vars_[j].u_of(vars_[j].start);
    return u;
  }

  // Start point k of the global search: k = 0 the configuration's values; k >= 1 point k of
  // a Halton sequence over the keyed variables, +-ln(spread) around the start in log space
  // (+-ln(spread) scale units for a linear one), clamped into the bounds. Extras and time
  // offsets keep their start.
  VectorXd start_point(int k, double spread) const {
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

  // The configuration of experiment f at u; nullopt if a value breaks a rule of the schema.
  std::optional<config::Config> config_at(size_t f, const VectorXd& u) const {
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

  double offset_at(size_t f, const VectorXd& u) const {
    return o_.fit_time_offset ? u[static_cast<Eigen::Index>(vars_.size() + f)] * kOffsetScale : 0.0;
  }

  // The model's observation of experiment f at u. Throws SimulationError.
  Observation observe_at(size_t f, const VectorXd& u) const {
    const auto c = config_at(f, u);
    if (!c) throw SimulationError("parameters outside the schema's rules");
    model::Model m = build_(*c);
    std::vector<double> extra;
    for (size_t j = keyed_; j < vars_.size(); ++j) extra.push_back(vars_[j].value(u[static_cast<Eigen::Index>(j)]));
    if (!extra.empty() && o_.add_extra) o_.add_extra(m, extra);
    if (o_.observe_extra) return o_.observe_extra(m, e_[f].data, offset_at(f, u), oo_, extra);
    return observe(m, e_[f].data, offset_at(f, u), oo_);
  }

  bool residuals(const VectorXd& u, VectorXd& r, int threads) const {
    r.resize(static_cast<Eigen::Index>(m_));
    std::vector<char> ok(e_.size(), 0);
    parallel_for(e_.size(), threads, [&](size_t f) {
      try {
        const Observation obs = observe_at(f, u);
        const auto& d = e_[f].data;
        Eigen::Index k = static_cast<Eigen::Index>(offsets_[f]);
        for (size_t c = 0; c < d.channels.size(); ++c)
          for (size_t i = 0; i < d.t.size(); ++i) r[k++] = (obs.values[c][i] - d.values[c][i]) / w_[f].sigma[c];
        ok[f] =
            r.segment(static_cast<Eigen::Index>(offsets_[f]), k - static_cast<Eigen::Index>(offsets_[f])).allFinite();
      } catch (const SimulationError&) {
        ok[f] = 0;  // a trial point where the model fails: an infinite cost for the solver
      }
    });
    return std::all_of(ok.begin(), ok.end(), [](char c) { return c != 0; });
  }

  // Per-file and per-channel summaries, and the fitted model for plots.
  void summarise(const VectorXd& u, const VectorXd& r, CalibrationResult& out) const {
    std::vector<std::string> all;
    for (const auto& e : e_) all.insert(all.end(), e.data.channels.begin(), e.data.channels.end());
    const std::vector<std::string> pooled = model::ordered_channels(all);
    std::vector<double> pooled_sum(pooled.size(), 0.0);
    const auto& phase_names = results::phase_names();
    std::vector<double> cell_chi2(pooled.size() * phase_names.size(), 0.0);
    std::vector<size_t> cell_n(cell_chi2.size(), 0);
    std::vector<size_t> pooled_n(pooled_sum.size(), 0);
    std::vector<bool> pooled_given(pooled_sum.size(), true);
    double total = 0.0;
    for (size_t f = 0; f < e_.size(); ++f) {
      const auto& d = e_[f].data;
      FileFit ff;
      ff.name = d.name;
      double file_sum = 0.0;
      size_t file_n = 0;
      Eigen::Index k = static_cast<Eigen::Index>(offsets_[f]);
      for (size_t c = 0; c < d.channels.size(); ++c) {
        const auto n = static_cast<Eigen::Index>(d.t.size());
        const double sum = r.segment(k, n).squaredNorm();
        k += n;
        ff.channels.push_back({d.channels[c], std::sqrt(sum / n), d.t.size(), w_[f].sigma[c], w_[f].given[c]});
        file_sum += sum;
        file_n += d.t.size();
        for (size_t q = 0; q < pooled_sum.size(); ++q)
          if (pooled[q] == d.channels[c]) {
            pooled_sum[q] += sum;
            pooled_n[q] += d.t.size();
            pooled_given[q] = pooled_given[q] && w_[f].given[c];
          }
      }
      ff.nrmse = std::sqrt(file_sum / static_cast<double>(file_n));
      total += file_sum;
      if (o_.fit_time_offset) ff.time_offset = offset_at(f, u);

      // The fitted model on the simulator's grid, for the fit plot.
      try {
        const Observation obs = observe_at(f, u);
        const auto params = config_at(f, u)->params;
        for (const auto& s : obs.result.samples) {
          ff.model_t.push_back(s.t - offset_at(f, u));  // on the data's clock
        }
        ff.model_values.resize(d.channels.size());
        const std::vector<Probe> pr = probes(d);
        const double h = obs.result.samples.size() > 1 ? obs.result.samples[1].t : 1.0;
        for (size_t c = 0; c < d.channels.size(); ++c) {
          const std::vector<double> y = grid_series(params, obs.result, h, pr[c]);
          for (const auto& s : obs.result.samples)
            ff.model_values[c].push_back(read_series(y, h, s.t, 0.0, {0.0, 0.0, 1, pr[c].sensor.delay}));
        }
        for (const auto& ev : obs.result.events)
          if (ev.type == "bullet_exit") ff.bullet_exits.push_back(ev.t - offset_at(f, u));
        // chi-square per channel x phase (phases from the fitted run's own events)
        const auto spans = results::phases(obs.result, d.t.back() + offset_at(f, u));
        std::vector<size_t> phase_of(d.t.size());
        for (size_t i = 0; i < d.t.size(); ++i) {
          const auto it =
              std::find(phase_names.begin(), phase_names.end(), results::phase_at(spans, d.t[i] + offset_at(f, u)));
          phase_of[i] =
              it == phase_names.end() ? phase_names.size() - 1 : static_cast<size_t>(it - phase_names.begin());
        }
        Eigen::Index k0 = static_cast<Eigen::Index>(offsets_[f]);
        for (size_t c = 0; c < d.channels.size(); ++c) {
          size_t row = 0;
          while (row < pooled.size() && pooled[row] != d.channels[c]) ++row;
          for (size_t i = 0; i < d.t.size(); ++i, ++k0) {
            if (row == pooled.size()) continue;
            cell_chi2[row * phase_names.size() + phase_of[i]] += r[k0] * r[k0];
            cell_n[row * phase_names.size() + phase_of[i]] += 1;
          }
        }
      } catch (const SimulationError& e) {
        ff.model_t.clear();
        ff.model_values.clear();
        ff.bullet_exits.clear();
        ff.model_error = e.what();
      }
      out.files.push_back(std::move(ff));
    }
    for (size_t q = 0; q < pooled_sum.size(); ++q)
      if (pooled_n[q] > 0)
        out.channels.push_back({pooled[q], std::sqrt(pooled_sum[q] / static_cast<double>(pooled_n[q])), pooled_n[q],
                                0.0, pooled_given[q]});
    out.nrmse = std::sqrt(total / static_cast<double>(m_));
    out.noise_known = true;
    for (const auto& w : w_)
      for (bool g : w.given) out.noise_known = out.noise_known && g;
    for (size_t q = 0; q < cell_chi2.size(); ++q) {
      if (cell_n[q] == 0) continue;
      PhaseCell cell;
      cell.channel = pooled[q / phase_names.size()];
      cell.phase = phase_names[q % phase_names.size()];
      cell.n = cell_n[q];
      cell.chi2 = cell_chi2[q];
      const double n = static_cast<double>(cell.n);
      cell.nrmse = std::sqrt(cell.chi2 / n);
      cell.z = (cell.chi2 - n) / std::sqrt(2.0 * n);
      cell.misfit = out.noise_known && cell.z > o_.misfit_z && cell.nrmse > o_.misfit_nrmse;
      out.misfit = out.misfit || cell.misfit;
      out.cells.push_back(std::move(cell));
    }
  }

  // Name of fit variable j, for the unidentifiable directions.
  std::string variable_name(size_t j) const {
    return j < vars_.size() ? vars_[j].name : "offset:" + e_[j - vars_.size()].data.name;
  }

 private:
  static const config::Key& key_of(const std::string& path) {
    const size_t dot = path.rfind('.');
    return *config::find_key(path.substr(0, dot), path.substr(dot + 1));
  }
  int threads() const { return thread_count(o_.threads); }
  double upper(size_t j) const {
    return j < vars_.size() ? vars_[j].u_of(vars_[j].upper) : o_.max_time_offset / kOffsetScale;
  }

  const std::vector<Experiment>& e_;
  const CalibrationOptions& o_;
  std::function<model::Model(const config::Config&)> build_;
  std::vector<Variable> vars_;  // the keys first (keyed_ of them), then the extras
  size_t keyed_ = 0;
  std::vector<FileWeights> w_;
  std::vector<size_t> offsets_;  // first residual of each file
  size_t m_ = 0, n_ = 0;
  ObserveOptions oo_;
};

}  // namespace

std::vector<double> noise_sigma(const config::Measurement& d) { return weights(d).sigma; }

const std::vector<std::string>& default_fit_keys() {
  static const std::vector<std::string> keys{"slide.k_c1",  "slide.b_c1", "slide.b_c2", "hand.k_hx",  "hand.k_hy",
                                             "hand.k_hphi", "hand.b_hx",  "hand.b_hy",  "hand.b_hphi"};
  return keys;
}

std::vector<std::string> resolve_fit_keys(const std::vector<std::string>& names) {
  std::vector<std::string> out;
  for (const auto& name : names) {
    std::vector<const config::Key*> found;
    for (const auto& k : config::schema())
      if (k.path() == name || (name.find('.') == std::string::npos && k.name == name)) found.push_back(&k);
    if (found.empty()) {
      std::string best;
      int best_d = std::numeric_limits<int>::max();
      for (const auto& k : config::schema())
        if (is_model_section(k.section) && k.kind == config::Kind::Number)
          for (const auto& cand : {k.path(), k.name})
            if (const int d = text::typo_distance(name, cand); d < best_d) best_d = d, best = k.path();
      throw InputError(
          "--fit " + name + ": unknown key" +
          (best_d <= std::max<int>(2, static_cast<int>(name.size())) ? ", did you mean '" + best + "'?" : ""));
    }
    if (found.size() > 1) {
      std::string list;
      for (auto* k : found) list += (list.empty() ? "" : ", ") + k->path();
      throw InputError("--fit " + name + ": ambiguous, name one of " + list);
    }
    const config::Key& k = *found.front();
    if (k.kind != config::Kind::Number || !is_model_section(k.section))
      throw InputError("--fit " + name + ": " + k.path() + " cannot be fitted (only real-valued model parameters can)");
    if (std::find(out.begin(), out.end(), k.path()) != out.end()) throw InputError("--fit " + name + ": given twice");
    out.push_back(k.path());
  }
  if (out.empty()) throw InputError("--fit: no parameter to fit");
  return out;
}

CalibrationResult calibrate(const std::vector<Experiment>& experiments, const CalibrationOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  Fit fit(experiments, o);
  const LeastSquaresProblem problem = fit.problem();
  LeastSquaresOptions so = o.solver;
  if (o.wall_budget_s > 0.0)
    so.deadline = wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(o.wall_budget_s));
  CalibrationResult out;
  out.starts_planned = std::max(1, o.starts);
  std::optional<LeastSquaresResult> best;
  std::string first_error;
  int evaluations = 0, jacobians = 0;
  for (int k = 0; k < out.starts_planned; ++k) {
    if (k > 0 && so.deadline && std::chrono::steady_clock::now() >= *so.deadline) {
      out.budget_exhausted = true;
      break;
    }
    try {
      LeastSquaresResult r = least_squares(problem, fit.start_point(k, o.start_spread), so);
      out.starts.push_back({r.cost, r.iterations, r.converged, r.reason});
      evaluations += r.evaluations;
      jacobians += r.jacobians;
      out.budget_exhausted = out.budget_exhausted || r.budget_exhausted;
      if (!best || r.cost < best->cost) {
        best = std::move(r);
        out.best_start = k;
      }
    } catch (const SimulationError& e) {
      // A start where the model cannot be simulated: recorded; the others go on.
      if (out.starts_planned == 1) throw;
      if (first_error.empty()) first_error = e.what();
      out.starts.push_back({std::numeric_limits<double>::infinity(), 0, false, e.what()});
    }
  }
  if (!best) throw SimulationError("calibrate: no start point could be simulated: " + first_error);
  const LeastSquaresResult& ls = *best;
  out.starts_in_best_basin = 0;
  for (const auto& st : out.starts)
    if (st.cost <= ls.cost + std::max(1.0, 1e-3 * ls.cost)) ++out.starts_in_best_basin;

  out.iterations = ls.iterations;
  out.evaluations = evaluations;
  out.jacobians = jacobians;
  out.cost = ls.cost;
  out.start_cost = ls.start_cost;
  out.residuals = static_cast<size_t>(ls.r.size());
  out.converged = ls.converged;
  out.reason = ls.reason;
  out.solver = o.solver.solver == Solver::Eigen ? "eigen" : "own";

  // Covariance of the fit variables, s^2 (J^T J)^-1, from the SVD of the scaled Jacobian
  // J = U S V^T: cov = s^2 V S^-2 V^T. s^2 is the residual variance (~1 at the noise level).
  const auto n = static_cast<Eigen::Index>(fit.unknowns());
  const double dof = std::max<double>(1.0, static_cast<double>(ls.r.size()) - static_cast<double>(n));
  const double s2 = ls.r.squaredNorm() / dof;
  Eigen::JacobiSVD<MatrixXd> svd(ls.J, Eigen::ComputeThinV);
  const VectorXd sv = svd.singularValues();
  const MatrixXd& V = svd.matrixV();
  VectorXd var = VectorXd::Zero(n);
  std::vector<bool> unbounded(static_cast<size_t>(n), false);
  for (Eigen::Index i = 0; i < sv.size(); ++i) {
    out.singular_values.push_back(sv[i]);
    const double half = sv[i] > 0.0 ? kZ95 * std::sqrt(s2) / sv[i] : std::numeric_limits<double>::infinity();
    if (half > 1.0) {
      Direction d{sv[i], {}};
      for (Eigen::Index j = 0; j < n; ++j)
        if (std::abs(V(j, i)) >= 0.1) d.components.emplace_back(fit.variable_name(static_cast<size_t>(j)), V(j, i));
      out.unidentifiable.push_back(std::move(d));
    }
    for (Eigen::Index j = 0; j < n; ++j) {
      if (sv[i] <= 1e-12 * sv[0]) {
        if (std::abs(V(j, i)) >= 1e-6) unbounded[static_cast<size_t>(j)] = true;
      } else {
        var[j] += s2 * V(j, i) * V(j, i) / (sv[i] * sv[i]);
      }
    }
  }

  const auto& vars = fit.vars();
  for (size_t j = 0; j < vars.size(); ++j) {
    const Variable& v = vars[j];
    FittedParam p;
    p.key = v.name;
    p.start = v.start;
    p.value = v.value(ls.u[static_cast<Eigen::Index>(j)]);
    p.lower = v.lower;
    p.upper = v.upper;
    p.log_space = v.log_space;
    const double u = ls.u[static_cast<Eigen::Index>(j)];
    const double prob_u_lo = v.u_of(v.lower), prob_u_hi = v.u_of(v.upper);
    p.at_bound = u <= prob_u_lo + 1e-9 || u >= prob_u_hi - 1e-9;
    const double half = kZ95 * std::sqrt(var[static_cast<Eigen::Index>(j)]);
    // Wider than a factor 1e20 (log) or not finite: the data do not bound it. An end past its
    // search bound is left out (the data bound only the other side: "< hi" or "> lo").
    if (!unbounded[j] && std::isfinite(half) && half < 46.0) {
      if (const double lo = v.value(u - half); lo > v.lower) p.lo95 = lo;
      if (const double hi = v.value(u + half); hi < v.upper) p.hi95 = hi;
    }
    out.params.push_back(p);
  }
  fit.summarise(ls.u, ls.r, out);
  if (o.fit_time_offset)
    for (size_t f = 0; f < out.files.size(); ++f) {
      const auto j = static_cast<Eigen::Index>(vars.size() + f);
      if (!unbounded[static_cast<size_t>(j)]) out.files[f].time_offset_ci95 = kZ95 * std::sqrt(var[j]) * kOffsetScale;
    }
  out.intervals_valid = !out.misfit;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

std::pair<double, double> interval_of(const FittedParam& p) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return {p.lo95.value_or(-inf), p.hi95.value_or(inf)};
}

config::Config apply_fit(const config::Config& c, const CalibrationResult& r) {
  config::Config out = c;
  for (const auto& p : r.params) {
    const size_t dot = p.key.rfind('.');
    if (dot == std::string::npos) continue;  // an extra variable: not a configuration key
    const config::Key* k = config::find_key(p.key.substr(0, dot), p.key.substr(dot + 1));
    if (!k) continue;
    k->set(out, config::Value{p.value});
    out.provenance[p.key] = config::Provenance{config::Origin::Set, "calibrate"};
  }
  return out;
}

}  // namespace recoil::analysis
