#include "sim/simulator.h"

#include <algorithm>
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

#include "common/error.h"
#include "model/breech.h"
#include "sim/dense_output.h"
#include "sim/short_recoil.h"
#include "sim/step_attempt.h"

// The stepper works on the scaled state as an Eigen vector: odeint's vector-space algebra then
// runs its stage sums as Eigen expressions in SIMD packets, the same operations per component as
// its array algebra over a std::array (results to the bit). Its internal vectors start at zero
// (odeint copies default-constructed steppers, and a default Eigen vector is uninitialised).
// The state vector is the mechanism's 8 components followed by the interior-ballistics state of
// the shot (Z, l, v, W_s; kGasScale), which stays 0 (and contributes nothing to the error norm)
// under the pulse and table breech models.
template <>
struct boost::numeric::odeint::state_wrapper<Eigen::Matrix<double, 12, 1>> {
  using state_wrapper_type = state_wrapper<Eigen::Matrix<double, 12, 1>>;
  Eigen::Matrix<double, 12, 1> m_v = Eigen::Matrix<double, 12, 1>::Zero();
};

namespace recoil::sim {
namespace {

namespace odeint = boost::numeric::odeint;
using VecZ = Eigen::Matrix<double, 12, 1>;  // the scaled state: 8 mechanical + 4 interior-ballistics components
using Dopri = odeint::runge_kutta_dopri5<VecZ, double, VecZ, double, odeint::vector_space_algebra>;
// Characteristic magnitudes of the interior-ballistics state Z, l, v, W_s (-, m, m/s, J).
constexpr std::array<double, 4> kGasScale{1.0, 0.1, 300.0, 10.0};
using Arr4 = Eigen::Array<double, 4, 1>;
using Controlled = odeint::controlled_runge_kutta<Dopri>;
using model::Vec3;
using model::Vec4;

Vec4 q_of(const State& x) { return {x[0], x[1], x[2], x[3]}; }
Vec4 qd_of(const State& x) { return {x[4], x[5], x[6], x[7]}; }

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// Discrete part of the state: which equations hold between two events.
struct Discrete {
  bool free = false;  // slide unlocked (4 DOF)
  model::Regions regions{false, true};
  bool load_active = false;  // P_s and Q act (from the shot to the end of the breech load)
  double t_shot = 0.0;
  int shot = -1;
  bool battery_armed = false;   // slide has passed its maximum travel: s -> 0 locks it
  bool counter_recoil = false;  // same, for effects
  // breech.model = "ballistics": the gas of the current shot, in the bore (integrated) or after
  // bullet exit (Bravin's blowdown from t_exit).
  enum class Gas { Off, Bore, After } gas = Gas::Off;
  bool burning = false;  // Z < 1
  double t_exit = 0.0;
  model::AfterEffect after{};
};

// Hard breakpoints of the firing cycle, in the order they act at one instant.
enum class Action { Shot = 0, Unlock = 1, BulletExit = 2, LoadKink = 3, LoadOff = 4, End = 5 };
struct Breakpoint {
  double t;
  Action action;
  int shot;
};

// Switching surfaces located on the dense output.
// Burnout (Z = 1), the pressure peak (dp/dt from + to -), bullet exit (l = l_g) and the end of the
// after-effect are those of the interior ballistics (breech.model = "ballistics").
enum class Surface {
  Backstop = 0,
  Front = 1,
  Battery = 2,
  MaxTravel = 3,
  Burnout = 4,
  PeakPressure = 5,
  BulletExit = 6,
  AfterEnd = 7,
  Count = 8
};

// Eight doubles as one Eigen array: the dense-output arithmetic below runs in SIMD packets.
using Arr8 = Eigen::Array<double, 8, 1>;
Eigen::Map<const Arr8> carr(const State& x) { return Eigen::Map<const Arr8>(x.data()); }
Eigen::Map<Arr8> arr(State& x) { return Eigen::Map<Arr8>(x.data()); }
const Arr8 kScaleArr = carr(kScale);
constexpr State kInvScale{1 / kScale[0], 1 / kScale[1], 1 / kScale[2], 1 / kScale[3],
                          1 / kScale[4], 1 / kScale[5], 1 / kScale[6], 1 / kScale[7]};

// One accepted step, in scaled variables, with what its dense output needs.
struct Step {
  double t0, t1;
  VecZ z0, dz0, z1, dz1;
  // Dense output in SI variables: x(t) = x0 + th (c[0] + th (c[1] + ... + th c[4])),
  // th = (t - t0) / (t1 - t0); x0, x1 the end points. poly is false when the stage
  // derivatives of the step were not captured (then odeint's calc_state is used).
  bool poly = false;
  State x0{}, x1{};
  std::array<Arr8, 5> c{};
  // The same for the interior-ballistics state (SI), filled only while a shot's gas is integrated.
  bool gas = false;
  Arr4 g0 = Arr4::Zero(), g1 = Arr4::Zero();
  std::array<Arr4, 5> cg{};
};

// Appends the grid samples i * dt_out, i = first, first + 1, ... while <= limit, of a step with
// its dense-output polynomial and no breech load, and returns the next index. The arithmetic is
// that of Integrator::interp() operation for operation, so the samples are the same to the bit;
// in packets of four (GCC vector extensions), which the "avx" clone runs as one instruction and
// the baseline x86-64 clone as two (AVX has no fused multiply-add, so nothing is contracted).
// Each sample is made in its place in the vector (no temporary, no zero fill).
using V4 = double __attribute__((vector_size(32)));
struct GridStep {
  V4 x0[2], c[5][2];
  const State *first, *last;  // the step's end points
  double t0, t1, h;
  bool free;
};
struct GridSample {  // converts to the Sample at tg straight into emplace_back's storage
  const GridStep& g;
  double tg, te;
  operator Sample() const {
    Sample r;
    r.t = tg;
    r.free = g.free;
    r.load = {};
    if (te <= g.t0) {
      r.x = *g.first;
    } else if (te >= g.t1) {
      r.x = *g.last;
    } else {
      const double th = (te - g.t0) / g.h;
      const V4 tv = {th, th, th, th};
      for (int k = 0; k < 2; ++k) {
        V4 v = g.c[3][k] + tv * g.c[4][k];
        v = g.c[2][k] + tv * v;
        v = g.c[1][k] + tv * v;
        v = g.c[0][k] + tv * v;
        const V4 x = g.x0[k] + tv * v;
        std::memcpy(r.x.data() + 4 * k, &x, sizeof x);
      }
    }
    return r;
  }
};
// An AVX clone and a default one, picked at load time by an ifunc resolver. Under ThreadSanitizer
// the resolver would run instrumented before the sanitizer's runtime is set up (a crash at
// start-up), so that build has the default clone only.
#if defined(__SANITIZE_THREAD__)
#define RECOIL_AVX_CLONES
#else
#define RECOIL_AVX_CLONES __attribute__((target_clones("avx", "default")))
#endif
RECOIL_AVX_CLONES size_t append_grid(std::vector<Sample>& out, const Step& s, size_t first, double dt_out, double limit,
                                     double t_stop, bool free) {
  GridStep g;
  std::memcpy(g.x0, s.x0.data(), sizeof g.x0);
  for (int j = 0; j < 5; ++j) std::memcpy(g.c[j], s.c[j].data(), sizeof g.c[j]);
  g.first = &s.x0;
  g.last = &s.x1;
  g.t0 = s.t0;
  g.t1 = s.t1;
  g.h = s.t1 - s.t0;
  g.free = free;
  size_t i = first;
  for (;; ++i) {
    const double tg = static_cast<double>(i) * dt_out;
    if (tg > limit) break;
    out.emplace_back(GridSample{g, tg, std::min(tg, t_stop)});
  }
  return i;
}

// The dense-output coefficients of a step: c[j] = (h kScale) (sum_i kDense[i][j] k_i) over the
// stages k1, k3, k4, k5, k6, k7 (scaled derivatives), summed left to right, in packets of four as
// append_grid (the same operations lane by lane in either clone).
RECOIL_AVX_CLONES void dense_coefficients(const std::array<const double*, 6>& k, double h, std::array<Arr8, 5>& c) {
  V4 kv[6][2], hs[2];
  for (int i = 0; i < 6; ++i) std::memcpy(kv[i], k[i], sizeof kv[i]);
  const V4 hv = {h, h, h, h};
  std::memcpy(hs, kScale.data(), sizeof hs);
  for (int q = 0; q < 2; ++q) hs[q] = hv * hs[q];
#pragma GCC unroll 5
  for (int j = 0; j < 5; ++j)
#pragma GCC unroll 2
    for (int q = 0; q < 2; ++q) {
      V4 sum = kDense[0][j] * kv[0][q];
#pragma GCC unroll 6
      for (int i = 1; i < 6; ++i) sum = sum + kDense[i][j] * kv[i][q];
      const V4 r = hs[q] * sum;
      std::memcpy(c[j].data() + 4 * q, &r, sizeof r);
    }
}

class Integrator {
 public:
  Integrator(const model::Model& m, const Options& o)
      : m_(m),
        p_(m.params),
        gas_(model::gas_of(m.params.ballistics)),
        o_(o),
        stepper_(Controlled::error_checker_type(p_.atol, p_.rtol), Controlled::step_adjuster_type(o.dt_max)) {}

  Result run();
  /// What was computed before a failure, as a RunFailure.
  RunFailure failure(const std::string& what);

 private:
  // --- physics in SI variables
  // The breech load at t; under breech.model = "ballistics" from the shot's gas state g at slide
  // travel s (in the bore) or the after-effect (after exit).
  model::BreechLoad load_at(double t, const model::GasState& g = {}, double s = 0.0) const {
    if (!d_.load_active) return {};  // most of the cycle: no call
    if (d_.gas == Discrete::Gas::Bore) return model::bore_load(gas_, model::pressures(gas_, g, s));
    if (d_.gas == Discrete::Gas::After) return model::after_effect_load(gas_, d_.after, t - d_.t_exit);
    return model::breech_load(p_, t - d_.t_shot, true);
  }
  model::EffectContext context(double t) const {
    model::EffectContext c;
    c.t = t;
    c.tau = d_.shot >= 0 ? t - d_.t_shot : -1.0;
    c.shot = d_.shot;
    c.slide_free = d_.free;
    c.regions = d_.regions;
    c.counter_recoil = d_.counter_recoil;
    return c;
  }
  Vec4 extra_at(const Vec4& q, const Vec4& qd, double t) const {
    if (m_.effects.empty()) return Vec4::Zero();
    return m_.extra_force(q, qd, context(t));
  }
  // q'' at (q, q', t) under the current discrete state (s'' = 0 with the slide locked).
  Vec4 accel(const Vec4& q, const Vec4& qd, double t, const model::GasState& g = {}) const {
    ++rhs_count_;
    const auto load = load_at(t, g, q[3]);
    const Vec4 extra = extra_at(q, qd, t);
    if (d_.free) return model::accel_free(p_, q, qd, load, d_.regions, extra);
    const Vec3 a = model::accel_locked(p_, q, qd, load, extra);
    return {a[0], a[1], a[2], 0.0};
  }

  // q'' for an output (not counted as an RHS evaluation of the integration); g: the gas state
  // there (breech.model = "ballistics"; zero otherwise).
  Vec4 output_accel(const State& x, double t, const model::GasState& g = {}) const {
    const long count = rhs_count_;
    const Vec4 a = accel(q_of(x), qd_of(x), t, g);
    rhs_count_ = count;
    return a;
  }
  // q'' at a grid sample when asked for.
  void record_acceleration(const State& x, double t, const model::GasState& g = {}) {
    if (!o_.accelerations) return;
    const Vec4 a = output_accel(x, t, g);
    res_.accelerations.push_back({a[0], a[1], a[2], a[3]});
  }
  // One accepted step up to t_stop as the observer sees it.
  class StepSegment final : public Segment {
   public:
    StepSegment(const Integrator& in, const Step& s, double t_stop) : in_(in), s_(s) {
      t0 = s.t0;
      t1 = t_stop;
      last = t_stop >= in.t_end_;
    }
    State state(double t) const override { return in_.interp(s_, t); }
    std::array<double, 4> accel(const State& x, double t) const override {
      const Vec4 a = in_.output_accel(x, t, in_.interp_gas(s_, t));
      return {a[0], a[1], a[2], a[3]};
    }

   private:
    const Integrator& in_;
    const Step& s_;
  };

  // --- scaling (per-coordinate absolute tolerance)
  static VecZ scale(const State& x, const model::GasState& g = {}) {
    VecZ z;
    for (int i = 0; i < 8; ++i) z[i] = x[i] / kScale[i];
    const std::array<double, 4> gv{g.Z, g.l, g.v, g.W_s};
    for (int i = 0; i < 4; ++i) z[8 + i] = gv[i] / kGasScale[i];
    return z;
  }
  static model::GasState gas_of(const VecZ& z) {
    return {z[8] * kGasScale[0], z[9] * kGasScale[1], z[10] * kGasScale[2], z[11] * kGasScale[3]};
  }
  static State unscale(const VecZ& z) {
    State x;
    for (int i = 0; i < 8; ++i) x[i] = z[i] * kScale[i];
    return x;
  }
  // The derivative of the scaled state: (q', q'') / kScale, with s' = 0 while the slide is locked.
  void rhs_scaled(const VecZ& z, VecZ& dz, double t) const {
    const Vec4 q{z[0] * kScale[0], z[1] * kScale[1], z[2] * kScale[2], z[3] * kScale[3]};
    const Vec4 qd{z[4] * kScale[4], z[5] * kScale[5], z[6] * kScale[6], z[7] * kScale[7]};
    const model::GasState g = gas_of(z);
    const Vec4 a = accel(q, qd, t, g);
    for (int i = 0; i < 3; ++i) dz[i] = qd[i] * kInvScale[i];  // a multiply, not a division, per RHS
    dz[3] = (d_.free ? qd[3] : 0.0) * kInvScale[3];
    for (int i = 0; i < 4; ++i) dz[4 + i] = a[i] * kInvScale[4 + i];
    if (d_.gas != Discrete::Gas::Bore) {
      for (int i = 8; i < 12; ++i) dz[i] = 0.0;
      return;
    }
    // The gas of the shot: the chamber grows with s, the gas does the work of P_s on the slide.
    const auto d = model::derivative(gas_, g, model::pressures(gas_, g, q[3]), d_.burning, d_.free ? qd[3] : 0.0);
    dz[8] = d.Z / kGasScale[0];
    dz[9] = d.l / kGasScale[1];
    dz[10] = d.v / kGasScale[2];
    dz[11] = d.W_s / kGasScale[3];
  }
  // Fills the dense-output polynomial of an accepted step from the stage derivatives that
  // the RHS wrapper captured during its try_step (k2 .. k7, in odeint's order).
  void prepare(Step& s) const {
    s.x0 = unscale(s.z0);
    s.x1 = unscale(s.z1);
    s.poly = n_stage_ == 6;
    s.gas = d_.gas == Discrete::Gas::Bore;
    if (s.gas) {
      const auto g0 = gas_of(s.z0), g1 = gas_of(s.z1);
      s.g0 = Arr4{g0.Z, g0.l, g0.v, g0.W_s};
      s.g1 = Arr4{g1.Z, g1.l, g1.v, g1.W_s};
    }
    if (!s.poly) return;
    const std::array<const double*, 6> k{s.dz0.data(),     stage_[1].data(), stage_[2].data(),
                                         stage_[3].data(), stage_[4].data(), s.dz1.data()};
    dense_coefficients(k, s.t1 - s.t0, s.c);
    if (s.gas) gas_coefficients(k, s.t1 - s.t0, s.cg);
  }
  // The interior-ballistics part of the dense output, as dense_coefficients for the mechanism.
  static void gas_coefficients(const std::array<const double*, 6>& k, double h, std::array<Arr4, 5>& c) {
    const Arr4 hs = h * Eigen::Map<const Arr4>(kGasScale.data());
    for (int j = 0; j < 5; ++j) {
      Arr4 sum = kDense[0][j] * Eigen::Map<const Arr4>(k[0] + 8);
      for (int i = 1; i < 6; ++i) sum += kDense[i][j] * Eigen::Map<const Arr4>(k[i] + 8);
      c[j] = hs * sum;
    }
  }
  // The gas state at t in the step (zero while no gas is integrated).
  model::GasState interp_gas(const Step& s, double t) const {
    if (!s.gas) return gas_of(s.z1);
    Arr4 v;
    if (t <= s.t0) {
      v = s.g0;
    } else if (t >= s.t1) {
      v = s.g1;
    } else if (!s.poly) {
      VecZ z;
      stepper_.stepper().calc_state(t, z, s.z0, s.dz0, s.t0, s.z1, s.dz1, s.t1);
      return gas_of(z);
    } else {
      const double th = (t - s.t0) / (s.t1 - s.t0);
      v = s.g0 + th * (s.cg[0] + th * (s.cg[1] + th * (s.cg[2] + th * (s.cg[3] + th * s.cg[4]))));
    }
    return {v[0], v[1], v[2], v[3]};
  }
  State interp(const Step& s, double t) const {
    if (t <= s.t0) return s.x0;
    if (t >= s.t1) return s.x1;
    if (!s.poly) {
      VecZ z;
      stepper_.stepper().calc_state(t, z, s.z0, s.dz0, s.t0, s.z1, s.dz1, s.t1);
      return unscale(z);
    }
    const double th = (t - s.t0) / (s.t1 - s.t0);
    Arr8 v = s.c[3] + th * s.c[4];
    v = s.c[2] + th * v;
    v = s.c[1] + th * v;
    v = s.c[0] + th * v;
    State x;
    arr(x) = carr(s.x0) + th * v;
    return x;
  }
  // One component of the dense output (event location evaluates only the one it needs).
  double interp(const Step& s, double t, int i) const {
    if (t <= s.t0) return s.x0[i];
    if (t >= s.t1) return s.x1[i];
    if (!s.poly) return interp(s, t)[i];
    const double th = (t - s.t0) / (s.t1 - s.t0);
    return s.x0[i] + th * (s.c[0][i] + th * (s.c[1][i] + th * (s.c[2][i] + th * (s.c[3][i] + th * s.c[4][i]))));
  }

  // --- the loop
  void apply(const Breakpoint& b);
  void integrate_to(double tb);
  void restart() { rhs_scaled(z_, dz_, t_); }
  struct Crossing {
    Surface surface;
    double t;
  };
  std::optional<Crossing> find_switch(const Step& s) const;
  double locate(const Step& s, int component, double offset, double lo, double hi) const;
  void process(const Step& s, double t_stop);
  void sample_grid(const Step& s, double t_stop);
  void sample_at(const Step& s, double t_stop);
  void apply_switch(const Crossing& c, State x, model::GasState g);
  std::optional<Crossing> find_gas_event(const Step& s) const;
  void apply_gas_event(const Crossing& c, const State& x, model::GasState& g);
  template <class G>
  double locate_fn(G g, double lo, double hi) const;
  void add_event(model::EventType type, double t, const State& x) { res_.events.push_back({type, t, d_.shot, x}); }
  void track_loads(double t, const State& x);
  void close_shot();
  void push_ledger(double t, const State& x, const model::GasState& g = {});

  const model::Model& m_;
  const model::Params& p_;
  const model::Gas gas_;  // the load's constants (breech.model = "ballistics")
  model::ShotStart gas_start_{};
  Options o_;
  mutable Controlled stepper_;
  mutable long rhs_count_ = 0;
  // Stage derivatives of the latest try_step (k2 .. k7), for the dense output.
  std::array<VecZ, 6> stage_{};
  int n_stage_ = 0;

  Discrete d_;
  double t_ = 0.0;
  VecZ z_ = VecZ::Zero(), dz_ = VecZ::Zero();
  double dt_next_ = 1e-7;
  long attempts_ = 0;
  double t_end_ = 0.0;
  size_t grid_i_ = 0;
  std::array<double, static_cast<int>(Surface::Count)> last_switch_{-1, -1, -1, -1, -1, -1, -1, -1};
  int closed_shot_ = -1;
  Ledger ledger_;
  double e0_ = 0.0;
  Result res_;
};

Result Integrator::run() {
  const auto wall0 = std::chrono::steady_clock::now();
  const double interval = p_.interval;
  t_end_ = o_.t_end >= 0.0 ? o_.t_end : p_.shots * interval;
  const bool ballistics = p_.breech_model == model::BreechModel::Ballistics;
  if (ballistics) gas_start_ = model::shot_start(gas_);
  if (!ballistics && p_.shots > 1 && model::breech_end(p_) >= interval)
    throw SimulationError("breech load lasts " + fmt("%g", model::breech_end(p_)) +
                          " s, longer than the shot interval " + fmt("%g", interval) + " s");

  // Hard breakpoints of every shot.
  std::vector<Breakpoint> bps;
  const double tau_u = model::unlock_delay(p_);
  for (int k = 0; k < p_.shots; ++k) {
    const double tk = k * interval;
    bps.push_back({tk, Action::Shot, k});
    if (tau_u >= 0.0) bps.push_back({tk + tau_u, Action::Unlock, k});
    if (ballistics) continue;  // exit and the end of the load are events of the shot's gas
    bps.push_back({tk + p_.t_e, Action::BulletExit, k});
    for (double tau : model::breech_breakpoints(p_)) bps.push_back({tk + tau, Action::LoadKink, k});
    bps.push_back({tk + model::breech_end(p_), Action::LoadOff, k});
  }
  bps.push_back({t_end_, Action::End, -1});
  std::stable_sort(bps.begin(), bps.end(), [](const Breakpoint& a, const Breakpoint& b) {
    return a.t < b.t || (a.t == b.t && a.action < b.action);
  });

  // Initial state: static equilibrium in battery, at rest.
  State x0{};
  if (o_.initial) {
    x0 = *o_.initial;
  } else {
    const Vec4 q0 = model::equilibrium(p_);
    for (int i = 0; i < 4; ++i) x0[i] = q0[i];
  }
  res_.initial = x0;
  z_ = scale(x0);
  t_ = 0.0;
  dt_next_ = o_.dt_first;
  ledger_.kinetic = model::kinetic_energy(p_, q_of(x0), qd_of(x0));
  ledger_.potential = model::potential_energy(p_, q_of(x0));
  e0_ = ledger_.kinetic + ledger_.potential;
  push_ledger(0.0, x0);
  if (o_.at) {
    res_.samples.reserve(o_.at->size());
    for (; grid_i_ < o_.at->size() && (*o_.at)[grid_i_] <= 0.0; ++grid_i_) {
      res_.samples.push_back({(*o_.at)[grid_i_], x0, false, {}});
      record_acceleration(x0, 0.0);
    }
  } else if (o_.dt_out > 0.0) {
    res_.samples.reserve(static_cast<size_t>(t_end_ / o_.dt_out) + 2);
    res_.samples.push_back({0.0, x0, false, {}});
    record_acceleration(x0, 0.0);
    grid_i_ = 1;
  }

  for (const auto& b : bps) {
    if (b.t > t_end_) break;
    integrate_to(b.t);
    apply(b);
    if (b.action == Action::End) break;
  }
  close_shot();
  std::stable_sort(res_.events.begin(), res_.events.end(), [](const Event& a, const Event& b) { return a.t < b.t; });

  res_.stats.rhs_evaluations = rhs_count_;
  res_.stats.rtol = p_.rtol;
  res_.stats.atol = p_.atol;
  res_.stats.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return std::move(res_);
}

void Integrator::apply(const Breakpoint& b) {
  const State x = unscale(z_);
  switch (b.action) {
    case Action::Shot: {
      if (d_.free) {
        throw SimulationError("out of battery at shot " + std::to_string(b.shot + 1) + " of " +
                              std::to_string(p_.shots) + ", t = " + fmt("%.6g", b.t) +
                              " s: the slide is still at s = " + fmt("%.3g", x[3] * 1e3) +
                              " mm (raise the spring rate or the shot interval)");
      }
      close_shot();
      d_.shot = b.shot;
      d_.t_shot = b.t;
      d_.load_active = true;
      d_.battery_armed = false;
      d_.counter_recoil = false;
      if (p_.breech_model == model::BreechModel::Ballistics) {
        // A fresh charge: burnt at constant volume to p_0, the bullet at rest (docs/model.md).
        if (d_.gas == Discrete::Gas::Bore)
          throw SimulationError("shot " + std::to_string(b.shot + 1) + " at t = " + fmt("%.6g", b.t) +
                                " s: the previous bullet is still in the bore");
        d_.gas = Discrete::Gas::Bore;
        d_.burning = true;
        ledger_.work_slide = 0.0;
        z_ = scale(x, {gas_start_.Z_0, 0.0, 0.0, 0.0});
      }
      ShotStats st;
      if (d_.gas == Discrete::Gas::Bore) {
        st.gas = GasStats{};
        st.gas->peak = model::pressures(gas_, gas_of(z_), 0.0);  // p_0: the peak when p only falls
        st.gas->t_m = b.t;
      }
      st.index = b.shot;
      st.t_shot = b.t;
      st.before = x;
      st.phi_max = {x[0], b.t};
      st.x_r_max = {x[1], b.t};
      st.s_max = {x[3], b.t};
      res_.shots.push_back(st);
      track_loads(b.t, x);
      add_event(model::EventType::shot, b.t, x);
      dt_next_ = o_.dt_first;
      break;
    }
    case Action::Unlock:
      if (!d_.free) {
        d_.free = true;
        d_.regions = {false, p_.e_2 > 0.0};
        res_.shots.back().t_unlock = b.t;
        add_event(model::EventType::unlock, b.t, x);
        dt_next_ = o_.dt_first;
      }
      break;
    case Action::BulletExit:
      res_.shots.back().t_exit = b.t;
      res_.shots.back().at_exit = x;
      add_event(model::EventType::bullet_exit, b.t, x);
      break;
    case Action::LoadKink:
      break;
    case Action::LoadOff:
      d_.load_active = false;
      break;
    case Action::End:
      break;
  }
}

void Integrator::integrate_to(double tb) {
  if (tb <= t_) return;
  restart();
  double dt = std::min(dt_next_, o_.dt_max);
  while (t_ < tb) {
    VecZ z1, dz1;
    double t1 = 0.0;
    n_stage_ = 0;
    const auto rhs = [this](const VecZ& z, VecZ& dz, double t) {
      rhs_scaled(z, dz, t);
      if (n_stage_ < 6) stage_[n_stage_] = dz;
      ++n_stage_;
    };
    if (!attempt_step(stepper_, rhs, t_, z_, dz_, tb, dt, z1, dz1, t1, attempts_, o_.max_steps, res_.stats)) continue;
    Step s{t_, t1, z_, dz_, z1, dz1};
    prepare(s);
    auto c = find_switch(s);
    if (d_.gas != Discrete::Gas::Off)
      if (const auto gc = find_gas_event(s); gc && (!c || gc->t <= c->t)) c = gc;
    const double t_stop = c ? c->t : s.t1;
    process(s, t_stop);
    if (c) {
      apply_switch(*c, interp(s, c->t), interp_gas(s, c->t));
      t_ = c->t;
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

double Integrator::locate(const Step& s, int component, double offset, double lo, double hi) const {
  auto g = [&](double t) { return interp(s, t, component) - offset; };
  const double glo = g(lo), ghi = g(hi);
  if (glo == 0.0) return lo;
  if (ghi == 0.0 || (glo > 0) == (ghi > 0)) return hi;
  std::uintmax_t iters = 80;
  const auto r =
      boost::math::tools::toms748_solve(g, lo, hi, glo, ghi, boost::math::tools::eps_tolerance<double>(48), iters);
  // The side of the bracket where the crossing has happened.
  return r.second;
}

template <class G>
double Integrator::locate_fn(G g, double lo, double hi) const {
  const double glo = g(lo), ghi = g(hi);
  if (glo >= 0.0) return lo;
  if (ghi < 0.0) return hi;
  std::uintmax_t iters = 100;
  const auto r =
      boost::math::tools::toms748_solve(g, lo, hi, glo, ghi, boost::math::tools::eps_tolerance<double>(52), iters);
  return r.second;  // where the crossing has happened
}

// The shot's gas events in the step (breech.model = "ballistics"): bullet exit l = l_g, burnout
// Z = 1, a peak of p (dp/dt from + to -, dp/dt exact on the dense output), the end of the
// after-effect; the earliest, located on the dense output.
std::optional<Integrator::Crossing> Integrator::find_gas_event(const Step& s) const {
  std::optional<Crossing> best;
  auto consider = [&](Surface surf, double t) {
    if (t <= last_switch_[static_cast<int>(surf)]) return;
    if (!best || t < best->t) best = Crossing{surf, t};
  };
  if (d_.gas == Discrete::Gas::After) {
    const double t_off = d_.t_exit + model::kAfterEffectSpan * d_.after.b;
    if (t_off <= s.t1) consider(Surface::AfterEnd, std::max(t_off, s.t0));
    return best;
  }
  const double l_g = p_.ballistics.l_g;
  if (s.g1[1] >= l_g)
    consider(Surface::BulletExit, locate_fn([&](double t) { return interp_gas(s, t).l - l_g; }, s.t0, s.t1));
  if (d_.burning && s.g1[0] >= 1.0)
    consider(Surface::Burnout, locate_fn([&](double t) { return interp_gas(s, t).Z - 1.0; }, s.t0, s.t1));
  if (d_.burning) {
    const double t_hi = best ? best->t : s.t1;
    auto falling = [&](double t) {
      const State x = interp(s, t);
      const model::GasState g = interp_gas(s, t);
      const double ds = d_.free ? x[7] : 0.0;
      return -model::pressure_rate(gas_, g, model::pressures(gas_, g, x[3]), true, x[3], ds);
    };
    if (falling(s.t0) < 0.0 && falling(t_hi) >= 0.0) consider(Surface::PeakPressure, locate_fn(falling, s.t0, t_hi));
  }
  return best;
}

void Integrator::apply_gas_event(const Crossing& c, const State& x, model::GasState& g) {
  GasStats& st = *res_.shots.back().gas;
  const double ds = d_.free ? x[7] : 0.0;
  auto keep_peak = [&](const model::Pressures& p) {
    if (p.p <= st.peak.p) return;
    st.peak = p;
    st.t_m = c.t;
    st.l_m = g.l;
  };
  const auto p = model::pressures(gas_, g, x[3]);
  const bool rising = d_.burning && model::pressure_rate(gas_, g, p, true, x[3], ds) > 0.0;
  switch (c.surface) {
    case Surface::Burnout:
      g.Z = 1.0;
      d_.burning = false;
      st.t_burnout = c.t;
      if (rising) keep_peak(p);  // the peak at the kink
      add_event(model::EventType::burnout, c.t, x);
      break;
    case Surface::PeakPressure:
      keep_peak(p);
      add_event(model::EventType::peak_pressure, c.t, x);
      break;
    case Surface::BulletExit: {
      if (rising) keep_peak(p);
      st.v_e = g.v;
      st.psi_e = model::burnt(gas_, g);
      st.W_s_e = g.W_s;
      st.s_e = x[3];
      st.at_exit = p;
      st.after = model::after_effect(gas_, g.v, p.p_b);
      d_.after = st.after;
      d_.t_exit = c.t;
      d_.gas = Discrete::Gas::After;
      auto& shot = res_.shots.back();
      shot.t_exit = c.t;
      shot.at_exit = x;
      add_event(model::EventType::bullet_exit, c.t, x);
      break;
    }
    case Surface::AfterEnd:
      d_.gas = Discrete::Gas::Off;
      d_.load_active = false;
      break;
    default:
      break;
  }
}

std::optional<Integrator::Crossing> Integrator::find_switch(const Step& s) const {
  if (!d_.free) return std::nullopt;
  const double s0 = s.z0[3] * kScale[3], s1 = s.z1[3] * kScale[3];
  const double ds0 = s.z0[7] * kScale[7], ds1 = s.z1[7] * kScale[7];
  const double s_c = p_.s_max - p_.e_1;
  std::optional<Crossing> best;
  auto consider = [&](Surface surf, int comp, double offset) {
    double t = locate(s, comp, offset, s.t0, s.t1);
    if (t <= last_switch_[static_cast<int>(surf)]) return;
    if (!best || t < best->t) best = Crossing{surf, t};
  };
  // Backstop element: entered going up through s_c, left coming down through it.
  if (!d_.regions.backstop && s1 > s_c && s0 <= s_c) consider(Surface::Backstop, 3, s_c);
  if (d_.regions.backstop && s1 < s_c && s0 >= s_c) consider(Surface::Backstop, 3, s_c);
  // Front damper zone: left going up through e_2, entered coming down through it.
  if (d_.regions.front && s1 > p_.e_2 && s0 <= p_.e_2) consider(Surface::Front, 3, p_.e_2);
  if (!d_.regions.front && s1 < p_.e_2 && s0 >= p_.e_2) consider(Surface::Front, 3, p_.e_2);
  // Maximum slide travel: s' changes sign from + to -; arms the return to battery. Also when
  // the step ends below s = 0: a small rebound after a bounce can peak and fall back through
  // battery within one step, and must still lock there.
  if (!d_.counter_recoil && ds0 > 0.0 && ds1 <= 0.0) consider(Surface::MaxTravel, 7, 0.0);
  // Return to battery: s falls to 0 from above.
  if (d_.battery_armed && s1 <= 0.0 && s0 > 0.0) consider(Surface::Battery, 3, 0.0);
  return best;
}

void Integrator::process(const Step& s, double t_stop) {
  const bool have_shot = !res_.shots.empty();

  if (o_.at)
    sample_at(s, t_stop);
  else if (o_.dt_out > 0.0)
    sample_grid(s, t_stop);
  if (o_.observer) o_.observer->segment(StepSegment(*this, s, t_stop));

  // Energy ledger: 3-point Gauss-Legendre quadrature of the power flows over [t0, t_stop].
  const double h = o_.ledger ? t_stop - s.t0 : 0.0;
  static constexpr double kNode[3] = {0.5 - 0.3872983346207417, 0.5, 0.5 + 0.3872983346207417};
  static constexpr double kWeight[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};
  if (h > 0.0) {
    for (int i = 0; i < 3; ++i) {
      const double t = s.t0 + kNode[i] * h;
      const State x = interp(s, t);
      const Vec4 q = q_of(x), qd = qd_of(x);
      const auto w =
          model::power(p_, q, qd, load_at(t, interp_gas(s, t), x[3]), d_.regions, d_.free, extra_at(q, qd, t));
      const double k = kWeight[i] * h;
      ledger_.work_breech += k * w.breech;
      ledger_.work_bore += k * w.bore;
      ledger_.work_extra += k * w.extra;
      ledger_.diss_hand_x += k * w.hand_x;
      ledger_.diss_hand_y += k * w.hand_y;
      ledger_.diss_hand_phi += k * w.hand_phi;
      ledger_.diss_backstop += k * w.backstop;
      ledger_.diss_front += k * w.front;
      if (d_.gas == Discrete::Gas::Bore) {
        const auto f = load_at(t, interp_gas(s, t), x[3]);
        if (d_.free) ledger_.work_slide += k * f.P_s * x[7];
        res_.shots.back().gas->impulse += k * (f.P_s - f.Q);
      }
      if (have_shot) track_loads(t, x);
    }
  }
  const State x_stop = interp(s, t_stop);
  if (o_.ledger) push_ledger(t_stop, x_stop, interp_gas(s, t_stop));
  if (!have_shot) return;
  auto& shot = res_.shots.back();
  track_loads(t_stop, x_stop);

  // Exact extrema of phi and x_r: where their rates change sign from + to -.
  auto extremum = [&](int pos, int rate, Extreme& e) {
    const double r0 = s.x0[rate], r1 = x_stop[rate];
    double t = t_stop, v = x_stop[pos];
    if (r0 > 0.0 && r1 <= 0.0) {
      t = locate(s, rate, 0.0, s.t0, t_stop);
      v = interp(s, t, pos);
    }
    if (v > e.value) e = {v, t};
  };
  extremum(0, 4, shot.phi_max);
  extremum(1, 5, shot.x_r_max);
  if (x_stop[3] > shot.s_max.value) shot.s_max = {x_stop[3], t_stop};
}

// Grid samples from the dense output: the grid times i * dt_out up to t_stop (and t_end), each
// evaluated by the step's polynomial straight into the result (append_grid) when no breech load
// acts and no q'' is asked for, as in most of the cycle; else by interp() one at a time.
void Integrator::sample_grid(const Step& s, double t_stop) {
  const double dt_out = o_.dt_out;
  // min(t_end_ + eps, t_stop + eps), as rounding is monotonic.
  const double limit = std::min(t_end_, t_stop) + 1e-12 * dt_out;
  if (s.poly && !d_.load_active && !o_.accelerations) {
    grid_i_ = append_grid(res_.samples, s, grid_i_, dt_out, limit, t_stop, d_.free);
    return;
  }
  for (;; ++grid_i_) {
    const double tg = static_cast<double>(grid_i_) * dt_out;
    if (tg > limit) break;
    const double te = std::min(tg, t_stop);
    const model::GasState g = interp_gas(s, te);
    const State x = interp(s, te);
    res_.samples.push_back({tg, x, d_.free, load_at(te, g, x[3])});
    record_acceleration(x, te, g);
  }
}

// Samples at the times Options::at asks for, in (t0, min(t_stop, t_end)], from the dense output.
void Integrator::sample_at(const Step& s, double t_stop) {
  const std::vector<double>& at = *o_.at;
  const double limit = std::min(t_end_, t_stop);
  for (; grid_i_ < at.size() && at[grid_i_] <= limit; ++grid_i_) {
    const double t = at[grid_i_];
    const model::GasState g = interp_gas(s, t);
    const State x = interp(s, t);
    res_.samples.push_back({t, x, d_.free, load_at(t, g, x[3])});
    record_acceleration(x, t, g);
  }
}

void Integrator::track_loads(double t, const State& x) {
  if (res_.shots.empty()) return;
  auto& shot = res_.shots.back();
  const auto h = model::hand_loads(p_, q_of(x), qd_of(x));
  auto upd = [t](Extreme& e, double v) {
    if (std::abs(v) > std::abs(e.value)) e = {v, t};
  };
  upd(shot.F_h_max, h.F_h);
  upd(shot.F_v_max, h.F_v);
  upd(shot.M_h_max, h.M_h);
}

void Integrator::apply_switch(const Crossing& c, State x, model::GasState g) {
  last_switch_[static_cast<int>(c.surface)] = c.t;
  auto& shot = res_.shots.back();
  switch (c.surface) {
    case Surface::Burnout:
    case Surface::PeakPressure:
    case Surface::BulletExit:
    case Surface::AfterEnd:
      apply_gas_event(c, x, g);
      break;
    case Surface::Backstop:
      x[3] = p_.s_max - p_.e_1;  // on the surface exactly
      if (!d_.regions.backstop) {
        d_.regions.backstop = true;
        if (!shot.t_backstop) {
          shot.t_backstop = c.t;
          shot.v_backstop = x[7];
        }
        add_event(model::EventType::backstop_contact, c.t, x);
      } else {
        d_.regions.backstop = false;
        if (!shot.t_release) shot.t_release = c.t;
        add_event(model::EventType::backstop_release, c.t, x);
      }
      break;
    case Surface::Front:
      x[3] = p_.e_2;
      d_.regions.front = !d_.regions.front;
      if (d_.regions.front) add_event(model::EventType::front_zone, c.t, x);
      break;
    case Surface::MaxTravel:
      x[7] = 0.0;
      d_.counter_recoil = true;
      d_.battery_armed = true;
      if (x[3] > shot.s_max.value) shot.s_max = {x[3], c.t};
      add_event(model::EventType::max_slide_travel, c.t, x);
      break;
    case Surface::Battery: {
      x[3] = 0.0;
      const Vec4 q = q_of(x), qd = qd_of(x);
      const double t_before = model::kinetic_energy(p_, q, qd);
      const double e = m_.lock_restitution();
      Vec4 qd_after;
      if (e > 0.0 && std::abs(qd[3]) > 0.05) {
        // Bounce: the slide rebounds with -e s'; phi, x_r, y_r momenta conserved.
        const model::Mat4 A = model::mass_matrix(p_, q);
        const double ds_after = -e * qd[3];
        const Vec3 rhs = A.topRows<3>() * qd - A.block<3, 1>(0, 3) * ds_after;
        const Vec3 v3 = A.topLeftCorner<3, 3>().llt().solve(rhs);
        qd_after = {v3[0], v3[1], v3[2], ds_after};
        d_.battery_armed = false;
        d_.counter_recoil = false;
        add_event(model::EventType::bounce, c.t, x);
      } else {
        const Vec3 v3 = model::lock_velocities(p_, q, qd);
        qd_after = {v3[0], v3[1], v3[2], 0.0};
        d_.free = false;
        d_.regions = {false, false};
        d_.battery_armed = false;
        if (!shot.t_battery) shot.t_battery = c.t;
        add_event(model::EventType::battery, c.t, x);
      }
      for (int i = 0; i < 4; ++i) x[4 + i] = qd_after[i];
      ledger_.loss_lock += t_before - model::kinetic_energy(p_, q, qd_after);
      track_loads(c.t, x);
      break;
    }
    case Surface::Count:
      break;
  }
  z_ = scale(x, g);
  push_ledger(c.t, x, g);
}

void Integrator::close_shot() {
  if (res_.shots.empty()) return;
  auto& shot = res_.shots.back();
  if (closed_shot_ == shot.index) return;
  closed_shot_ = shot.index;
  State x{};
  x[0] = shot.phi_max.value;
  res_.events.push_back({model::EventType::peak_climb, shot.phi_max.t, shot.index, x});
}

void Integrator::push_ledger(double t, const State& x, const model::GasState& g) {
  if (d_.gas == Discrete::Gas::Bore) {
    const auto& in = p_.ballistics;
    const double psi = model::burnt(gas_, g);
    ledger_.gas_released = gas_.f_e * in.omega * psi / gas_.theta;
    ledger_.gas_internal = model::pressures(gas_, g, x[3]).p * model::free_volume(gas_, psi, g.l, x[3]) / gas_.theta;
    ledger_.gas_kinetic = 0.5 * gas_.phi * in.m * g.v * g.v;
    ledger_.gas_slide = g.W_s;
  }
  ledger_.kinetic = model::kinetic_energy(p_, q_of(x), qd_of(x));
  ledger_.potential = model::potential_energy(p_, q_of(x));
  const double work = ledger_.work_breech + ledger_.work_bore + ledger_.work_extra;
  const double residual = ledger_.kinetic + ledger_.potential - e0_ - (work - ledger_.dissipated());
  if (!o_.ledger_points && res_.ledger.size() >= 2)
    res_.ledger.back() = {t, ledger_, residual};
  else
    res_.ledger.push_back({t, ledger_, residual});
}

}  // namespace

RunFailure Integrator::failure(const std::string& what) {
  const State x = unscale(z_);
  close_shot();
  std::stable_sort(res_.events.begin(), res_.events.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
  res_.stats.rhs_evaluations = rhs_count_;
  res_.stats.rtol = p_.rtol;
  res_.stats.atol = p_.atol;
  return RunFailure(what, std::move(res_), t_, x);
}

Result simulate(const model::Model& m, const Options& o) {
  if (m.params.action == model::Action::ShortRecoil) return simulate_short_recoil(m, o);
  Integrator integrator(m, o);
  try {
    return integrator.run();
  } catch (const SimulationError& e) {
    throw integrator.failure(e.what());
  }
}

Result simulate(const model::Params& p, const Options& o) {
  model::Model m{p, {}};
  return simulate(m, o);
}

Derived derive(const model::Params& p, const State& x) {
  const Vec4 q = q_of(x), qd = qd_of(x);
  const auto r = model::slide_position(p, q);
  const auto h = model::hand_loads(p, q, qd);
  return {r[0], r[1], h.F_h, h.F_v, h.M_h};
}

}  // namespace recoil::sim
