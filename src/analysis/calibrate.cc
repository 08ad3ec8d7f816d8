#include "analysis/calibrate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numeric>

#include <Eigen/SVD>

#include "analysis/observe.h"
#include "analysis/parallel.h"
#include "common/error.h"
#include "common/limits.h"
#include "common/text.h"
#include "config/loader.h"
#include "config/schema.h"
#include "results/phases.h"

namespace recoil::analysis {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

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

}  // namespace

double fit_memory(double data_samples, double unknowns, double grid_samples, int threads) {
  namespace mm = memory_model;
  return mm::kBaseline + data_samples * (mm::kFitSample + unknowns * mm::kFitSampleUnknown) +
         grid_samples * mm::kGridSample * std::max(1, threads);
}

namespace {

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
  }

  size_t unknowns() const { return n_; }
  const std::vector<Variable>& vars() const { return vars_; }

  LeastSquaresProblem problem() const {
    std::vector<size_t> all(n_);
    std::iota(all.begin(), all.end(), size_t{0});
    return problem(all, start());
  }

  // The sub-problem of the staged search: only the variables in `free` move (the others are
  // held at their values in `held`). Its u holds the free variables, in `free` order.
  LeastSquaresProblem problem(const std::vector<size_t>& free, const VectorXd& held) const {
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

  // The model's observation of experiment f at u: at the data's times only, or (`grid`) with
  // the simulator's grid in its result, for the fit plot. Throws SimulationError.
  Observation observe_at(size_t f, const VectorXd& u, bool grid = false) const {
    const auto c = config_at(f, u);
    if (!c) throw SimulationError("parameters outside the schema's rules");
    model::Model m = build_(*c);
    std::vector<double> extra;
    for (size_t j = keyed_; j < vars_.size(); ++j) extra.push_back(vars_[j].value(u[static_cast<Eigen::Index>(j)]));
    if (!extra.empty() && o_.add_extra) o_.add_extra(m, extra);
    ObserveOptions oo = oo_;
    oo.at_samples = !grid;
    if (o_.observe_extra) return o_.observe_extra(m, e_[f].data, offset_at(f, u), oo, extra);
    return observe(m, e_[f].data, offset_at(f, u), oo);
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

  // The phase of the firing cycle (index into results::phase_names()) of every sample of file
  // f, from the run `obs` at u (its own events).
  std::vector<size_t> sample_phases(size_t f, const Observation& obs, const VectorXd& u) const {
    const auto& d = e_[f].data;
    const auto& names = results::phase_names();
    const auto spans = results::phases(obs.result, d.t.back() + offset_at(f, u));
    std::vector<size_t> out(d.t.size());
    for (size_t i = 0; i < d.t.size(); ++i) {
      const auto it = std::find(names.begin(), names.end(), results::phase_at(spans, d.t[i] + offset_at(f, u)));
      out[i] = it == names.end() ? names.size() - 1 : static_cast<size_t>(it - names.begin());
    }
    return out;
  }

  // The staged start applies when the fit holds hand and contact coefficients.
  bool staged_applies() const { return !group(config::Group::Hand).empty() && !group(config::Group::Contact).empty(); }

  // The staged start (docs/diagnosis.md, "Staged search"): from the configuration's values,
  // the offsets fitted in every stage,
  //  1. "hand": the hand coefficients with the contact damping, the contact stiffness held;
  //  2. "contact": grids of costs over the damping ratio and the stiffness along it (below),
  //     the contact fitted locally from the best points, the hand held; then the hand and the
  //     damping again at the stiffness found;
  //  3. "joint": every variable on every sample from there.
  // Returns the joint stage's result, with the evaluations and Jacobians of all three, and
  // the stages' costs in `stages`. Throws SimulationError where the model fails at the start.
  LeastSquaresResult staged(const LeastSquaresOptions& so, double spread, int profile,
                            std::vector<StartStage>& stages) const {
    const VectorXd u0 = start();
    int evaluations = 0, jacobians = 0;
    bool exhausted = false;
    const auto run = [&](const std::vector<size_t>& free, const VectorXd& held) {
      const LeastSquaresProblem p = problem(free, held);
      VectorXd v(static_cast<Eigen::Index>(free.size()));
      for (size_t i = 0; i < free.size(); ++i)
        v[static_cast<Eigen::Index>(i)] = held[static_cast<Eigen::Index>(free[i])];
      LeastSquaresResult r = least_squares(p, v, so);
      evaluations += r.evaluations;
      jacobians += r.jacobians;
      exhausted = exhausted || r.budget_exhausted;
      VectorXd u = held;
      for (size_t i = 0; i < free.size(); ++i)
        u[static_cast<Eigen::Index>(free[i])] = r.u[static_cast<Eigen::Index>(i)];
      return std::pair{u, r};
    };
    const auto past_deadline = [&] { return so.deadline && std::chrono::steady_clock::now() >= *so.deadline; };
    std::vector<size_t> offsets(n_ - vars_.size());
    std::iota(offsets.begin(), offsets.end(), vars_.size());
    const auto with_offsets = [&](std::vector<size_t> v) {
      v.insert(v.end(), offsets.begin(), offsets.end());
      return v;
    };

    // The contact's stiffness (profiled) and its damping keys.
    std::optional<size_t> stiffness;
    std::vector<size_t> damping, hand = group(config::Group::Hand);
    for (size_t j : group(config::Group::Contact)) {
      if (vars_[j].name == "slide.k_c1" && vars_[j].log_space)
        stiffness = j;
      else
        damping.push_back(j);
    }
    std::vector<size_t> first = hand;
    first.insert(first.end(), damping.begin(), damping.end());

    // 1. the hand, with the contact's damping (its restitution sets the state every later phase
    //    starts from, so the hand cannot be fitted with it wrong), the stiffness held
    auto [u1, r1] = run(with_offsets(first), u0);
    stages.push_back({"hand", "hand coefficients and contact damping, the stiffness held", r1.cost});

    // 2. the contact. The cost of a grid of points (one simulation each, in parallel); the best
    //    `keep` are fitted locally (contact keys and offsets, the hand held); the best kept.
    VectorXd u2 = u1;
    double c2 = r1.cost;
    int points = 0;
    const std::vector<size_t> contact = with_offsets(group(config::Group::Contact));
    const auto search = [&](const std::vector<VectorXd>& grid, size_t keep) {
      std::vector<double> cost(grid.size(), std::numeric_limits<double>::infinity());
      parallel_for(grid.size(), threads(), [&](size_t g) {
        VectorXd r;
        if (residuals(grid[g], r, 1)) cost[g] = 0.5 * r.squaredNorm();
      });
      evaluations += static_cast<int>(grid.size());
      points += static_cast<int>(grid.size());
      std::vector<size_t> order(grid.size());
      std::iota(order.begin(), order.end(), size_t{0});
      std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return cost[a] < cost[b]; });
      for (size_t q = 0; q < std::min(keep, order.size()) && !past_deadline(); ++q) {
        if (!std::isfinite(cost[order[q]])) break;
        try {
          auto fitted = run(contact, grid[order[q]]);
          if (fitted.second.cost < c2) {
            c2 = fitted.second.cost;
            u2 = fitted.first;
          }
        } catch (const SimulationError&) {
          // the model fails there: the next point
        }
      }
    };
    if (!past_deadline() && stiffness && !damping.empty()) {
      const auto js = static_cast<Eigen::Index>(*stiffness), jb = static_cast<Eigen::Index>(damping.front());
      const double lo_b = lower(damping.front()), hi_b = upper(damping.front());
      // 2a. the damping ratio at the stiffness held: b_c1 over a factor 1.5 either way in steps of
      //     0.4 %. Where the contact lasts about a sampling interval, the data fix its restitution
      //     (the damping ratio b / (2 sqrt(k m))) sharply and the cost has minima within a
      //     percent of each other along it, so a local search from one ratio lands in whichever
      //     is nearest.
      std::vector<VectorXd> grid;
      constexpr int kRatioPoints = 201;
      for (int i = 0; i < kRatioPoints; ++i) {
        VectorXd u = u2;
        u[jb] = std::clamp(u2[jb] + std::log(1.5) * (-1.0 + 2.0 * i / (kRatioPoints - 1)), lo_b, hi_b);
        grid.push_back(u);
      }
      search(grid, 3);
      // 2b. the stiffness along that ratio (b with sqrt(k)): `profile` points a factor `spread`
      //     either way, each with the ratio refined +-4 % in steps of 0.4 %;
      //     2c. the same once more between the neighbours of the best stiffness, at a step
      //     `profile - 1` times finer.
      const int nk = std::max(2, profile);
      double half = std::log(std::max(spread, 1.0));
      for (int pass = 0; pass < 2 && !past_deadline(); ++pass, half *= 2.0 / (nk - 1)) {
        grid.clear();
        // A snapshot: search() below moves u2 to the best point it finds.
        const VectorXd base = u2;  // NOLINT(performance-unnecessary-copy-initialization)
        for (int i = 0; i < nk; ++i)
          for (int z = -10; z <= 10; ++z) {
            VectorXd u = base;
            u[js] = std::clamp(base[js] + (-1.0 + 2.0 * i / (nk - 1)) * half, lower(*stiffness), upper(*stiffness));
            u[jb] = std::clamp(base[jb] + 0.5 * (u[js] - base[js]) + 0.004 * z, lo_b, hi_b);
            grid.push_back(u);
          }
        search(grid, 3);
      }
      char detail[240];
      std::snprintf(detail, sizeof detail,
                    "%d points over the damping ratio (x1.5 either way) and %s along it (x%g either way), the "
                    "contact fitted from the best; %s = %.3g",
                    points, vars_[*stiffness].name.c_str(), spread, vars_[*stiffness].name.c_str(),
                    vars_[*stiffness].value(u2[js]));
      stages.push_back({"contact", detail, c2});
    } else if (!past_deadline()) {
      auto fitted = run(contact, u1);
      if (fitted.second.cost < c2) u2 = fitted.first, c2 = fitted.second.cost;
      stages.push_back({"contact", "contact coefficients, the hand held", c2});
    }

    // 2d. the hand and the damping again at that stiffness (the hand of step 1 was fitted
    //     against the starting contact), so the joint fit starts inside the valley.
    if (!past_deadline() && stiffness) {
      auto fitted = run(with_offsets(first), u2);
      if (fitted.second.cost < c2) u2 = fitted.first, c2 = fitted.second.cost;
    }

    // 3. everything, on every sample
    std::vector<size_t> all(n_);
    std::iota(all.begin(), all.end(), size_t{0});
    auto [u3, r3] = run(all, u2);
    stages.push_back({"joint", "every variable on every sample", r3.cost});
    r3.evaluations = evaluations;
    r3.jacobians = jacobians;
    r3.budget_exhausted = exhausted;
    VectorXd r0;
    if (residuals(u0, r0, threads())) r3.start_cost = 0.5 * r0.squaredNorm();
    r3.u = u3;
    return r3;
  }

  // The profile likelihood of the contact stiffness along its restitution valley (docs/diagnosis.md,
  // "Staged search"): from the best point u (cost `best`), k_c1 stepped by a factor 1.03 either
  // way, b_c1 carried along with sqrt(k_c1) and every other variable refitted at each step; the
  // steps whose cost stays within 1.92 (a chi-square of 3.84, one degree of freedom) of the best
  // span the 95 % region. A side ends after two steps above it or at 8 steps. Returns the
  // range of k_c1 and of b_c1 over that region (u's own values where nothing qualifies).
  struct ValleyRange {
    double k_lo, k_hi, b_lo, b_hi;
  };
  std::optional<ValleyRange> valley_profile(const VectorXd& u, double best, const LeastSquaresOptions& so) const {
    std::optional<size_t> js, jb;
    for (size_t j : group(config::Group::Contact)) {
      if (vars_[j].name == "slide.k_c1" && vars_[j].log_space) js = j;
      if (vars_[j].name == "slide.b_c1" && vars_[j].log_space) jb = j;
    }
    if (!js || !jb) return std::nullopt;
    std::vector<size_t> free;
    for (size_t j = 0; j < n_; ++j)
      if (j != *js) free.push_back(j);
    ValleyRange out{
        vars_[*js].value(u[static_cast<Eigen::Index>(*js)]), vars_[*js].value(u[static_cast<Eigen::Index>(*js)]),
        vars_[*jb].value(u[static_cast<Eigen::Index>(*jb)]), vars_[*jb].value(u[static_cast<Eigen::Index>(*jb)])};
    const double step = std::log(1.03), limit = best + 0.5 * 3.841458820694124;
    for (const double dir : {-1.0, 1.0}) {
      VectorXd at = u;
      int above = 0;
      for (int i = 1; i <= 8 && above < 2; ++i) {
        if (so.deadline && std::chrono::steady_clock::now() >= *so.deadline) break;
        VectorXd held = at;
        const auto k = static_cast<Eigen::Index>(*js), b = static_cast<Eigen::Index>(*jb);
        held[k] = u[k] + dir * step * i;
        if (held[k] < lower(*js) || held[k] > upper(*js)) break;
        held[b] = std::clamp(at[b] + 0.5 * (held[k] - at[k]), lower(*jb), upper(*jb));
        try {
          const LeastSquaresProblem p = problem(free, held);
          VectorXd v(static_cast<Eigen::Index>(free.size()));
          for (size_t q = 0; q < free.size(); ++q)
            v[static_cast<Eigen::Index>(q)] = held[static_cast<Eigen::Index>(free[q])];
          const LeastSquaresResult r = least_squares(p, v, so);
          for (size_t q = 0; q < free.size(); ++q)
            held[static_cast<Eigen::Index>(free[q])] = r.u[static_cast<Eigen::Index>(q)];
          at = held;
          if (r.cost <= limit) {
            above = 0;
            out.k_lo = std::min(out.k_lo, vars_[*js].value(held[k]));
            out.k_hi = std::max(out.k_hi, vars_[*js].value(held[k]));
            out.b_lo = std::min(out.b_lo, vars_[*jb].value(held[b]));
            out.b_hi = std::max(out.b_hi, vars_[*jb].value(held[b]));
          } else {
            ++above;
          }
        } catch (const SimulationError&) {
          break;
        }
      }
    }
    return out;
  }

  // The fitted keys of a group of the schema (the hand, the contact); indices into vars().
  std::vector<size_t> group(config::Group g) const {
    std::vector<size_t> out;
    for (size_t j = 0; j < keyed_; ++j)
      if (vars_[j].key->group == g) out.push_back(j);
    return out;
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
        const Observation obs = observe_at(f, u, true);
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
        const std::vector<size_t> phase_of = sample_phases(f, obs, u);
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
  double lower(size_t j) const {
    return j < vars_.size() ? vars_[j].u_of(vars_[j].lower) : -o_.max_time_offset / kOffsetScale;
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
  static const std::vector<std::string> keys = config::paths_with(config::Role::Calibrated);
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
        if (k.role != config::Role::Setting && k.kind == config::Kind::Number)
          for (const auto& cand : {k.path(), k.name})
            if (const int d = text::typo_distance(name, cand); d < best_d) best_d = d, best = k.path();
      throw InputError(
          "--fit " + text::echo(name) + ": unknown key" +
          (best_d <= std::max<int>(2, static_cast<int>(name.size())) ? ", did you mean '" + best + "'?" : ""));
    }
    if (found.size() > 1) {
      std::string list;
      for (auto* k : found) list += (list.empty() ? "" : ", ") + k->path();
      throw InputError("--fit " + name + ": ambiguous, name one of " + list);
    }
    const config::Key& k = *found.front();
    if (k.kind != config::Kind::Number)
      throw InputError("--fit " + name + ": " + k.path() + " cannot be fitted (only real-valued model parameters can)");
    if (const auto why = config::setting_refused(k, "fitted")) throw InputError("--fit " + name + ": " + *why);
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
  if (so.stall_cost == 0.0) so.stall_cost = o.stall_cost;
  if (o.wall_budget_s > 0.0)
    so.deadline = wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(o.wall_budget_s));
  CalibrationResult out;
  out.starts_planned = std::max(1, o.starts);
  std::optional<LeastSquaresResult> best;
  std::string first_error;
  int evaluations = 0, jacobians = 0;
  for (int k = std::clamp(o.first_start, 0, out.starts_planned - 1); k < out.starts_planned; ++k) {
    if (k > 0 && so.deadline && std::chrono::steady_clock::now() >= *so.deadline) {
      out.budget_exhausted = true;
      break;
    }
    // Start 1 is the staged search where it applies; the Halton points follow it.
    const bool staged = k == 1 && o.staged && fit.staged_applies();
    const int halton = k >= 1 && o.staged && fit.staged_applies() ? k - 1 : k;
    StartFit sf;
    sf.kind = k == 0 ? "configuration" : staged ? "staged" : "halton";
    try {
      LeastSquaresResult r = staged ? fit.staged(so, o.start_spread, o.stiffness_profile, sf.stages)
                                    : least_squares(problem, fit.start_point(halton, o.start_spread), so);
      sf.cost = r.cost;
      sf.iterations = r.iterations;
      sf.converged = r.converged;
      sf.reason = r.reason;
      out.starts.push_back(sf);
      evaluations += r.evaluations;
      jacobians += r.jacobians;
      out.budget_exhausted = out.budget_exhausted || r.budget_exhausted;
      if (!best || r.cost < best->cost) {
        best = std::move(r);
        out.best_start = static_cast<int>(out.starts.size()) - 1;
      }
    } catch (const SimulationError& e) {
      // A start where the model cannot be simulated: recorded; the others go on.
      if (out.starts_planned == 1) throw;
      if (first_error.empty()) first_error = e.what();
      sf.cost = std::numeric_limits<double>::infinity();
      sf.reason = e.what();
      out.starts.push_back(sf);
    }
  }
  if (!best && first_error.empty())
    throw SimulationError("calibrate: the wall budget was spent before any start ran (raise --budget)");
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
  const VectorXd& sv = svd.singularValues();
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
  // The staged start won: the contact's intervals also cover its profile along the restitution
  // valley, where the cost is rippled and a linearised interval is far too narrow.
  if (o.valley_profile && out.intervals_valid && out.starts[static_cast<size_t>(out.best_start)].kind == "staged")
    if (const auto v = fit.valley_profile(ls.u, ls.cost, so)) {
      for (auto& p : out.params) {
        const bool k = p.key == "slide.k_c1", b = p.key == "slide.b_c1";
        if (!k && !b) continue;
        const double lo = k ? v->k_lo : v->b_lo, hi = k ? v->k_hi : v->b_hi;
        if (p.lo95 && lo < *p.lo95) p.lo95 = lo > p.lower ? std::optional<double>(lo) : std::nullopt;
        if (p.hi95 && hi > *p.hi95) p.hi95 = hi < p.upper ? std::optional<double>(hi) : std::nullopt;
      }
      out.valley_profiled = true;
    }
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
