#include "analysis/least_squares.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

// Eigen's unsupported LM leaves m_iter unset until minimize() runs; GCC 12 cannot see that
// minimize() sets it and warns (-Wmaybe-uninitialized) inside the header.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <unsupported/Eigen/LevenbergMarquardt>
#pragma GCC diagnostic pop

#include "common/error.h"

namespace recoil::analysis {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kInf = std::numeric_limits<double>::infinity();

VectorXd clamp(const VectorXd& u, const LeastSquaresProblem& p) { return u.cwiseMax(p.lower).cwiseMin(p.upper); }

// Common start: the clamped start point, its residuals and Jacobian.
void start(const LeastSquaresProblem& p, const VectorXd& u0, LeastSquaresResult& res) {
  res.u = clamp(u0, p);
  if (!p.residuals(res.u, res.r))
    throw SimulationError("least squares: the model cannot be evaluated at the start point");
  ++res.evaluations;
  res.cost = res.start_cost = 0.5 * res.r.squaredNorm();
  if (!p.jacobian(res.u, res.r, res.J))
    throw SimulationError("least squares: the Jacobian cannot be evaluated at the start point");
  ++res.jacobians;
}

// Why the fit must stop now (evaluation cap or deadline), or nullptr.
const char* out_of_budget(const LeastSquaresResult& res, const LeastSquaresOptions& o) {
  if (o.max_evaluations > 0 && res.evaluations >= o.max_evaluations) return "evaluation limit reached";
  if (o.deadline && std::chrono::steady_clock::now() >= *o.deadline) return "time budget reached";
  return nullptr;
}

// Projected Levenberg-Marquardt (Madsen, Nielsen & Tingleff, "Methods for non-linear least
// squares problems", 2004, alg. 3.16, with Marquardt's diagonal scaling and a box).
LeastSquaresResult own(const LeastSquaresProblem& p, const VectorXd& u0, const LeastSquaresOptions& o) {
  LeastSquaresResult res;
  start(p, u0, res);
  const Eigen::Index n = res.u.size();
  MatrixXd A = res.J.transpose() * res.J;
  VectorXd g = res.J.transpose() * res.r;
  double lambda = 1e-3, nu = 2.0;
  std::vector<double> history{res.cost};  // the cost after each accepted step

  for (;;) {
    if (res.jacobians > o.max_iterations) {
      res.reason = "iteration limit (" + std::to_string(o.max_iterations) + ") reached";
      return res;
    }
    if (const char* why = out_of_budget(res, o)) {
      res.budget_exhausted = true;
      res.reason = why;
      return res;
    }
    // Variables at a bound whose descent direction points out of the box stay there.
    std::vector<Eigen::Index> free;
    for (Eigen::Index j = 0; j < n; ++j) {
      const bool out_low = res.u[j] <= p.lower[j] && g[j] > 0.0;
      const bool out_high = res.u[j] >= p.upper[j] && g[j] < 0.0;
      if (!out_low && !out_high) free.push_back(j);
    }
    double gmax = 0.0;
    for (auto j : free) gmax = std::max(gmax, std::abs(g[j]));
    if (free.empty() || gmax <= o.gtol * (1.0 + res.cost)) {
      res.converged = true;
      res.reason = free.empty() ? "every parameter held at a bound" : "gradient below gtol";
      return res;
    }
    const auto nf = static_cast<Eigen::Index>(free.size());
    MatrixXd Af(nf, nf);
    VectorXd gf(nf), Df(nf);
    for (Eigen::Index a = 0; a < nf; ++a) {
      gf[a] = g[free[a]];
      for (Eigen::Index b = 0; b < nf; ++b) Af(a, b) = A(free[a], free[b]);
    }
    // Marquardt scaling, floored so that a parameter without influence still gets damped.
    const double dmax = Af.diagonal().maxCoeff();
    for (Eigen::Index a = 0; a < nf; ++a) Df[a] = std::max(Af(a, a), 1e-12 * dmax + 1e-300);

    // Inner loop: raise the damping until a step lowers the cost.
    for (;;) {
      MatrixXd M = Af;
      M.diagonal() += lambda * Df;
      const VectorXd hf = M.ldlt().solve(-gf);
      VectorXd u_new = res.u;
      for (Eigen::Index a = 0; a < nf; ++a) u_new[free[a]] += hf[a];
      u_new = clamp(u_new, p);
      const VectorXd step = u_new - res.u;
      const bool small_step = step.norm() <= o.xtol * (res.u.norm() + o.xtol);
      VectorXd r_new;
      const bool ok = p.residuals(u_new, r_new);
      ++res.evaluations;
      const double cost_new = ok ? 0.5 * r_new.squaredNorm() : kInf;
      const double predicted = -(g.dot(step) + 0.5 * step.dot(A * step));
      const double rho = predicted > 0.0 ? (res.cost - cost_new) / predicted : -1.0;
      if (std::isfinite(cost_new) && cost_new < res.cost) {
        const double reduction = (res.cost - cost_new) / res.cost;
        res.u = u_new;
        res.r = r_new;
        res.cost = cost_new;
        ++res.iterations;
        lambda *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
        nu = 2.0;
        if (o.progress) o.progress(res.iterations, res.cost, lambda);
        MatrixXd J_new;
        if (!p.jacobian(res.u, res.r, J_new)) {
          res.reason = "the Jacobian cannot be evaluated at the best point";
          return res;
        }
        ++res.jacobians;
        res.J = std::move(J_new);
        A = res.J.transpose() * res.J;
        g = res.J.transpose() * res.r;
        if (reduction <= o.ftol) {
          res.converged = true;
          res.reason = "relative cost reduction below ftol";
          return res;
        }
        if (small_step) {
          res.converged = true;
          res.reason = "step below xtol";
          return res;
        }
        history.push_back(res.cost);
        const auto back = static_cast<size_t>(std::max(1, o.stall_iterations));
        if (o.stall_cost > 0.0 && history.size() > back &&
            history[history.size() - 1 - back] - res.cost < o.stall_cost) {
          res.converged = true;
          char why[120];
          std::snprintf(why, sizeof why, "cost fell by less than %g over the last %zu steps", o.stall_cost, back);
          res.reason = why;
          return res;
        }
        break;
      }
      // A rejected step that no longer moves: the damping cannot find a lower cost nearby, so
      // this is a minimum at the resolution of the finite differences (converged; exit 0).
      if (small_step && lambda > 1e8) {
        res.converged = true;
        res.reason = "no step lowers the cost (a minimum at the resolution of the finite differences)";
        return res;
      }
      lambda *= nu;
      nu *= 2.0;
      if (lambda > 1e16) {
        res.converged = true;
        res.reason = "no step lowers the cost (a minimum: damping exhausted)";
        return res;
      }
      if (const char* why = out_of_budget(res, o)) {
        res.budget_exhausted = true;
        res.reason = why;
        return res;
      }
    }
  }
}

// Eigen's LevenbergMarquardt functor (its DenseFunctor interface); u is clamped into the box.
struct EigenFunctor {
  using Scalar = double;
  using InputType = VectorXd;
  using ValueType = VectorXd;
  using JacobianType = MatrixXd;
  using QRSolver = Eigen::ColPivHouseholderQR<JacobianType>;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };

  const LeastSquaresProblem& p;
  Eigen::Index m, n;
  LeastSquaresResult& best;  // best point seen, since Eigen returns its last iterate
  double failed_value;       // residual of a failed evaluation: far above any real cost

  int inputs() const { return static_cast<int>(n); }
  int values() const { return static_cast<int>(m); }

  int operator()(const VectorXd& x, VectorXd& f) {
    const VectorXd u = clamp(x, p);
    ++best.evaluations;
    if (!p.residuals(u, f)) {
      f = VectorXd::Constant(m, failed_value);
      return 0;
    }
    if (0.5 * f.squaredNorm() < best.cost) best.u = u, best.r = f, best.cost = 0.5 * f.squaredNorm();
    return 0;
  }
  int df(const VectorXd& x, MatrixXd& J) {
    const VectorXd u = clamp(x, p);
    VectorXd r;
    if (!p.residuals(u, r) || !p.jacobian(u, r, J)) return -1;
    ++best.jacobians;
    return 0;
  }
};

const char* eigen_status(Eigen::LevenbergMarquardtSpace::Status s, bool* converged) {
  using namespace Eigen::LevenbergMarquardtSpace;
  *converged = s == RelativeReductionTooSmall || s == RelativeErrorTooSmall || s == RelativeErrorAndReductionTooSmall ||
               s == CosinusTooSmall;
  switch (s) {
    case RelativeReductionTooSmall:
      return "relative cost reduction below ftol";
    case RelativeErrorTooSmall:
      return "step below xtol";
    case RelativeErrorAndReductionTooSmall:
      return "relative cost reduction and step below tolerance";
    case CosinusTooSmall:
      return "gradient orthogonal to the residuals (gtol)";
    case TooManyFunctionEvaluation:
      return "evaluation limit reached";
    case FtolTooSmall:
      return "ftol too small: no further reduction possible";
    case XtolTooSmall:
      return "xtol too small: no further improvement possible";
    case GtolTooSmall:
      return "gtol too small: no further improvement possible";
    case UserAsked:
      return "the Jacobian cannot be evaluated";
    default:
      return "improper input parameters";
  }
}

LeastSquaresResult eigen(const LeastSquaresProblem& p, const VectorXd& u0, const LeastSquaresOptions& o) {
  LeastSquaresResult res;
  start(p, u0, res);
  const double start_cost = res.cost;
  EigenFunctor f{p, res.r.size(), res.u.size(), res, 1e3 * std::sqrt(2.0 * start_cost / res.r.size() + 1.0)};
  Eigen::LevenbergMarquardt<EigenFunctor> lm(f);
  lm.setFtol(o.ftol);
  lm.setXtol(o.xtol);
  lm.setGtol(o.gtol);
  lm.setMaxfev(o.max_iterations * 3);
  // MINPACK's initial step bound, factor * |D u|: the default 100 lets the first steps jump to
  // a bound on these log-space problems, where the clamp leaves Eigen stuck (measured: cost
  // 14x the optimum after 33 Jacobians); 0.1 converges (11 Jacobians).
  lm.setFactor(0.1);
  VectorXd x = res.u;
  const auto status = lm.minimize(x);
  res.start_cost = start_cost;
  res.iterations = static_cast<int>(lm.iterations());
  res.reason = eigen_status(status, &res.converged);
  // The Jacobian at the best point, for the intervals.
  MatrixXd J;
  if (p.jacobian(res.u, res.r, J)) res.J = std::move(J), ++res.jacobians;
  if (o.progress) o.progress(res.iterations, res.cost, lm.lm_param());
  return res;
}

}  // namespace

LeastSquaresResult least_squares(const LeastSquaresProblem& p, const VectorXd& u0, const LeastSquaresOptions& o) {
  return o.solver == Solver::Eigen ? eigen(p, u0, o) : own(p, u0, o);
}

}  // namespace recoil::analysis
