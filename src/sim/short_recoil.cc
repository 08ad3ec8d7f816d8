#include "sim/short_recoil.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include <Eigen/Dense>
#include <boost/math/tools/roots.hpp>
#include <boost/numeric/odeint.hpp>
#include <boost/numeric/odeint/external/eigen/eigen.hpp>

#include "model/breech.h"
#include "sim/dense_output.h"
#include "sim/step_attempt.h"

// The locked breech's own loop (docs/model.md, "The locked breech"), on Boost.Odeint's
// Dormand-Prince 5(4) controlled stepper and its dense output (calc_state), with the blowback
// integrator's conventions: hard breakpoints at the shot, the departure and bullet exit;
// switching surfaces located on the dense output with TOMS 748 and the integration restarted
// there; samples from the dense output; a 3-point Gauss-Legendre energy ledger. The state is
// always the ten components [q5, q5'] scaled by kScale5; the coordinates a mode holds fixed
// have zero rate and are set from the mode's constraints (complete()).
// The stepper works on the scaled state as an Eigen vector, as the blowback integrator's does
// (sim/simulator.cc): odeint's vector-space algebra then runs its stage sums in SIMD packets, the
// same operations per component as its array algebra over a std::array. Its internal vectors
// start at zero (odeint copies default-constructed steppers; a default Eigen vector is
// uninitialised).
template <>
struct boost::numeric::odeint::state_wrapper<Eigen::Matrix<double, 10, 1>> {
  using state_wrapper_type = state_wrapper<Eigen::Matrix<double, 10, 1>>;
  Eigen::Matrix<double, 10, 1> m_v = Eigen::Matrix<double, 10, 1>::Zero();
};

namespace recoil::sim {
namespace locked_breech {
namespace {

namespace odeint = boost::numeric::odeint;
using model::Flags5;
using model::Mode;
using model::Vec4;
using model::Vec5;
using Z = Eigen::Matrix<double, 10, 1>;
using Dopri = odeint::runge_kutta_dopri5<Z, double, Z, double, odeint::vector_space_algebra>;
using Controlled = odeint::controlled_runge_kutta<Dopri>;

// Characteristic magnitudes of [phi, x_r, y_r, s, s_b] and their rates (docs/model.md).
constexpr std::array<double, 10> kScale5{0.1, 0.01, 0.01, 0.03, 0.005, 10.0, 1.0, 1.0, 10.0, 5.0};
constexpr std::array<double, 10> kInvScale5{1 / kScale5[0], 1 / kScale5[1], 1 / kScale5[2], 1 / kScale5[3],
                                            1 / kScale5[4], 1 / kScale5[5], 1 / kScale5[6], 1 / kScale5[7],
                                            1 / kScale5[8], 1 / kScale5[9]};

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

Vec5 q_of(const State5& x) { return Eigen::Map<const Vec5>(x.data()); }
Vec5 qd_of(const State5& x) { return Eigen::Map<const Vec5>(x.data() + 5); }
State to_state(const State5& x) { return {x[0], x[1], x[2], x[3], x[5], x[6], x[7], x[8]}; }

enum class Action { Shot = 0, Depart = 1, BulletExit = 2, LoadKink = 3, LoadOff = 4, End = 5 };
struct Breakpoint {
  double t;
  Action action;
  int shot;
};

// Switching surfaces, in the order of docs/model.md's event table (the order at one instant).
// Each is armed in some modes and fires when its function rises through 0.
enum class Ev {
  FrontExit,
  FrontEnter,
  BackstopOn,
  BackstopOff,
  MaxTravel,
  BarrelUnlock,
  Separation,
  SeparationStop,
  StopOn,
  StopOff,
  Catch,
  CatchStop,
  Pickup,
  Relock,
  Battery,
  Count
};

struct Disc {
  Mode mode = Mode::Battery;
  Flags5 fl{{false, false}, false, false};
  bool load_active = false;
  double t_shot = 0.0;
  int shot = -1;
  bool counter = false;  // past max_slide_travel in this shot
  // Where the shot's barrel is, for the effects' phase (model::EffectContext): locked from the shot
  // to the lugs' disengaging, unlocking from there to the barrel stop (or the backstop).
  enum class BarrelPhase { None, Locked, Unlocking } barrel_phase = BarrelPhase::None;
  bool sep_armed = false;  // separation armed (recoil, coupled, lugs disengaged)
  double s_p = 0.0;        // where the barrel is parked
};

struct Step {
  double t0, t1;
  Z z0, dz0, z1, dz1;
  // The dense output as a polynomial (sim/dense_output.h) in SI units: x(th) = x0 + th (c[0] + th
  // (c[1] + ... + th c[4])), th = (t - t0) / (t1 - t0); poly is false when the stages were not
  // captured (then odeint's calc_state is used).
  bool poly = false;
  State5 x0{}, x1{};
  std::array<State5, 5> c{};
};

// Appends the grid samples i * dt_out, i = first, first + 1, ... while <= limit, of a step with
// its dense-output polynomial, no breech load and no coupling force (mode battery, unlocked or
// parked), and returns the next index. The arithmetic is interp()'s and complete()'s operation for
// operation, so the samples are the same to the bit as those push_sample() makes; in packets of
// four (GCC vector extensions) over the state permuted to the sample's order [phi, x_r, y_r, s,
// phi', x_r', y_r', s', s_b, s_b'] (AVX has no fused multiply-add, so nothing is contracted). Each
// sample is made in its place in the vector. The grid is most of a shot's samples (the pistol
// back in battery), and sample by sample it cost more than the integration.
using V4 = double __attribute__((vector_size(32)));
using I4 = long long __attribute__((vector_size(32)));
constexpr std::array<int, 10> kSamplePerm{0, 1, 2, 3, 5, 6, 7, 8, 4, 9};
// A State5 permuted to the sample's order, in three packets (the last two lanes unused).
struct Packed5 {
  V4 v[3];
};
Packed5 pack(const State5& x) {
  double w[12] = {};
  for (int i = 0; i < 10; ++i) w[i] = x[kSamplePerm[i]];
  Packed5 r;
  std::memcpy(r.v, w, sizeof r.v);
  return r;
}
struct GridSample5 {  // converts to the Sample at tg straight into emplace_back's storage
  double tg;
  bool free;
  V4 x0, x1;  // the sample's state, phi .. s'
  operator Sample() const {
    Sample r;
    r.t = tg;
    r.free = free;
    r.load = {};
    std::memcpy(r.x.data(), &x0, sizeof x0);
    std::memcpy(r.x.data() + 4, &x1, sizeof x1);
    return r;
  }
};
// An AVX clone and a default one, picked at load time by an ifunc resolver, as for the blowback
// integrator's grid (sim/simulator.cc, which defines the same macro; none under ThreadSanitizer,
// whose runtime is not set up when the resolver would run).
#ifndef RECOIL_AVX_CLONES
#if defined(__SANITIZE_THREAD__)
#define RECOIL_AVX_CLONES
#else
#define RECOIL_AVX_CLONES __attribute__((target_clones("avx", "default")))
#endif
#endif
// flatten inlines the packed helpers into each clone (GCC; clang, which clang-tidy runs, refuses it
// beside target_clones).
#if defined(__clang__)
#define RECOIL_FLATTEN
#else
#define RECOIL_FLATTEN __attribute__((flatten))
#endif
RECOIL_AVX_CLONES RECOIL_FLATTEN size_t append_grid5(std::vector<Sample>& out, std::vector<BarrelSample>& barrel,
                                                     const Step& s, Mode mode, double s_p, size_t first, double dt_out,
                                                     double limit, double t_stop) {
  Packed5 c[5];
  for (int j = 0; j < 5; ++j) c[j] = pack(s.c[j]);
  const Packed5 x0 = pack(s.x0), x_first = x0, x_last = pack(s.x1);
  // complete() on the bits of the packets, (v & keep) | fill: s, s', s_b, s_b' = +0 in battery,
  // s_b = s_p and s_b' = +0 parked. Lane by lane (a store of a lane, then a load of the packet)
  // it stalled store forwarding at every sample.
  I4 keep[3] = {{-1, -1, -1, -1}, {-1, -1, -1, -1}, {-1, -1, -1, -1}}, fill[3] = {};
  if (mode == Mode::Battery) {
    keep[0][3] = keep[1][3] = keep[2][0] = keep[2][1] = 0;
  } else if (mode == Mode::Parked) {
    keep[2][0] = keep[2][1] = 0;
    fill[2][0] = std::bit_cast<long long>(s_p);
  }
  const double t0 = s.t0, t1 = s.t1, h = s.t1 - s.t0;
  const bool free = mode != Mode::Battery;
  size_t i = first;
  for (;; ++i) {
    const double tg = static_cast<double>(i) * dt_out;
    if (tg > limit) break;
    const double te = std::min(tg, t_stop);
    V4 v[3];
    if (te <= t0 || te >= t1) {
#pragma GCC unroll 3
      for (int k = 0; k < 3; ++k) v[k] = te <= t0 ? x_first.v[k] : x_last.v[k];
    } else {
      const double th = (te - t0) / h;
      const V4 tv = {th, th, th, th};
#pragma GCC unroll 3
      for (int k = 0; k < 3; ++k) {
        V4 u = c[3].v[k] + tv * c[4].v[k];
        u = c[2].v[k] + tv * u;
        u = c[1].v[k] + tv * u;
        u = c[0].v[k] + tv * u;
        v[k] = x0.v[k] + tv * u;
      }
    }
#pragma GCC unroll 3
    for (int k = 0; k < 3; ++k) v[k] = reinterpret_cast<V4>((reinterpret_cast<I4>(v[k]) & keep[k]) | fill[k]);
    out.emplace_back(GridSample5{tg, free, v[0], v[1]});
    barrel.push_back({v[2][0], v[2][1], 0.0, mode});
  }
  return i;
}

class ShortRecoil {
 public:
  ShortRecoil(const model::Model& m, const Options& o)
      : p_(m.params),
        m_(m),
        o_(o),
        stepper_(Controlled::error_checker_type(p_.atol, p_.rtol), Controlled::step_adjuster_type(o.dt_max)) {}
  Result run();
  RunFailure failure(const std::string& what) {
    close_shot();
    sort_events();
    res_.stats.rtol = p_.rtol;
    res_.stats.atol = p_.atol;
    return RunFailure(what, std::move(res_), t_, to_state(current()));
  }

 private:
  // --- physics
  model::BreechLoad load_at(double t) const {
    if (!d_.load_active) return {};
    return model::breech_load(p_, t - d_.t_shot, true);
  }
  State5 complete(State5 x) const {
    switch (d_.mode) {
      case Mode::Battery:
        x[3] = x[4] = x[8] = x[9] = 0.0;
        break;
      case Mode::Coupled:
        x[4] = x[3];
        x[9] = x[8];
        break;
      case Mode::Parked:
        x[4] = d_.s_p;
        x[9] = 0.0;
        break;
      case Mode::Unlocked:
        break;
    }
    return x;
  }
  static State5 unscale(const Z& z) {
    State5 x;
    for (int i = 0; i < 10; ++i) x[i] = z[i] * kScale5[i];
    return x;
  }
  static Z scale(const State5& x) {
    Z z;
    for (int i = 0; i < 10; ++i) z[i] = x[i] / kScale5[i];
    return z;
  }
  State5 current() const { return complete(unscale(z_)); }
  // What the effects see (model/effects.h): the slide moves in every mode but battery; the phase
  // flags switch at the integrator's events, where it restarts.
  model::EffectContext context(double t) const {
    model::EffectContext c;
    c.t = t;
    c.tau = d_.shot >= 0 ? t - d_.t_shot : -1.0;
    c.shot = d_.shot;
    c.slide_free = d_.mode != Mode::Battery;
    c.regions = d_.fl.slide;
    c.counter_recoil = d_.counter;
    c.barrel_locked = d_.barrel_phase == Disc::BarrelPhase::Locked;
    c.barrel_unlocking = d_.barrel_phase == Disc::BarrelPhase::Unlocking;
    return c;
  }
  // The effects' generalized force on [phi, x_r, y_r, s] at x (zero without effects).
  Vec4 extra(const State5& x, double t) const {
    if (m_.effects.empty()) return Vec4::Zero();
    return m_.extra_force(Vec4(x[0], x[1], x[2], x[3]), Vec4(x[5], x[6], x[7], x[8]), context(t));
  }
  Vec5 accel(const State5& x, double t) const {
    ++rhs_count_;
    return model::accel5(p_, d_.mode, q_of(x), qd_of(x), load_at(t), d_.fl, extra(x, t));
  }
  void rhs(const Z& z, Z& dz, double t) const {
    const State5 x = complete(unscale(z));
    const Vec5 a = accel(x, t);
    const int n = model::dof(d_.mode);
    for (int i = 0; i < 5; ++i) {
      const bool on = i < n;
      dz[i] = on ? x[5 + i] * kInvScale5[i] : 0.0;  // multiplies, not ten divisions per RHS
      dz[5 + i] = on ? a[i] * kInvScale5[5 + i] : 0.0;
    }
  }
  // The polynomial of an accepted step from the stages k1, k3 .. k7 the RHS captured.
  void prepare(Step& s) const {
    s.poly = n_stage_ == 6;
    if (!s.poly) return;
    s.x0 = unscale(s.z0);
    s.x1 = unscale(s.z1);
    const std::array<const Z*, 6> k{&s.dz0, &stage_[1], &stage_[2], &stage_[3], &stage_[4], &s.dz1};
    const double h = s.t1 - s.t0;
    // Component by component innermost (the same sums in the same order per component, so the
    // same coefficients): over the stages innermost it ran as a scalar loop of loads through k.
    for (int j = 0; j < 5; ++j) {
      Z sum = Z::Zero();
      for (int n = 0; n < 6; ++n) {
        const double w = kDense[n][j];
        const Z& kn = *k[n];
        for (int i = 0; i < 10; ++i) sum[i] += w * kn[i];
      }
      for (int i = 0; i < 10; ++i) s.c[j][i] = h * kScale5[i] * sum[i];
    }
  }
  State5 interp(const Step& s, double t) const {
    if (t <= s.t0) return complete(unscale(s.z0));
    if (t >= s.t1) return complete(unscale(s.z1));
    if (s.poly) {
      const double th = (t - s.t0) / (s.t1 - s.t0);
      State5 x;
      for (int i = 0; i < 10; ++i)
        x[i] = s.x0[i] + th * (s.c[0][i] + th * (s.c[1][i] + th * (s.c[2][i] + th * (s.c[3][i] + th * s.c[4][i]))));
      return complete(x);
    }
    Z z;
    stepper_.stepper().calc_state(t, z, s.z0, s.dz0, s.t0, s.z1, s.dz1, s.t1);
    return complete(unscale(z));
  }
  double lambda(const State5& x, double t) const {
    if (d_.mode != Mode::Coupled) return 0.0;
    return model::coupling_force(p_, q_of(x), qd_of(x), load_at(t), d_.fl, extra(x, t));
  }
  Flags5 unlocked_flags(const State5& x) const {
    Flags5 f = d_.fl;
    set_barrel_flags(f, x[4], x[9]);
    return f;
  }
  double separation_g(const State5& x, double t) const {
    return model::separation_rate(p_, q_of(x), qd_of(x), load_at(t), unlocked_flags(x), extra(x, t));
  }
  // The cam ramp's and the stop's switches from the barrel's position, a coordinate on a surface
  // counting on the side its velocity points to.
  void set_barrel_flags(Flags5& f, double sb, double dsb) const {
    const auto& b = p_.barrel;
    f.ramp = (sb > b.d_free && sb < b.d_stop) || (sb == b.d_free && dsb > 0) || (sb == b.d_stop && dsb < 0);
    f.stop = sb > b.d_stop || (sb == b.d_stop && dsb > 0);
    if (!(b.d_stop > b.d_free)) f.ramp = false;
  }
  bool armed(Ev e) const;
  double value(Ev e, const State5& x, double t) const;

  // --- the loop
  void apply(const Breakpoint& b);
  void integrate_to(double tb);
  void restart() { rhs(z_, dz_, t_); }
  // The state at an event inside a step from a step of the method that ends there (not the dense
  // output, whose error is an order larger): the invariants (momentum) then keep the step's accuracy.
  State5 step_to(const Step& s, double t) {
    if (t <= s.t0) return interp(s, s.t0);
    Z z1, dz1;
    stepper_.stepper().do_step([this](const Z& z, Z& dz, double tt) { rhs(z, dz, tt); }, s.z0, s.dz0, s.t0, z1, dz1,
                               t - s.t0);
    return complete(unscale(z1));
  }
  struct Crossing {
    Ev ev;
    double t;
  };
  std::optional<Crossing> find_event(const Step& s) const;
  void fire(Ev e, double t, State5 x);
  void fire_map(Ev e, double t, State5& x);
  void settle(double t);
  void impact(Mode to, State5& x, double& loss);
  void process(const Step& s, double t_stop);
  void ledger_quadrature(const Step& s, double t_stop);
  void sample(const Step& s, double t_stop);
  void push_sample(double t, const State5& x, double te);
  void track(double t, const State5& x);
  void add_event(model::EventType type, double t, const State5& x) {
    res_.events.push_back({type, t, d_.shot, to_state(x)});
  }
  void push_ledger(double t, const State5& x);
  void close_shot();
  void sort_events() {
    std::stable_sort(res_.events.begin(), res_.events.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
  }
  ShotStats& shot() { return res_.shots.back(); }
  BarrelStats& barrel() { return *res_.shots.back().barrel; }
  class StepSegment;

  const model::Params& p_;
  const model::Model& m_;  // its effects
  Options o_;
  mutable Controlled stepper_;
  mutable long rhs_count_ = 0;
  std::array<Z, 6> stage_{};  // the stage derivatives of the latest try_step (k2 .. k7)
  int n_stage_ = 0;
  Disc d_;
  double t_ = 0.0, t_end_ = 0.0, dt_next_ = 1e-7, e0_ = 0.0;
  Z z_ = Z::Zero(), dz_ = Z::Zero();
  long attempts_ = 0;
  size_t grid_i_ = 0;
  int closed_shot_ = -1;
  Ledger ledger_;
  Result res_;
};

class ShortRecoil::StepSegment final : public Segment {
 public:
  StepSegment(const ShortRecoil& in, const Step& s, double t_stop) : in_(in), s_(s) {
    t0 = s.t0;
    t1 = t_stop;
    last = t_stop >= in.t_end_;
  }
  State state(double t) const override { return to_state(in_.interp(s_, t)); }
  std::array<double, 4> accel(const State& x, double t) const override {
    const State5 x5 = in_.interp(s_, t);
    const long count = in_.rhs_count_;
    const Vec5 a = in_.accel(x5, t);
    in_.rhs_count_ = count;
    (void)x;
    return {a[0], a[1], a[2], a[3]};
  }

 private:
  const ShortRecoil& in_;
  const Step& s_;
};

bool ShortRecoil::armed(Ev e) const {
  const Mode m = d_.mode;
  const bool moving = m != Mode::Battery;
  const auto& f = d_.fl;
  switch (e) {
    case Ev::FrontExit:
      return moving && f.slide.front;
    case Ev::FrontEnter:
      return moving && !f.slide.front && p_.e_2 > 0.0;
    case Ev::BackstopOn:
      return moving && !f.slide.backstop;
    case Ev::BackstopOff:
      return moving && f.slide.backstop;
    case Ev::MaxTravel:
      return moving && !d_.counter;
    case Ev::BarrelUnlock:
      return m == Mode::Coupled && !f.ramp && !f.stop && p_.barrel.d_free > 0.0;
    case Ev::Separation:
    case Ev::SeparationStop:
      return m == Mode::Coupled && d_.sep_armed;
    case Ev::StopOn:
      return (m == Mode::Unlocked || (m == Mode::Coupled && !d_.sep_armed)) && !f.stop && p_.barrel.d_free > 0.0;
    case Ev::StopOff:
      return m == Mode::Coupled && f.stop;
    case Ev::Catch:
      return m == Mode::Unlocked && !f.stop;
    case Ev::CatchStop:
      return m == Mode::Unlocked && f.stop;
    case Ev::Pickup:
      return m == Mode::Unlocked || (m == Mode::Parked && d_.counter);
    case Ev::Relock:
      return m == Mode::Coupled && f.ramp && d_.counter;
    case Ev::Battery:
      return m == Mode::Coupled && d_.counter;
    case Ev::Count:
      break;
  }
  return false;
}

// The switching function of an event: it fires where this rises through 0.
double ShortRecoil::value(Ev e, const State5& x, double t) const {
  const double s = x[3], sb = x[4], ds = x[8], dsb = x[9];
  const double s_c = p_.s_max - p_.e_1, e2 = p_.e_2;
  const auto& b = p_.barrel;
  switch (e) {
    case Ev::FrontExit:
      return s - e2;
    case Ev::FrontEnter:
      return e2 - s;
    case Ev::BackstopOn:
      return s - s_c;
    case Ev::BackstopOff:
      return s_c - s;
    case Ev::MaxTravel:
      return -ds;
    case Ev::BarrelUnlock:
      return sb - b.d_free;
    case Ev::Separation:
      return separation_g(x, t);
    case Ev::SeparationStop:
    case Ev::StopOn:
      return sb - b.d_stop;
    case Ev::StopOff:
    case Ev::CatchStop:
      return b.d_stop - sb;
    case Ev::Catch:
      return -dsb;
    case Ev::Pickup:
      return sb - s;
    case Ev::Relock:
      return b.d_free - sb;
    case Ev::Battery:
      return -s;
    case Ev::Count:
      break;
  }
  return -1.0;
}

std::optional<ShortRecoil::Crossing> ShortRecoil::find_event(const Step& s) const {
  const State5 x0 = interp(s, s.t0), x1 = interp(s, s.t1);
  std::optional<Crossing> best;
  for (int i = 0; i < static_cast<int>(Ev::Count); ++i) {
    const Ev e = static_cast<Ev>(i);
    if (!armed(e)) continue;
    const double v0 = value(e, x0, s.t0), v1 = value(e, x1, s.t1);
    if (!(v0 < 0.0 && v1 >= 0.0)) continue;
    auto g = [&](double t) { return value(e, interp(s, t), t); };
    double t = s.t1;
    if (v1 > 0.0) {
      std::uintmax_t iters = 100;
      const auto r = boost::math::tools::toms748_solve(g, s.t0, s.t1, v0, v1,
                                                       boost::math::tools::eps_tolerance<double>(52), iters);
      t = r.second;  // the side where the crossing has happened
    }
    if (!best || t < best->t) best = Crossing{e, t};
  }
  // g jumps up where the barrel meets its stop (the stop's damper acts at contact): a root of g
  // there is the separation at the stop, which puts s_b onto d_stop. Taken as a separation short
  // of the stop, the state a rounding error before it would go on into the stop at once, and
  // the velocities there could read as a pickup.
  if (best && best->ev == Ev::Separation && value(Ev::SeparationStop, interp(s, best->t), best->t) >= 0.0)
    best->ev = Ev::SeparationStop;
  return best;
}

void ShortRecoil::impact(Mode to, State5& x, double& loss) {
  const Vec5 q = q_of(x), qd = qd_of(x);
  const double before = model::kinetic_energy5(p_, q, qd);
  const Vec5 v = model::impact5(p_, to, q, qd);
  for (int i = 0; i < 5; ++i) x[5 + i] = v[i];
  loss += before - model::kinetic_energy5(p_, q, v);
}

// Applies event e at t to the state x (positions continuous; the crossing coordinate snapped onto
// its surface), then the instantaneous consequences (settle).
void ShortRecoil::fire(Ev e, double t, State5 x) {
  const auto& b = p_.barrel;
  using ET = model::EventType;
  auto snap_s = [&](double v) {
    x[3] = v;
    if (d_.mode == Mode::Coupled) x[4] = v;
  };
  switch (e) {
    case Ev::FrontExit:
      snap_s(p_.e_2);
      d_.fl.slide.front = false;
      break;
    case Ev::FrontEnter:
      snap_s(p_.e_2);
      d_.fl.slide.front = true;
      add_event(ET::front_zone, t, x);
      break;
    case Ev::BackstopOn:
      snap_s(p_.s_max - p_.e_1);
      d_.fl.slide.backstop = true;
      d_.barrel_phase = Disc::BarrelPhase::None;
      if (!shot().t_backstop) {
        shot().t_backstop = t;
        shot().v_backstop = x[8];
      }
      add_event(ET::backstop_contact, t, x);
      break;
    case Ev::BackstopOff:
      snap_s(p_.s_max - p_.e_1);
      d_.fl.slide.backstop = false;
      if (!shot().t_release) shot().t_release = t;
      add_event(ET::backstop_release, t, x);
      break;
    case Ev::MaxTravel:
      x[8] = 0.0;
      if (d_.mode == Mode::Coupled) x[9] = 0.0;
      d_.counter = true;
      d_.sep_armed = false;
      if (x[3] > shot().s_max.value) shot().s_max = {x[3], t};
      add_event(ET::max_slide_travel, t, x);
      break;
    case Ev::BarrelUnlock:
      x[3] = x[4] = b.d_free;
      d_.fl.ramp = true;
      if (!d_.counter) d_.sep_armed = true;
      if (!barrel().t_unlock) {
        barrel().t_unlock = t;
        barrel().v_unlock = x[8];
      }
      if (d_.barrel_phase == Disc::BarrelPhase::Locked) d_.barrel_phase = Disc::BarrelPhase::Unlocking;
      add_event(ET::barrel_unlock, t, x);
      break;
    case Ev::StopOff:
      x[3] = x[4] = b.d_stop;
      d_.fl.stop = false;
      d_.fl.ramp = true;
      break;
    case Ev::Relock:
      x[3] = x[4] = b.d_free;
      d_.fl.ramp = false;
      if (!barrel().t_relock) barrel().t_relock = t;
      add_event(ET::relock, t, x);
      break;
    default:
      fire_map(e, t, x);
      break;
  }
  z_ = scale(x);
  push_ledger(t, x);
  track(t, x);
  settle(t);
}

// The events that change the mode (and their impact maps).
void ShortRecoil::fire_map(Ev e, double t, State5& x) {
  const auto& b = p_.barrel;
  using ET = model::EventType;
  auto stop_reached = [&] {
    if (!barrel().t_stop) {
      barrel().t_stop = t;
      barrel().v_stop = x[9];
    }
    d_.barrel_phase = Disc::BarrelPhase::None;
    add_event(ET::barrel_stop, t, x);
  };
  switch (e) {
    case Ev::Separation:
    case Ev::SeparationStop:
      if (e == Ev::SeparationStop) x[3] = x[4] = b.d_stop;
      d_.mode = Mode::Unlocked;
      d_.sep_armed = false;
      set_barrel_flags(d_.fl, x[4], x[9]);
      if (e == Ev::SeparationStop) d_.fl.stop = true, d_.fl.ramp = false;
      if (!barrel().t_separation) {
        barrel().t_separation = t;
        barrel().s_b_separation = x[4];
      }
      add_event(ET::separation, t, x);
      if (e == Ev::SeparationStop) stop_reached();
      break;
    case Ev::StopOn:
      x[4] = b.d_stop;
      if (d_.mode == Mode::Coupled) x[3] = b.d_stop;
      d_.fl.stop = true;
      d_.fl.ramp = false;
      stop_reached();
      break;
    case Ev::Catch:
    case Ev::CatchStop:
      if (e == Ev::CatchStop) x[4] = b.d_stop;
      d_.mode = Mode::Parked;
      d_.s_p = x[4];
      d_.fl.ramp = d_.fl.stop = false;
      impact(Mode::Parked, x, ledger_.loss_barrel);
      if (!barrel().t_catch) barrel().t_catch = t;
      add_event(ET::barrel_catch, t, x);
      break;
    case Ev::Pickup: {
      if (d_.mode == Mode::Unlocked)
        x[4] = x[3];
      else
        x[3] = x[4] = d_.s_p;
      d_.mode = Mode::Coupled;
      impact(Mode::Coupled, x, ledger_.loss_barrel);
      set_barrel_flags(d_.fl, x[4], x[9]);
      if (d_.counter) {
        if (!barrel().t_pickup) barrel().t_pickup = t;
        add_event(ET::pickup, t, x);
      } else {
        add_event(ET::catch_up, t, x);
        if (x[8] > 0.0) {
          d_.sep_armed = true;
        } else {
          d_.counter = true;
          add_event(ET::max_slide_travel, t, x);
        }
      }
      break;
    }
    case Ev::Battery:
      x[3] = x[4] = 0.0;
      d_.mode = Mode::Battery;
      impact(Mode::Battery, x, ledger_.loss_lock);
      d_.fl = Flags5{{false, false}, false, false};
      d_.sep_armed = false;
      if (!shot().t_battery) shot().t_battery = t;
      add_event(ET::battery, t, x);
      break;
    default:
      break;
  }
}

// What happens at an instant once the state there is known (docs/model.md): a separation with
// g >= 0 at a segment start, a pickup whose gap is closed and closing, a battery at s = 0.
// Each fire() settles again, so a chain (catch, pickup, battery) runs to its end at that instant.
void ShortRecoil::settle(double t) {
  const State5 x = current();
  const Mode m = d_.mode;
  if (m == Mode::Coupled && d_.sep_armed && separation_g(x, t) >= 0.0)
    fire(Ev::Separation, t, x);
  else if (m == Mode::Unlocked && x[3] - x[4] <= 0.0 && x[8] - x[9] < 0.0)
    fire(Ev::Pickup, t, x);
  else if (m == Mode::Parked && d_.counter && x[3] - d_.s_p <= 0.0 && x[8] < 0.0)
    fire(Ev::Pickup, t, x);
  else if (m == Mode::Coupled && d_.counter && x[3] <= 0.0 && x[8] < 0.0)
    fire(Ev::Battery, t, x);
}

// The delay of the departure from battery after the shot: the root of P_s - chi Q = F_0 (chi = 1
// with a locked travel, when the forward stop holds the group; 0 in the blowback limit, when only
// the slide leaves). Negative when the group never leaves.
double departure_delay(const model::Params& p) {
  const double chi = p.barrel.d_free > 0.0 ? 1.0 : 0.0;
  model::Params q = p;
  if (p.breech_model == model::BreechModel::Table) {
    for (size_t i = 0; i < q.table.P_s.size(); ++i) q.table.P_s[i] -= chi * q.table.Q[i];
  } else {
    if (1.0 - chi * p.kappa_Q <= 0.0) return -1.0;
    q.F_0 = p.F_0 / (1.0 - chi * p.kappa_Q);
  }
  return model::unlock_delay(q);
}

Result ShortRecoil::run() {
  const auto wall0 = std::chrono::steady_clock::now();
  if (p_.breech_model == model::BreechModel::Ballistics)
    throw SimulationError("pistol.action = \"short_recoil\" takes breech.model = \"pulse\" or \"table\"");
  const double interval = p_.interval;
  t_end_ = o_.t_end >= 0.0 ? o_.t_end : p_.shots * interval;
  if (p_.shots > 1 && model::breech_end(p_) >= interval)
    throw SimulationError("breech load lasts " + fmt("%g", model::breech_end(p_)) +
                          " s, longer than the shot interval " + fmt("%g", interval) + " s");
  std::vector<Breakpoint> bps;
  const double tau_d = departure_delay(p_);
  for (int k = 0; k < p_.shots; ++k) {
    const double tk = k * interval;
    bps.push_back({tk, Action::Shot, k});
    if (tau_d >= 0.0) bps.push_back({tk + tau_d, Action::Depart, k});
    bps.push_back({tk + p_.t_e, Action::BulletExit, k});
    for (double tau : model::breech_breakpoints(p_)) bps.push_back({tk + tau, Action::LoadKink, k});
    bps.push_back({tk + model::breech_end(p_), Action::LoadOff, k});
  }
  bps.push_back({t_end_, Action::End, -1});
  std::stable_sort(bps.begin(), bps.end(), [](const Breakpoint& a, const Breakpoint& b) {
    return a.t < b.t || (a.t == b.t && a.action < b.action);
  });
  State5 x0{};
  if (o_.initial) {
    const State& i = *o_.initial;
    x0 = {i[0], i[1], i[2], i[3], 0.0, i[4], i[5], i[6], i[7], 0.0};
  } else {
    const Vec5 q0 = model::equilibrium5(p_);
    for (int i = 0; i < 5; ++i) x0[i] = q0[i];
  }
  z_ = scale(complete(x0));
  x0 = current();
  res_.initial = to_state(x0);
  dt_next_ = o_.dt_first;
  e0_ = model::kinetic_energy5(p_, q_of(x0), qd_of(x0)) + model::potential_energy5(p_, q_of(x0));
  push_ledger(0.0, x0);
  if (o_.at) {
    res_.samples.reserve(o_.at->size());
    res_.barrel.reserve(o_.at->size());
    for (; grid_i_ < o_.at->size() && (*o_.at)[grid_i_] <= 0.0; ++grid_i_) push_sample((*o_.at)[grid_i_], x0, 0.0);
  } else if (o_.dt_out > 0.0) {
    res_.samples.reserve(static_cast<size_t>(t_end_ / o_.dt_out) + 2);
    res_.barrel.reserve(res_.samples.capacity());
    push_sample(0.0, x0, 0.0);
    grid_i_ = 1;
  }
  for (const auto& b : bps) {
    if (b.t > t_end_) break;
    integrate_to(b.t);
    apply(b);
    if (b.action == Action::End) break;
  }
  close_shot();
  sort_events();
  res_.stats.rhs_evaluations = rhs_count_;
  res_.stats.rtol = p_.rtol;
  res_.stats.atol = p_.atol;
  res_.stats.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return std::move(res_);
}

void ShortRecoil::apply(const Breakpoint& b) {
  State5 x = current();
  switch (b.action) {
    case Action::Shot: {
      if (d_.mode != Mode::Battery)
        throw SimulationError("out of battery at shot " + std::to_string(b.shot + 1) + " of " +
                              std::to_string(p_.shots) + ", t = " + fmt("%.6g", b.t) +
                              " s: the slide is still at s = " + fmt("%.3g", x[3] * 1e3) +
                              " mm (raise the spring rate or the shot interval)");
      close_shot();
      d_.shot = b.shot;
      d_.t_shot = b.t;
      d_.load_active = true;
      d_.counter = false;
      d_.sep_armed = false;
      d_.barrel_phase = Disc::BarrelPhase::Locked;
      ShotStats st;
      st.index = b.shot;
      st.t_shot = b.t;
      st.before = to_state(x);
      st.phi_max = {x[0], b.t};
      st.x_r_max = {x[1], b.t};
      st.s_max = {x[3], b.t};
      st.barrel = BarrelStats{};
      res_.shots.push_back(st);
      track(b.t, x);
      add_event(model::EventType::shot, b.t, x);
      dt_next_ = o_.dt_first;
      break;
    }
    case Action::Depart:
      if (d_.mode != Mode::Battery) break;
      d_.mode = p_.barrel.d_free > 0.0 ? Mode::Coupled : Mode::Parked;
      d_.s_p = 0.0;
      d_.fl = Flags5{{false, p_.e_2 > 0.0}, false, false};
      shot().t_unlock = b.t;
      add_event(model::EventType::unlock, b.t, x);
      dt_next_ = o_.dt_first;
      break;
    case Action::BulletExit:
      shot().t_exit = b.t;
      shot().at_exit = to_state(x);
      add_event(model::EventType::bullet_exit, b.t, x);
      break;
    case Action::LoadOff:
      d_.load_active = false;
      break;
    case Action::LoadKink:
    case Action::End:
      break;
  }
  // The load switches here: a coupled pair with separation armed tests g again.
  if (b.action != Action::End && d_.mode != Mode::Battery) settle(b.t);
}

void ShortRecoil::integrate_to(double tb) {
  if (tb <= t_) return;
  restart();
  double dt = std::min(dt_next_, o_.dt_max);
  while (t_ < tb) {
    Z z1, dz1;
    double t1 = 0.0;
    // The stage derivatives of the try (k2 .. k7) give the step's dense-output polynomial
    // (prepare()): a sixth of calc_state's work per sample, event and quadrature node.
    n_stage_ = 0;
    const auto f = [this](const Z& z, Z& dz, double t) {
      rhs(z, dz, t);
      if (n_stage_ < 6) stage_[n_stage_] = dz;
      ++n_stage_;
    };
    if (!attempt_step(stepper_, f, t_, z_, dz_, tb, dt, z1, dz1, t1, attempts_, o_.max_steps, res_.stats)) continue;
    Step s{t_, t1, z_, dz_, z1, dz1};
    prepare(s);
    const auto c = find_event(s);
    const double t_stop = c ? c->t : s.t1;
    process(s, t_stop);
    if (c) {
      const State5 xc = step_to(s, c->t);
      t_ = c->t;
      fire(c->ev, c->t, xc);
      restart();
      dt = std::min(dt, std::max(o_.dt_first, 0.5 * (c->t - s.t0)));
      continue;
    }
    z_ = z1;
    dz_ = dz1;
    t_ = s.t1;
  }
  dt_next_ = dt;
}

void ShortRecoil::process(const Step& s, double t_stop) {
  sample(s, t_stop);
  if (o_.observer) o_.observer->segment(StepSegment(*this, s, t_stop));
  if (o_.ledger) ledger_quadrature(s, t_stop);
  const State5 x_stop = interp(s, t_stop);
  if (o_.ledger) push_ledger(t_stop, x_stop);
  if (res_.shots.empty()) return;
  auto& st = shot();
  track(t_stop, x_stop);
  // Exact extrema of phi and x_r: where their rates change sign from + to -.
  const State5 x0 = interp(s, s.t0);
  auto extremum = [&](int pos, int rate, Extreme& e) {
    double t = t_stop, v = x_stop[pos];
    if (x0[rate] > 0.0 && x_stop[rate] <= 0.0) {
      auto g = [&](double tt) { return interp(s, tt)[rate]; };
      std::uintmax_t iters = 80;
      const auto r = boost::math::tools::toms748_solve(g, s.t0, t_stop, x0[rate], x_stop[rate],
                                                       boost::math::tools::eps_tolerance<double>(48), iters);
      t = r.second;
      v = interp(s, t)[pos];
    }
    if (v > e.value) e = {v, t};
  };
  extremum(0, 5, st.phi_max);
  extremum(1, 6, st.x_r_max);
  if (x_stop[3] > st.s_max.value) st.s_max = {x_stop[3], t_stop};
}

// 3-point Gauss-Legendre quadrature of the power flows over [t0, t_stop].
void ShortRecoil::ledger_quadrature(const Step& s, double t_stop) {
  const double h = t_stop - s.t0;
  if (!(h > 0.0)) return;
  static constexpr double kNode[3] = {0.5 - 0.3872983346207417, 0.5, 0.5 + 0.3872983346207417};
  static constexpr double kWeight[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};
  for (int i = 0; i < 3; ++i) {
    const double t = s.t0 + kNode[i] * h;
    const State5 x = interp(s, t);
    const auto w = model::power5(p_, q_of(x), qd_of(x), load_at(t), d_.fl);
    const double k = kWeight[i] * h;
    ledger_.work_breech += k * w.base.breech;
    ledger_.work_bore += k * w.base.bore;
    ledger_.diss_hand_x += k * w.base.hand_x;
    ledger_.diss_hand_y += k * w.base.hand_y;
    ledger_.diss_hand_phi += k * w.base.hand_phi;
    ledger_.diss_backstop += k * w.base.backstop;
    ledger_.diss_front += k * w.base.front;
    ledger_.diss_cam += k * w.cam;
    ledger_.diss_stop += k * w.stop;
    if (!m_.effects.empty()) ledger_.work_extra += k * extra(x, t).dot(Vec4(x[5], x[6], x[7], x[8]));
    track(t, x);
  }
}

// A sample at t of the state x, which the dense output gives at te (te < t past the run's end).
void ShortRecoil::push_sample(double t, const State5& x, double te) {
  res_.samples.push_back({t, to_state(x), d_.mode != Mode::Battery, load_at(te)});
  res_.barrel.push_back({x[4], x[9], lambda(x, te), d_.mode});
  if (o_.accelerations) {
    const long count = rhs_count_;
    const Vec5 a = accel(x, te);
    rhs_count_ = count;
    res_.accelerations.push_back({a[0], a[1], a[2], a[3]});
  }
}

void ShortRecoil::sample(const Step& s, double t_stop) {
  if (o_.at) {
    const double limit = std::min(t_end_, t_stop);
    for (; grid_i_ < o_.at->size() && (*o_.at)[grid_i_] <= limit; ++grid_i_) {
      const double t = (*o_.at)[grid_i_];
      push_sample(t, interp(s, t), t);
    }
    return;
  }
  if (!(o_.dt_out > 0.0)) return;
  const double limit = std::min(t_end_, t_stop) + 1e-12 * o_.dt_out;
  if (s.poly && !d_.load_active && !o_.accelerations && d_.mode != Mode::Coupled) {
    grid_i_ = append_grid5(res_.samples, res_.barrel, s, d_.mode, d_.s_p, grid_i_, o_.dt_out, limit, t_stop);
    return;
  }
  for (;; ++grid_i_) {
    const double tg = static_cast<double>(grid_i_) * o_.dt_out;
    if (tg > limit) break;
    const double te = std::min(tg, t_stop);
    push_sample(tg, interp(s, te), te);
  }
}

void ShortRecoil::track(double t, const State5& x) {
  if (res_.shots.empty()) return;
  auto& st = shot();
  const auto h =
      model::hand_loads(p_, Eigen::Vector4d(x[0], x[1], x[2], x[3]), Eigen::Vector4d(x[5], x[6], x[7], x[8]));
  auto upd = [t](Extreme& e, double v) {
    if (std::abs(v) > std::abs(e.value)) e = {v, t};
  };
  upd(st.F_h_max, h.F_h);
  upd(st.F_v_max, h.F_v);
  upd(st.M_h_max, h.M_h);
  if (d_.mode == Mode::Coupled) {
    const double l = lambda(x, t);
    st.barrel->lambda_min = std::min(st.barrel->lambda_min, l);
    st.barrel->lambda_max = std::max(st.barrel->lambda_max, l);
  }
}

void ShortRecoil::push_ledger(double t, const State5& x) {
  const auto e = model::energies5(p_, q_of(x), qd_of(x));
  ledger_.kinetic = e.T;
  ledger_.potential = e.V;
  const double work = ledger_.work_breech + ledger_.work_bore + ledger_.work_extra;
  const double residual = ledger_.kinetic + ledger_.potential - e0_ - (work - ledger_.dissipated());
  if (!o_.ledger_points && res_.ledger.size() >= 2)
    res_.ledger.back() = {t, ledger_, residual};
  else
    res_.ledger.push_back({t, ledger_, residual});
}

void ShortRecoil::close_shot() {
  if (res_.shots.empty()) return;
  auto& st = shot();
  if (closed_shot_ == st.index) return;
  closed_shot_ = st.index;
  State x{};
  x[0] = st.phi_max.value;
  res_.events.push_back({model::EventType::peak_climb, st.phi_max.t, st.index, x});
}

}  // namespace
}  // namespace locked_breech

Result simulate_short_recoil(const model::Model& m, const Options& o) {
  // A lock-up that rebounds (return_bounce) is a map of the blowback's lock-up; the locked breech's
  // battery impact has no restitution yet.
  if (m.lock_restitution() > 0.0)
    throw SimulationError(
        "return_bounce (a lock-up restitution) is not available with pistol.action = \"short_recoil\"");
  locked_breech::ShortRecoil integrator(m, o);
  try {
    return integrator.run();
  } catch (const SimulationError& e) {
    throw integrator.failure(e.what());
  }
}

}  // namespace recoil::sim
