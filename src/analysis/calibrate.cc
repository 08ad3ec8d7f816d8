#include "analysis/calibrate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numeric>

#include <Eigen/SVD>

#include "analysis/calibration_fit.h"
#include "analysis/observe.h"
#include "analysis/parallel.h"
#include "common/budget_clock.h"
#include "common/error.h"
#include "common/limits.h"
#include "common/text.h"
#include "config/loader.h"
#include "config/schema.h"
#include "results/phases.h"

namespace recoil::analysis {

using Eigen::MatrixXd;
using Eigen::VectorXd;

double fit_memory(double data_samples, double unknowns, double grid_samples, int threads) {
  namespace mm = memory_model;
  return mm::kBaseline + data_samples * (mm::kFitSample + unknowns * mm::kFitSampleUnknown) +
         grid_samples * mm::kGridSample * std::max(1, threads);
}

std::vector<double> noise_sigma(const config::Measurement& d) { return calibration::weights(d).sigma; }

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

namespace calibration {

// The solver's options of a calibration: its stall test and the wall budget's deadline.
LeastSquaresOptions solver_options(const CalibrationOptions& o, budget::Clock::time_point start) {
  LeastSquaresOptions so = o.solver;
  if (so.stall_cost == 0.0) so.stall_cost = o.stall_cost;
  if (o.wall_budget_s > 0.0) so.deadline = budget::after(start, o.wall_budget_s);
  return so;
}

// The starts of the global search, each recorded in out.starts; returns the best (lowest cost)
// and sets out's start counts, evaluations and Jacobians. Throws SimulationError when no start
// could be simulated (or, with one start, where it fails).
LeastSquaresResult run_starts(const Fit& fit, const CalibrationOptions& o, const LeastSquaresOptions& so,
                              CalibrationResult& out) {
  const LeastSquaresProblem problem = fit.problem();
  out.starts_planned = std::max(1, o.starts);
  std::optional<LeastSquaresResult> best;
  std::string first_error;
  int evaluations = 0, jacobians = 0;
  for (int k = std::clamp(o.first_start, 0, out.starts_planned - 1); k < out.starts_planned; ++k) {
    if (k > 0 && so.deadline && budget::now() >= *so.deadline) {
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
  out.starts_in_best_basin = 0;
  for (const auto& st : out.starts)
    if (st.cost <= best->cost + std::max(1.0, 1e-3 * best->cost)) ++out.starts_in_best_basin;
  out.evaluations = evaluations;
  out.jacobians = jacobians;
  return std::move(*best);
}

// The variances of the fit variables, and which the data leave unbounded.
struct Covariance {
  VectorXd var;
  std::vector<bool> unbounded;
};

// Covariance of the fit variables, s^2 (J^T J)^-1, from the SVD of the scaled Jacobian
// J = U S V^T: cov = s^2 V S^-2 V^T. s^2 is the residual variance (~1 at the noise level).
// Also out's singular values and the directions the data cannot pin down.
Covariance covariance(const Fit& fit, const LeastSquaresResult& ls, CalibrationResult& out) {
  const auto n = static_cast<Eigen::Index>(fit.unknowns());
  const double dof = std::max<double>(1.0, static_cast<double>(ls.r.size()) - static_cast<double>(n));
  const double s2 = ls.r.squaredNorm() / dof;
  Eigen::JacobiSVD<MatrixXd> svd(ls.J, Eigen::ComputeThinV);
  const VectorXd& sv = svd.singularValues();
  const MatrixXd& V = svd.matrixV();
  Covariance cov{VectorXd::Zero(n), std::vector<bool>(static_cast<size_t>(n), false)};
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
        if (std::abs(V(j, i)) >= 1e-6) cov.unbounded[static_cast<size_t>(j)] = true;
      } else {
        cov.var[j] += s2 * V(j, i) * V(j, i) / (sv[i] * sv[i]);
      }
    }
  }
  return cov;
}

// The fitted parameters with their 95 % intervals.
std::vector<FittedParam> fitted_params(const Fit& fit, const LeastSquaresResult& ls, const Covariance& cov) {
  std::vector<FittedParam> out;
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
    const double half = kZ95 * std::sqrt(cov.var[static_cast<Eigen::Index>(j)]);
    // Wider than a factor 1e20 (log) or not finite: the data do not bound it. An end past its
    // search bound is left out (the data bound only the other side: "< hi" or "> lo").
    if (!cov.unbounded[j] && std::isfinite(half) && half < 46.0) {
      if (const double lo = v.value(u - half); lo > v.lower) p.lo95 = lo;
      if (const double hi = v.value(u + half); hi < v.upper) p.hi95 = hi;
    }
    out.push_back(p);
  }
  return out;
}

// The staged start won: the contact's intervals also cover its profile along the restitution
// valley, where the cost is rippled and a linearised interval is far too narrow.
void widen_by_valley(const ValleyRange& v, CalibrationResult& out) {
  for (auto& p : out.params) {
    const bool k = p.key == "slide.k_c1", b = p.key == "slide.b_c1";
    if (!k && !b) continue;
    const double lo = k ? v.k_lo : v.b_lo, hi = k ? v.k_hi : v.b_hi;
    if (p.lo95 && lo < *p.lo95) p.lo95 = lo > p.lower ? std::optional<double>(lo) : std::nullopt;
    if (p.hi95 && hi > *p.hi95) p.hi95 = hi < p.upper ? std::optional<double>(hi) : std::nullopt;
  }
  out.valley_profiled = true;
}

// Everything calibrate() reports of the best point ls (but the valley).
void describe(const Fit& fit, const LeastSquaresResult& ls, const CalibrationOptions& o, CalibrationResult& out) {
  out.iterations = ls.iterations;
  out.cost = ls.cost;
  out.start_cost = ls.start_cost;
  out.residuals = static_cast<size_t>(ls.r.size());
  out.converged = ls.converged;
  out.reason = ls.reason;
  out.solver = o.solver.solver == Solver::Eigen ? "eigen" : "own";
  out.files.clear();
  out.channels.clear();
  out.cells.clear();
  out.unidentifiable.clear();
  out.singular_values.clear();
  out.profiled.clear();
  out.misfit = false;
  const Covariance cov = covariance(fit, ls, out);
  out.params = fitted_params(fit, ls, cov);
  fit.summarise(ls.u, ls.r, out);
  if (o.fit_time_offset)
    for (size_t f = 0; f < out.files.size(); ++f) {
      const auto j = static_cast<Eigen::Index>(fit.vars().size() + f);
      if (!cov.unbounded[static_cast<size_t>(j)])
        out.files[f].time_offset_ci95 = kZ95 * std::sqrt(cov.var[j]) * kOffsetScale;
    }
  if (o.fit_time_offset)
    for (auto& f : out.files)
      if (f.time_offset && std::abs(*f.time_offset) >= o.max_time_offset * (1.0 - 1e-6)) {
        f.offset_at_bound = true;
        out.misfit = true;
      }
  out.intervals_valid = !out.misfit;
}

// What the profile of one loose parameter found: its interval's ends (nullopt: the cost stays
// within the limit up to the search bound) and the lowest point it met.
struct Profile {
  std::optional<double> lo, hi;
  VectorXd lowest;
  double lowest_cost = std::numeric_limits<double>::infinity();
  int evaluations = 0, jacobians = 0;
};

// The profile likelihood of variable j (log space) from the best point ls: held at growing
// distances either side, every other variable refitted from the previous point.
Profile profile_of(const Fit& fit, const LeastSquaresResult& ls, size_t j, double half, const LeastSquaresOptions& so) {
  const double limit = ls.cost + 0.5 * 3.841458820694124;
  const auto k = static_cast<Eigen::Index>(j);
  std::vector<size_t> free;
  for (size_t q = 0; q < fit.unknowns(); ++q)
    if (q != j) free.push_back(q);
  Profile out;
  const Variable& v = fit.vars()[j];
  for (const double dir : {-1.0, 1.0}) {
    VectorXd at = ls.u;
    std::optional<double> end;  // the first distance out of the limit
    bool bounded = false;
    // Steps of half the linearised half-width, growing, to 10 log units (a factor 2e4).
    std::vector<double> distances;
    const double unit = std::isfinite(half) && half > 0.0 ? std::min(0.5 * half, 0.5) : 0.25;
    for (const double m : {1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0, 32.0, 48.0, 64.0})
      if (m * unit <= 10.0) distances.push_back(m * unit);
    for (const double d : distances) {
      if (so.deadline && budget::now() >= *so.deadline) break;
      VectorXd held = at;
      held[k] = std::clamp(ls.u[k] + dir * d, fit.lower(j), fit.upper(j));
      const bool at_bound = held[k] == fit.lower(j) || held[k] == fit.upper(j);
      try {
        const auto [fitted, r] = fit.fit_free(free, held, so);
        out.evaluations += r.evaluations;
        out.jacobians += r.jacobians;
        held = fitted;
        if (r.cost < out.lowest_cost) out.lowest = held, out.lowest_cost = r.cost;
        if (r.cost > limit) {
          end = v.value(held[k]);
          bounded = true;
          break;
        }
      } catch (const SimulationError&) {
        end = v.value(held[k]);  // the model fails there: the data's side ends before it
        bounded = true;
        break;
      }
      at = held;
      if (at_bound) break;
    }
    if (bounded) (dir < 0 ? out.lo : out.hi) = end;
  }
  return out;
}

// CalibrationOptions::profile_loose: the loose parameters' intervals from their profiles; the
// search goes on from a lower point a profile meets (once), and the profiles are redone there.
void profile_loose(const Fit& fit, LeastSquaresResult& ls, const CalibrationOptions& o, const LeastSquaresOptions& so,
                   CalibrationResult& out) {
  for (int round = 0; round < 2; ++round) {
    // Loose: in a direction the data leave unbounded, or a linearised 95 % half-width above 0.25
    // log units (+-28 %), where a rugged or one-sided cost makes the linear interval misleading
    // (a barrel stop's k_bs came out at half the truth with an interval of +-50 % ending below it).
    std::vector<size_t> loose;
    std::vector<double> half;
    for (size_t j = 0; j < fit.vars().size(); ++j) {
      const Variable& v = fit.vars()[j];
      if (!v.log_space || (out.valley_profiled && (v.name == "slide.k_c1" || v.name == "slide.b_c1"))) continue;
      const FittedParam& p = out.params[j];
      const double h = p.lo95 && p.hi95 && *p.lo95 > 0.0 ? 0.5 * std::log(*p.hi95 / *p.lo95)
                                                         : std::numeric_limits<double>::infinity();
      bool in_direction = false;
      for (const auto& d : out.unidentifiable)
        for (const auto& c : d.components) in_direction = in_direction || c.first == v.name;
      if (in_direction || h > 0.25) {
        loose.push_back(j);
        half.push_back(h);
      }
    }
    if (loose.empty()) return;
    std::vector<Profile> profiles;
    const VectorXd* lowest = nullptr;
    double lowest_cost = ls.cost - std::max(0.5, 1e-6 * ls.cost);
    for (size_t i = 0; i < loose.size(); ++i) {
      profiles.push_back(profile_of(fit, ls, loose[i], half[i], so));
      out.evaluations += profiles.back().evaluations;
      out.jacobians += profiles.back().jacobians;
    }
    for (const auto& p : profiles)
      if (p.lowest_cost < lowest_cost) lowest = &p.lowest, lowest_cost = p.lowest_cost;
    if (lowest && round == 0) {
      try {
        LeastSquaresResult lower = least_squares(fit.problem(), *lowest, so);
        out.evaluations += lower.evaluations;
        out.jacobians += lower.jacobians;
        if (lower.cost < ls.cost) {
          lower.start_cost = ls.start_cost;
          ls = std::move(lower);
          describe(fit, ls, o, out);
          out.valley_profiled = false;  // the valley's widening was of the point left behind
          ++out.valley_moves;
          if (!out.intervals_valid) return;
          continue;
        }
      } catch (const SimulationError&) {
      }
    }
    for (size_t i = 0; i < loose.size(); ++i) {
      FittedParam& p = out.params[loose[i]];
      p.lo95 = profiles[i].lo && *profiles[i].lo > p.lower ? profiles[i].lo : std::nullopt;
      p.hi95 = profiles[i].hi && *profiles[i].hi < p.upper ? profiles[i].hi : std::nullopt;
      out.profiled.push_back(p.key);
    }
    return;
  }
}

}  // namespace calibration

CalibrationResult calibrate(const std::vector<Experiment>& experiments, const CalibrationOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  const calibration::Fit fit(experiments, o);
  const LeastSquaresOptions so = calibration::solver_options(o, budget::now());
  CalibrationResult out;
  LeastSquaresResult ls = calibration::run_starts(fit, o, so, out);
  calibration::describe(fit, ls, o, out);
  // The staged start won and the fit is at the noise: the contact's valley is profiled. Its cost
  // is rippled (an accelerometer's samples meet the backstop's jump at other phases as k_c1
  // moves), so the profile can meet a point lower than the one the search ended in (a record
  // without any effect then looked like a gap on its held-out file: issue 26): the search goes
  // on from the lowest point met, and the valley is profiled again from where it ends.
  constexpr int kValleyRounds = 3;
  const auto walk = [&] {
    return o.valley_profile &&
           ((out.intervals_valid && out.starts[static_cast<size_t>(out.best_start)].kind == "staged") ||
            o.valley_from_any_start);
  };
  for (int round = 0; round < kValleyRounds && walk(); ++round) {
    double fine = 0.0;  // the linearised standard deviation of log k_c1
    for (const auto& p : out.params)
      if (p.key == "slide.k_c1" && p.lo95 && p.hi95 && *p.lo95 > 0.0) fine = std::log(*p.hi95 / *p.lo95) / (2.0 * kZ95);
    // The whole profile, then its lowest point: ending it at the first point below (next to
    // u, a fine step lower by a little) crawls along the ripples instead of crossing them.
    const double lower_than = ls.cost - std::max(0.5, 1e-6 * ls.cost);
    const auto v = fit.valley_profile(ls.u, ls.cost, so, fine);
    if (!v) break;
    out.evaluations += v->evaluations;
    out.jacobians += v->jacobians;
    std::optional<LeastSquaresResult> lower;
    if (v->lowest_cost < lower_than) {
      try {
        lower = least_squares(fit.problem(), v->lowest, so);
        out.evaluations += lower->evaluations;
        out.jacobians += lower->jacobians;
      } catch (const SimulationError&) {
      }
    }
    if (!lower || !(lower->cost < ls.cost)) {
      if (out.intervals_valid) calibration::widen_by_valley(*v, out);
      break;
    }
    lower->start_cost = ls.start_cost;
    ls = std::move(*lower);
    ++out.valley_moves;
    calibration::describe(fit, ls, o, out);
  }
  if (o.profile_loose && out.intervals_valid) calibration::profile_loose(fit, ls, o, so, out);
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
