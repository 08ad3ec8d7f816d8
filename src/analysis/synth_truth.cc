#include "analysis/synth_truth.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/error.h"
#include "common/text.h"
#include "model/breech.h"
#include "model/effect_library.h"

namespace recoil::analysis {
namespace {

using model::Vec4;
using units::Dim;
constexpr double kPi = std::numbers::pi;

// Smooth unit step in the velocity: 0 for v << -eps, 1 for v >> eps (algebraic, not tanh).
double rearward(double v, double eps) { return 0.5 * (1.0 + v / std::sqrt(v * v + eps * eps)); }

// Parameters looked up by name (all present: defaults filled in by make_truth_effect).
struct Values {
  std::map<std::string, double> v;
  double operator[](const std::string& k) const { return v.at(k); }
};

// --- library effects, truth forms ---------------------------------------------------------

class TruthRailFriction final : public model::Effect {
 public:
  explicit TruthRailFriction(const Values& v)
      : F_c_(v["F_f"]), r_st_(v["r_st"]), v_s_(v["v_s"]), b_v_(v["b_v"]), eps_(v["v_eps"]) {}
  std::string name() const override { return "truth:rail_friction"; }
  Vec4 force(const model::Params&, const Vec4&, const Vec4& qd, const model::EffectContext& c) const override {
    if (!c.slide_free) return Vec4::Zero();
    const double v = qd[3];
    const double level = F_c_ * (1.0 + (r_st_ - 1.0) * std::exp(-(v / v_s_) * (v / v_s_)));
    return {0, 0, 0, -level * v / std::sqrt(v * v + eps_ * eps_) - b_v_ * v};
  }

 private:
  double F_c_, r_st_, v_s_, b_v_, eps_;
};

class TruthSpringPreload final : public model::Effect {
 public:
  explicit TruthSpringPreload(const Values& v) : dF_0_(v["dF_0"]), beta_(v["beta"]) {}
  std::string name() const override { return "truth:spring_preload"; }
  Vec4 force(const model::Params&, const Vec4& q, const Vec4&, const model::EffectContext& c) const override {
    if (!c.slide_free) return Vec4::Zero();
    return {0, 0, 0, -dF_0_ * (1.0 + beta_ * q[3] / 0.03)};
  }

 private:
  double dF_0_, beta_;
};

class TruthHammerCocking final : public model::Effect {
 public:
  explicit TruthHammerCocking(const Values& v) : F_hc_(v["F_hc"]), s_hc_(v["s_hc"]) {}
  std::string name() const override { return "truth:hammer_cocking"; }
  Vec4 force(const model::Params&, const Vec4& q, const Vec4& qd, const model::EffectContext& c) const override {
    const double s = q[3];
    if (!c.slide_free || s <= 0.0 || s >= s_hc_) return Vec4::Zero();
    const double w = std::sin(kPi * s / s_hc_);
    return {0, 0, 0, -F_hc_ * w * w * rearward(qd[3], 0.02)};
  }

 private:
  double F_hc_, s_hc_;
};

class TruthFeedResistance final : public model::Effect {
 public:
  explicit TruthFeedResistance(const Values& v)
      : F_fd_(v["F_fd"]), s_a_(v["s_a"]), s_b_(v["s_b"]), taper_(v["taper"]), c_v_(v["c_v"]) {}
  std::string name() const override { return "truth:feed_resistance"; }
  Vec4 force(const model::Params&, const Vec4& q, const Vec4& qd, const model::EffectContext& c) const override {
    if (!c.slide_free || !c.counter_recoil) return Vec4::Zero();
    const double s = q[3];
    if (s <= s_a_ || s >= s_b_) return Vec4::Zero();
    // Tukey window: cosine tapers of length `taper` at both ends, flat between.
    double w = 1.0;
    if (s < s_a_ + taper_) w = 0.5 * (1.0 - std::cos(kPi * (s - s_a_) / taper_));
    if (s > s_b_ - taper_) w = std::min(w, 0.5 * (1.0 - std::cos(kPi * (s_b_ - s) / taper_)));
    const double speed = std::sqrt(qd[3] * qd[3] + 1e-4);
    return {0, 0, 0, F_fd_ * w * (1.0 + c_v_ * speed)};
  }

 private:
  double F_fd_, s_a_, s_b_, taper_, c_v_;
};

class TruthGasAftereffect final : public model::Effect {
 public:
  explicit TruthGasAftereffect(const Values& v) : P_r_(v["P_r"]), tau_g_(v["tau_g"]), n_(v["n"]) {}
  std::string name() const override { return "truth:gas_aftereffect"; }
  Vec4 force(const model::Params& p, const Vec4& q, const Vec4&, const model::EffectContext& c) const override {
    const double t_e = model::breech_end(p);
    const double u = c.tau - t_e;
    if (c.shot < 0 || !(u > 0.0)) return Vec4::Zero();
    // Same impulse P_r tau_g as the library's exponential, with a power-law tail and a
    // rational onset over ~4 us (continuous at t_e, where the integrator restarts).
    const double f = P_r_ * u / (u + 4e-6) * std::pow(1.0 + u / ((n_ - 1.0) * tau_g_), -n_);
    return f * Vec4(p.a - p.c, std::cos(q[0]), -std::sin(q[0]), 1.0);
  }

 private:
  double P_r_, tau_g_, n_;
};

class TruthHandHardening final : public model::Effect {
 public:
  explicit TruthHandHardening(const Values& v) : x_0_(v["x_0"]), phi_0_(v["phi_0"]), p_(v["p"]) {}
  std::string name() const override { return "truth:hand_hardening"; }
  Vec4 force(const model::Params& p, const Vec4& q, const Vec4&, const model::EffectContext&) const override {
    return {-p.k_hphi * std::pow(std::abs(q[0] / phi_0_), p_) * q[0],
            -p.k_hx * std::pow(std::abs(q[1] / x_0_), p_) * q[1], 0, 0};
  }

 private:
  double x_0_, phi_0_, p_;
};

class TruthReturnBounce final : public model::Effect {
 public:
  explicit TruthReturnBounce(const Values& v) : e_(v["e"]), b_buf_(v["b_buf"]), d_buf_(v["d_buf"]) {}
  std::string name() const override { return "truth:return_bounce"; }
  Vec4 force(const model::Params&, const Vec4& q, const Vec4& qd, const model::EffectContext& c) const override {
    const double s = q[3];
    if (!c.slide_free || !c.counter_recoil || s >= d_buf_) return Vec4::Zero();
    const double w = 0.5 * (1.0 + std::cos(kPi * std::max(s, 0.0) / d_buf_));
    return {0, 0, 0, -b_buf_ * qd[3] * w};
  }
  double lock_restitution() const override { return e_; }

 private:
  double e_, b_buf_, d_buf_;
};

class TruthMuscleReaction final : public model::Effect {
 public:
  explicit TruthMuscleReaction(const Values& v) : M_0_(v["M_0"]), t_lat_(v["t_lat"]), T_r_(v["T_r"]) {}
  std::string name() const override { return "truth:muscle_reaction"; }
  Vec4 force(const model::Params&, const Vec4&, const Vec4&, const model::EffectContext& c) const override {
    const double u = (c.tau - t_lat_) / T_r_;
    if (c.shot < 0 || !(u > 0.0)) return Vec4::Zero();
    const double r = u >= 1.0 ? 1.0 : u * u * (3.0 - 2.0 * u);
    return {-M_0_ * r, 0, 0, 0};
  }

 private:
  double M_0_, t_lat_, T_r_;
};

// --- outside the library ----------------------------------------------------------------

class BarrelWhip final : public model::Effect {
 public:
  explicit BarrelWhip(const Values& v) : A_(v["A"]), f_(v["f"]), T_d_(v["T_d"]) {}
  std::string name() const override { return "truth:barrel_whip"; }
  Vec4 force(const model::Params&, const Vec4&, const Vec4&, const model::EffectContext& c) const override {
    if (c.shot < 0 || !(c.tau > 0.0)) return Vec4::Zero();
    return {A_ * std::sin(2.0 * kPi * f_ * c.tau) * std::exp(-c.tau / T_d_), 0, 0, 0};
  }

 private:
  double A_, f_, T_d_;
};

class GripSlip final : public model::Effect {
 public:
  explicit GripSlip(const Values& v) : F_s_(v["F_s"]) {}
  std::string name() const override { return "truth:grip_slip"; }
  // The nominal damper force b_hx v is replaced by F_s tanh(b_hx v / F_s): the difference.
  Vec4 force(const model::Params& p, const Vec4&, const Vec4& qd, const model::EffectContext&) const override {
    const double f = p.b_hx * qd[1];
    return {0, f - F_s_ * std::tanh(f / F_s_), 0, 0};
  }

 private:
  double F_s_;
};

// --- the table ---------------------------------------------------------------------------

struct Entry {
  TruthSpec spec;
  std::function<TruthEffect(const Values&)> make;
};

template <class E>
std::function<TruthEffect(const Values&)> force_only() {
  return [](const Values& v) { return TruthEffect{std::make_shared<const E>(v), nullptr}; };
}

std::vector<Entry> make_entries() {
  std::vector<Entry> e;
  e.push_back({{"rail_friction",
                "Stribeck: -(F_f + (r_st - 1) F_f exp(-(v/v_s)^2)) v / sqrt(v^2 + v_eps^2) - b_v v",
                {{"F_f", Dim::Force, 5.0, 0.0, 500.0, "Coulomb friction level"},
                 {"r_st", Dim::None, 1.6, 1.0, 5.0, "static-to-Coulomb ratio"},
                 {"v_s", Dim::Velocity, 0.15, 1e-3, 10.0, "Stribeck speed"},
                 {"b_v", Dim::Damping, 0.5, 0.0, 100.0, "viscous friction"},
                 {"v_eps", Dim::Velocity, 0.005, 1e-4, 0.1, "regularisation speed"}}},
               force_only<TruthRailFriction>()});
  e.push_back({{"spring_preload",
                "-dF_0 (1 + beta s / 30 mm) while free",
                {{"dF_0", Dim::Force, 10.0, -100.0, 100.0, "extra preload"},
                 {"beta", Dim::None, 0.3, 0.05, 1.0, "rate change that goes with it (> 0: never the library form)"}}},
               force_only<TruthSpringPreload>()});
  e.push_back({{"hammer_cocking",
                "-F_hc sin^2(pi s / s_hc) on [0, s_hc], rearward stroke",
                {{"F_hc", Dim::Force, 30.0, 0.0, 1000.0, "peak hammer resistance"},
                 {"s_hc", Dim::Length, 0.012, 1e-3, 0.03, "cocking stroke"}}},
               force_only<TruthHammerCocking>()});
  e.push_back({{"feed_resistance",
                "+F_fd tukey(s; s_a, s_b, taper) (1 + c_v |v|) in counter-recoil",
                {{"F_fd", Dim::Force, 20.0, 0.0, 1000.0, "feed resistance level"},
                 {"s_a", Dim::Length, 0.004, 0.0, 0.03, "window start"},
                 {"s_b", Dim::Length, 0.022, 0.0, 0.03, "window end"},
                 {"taper", Dim::Length, 0.003, 1e-4, 0.015, "cosine taper length"},
                 {"c_v", Dim::None, 0.05, 0.0, 1.0, "speed dependence (s/m)"}}},
               force_only<TruthFeedResistance>()});
  e.push_back({{"gas_aftereffect",
                "P_r u / (u + 4 us) (1 + u / ((n - 1) tau_g))^-n, u = tau - t_e, along the bore",
                {{"P_r", Dim::Force, 300.0, 0.0, 20000.0, "residual force at bullet exit"},
                 {"tau_g", Dim::Time, 2e-4, 1e-6, 0.01, "decay time (impulse P_r tau_g)"},
                 {"n", Dim::None, 2.5, 1.2, 10.0, "power-law exponent"}}},
               force_only<TruthGasAftereffect>()});
  e.push_back({{"hand_hardening",
                "-k_hx |x_r / x_0|^p x_r, -k_hphi |phi / phi_0|^p phi",
                {{"x_0", Dim::Length, 0.02, 1e-4, 10.0, "horizontal hardening scale"},
                 {"phi_0", Dim::Angle, 0.2, 1e-3, 100.0, "angular hardening scale"},
                 {"p", Dim::None, 1.5, 0.5, 1.75, "exponent (< 2: never the library form)"}}},
               force_only<TruthHandHardening>()});
  e.push_back({{"return_bounce",
                "restitution e plus a viscous buffer -b_buf v (1 + cos(pi s / d_buf)) / 2",
                {{"e", Dim::None, 0.3, 0.0, 0.9, "restitution at lock-up"},
                 {"b_buf", Dim::Damping, 40.0, 1.0, 1000.0, "front buffer damping (> 0: never the library form)"},
                 {"d_buf", Dim::Length, 1.5e-3, 1e-4, 0.01, "front buffer length"}}},
               force_only<TruthReturnBounce>()});
  e.push_back({{"muscle_reaction",
                "-M_0 smoothstep((tau - t_lat) / T_r) on phi",
                {{"M_0", Dim::Torque, 0.5, 0.0, 50.0, "corrective torque"},
                 {"t_lat", Dim::Time, 0.055, 0.0, 0.25, "latency"},
                 {"T_r", Dim::Time, 0.03, 1e-3, 0.25, "ramp time"}}},
               force_only<TruthMuscleReaction>()});
  e.push_back({{"barrel_whip",
                "A sin(2 pi f tau) exp(-tau / T_d) on phi",
                {{"A", Dim::Torque, 2.0, 0.0, 50.0, "torque amplitude"},
                 {"f", Dim::Frequency, 250.0, 1.0, 20000.0, "frequency"},
                 {"T_d", Dim::Time, 0.01, 1e-5, 0.25, "decay time"}}},
               force_only<BarrelWhip>()});
  e.push_back({{"grip_slip",
                "hand damper b_hx v saturates to F_s tanh(b_hx v / F_s)",
                {{"F_s", Dim::Force, 300.0, 1.0, 1e5, "grip slip force"}}},
               force_only<GripSlip>()});
  e.push_back({{"sensor_drift",
                "camera drift d (1 - cos(2 pi t / T)) / 2 on phi, x_r, x_s",
                {{"d_x", Dim::Length, 1e-4, -0.01, 0.01, "drift of x_r and x_s"},
                 {"d_phi", Dim::Angle, 1e-3, -0.1, 0.1, "drift of phi"},
                 {"T", Dim::Time, 0.6, 1e-3, 100.0, "drift period"}}},
               [](const Values& v) {
                 const double d_x = v["d_x"], d_phi = v["d_phi"], T = v["T"];
                 TruthEffect t;
                 t.sensor = [d_x, d_phi, T](std::string_view ch, double time) {
                   const double shape = 0.5 * (1.0 - std::cos(2.0 * kPi * std::max(time, 0.0) / T));
                   if (ch == "phi") return d_phi * shape;
                   if (ch == "x_r" || ch == "x_s") return d_x * shape;
                   return 0.0;
                 };
                 return t;
               }});
  return e;
}

const std::vector<Entry>& entries() {
  static const std::vector<Entry> e = make_entries();
  return e;
}

std::vector<std::string> names() {
  std::vector<std::string> out;
  for (const auto& e : entries()) out.push_back(e.spec.name);
  return out;
}

const Entry& entry(std::string_view name) {
  for (const auto& e : entries())
    if (e.spec.name == name) return e;
  std::string all;
  for (const auto& n : names()) all += (all.empty() ? "" : ", ") + n;
  throw InputError("unknown effect '" + text::echo(name) + "'" + text::did_you_mean(name, names()) +
                   " (effects: " + all + ")");
}

}  // namespace

const std::vector<TruthSpec>& truth_specs() {
  static const std::vector<TruthSpec> specs = [] {
    std::vector<TruthSpec> out;
    for (const auto& e : entries()) out.push_back(e.spec);
    return out;
  }();
  return specs;
}

const TruthSpec& truth_spec(std::string_view name) { return entry(name).spec; }

bool TruthSpec::in_library() const { return model::find_effect_spec(name) != nullptr; }

TruthEffect make_truth_effect(const TruthSetting& s) {
  const Entry& e = entry(s.name);
  Values v;
  std::vector<std::string> known;
  for (const auto& p : e.spec.params) {
    v.v[p.name] = p.default_value;
    known.push_back(p.name);
  }
  for (const auto& given : s.params) {
    const std::string& k = given.first;  // not a structured binding: a lambda captures it (clang before 16 cannot)
    const double value = given.second;
    auto it = std::find_if(e.spec.params.begin(), e.spec.params.end(), [&](const auto& p) { return p.name == k; });
    if (it == e.spec.params.end()) {
      std::string all;
      for (const auto& n : known) all += (all.empty() ? "" : ", ") + n;
      throw InputError("effect " + s.name + ": unknown parameter '" + text::echo(k) + "'" +
                       text::did_you_mean(k, known) + " (parameters: " + all + ")");
    }
    if (!std::isfinite(value) || value < it->lower || value > it->upper)
      throw InputError("effect " + s.name + ": " + k + ": must be in [" + text::shortest(it->lower) + ", " +
                       text::shortest(it->upper) + "] " + std::string(units::si_symbol(it->dim)) + ", got " +
                       text::shortest(value));
    v.v[k] = value;
  }
  return e.make(v);
}

}  // namespace recoil::analysis
