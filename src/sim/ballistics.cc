#include "sim/ballistics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>

#include <boost/math/tools/roots.hpp>
#include <boost/numeric/odeint.hpp>

#include "common/error.h"
#include "common/text.h"

namespace recoil::sim {
namespace {

namespace odeint = boost::numeric::odeint;

// Reduced state: Z, l / l_g, v / v_lim, impulse / ((m + omega/2) v_lim), work / (f_e omega / theta),
// with v_lim = sqrt(2 f_e omega / (theta phi m)) the velocity of an infinitely long barrel: every
// component is of order one, so one absolute tolerance serves them all.
using Y = std::array<double, 5>;
using Dense = odeint::result_of::make_dense_output<odeint::runge_kutta_dopri5<Y>>::type;

class FixedBreech {
 public:
  FixedBreech(const model::Ballistics& in, const BallisticsOptions& o)
      : in_(in), o_(o), g_(model::gas_of(in)), dense_(odeint::make_dense_output(o.rtol, o.rtol, Stepper())) {
    v_lim_ = std::sqrt(2.0 * g_.f_e * in.omega / (g_.theta * g_.phi * in.m));
    impulse_ref_ = (in.m + 0.5 * in.omega) * v_lim_;
    work_ref_ = g_.f_e * in.omega / g_.theta;
  }

  BallisticsResult run();

 private:
  using Stepper = odeint::runge_kutta_dopri5<Y>;

  model::GasState gas(const Y& y) const { return {y[0], y[1] * in_.l_g, y[2] * v_lim_, 0.0}; }
  model::Pressures pressures(const Y& y) const { return model::pressures(g_, gas(y), 0.0); }
  double pressure_rate(const Y& y, bool burning) const {
    const auto x = gas(y);
    return model::pressure_rate(g_, x, model::pressures(g_, x, 0.0), burning, 0.0, 0.0);
  }
  void rhs(const Y& y, Y& dy, bool burning) const {
    const auto x = gas(y);
    const auto p = model::pressures(g_, x, 0.0);
    const auto d = model::derivative(g_, x, p, burning, 0.0);
    const auto f = model::bore_load(g_, p);
    dy[0] = d.Z;
    dy[1] = d.l / in_.l_g;
    dy[2] = d.v / v_lim_;
    dy[3] = (f.P_s - f.Q) / impulse_ref_;
    dy[4] = in_.A_b * p.p * x.v / work_ref_;
  }
  Y state_at(double t) const {
    Y y;
    dense_.calc_state(t, y);
    return y;
  }
  // The crossing of g from < 0 to >= 0 in (t0, t1], located on the dense output: the side of the
  // final bracket where it has happened.
  template <class G>
  double locate(G g, double t0, double t1) const {
    const double g0 = g(t0), g1 = g(t1);
    if (g1 == 0.0) return t1;
    std::uintmax_t iters = 200;
    const auto r =
        boost::math::tools::toms748_solve(g, t0, t1, g0, g1, boost::math::tools::eps_tolerance<double>(52), iters);
    return r.second;
  }
  void sample(double t_stop);
  BallisticsSample sample_of(double t, const Y& y) const;
  void finish(BallisticsResult& r, double t_e, const Y& y);

  const model::Ballistics& in_;
  BallisticsOptions o_;
  model::Gas g_;
  Dense dense_;
  double v_lim_ = 0, impulse_ref_ = 0, work_ref_ = 0;
  bool burning_ = true;
  size_t grid_i_ = 1;
  std::vector<BallisticsSample> samples_;
  // Candidates for the largest mean pressure: (p, t, l, how).
  struct Candidate {
    model::Pressures p;
    double t, l;
    PeakAt at;
  };
  std::vector<Candidate> candidates_;
};

BallisticsSample FixedBreech::sample_of(double t, const Y& y) const {
  const auto p = pressures(y);
  return {t, p.p, p.p_b, p.p_s, y[2] * v_lim_, y[1] * in_.l_g, model::burnt(g_, gas(y))};
}

// Grid samples i * dt_out in (previous time, t_stop].
void FixedBreech::sample(double t_stop) {
  if (o_.dt_out <= 0.0) return;
  for (;; ++grid_i_) {
    const double t = static_cast<double>(grid_i_) * o_.dt_out;
    if (t > t_stop) break;
    samples_.push_back(sample_of(t, state_at(t)));
  }
}

BallisticsResult FixedBreech::run() {
  BallisticsResult r;
  r.start = model::shot_start(g_);
  Y y0{r.start.Z_0, 0.0, 0.0, 0.0, 0.0};
  samples_.push_back(sample_of(0.0, y0));
  candidates_.push_back({pressures(y0), 0.0, 0.0, PeakAt::Start});
  auto system = [this](const Y& y, Y& dy, double) { rhs(y, dy, burning_); };
  dense_.initialize(y0, 0.0, 1e-9);
  long steps = 0;
  try {
    for (;;) {
      if (++steps > o_.max_steps)
        throw SimulationError("ballistics: step limit of " + std::to_string(o_.max_steps) +
                              " reached at t = " + text::shortest(dense_.current_time()) + " s");
      const auto [t0, t1] = dense_.do_step(system);
      const Y& y1 = dense_.current_state();
      for (double v : y1)
        if (!std::isfinite(v))
          throw SimulationError("ballistics: non-finite state at t = " + text::shortest(t1) + " s");
      // The earliest of burnout and exit ends this stretch of the integration.
      double t_stop = t1;
      bool exit = false, burnout = false;
      if (burning_ && y1[0] >= 1.0) {
        t_stop = locate([&](double t) { return state_at(t)[0] - 1.0; }, t0, t1);
        burnout = true;
      }
      if (state_at(t_stop)[1] >= 1.0) {
        t_stop = locate([&](double t) { return state_at(t)[1] - 1.0; }, t0, t_stop);
        exit = true;
        burnout = false;
      }
      // A peak of p: dp/dt from + to - inside the stretch.
      auto rate = [&](double t) { return -pressure_rate(state_at(t), burning_); };
      if (burning_ && rate(t0) < 0.0 && rate(t_stop) >= 0.0) {
        const double t_m = locate(rate, t0, t_stop);
        const Y y = state_at(t_m);
        candidates_.push_back({pressures(y), t_m, y[1] * in_.l_g, PeakAt::Root});
      }
      sample(t_stop);
      Y y = state_at(t_stop);
      if (exit) {
        finish(r, t_stop, y);
        break;
      }
      if (burnout) {
        y[0] = 1.0;
        if (pressure_rate(y, true) > 0.0)
          candidates_.push_back({pressures(y), t_stop, y[1] * in_.l_g, PeakAt::Burnout});
        burning_ = false;
        r.burnout = sample_of(t_stop, y);
        dense_.initialize(y, t_stop, std::max(1e-12, 0.1 * (t1 - t0)));
      }
      if (t_stop > o_.t_max)
        throw SimulationError("ballistics: the bullet has not left the barrel after " + text::shortest(o_.t_max) +
                              " s (travel " + text::shortest(y[1] * in_.l_g * 1e3) + " mm of " +
                              text::shortest(in_.l_g * 1e3) + " mm)");
    }
  } catch (const odeint::odeint_error& e) {
    throw SimulationError(std::string("ballistics: the integration failed: ") + e.what());
  }
  r.steps = steps;
  r.samples = std::move(samples_);
  return r;
}

void FixedBreech::finish(BallisticsResult& r, double t_e, const Y& y) {
  r.t_e = t_e;
  r.v_e = y[2] * v_lim_;
  r.at_exit = pressures(y);
  r.psi_e = model::burnt(g_, gas(y));
  if (o_.dt_out > 0.0 && (samples_.empty() || samples_.back().t < t_e)) samples_.push_back(sample_of(t_e, y));
  // p only rising up to exit: the largest p is at exit.
  if (pressure_rate(y, burning_) > 0.0) candidates_.push_back({r.at_exit, t_e, in_.l_g, PeakAt::Exit});
  const auto best = std::max_element(candidates_.begin(), candidates_.end(),
                                     [](const Candidate& a, const Candidate& b) { return a.p.p < b.p.p; });
  r.peak = best->p;
  r.t_m = best->t;
  r.l_m = best->l;
  r.peak_at = best->at;
  r.impulse = y[3] * impulse_ref_;
  r.work = y[4] * work_ref_;
  r.energy_released = g_.f_e * in_.omega * r.psi_e / g_.theta;
  r.energy_gas = r.at_exit.p * model::free_volume(g_, r.psi_e, in_.l_g, 0.0) / g_.theta;
  r.after = model::after_effect(g_, r.v_e, r.at_exit.p_b);
}

}  // namespace

BallisticsResult solve_fixed_breech(const model::Ballistics& in, const BallisticsOptions& o) {
  FixedBreech solver(in, o);
  return solver.run();
}

}  // namespace recoil::sim
