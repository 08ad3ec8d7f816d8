// The staged start of the global search and the profile of the contact along its restitution
// valley (docs/diagnosis.md, "Staged search").
#include "analysis/calibration_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <string>
#include <utility>

#include "analysis/parallel.h"
#include "common/budget_clock.h"
#include "common/error.h"

namespace recoil::analysis::calibration {

std::pair<VectorXd, LeastSquaresResult> Fit::fit_free(const std::vector<size_t>& free, const VectorXd& held,
                                                      const LeastSquaresOptions& so) const {
  const LeastSquaresProblem p = problem(free, held);
  VectorXd v(static_cast<Eigen::Index>(free.size()));
  for (size_t i = 0; i < free.size(); ++i) v[static_cast<Eigen::Index>(i)] = held[static_cast<Eigen::Index>(free[i])];
  LeastSquaresResult r = least_squares(p, v, so);
  VectorXd u = held;
  for (size_t i = 0; i < free.size(); ++i) u[static_cast<Eigen::Index>(free[i])] = r.u[static_cast<Eigen::Index>(i)];
  return {std::move(u), std::move(r)};
}

// The state of one staged start: the counts over its fits and the best point of its contact stage.
class StagedSearch {
 public:
  StagedSearch(const Fit& fit, const LeastSquaresOptions& so) : fit_(fit), so_(so) {
    offsets_.resize(fit.unknowns() - fit.vars().size());
    std::iota(offsets_.begin(), offsets_.end(), fit.vars().size());
  }

  int evaluations = 0, jacobians = 0, points = 0;
  bool exhausted = false;
  VectorXd best_u;  // the contact stage's best point and its cost
  double best_cost = 0;

  // A fit of the variables `free` only, from `held`: the full point and the solver's result.
  std::pair<VectorXd, LeastSquaresResult> run(const std::vector<size_t>& free, const VectorXd& held) {
    auto fitted = fit_.fit_free(free, held, so_);
    evaluations += fitted.second.evaluations;
    jacobians += fitted.second.jacobians;
    exhausted = exhausted || fitted.second.budget_exhausted;
    return fitted;
  }

  bool past_deadline() const { return so_.deadline && budget::now() >= *so_.deadline; }

  // `v` with every time offset.
  std::vector<size_t> with_offsets(std::vector<size_t> v) const {
    v.insert(v.end(), offsets_.begin(), offsets_.end());
    return v;
  }

  // The cost of a grid of points (one simulation each, in parallel); the best `keep` are fitted
  // locally (the variables `contact`, the hand held); best_u moves to the best of those fits.
  void search(const std::vector<VectorXd>& grid, size_t keep, const std::vector<size_t>& contact) {
    std::vector<double> cost(grid.size(), std::numeric_limits<double>::infinity());
    parallel_for(grid.size(), fit_.threads(), [&](size_t g) {
      VectorXd r;
      if (fit_.residuals(grid[g], r, 1)) cost[g] = 0.5 * r.squaredNorm();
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
        if (fitted.second.cost < best_cost) {
          best_cost = fitted.second.cost;
          best_u = fitted.first;
        }
      } catch (const SimulationError&) {
        // the model fails there: the next point
      }
    }
  }

  // Stage 2 with the stiffness profiled and the first damping key: the grids below, each
  // searched; returns the stage's detail.
  std::string contact_grids(size_t stiffness, size_t damping, double spread, int profile,
                            const std::vector<size_t>& contact) {
    const auto js = static_cast<Eigen::Index>(stiffness), jb = static_cast<Eigen::Index>(damping);
    const double lo_b = fit_.lower(damping), hi_b = fit_.upper(damping);
    // 2a. the damping ratio at the stiffness held: b_c1 over a factor 1.5 either way in steps of
    //     0.4 %. Where the contact lasts about a sampling interval, the data fix its restitution
    //     (the damping ratio b / (2 sqrt(k m))) sharply and the cost has minima within a
    //     percent of each other along it, so a local search from one ratio lands in whichever
    //     is nearest.
    std::vector<VectorXd> grid;
    constexpr int kRatioPoints = 201;
    for (int i = 0; i < kRatioPoints; ++i) {
      VectorXd u = best_u;
      u[jb] = std::clamp(best_u[jb] + std::log(1.5) * (-1.0 + 2.0 * i / (kRatioPoints - 1)), lo_b, hi_b);
      grid.push_back(u);
    }
    search(grid, 3, contact);
    // 2b. the stiffness along that ratio (b with sqrt(k)): `profile` points a factor `spread`
    //     either way, each with the ratio refined +-4 % in steps of 0.4 %;
    //     2c. the same once more between the neighbours of the best stiffness, at a step
    //     `profile - 1` times finer.
    const int nk = std::max(2, profile);
    double half = std::log(std::max(spread, 1.0));
    for (int pass = 0; pass < 2 && !past_deadline(); ++pass, half *= 2.0 / (nk - 1)) {
      grid.clear();
      // A snapshot: search() below moves best_u to the best point it finds.
      const VectorXd base = best_u;  // NOLINT(performance-unnecessary-copy-initialization)
      for (int i = 0; i < nk; ++i)
        for (int z = -10; z <= 10; ++z) {
          VectorXd u = base;
          u[js] =
              std::clamp(base[js] + (-1.0 + 2.0 * i / (nk - 1)) * half, fit_.lower(stiffness), fit_.upper(stiffness));
          u[jb] = std::clamp(base[jb] + 0.5 * (u[js] - base[js]) + 0.004 * z, lo_b, hi_b);
          grid.push_back(u);
        }
      search(grid, 3, contact);
    }
    const Variable& k = fit_.vars()[stiffness];
    char detail[240];
    std::snprintf(detail, sizeof detail,
                  "%d points over the damping ratio (x1.5 either way) and %s along it (x%g either way), the "
                  "contact fitted from the best; %s = %.3g",
                  points, k.name.c_str(), spread, k.name.c_str(), k.value(best_u[js]));
    return detail;
  }

 private:
  const Fit& fit_;
  const LeastSquaresOptions& so_;
  std::vector<size_t> offsets_;  // the time offsets' variables
};

LeastSquaresResult Fit::staged(const LeastSquaresOptions& so, double spread, int profile,
                               std::vector<StartStage>& stages) const {
  const VectorXd u0 = start();
  StagedSearch s(*this, so);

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
  auto [u1, r1] = s.run(s.with_offsets(first), u0);
  stages.push_back({"hand", "hand coefficients and contact damping, the stiffness held", r1.cost});

  // 2. the contact: grids of points, the best fitted locally (contact keys and offsets, the hand
  //    held); the best kept.
  s.best_u = u1;
  s.best_cost = r1.cost;
  const std::vector<size_t> contact = s.with_offsets(group(config::Group::Contact));
  if (!s.past_deadline() && stiffness && !damping.empty()) {
    const std::string detail = s.contact_grids(*stiffness, damping.front(), spread, profile, contact);
    stages.push_back({"contact", detail, s.best_cost});
  } else if (!s.past_deadline()) {
    auto fitted = s.run(contact, u1);
    if (fitted.second.cost < s.best_cost) s.best_u = fitted.first, s.best_cost = fitted.second.cost;
    stages.push_back({"contact", "contact coefficients, the hand held", s.best_cost});
  }

  // 2d. the hand and the damping again at that stiffness (the hand of step 1 was fitted
  //     against the starting contact), so the joint fit starts inside the valley.
  if (!s.past_deadline() && stiffness) {
    auto fitted = s.run(s.with_offsets(first), s.best_u);
    if (fitted.second.cost < s.best_cost) s.best_u = fitted.first, s.best_cost = fitted.second.cost;
  }

  // 3. everything, on every sample
  std::vector<size_t> all(n_);
  std::iota(all.begin(), all.end(), size_t{0});
  auto [u3, r3] = s.run(all, s.best_u);
  stages.push_back({"joint", "every variable on every sample", r3.cost});
  r3.evaluations = s.evaluations;
  r3.jacobians = s.jacobians;
  r3.budget_exhausted = s.exhausted;
  VectorXd r0;
  if (residuals(u0, r0, threads())) r3.start_cost = 0.5 * r0.squaredNorm();
  r3.u = u3;
  return r3;
}

std::optional<ValleyRange> Fit::valley_profile(const VectorXd& u, double best, const LeastSquaresOptions& so,
                                               double fine) const {
  std::optional<size_t> js, jb;
  for (size_t j : group(config::Group::Contact)) {
    if (vars_[j].name == "slide.k_c1" && vars_[j].log_space) js = j;
    if (vars_[j].name == "slide.b_c1" && vars_[j].log_space) jb = j;
  }
  if (!js || !jb) return std::nullopt;
  std::vector<size_t> free;
  for (size_t j = 0; j < n_; ++j)
    if (j != *js) free.push_back(j);
  ValleyRange out{vars_[*js].value(u[static_cast<Eigen::Index>(*js)]),
                  vars_[*js].value(u[static_cast<Eigen::Index>(*js)]),
                  vars_[*jb].value(u[static_cast<Eigen::Index>(*jb)]),
                  vars_[*jb].value(u[static_cast<Eigen::Index>(*jb)]),
                  u,
                  best};
  // The distances (log k_c1) from u: the fine ones first (fine, 2 fine, 4 fine, ... below one
  // step; they look for a lower point within the valley's first step and do not end a side),
  // then 1 to 8 steps.
  const double step = std::log(1.03), limit = best + 0.5 * 3.841458820694124;
  std::vector<std::pair<double, bool>> distances;  // distance, fine
  for (double d = fine; d > 0.0 && d < 0.75 * step && distances.size() < 8; d *= 2.0) distances.emplace_back(d, true);
  for (int i = 1; i <= 8; ++i) distances.emplace_back(step * i, false);
  for (const double dir : {-1.0, 1.0}) {
    VectorXd at = u;
    int above = 0;
    for (size_t i = 0; i < distances.size() && above < 2; ++i) {
      if (so.deadline && budget::now() >= *so.deadline) break;
      VectorXd held = at;
      const auto k = static_cast<Eigen::Index>(*js), b = static_cast<Eigen::Index>(*jb);
      held[k] = u[k] + dir * distances[i].first;
      if (held[k] < lower(*js) || held[k] > upper(*js)) break;
      held[b] = std::clamp(at[b] + 0.5 * (held[k] - at[k]), lower(*jb), upper(*jb));
      try {
        const auto [fitted, r] = fit_free(free, held, so);
        out.evaluations += r.evaluations;
        out.jacobians += r.jacobians;
        held = fitted;
        at = held;
        if (r.cost < out.lowest_cost) {
          out.lowest = held;
          out.lowest_cost = r.cost;
        }
        if (r.cost <= limit) {
          above = 0;
          out.k_lo = std::min(out.k_lo, vars_[*js].value(held[k]));
          out.k_hi = std::max(out.k_hi, vars_[*js].value(held[k]));
          out.b_lo = std::min(out.b_lo, vars_[*jb].value(held[b]));
          out.b_hi = std::max(out.b_hi, vars_[*jb].value(held[b]));
        } else if (!distances[i].second) {
          ++above;
        }
      } catch (const SimulationError&) {
        break;
      }
    }
  }
  return out;
}

}  // namespace recoil::analysis::calibration
