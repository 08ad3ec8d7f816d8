// Bounded nonlinear least squares, min 0.5 |r(u)|^2 subject to lower <= u <= upper, by
// Levenberg-Marquardt, with two interchangeable solvers:
//  - Solver::ProjectedLM (the CLI's `--solver own`): a projected LM on Eigen (Marquardt scaling
//    diag(J^T J), Nielsen's damping update, variables held at a bound while the gradient pushes
//    them outward). Bounds are honoured exactly and the step never leaves the box, so no
//    transform distorts the covariance at the solution.
//  - Solver::Eigen: Eigen's unsupported LevenbergMarquardt (MINPACK lmder), which has no
//    bounds; u is clamped into the box inside the functor.
// The caller supplies r(u) and J(u) (e.g. by parallel finite differences); either may report
// a failed evaluation (a simulation that failed at a trial point), which counts as an
// infinite cost: the step is rejected and the damping raised.
#pragma once
#include <chrono>
#include <functional>
#include <optional>
#include <string>

#include <Eigen/Dense>

namespace recoil::analysis {

struct LeastSquaresProblem {
  Eigen::VectorXd lower, upper;  ///< box on u
  /// r(u); returns false if it cannot be evaluated there.
  std::function<bool(const Eigen::VectorXd& u, Eigen::VectorXd& r)> residuals;
  /// J(u) = dr/du given r(u); returns false if it cannot be evaluated there.
  std::function<bool(const Eigen::VectorXd& u, const Eigen::VectorXd& r, Eigen::MatrixXd& J)> jacobian;
};

enum class Solver { ProjectedLM, Eigen };

struct LeastSquaresOptions {
  Solver solver = Solver::ProjectedLM;
  int max_iterations = 60;  ///< Jacobian evaluations at most
  double ftol = 1e-8;       ///< converged: relative cost reduction of an accepted step below this
  double xtol = 1e-8;       ///< converged: step below xtol (|u| + xtol)
  double gtol = 1e-10;      ///< converged: largest free gradient component below gtol (1 + cost)
  int max_evaluations = 0;  ///< residual evaluations at most (0: no cap)
  /// converged: the cost fell by less than stall_cost over the last stall_iterations accepted
  /// steps (0: off). A fit in noise units uses 0.5 (a chi-square change of 1): progress below
  /// what the data can tell apart, e.g. a crawl along a rippled valley.
  double stall_cost = 0;
  int stall_iterations = 10;
  /// Deadline on the budget clock (common/budget_clock.h: the wall clock, or the tests'
  /// evaluation count; none: unbounded): the fit stops at the best point found so far.
  std::optional<std::chrono::steady_clock::time_point> deadline;
  /// Called after each accepted step: iteration, cost, damping (ProjectedLM only for damping).
  std::function<void(int, double, double)> progress;
};

struct LeastSquaresResult {
  Eigen::VectorXd u, r;  ///< best point found and its residuals
  Eigen::MatrixXd J;     ///< Jacobian at u
  double cost = 0;       ///< 0.5 |r|^2 at u
  double start_cost = 0;
  int iterations = 0;   ///< accepted steps
  int evaluations = 0;  ///< residual evaluations (Jacobians not counted)
  int jacobians = 0;    ///< Jacobian evaluations
  bool converged = false;
  bool budget_exhausted = false;  ///< stopped by max_evaluations or the deadline (not converged)
  std::string reason;             ///< why it stopped, e.g. "relative cost reduction below ftol = 1e-08"
};

/// Throws SimulationError if r or J cannot be evaluated at the (clamped) start point.
LeastSquaresResult least_squares(const LeastSquaresProblem& p, const Eigen::VectorXd& u0,
                                 const LeastSquaresOptions& o = {});

}  // namespace recoil::analysis
