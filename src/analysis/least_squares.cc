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

#include "common/budget_clock.h"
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
  if (o.deadline && budget::now() >= *o.deadline) return "time budget reached";
  return nullptr;
}

// Projected Levenberg-Marquardt (Madsen, Nielsen & Tingleff, "Methods for non-linear least
// squares problems", 2004, alg. 3.16, with Marquardt's diagonal scaling and a box). One outer
// iteration: the stopping tests, the free variables, then damped steps on them until one lowers
// the cost (accept) or the damping is exhausted (reject).
class ProjectedLM {
 public:
  ProjectedLM(const LeastSquaresProblem& p, const LeastSquaresOptions& o) : p_(p), o_(o) {}

  LeastSquaresResult run(const VectorXd& u0) {
    start(p_, u0, res_);
    normal_equations();
    history_.push_back(res_.cost);
    for (;;) {
      if (out_of_iterations_or_budget()) return res_;
      const std::vector<Eigen::Index> free = free_variables();
      if (gradient_small(free)) return res_;
      if (!damped_steps(free)) return res_;
    }
  }

 private:
  // The free variables' part of the normal equations, with Marquardt's scaling Df.
  struct Reduced {
    MatrixXd A;
    VectorXd g, D;
  };

  // A trial step from the current point.
  struct Trial {
    VectorXd u, r, step;
    double cost = kInf, rho = -1.0;
    bool small = false;
  };

  void normal_equations() {
    A_ = res_.J.transpose() * res_.J;
    g_ = res_.J.transpose() * res_.r;
  }

  bool stop(const std::string& why, bool converged) {
    res_.converged = converged;
    res_.reason = why;
    return true;
  }

  bool budget_spent() {
    const char* why = out_of_budget(res_, o_);
    if (why) res_.budget_exhausted = true, res_.reason = why;
    return why != nullptr;
  }

  bool out_of_iterations_or_budget() {
    if (res_.jacobians > o_.max_iterations)
      return stop("iteration limit (" + std::to_string(o_.max_iterations) + ") reached", false);
    return budget_spent();
  }

  // Variables at a bound whose descent direction points out of the box stay there.
  std::vector<Eigen::Index> free_variables() const {
    std::vector<Eigen::Index> free;
    for (Eigen::Index j = 0; j < res_.u.size(); ++j) {
      const bool out_low = res_.u[j] <= p_.lower[j] && g_[j] > 0.0;
      const bool out_high = res_.u[j] >= p_.upper[j] && g_[j] < 0.0;
      if (!out_low && !out_high) free.push_back(j);
    }
    return free;
  }

  bool gradient_small(const std::vector<Eigen::Index>& free) {
    double gmax = 0.0;
    for (auto j : free) gmax = std::max(gmax, std::abs(g_[j]));
    if (!free.empty() && gmax > o_.gtol * (1.0 + res_.cost)) return false;
    return stop(free.empty() ? "every parameter held at a bound" : "gradient below gtol", true);
  }

  Reduced reduced(const std::vector<Eigen::Index>& free) const {
    const auto nf = static_cast<Eigen::Index>(free.size());
    Reduced s{MatrixXd(nf, nf), VectorXd(nf), VectorXd(nf)};
    for (Eigen::Index a = 0; a < nf; ++a) {
      s.g[a] = g_[free[a]];
      for (Eigen::Index b = 0; b < nf; ++b) s.A(a, b) = A_(free[a], free[b]);
    }
    // Marquardt scaling, floored so that a parameter without influence still gets damped.
    const double dmax = s.A.diagonal().maxCoeff();
    for (Eigen::Index a = 0; a < nf; ++a) s.D[a] = std::max(s.A(a, a), 1e-12 * dmax + 1e-300);
    return s;
  }

  Trial trial(const std::vector<Eigen::Index>& free, const Reduced& s) {
    MatrixXd M = s.A;
    M.diagonal() += lambda_ * s.D;
    const VectorXd hf = M.ldlt().solve(-s.g);
    Trial t;
    t.u = res_.u;
    for (Eigen::Index a = 0; a < static_cast<Eigen::Index>(free.size()); ++a) t.u[free[a]] += hf[a];
    t.u = clamp(t.u, p_);
    t.step = t.u - res_.u;
    t.small = t.step.norm() <= o_.xtol * (res_.u.norm() + o_.xtol);
    const bool ok = p_.residuals(t.u, t.r);
    ++res_.evaluations;
    t.cost = ok ? 0.5 * t.r.squaredNorm() : kInf;
    const double predicted = -(g_.dot(t.step) + 0.5 * t.step.dot(A_ * t.step));
    t.rho = predicted > 0.0 ? (res_.cost - t.cost) / predicted : -1.0;
    return t;
  }

  // Raise the damping until a step lowers the cost. False: the fit stops (res_ says why).
  bool damped_steps(const std::vector<Eigen::Index>& free) {
    const Reduced s = reduced(free);
    for (;;) {
      Trial t = trial(free, s);
      if (std::isfinite(t.cost) && t.cost < res_.cost) return !accept(t);
      if (reject(t)) return false;
    }
  }

  // Moves to the trial point; true when a convergence test (or the Jacobian) stops the fit.
  bool accept(Trial& t) {
    const double reduction = (res_.cost - t.cost) / res_.cost;
    res_.u = std::move(t.u);
    res_.r = std::move(t.r);
    res_.cost = t.cost;
    ++res_.iterations;
    lambda_ *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * t.rho - 1.0, 3));
    nu_ = 2.0;
    if (o_.progress) o_.progress(res_.iterations, res_.cost, lambda_);
    MatrixXd J_new;
    if (!p_.jacobian(res_.u, res_.r, J_new)) return stop("the Jacobian cannot be evaluated at the best point", false);
    ++res_.jacobians;
    res_.J = std::move(J_new);
    normal_equations();
    if (reduction <= o_.ftol) return stop("relative cost reduction below ftol", true);
    if (t.small) return stop("step below xtol", true);
    history_.push_back(res_.cost);
    const auto back = static_cast<size_t>(std::max(1, o_.stall_iterations));
    if (o_.stall_cost > 0.0 && history_.size() > back &&
        history_[history_.size() - 1 - back] - res_.cost < o_.stall_cost) {
      char why[120];
      std::snprintf(why, sizeof why, "cost fell by less than %g over the last %zu steps", o_.stall_cost, back);
      return stop(why, true);
    }
    return false;
  }

  // Raises the damping after a step that did not lower the cost; true when the fit stops.
  bool reject(const Trial& t) {
    // A rejected step that no longer moves: the damping cannot find a lower cost nearby, so
    // this is a minimum at the resolution of the finite differences (converged; exit 0).
    if (t.small && lambda_ > 1e8)
      return stop("no step lowers the cost (a minimum at the resolution of the finite differences)", true);
    lambda_ *= nu_;
    nu_ *= 2.0;
    if (lambda_ > 1e16) return stop("no step lowers the cost (a minimum: damping exhausted)", true);
    return budget_spent();
  }

  const LeastSquaresProblem& p_;
  const LeastSquaresOptions& o_;
  LeastSquaresResult res_;
  MatrixXd A_;  // J^T J
  VectorXd g_;  // J^T r
  double lambda_ = 1e-3, nu_ = 2.0;
  std::vector<double> history_;  // the cost after each accepted step
};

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
  return o.solver == Solver::Eigen ? eigen(p, u0, o) : ProjectedLM(p, o).run(u0);
}

}  // namespace recoil::analysis
