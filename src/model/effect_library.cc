#include "model/effect_library.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/text.h"
#include "common/units.h"
#include "model/breech.h"

namespace recoil::model {
namespace {

using units::Dim;
namespace lc = library_constants;

// Generalized direction of a force along the bore acting like P_s (dynamics.h, b vector).
Vec4 bore_direction(const Params& p, const Vec4& q) { return {p.a - p.c, std::cos(q[0]), -std::sin(q[0]), 1.0}; }

// A force on the slide only (the slide-receiver pair is internal: it acts on s alone).
Vec4 on_slide(double f) { return {0.0, 0.0, 0.0, f}; }

// --- the forms ---------------------------------------------------------------------------

class RailFriction final : public Effect {
 public:
  explicit RailFriction(const std::vector<double>& v) : F_f_(v[0]) {}
  std::string name() const override { return "rail_friction"; }
  Vec4 force(const Params&, const Vec4&, const Vec4& qd, const EffectContext& c) const override {
    if (!c.slide_free) return Vec4::Zero();
    return on_slide(-F_f_ * std::tanh(qd[3] / lc::kRailVEps));
  }

 private:
  double F_f_;
};

class SpringPreload final : public Effect {
 public:
  explicit SpringPreload(const std::vector<double>& v) : dF_0_(v[0]) {}
  std::string name() const override { return "spring_preload"; }
  Vec4 force(const Params&, const Vec4&, const Vec4&, const EffectContext& c) const override {
    if (!c.slide_free) return Vec4::Zero();
    return on_slide(-dF_0_);
  }

 private:
  double dF_0_;
};

class HammerCocking final : public Effect {
 public:
  explicit HammerCocking(const std::vector<double>& v) : F_hc_(v[0]), s_hc_(v[1]) {}
  std::string name() const override { return "hammer_cocking"; }
  Vec4 force(const Params&, const Vec4& q, const Vec4& qd, const EffectContext& c) const override {
    if (!c.slide_free) return Vec4::Zero();
    const double window = logistic((s_hc_ - q[3]) / lc::kHammerEdge);
    const double rearward = 0.5 * (1.0 + std::tanh(qd[3] / lc::kHammerVEps));
    return on_slide(-F_hc_ * window * rearward);
  }

 private:
  double F_hc_, s_hc_;
};

class FeedResistance final : public Effect {
 public:
  explicit FeedResistance(const std::vector<double>& v) : F_fd_(v[0]) {}
  std::string name() const override { return "feed_resistance"; }
  Vec4 force(const Params&, const Vec4& q, const Vec4&, const EffectContext& c) const override {
    if (!c.slide_free || !c.counter_recoil) return Vec4::Zero();
    const double s = q[3];
    const double window = logistic((s - lc::kFeedStart) / lc::kFeedEdge) * logistic((lc::kFeedEnd - s) / lc::kFeedEdge);
    return on_slide(F_fd_ * window);
  }

 private:
  double F_fd_;
};

class GasAftereffect final : public Effect {
 public:
  explicit GasAftereffect(const std::vector<double>& v) : P_r_(v[0]), tau_g_(v[1]) {}
  std::string name() const override { return "gas_aftereffect"; }
  Vec4 force(const Params& p, const Vec4& q, const Vec4&, const EffectContext& c) const override {
    const double t_e = breech_end(p);
    const double u = c.tau - t_e;
    // Past 700 decay times exp(-u / tau_g) < 1e-304: the force is zero in double precision, and
    // computing it would take exp's underflow path on every later evaluation of the record.
    if (c.shot < 0 || !(u > 0.0) || u > 700.0 * tau_g_) return Vec4::Zero();
    // Onset over kGasRise: the force is continuous at t_e, so the first stage of the step
    // that restarts there (evaluated at tau = t_e exactly) sees the same force as the rest.
    return P_r_ * -std::expm1(-u / lc::kGasRise) * std::exp(-u / tau_g_) * bore_direction(p, q);
  }

 private:
  double P_r_, tau_g_;
};

class HandHardening final : public Effect {
 public:
  explicit HandHardening(const std::vector<double>& v) : x_0_(v[0]), phi_0_(v[1]) {}
  std::string name() const override { return "hand_hardening"; }
  Vec4 force(const Params& p, const Vec4& q, const Vec4&, const EffectContext&) const override {
    const double ux = q[1] / x_0_, uphi = q[0] / phi_0_;
    return {-p.k_hphi * uphi * uphi * q[0], -p.k_hx * ux * ux * q[1], 0.0, 0.0};
  }

 private:
  double x_0_, phi_0_;
};

class ReturnBounce final : public Effect {
 public:
  explicit ReturnBounce(const std::vector<double>& v) : e_(v[0]) {}
  std::string name() const override { return "return_bounce"; }
  Vec4 force(const Params&, const Vec4&, const Vec4&, const EffectContext&) const override { return Vec4::Zero(); }
  double lock_restitution() const override { return e_; }

 private:
  double e_;
};

class MuscleReaction final : public Effect {
 public:
  explicit MuscleReaction(const std::vector<double>& v) : M_0_(v[0]), t_lat_(v[1]), F_m_(v[2]) {}
  std::string name() const override { return "muscle_reaction"; }
  Vec4 force(const Params&, const Vec4&, const Vec4&, const EffectContext& c) const override {
    const double u = c.tau - t_lat_;
    if (c.shot < 0 || !(u > 0.0)) return Vec4::Zero();
    const double x = u / lc::kMuscleRamp;
    const double r = 1.0 - (1.0 + x) * std::exp(-x);
    return {-M_0_ * r, -F_m_ * r, 0.0, 0.0};
  }

 private:
  double M_0_, t_lat_, F_m_;
};

// --- the table ---------------------------------------------------------------------------

using Factory = std::shared_ptr<const Effect> (*)(const std::vector<double>&);

template <class E>
std::shared_ptr<const Effect> create(const std::vector<double>& v) {
  return std::make_shared<const E>(v);
}

struct Entry {
  EffectSpec spec;
  Factory factory;
};

// The phases with the slide free; locked_recoil and unlocking are a locked breech's (the slide
// moves with or past the barrel there).
const std::vector<Phase> kFreePhases{Phase::breech,   Phase::locked_recoil,  Phase::unlocking, Phase::free_recoil,
                                     Phase::backstop, Phase::counter_recoil, Phase::battery};
const std::vector<Phase> kAllPhases = [] {
  const auto every = all<Phase>();
  return std::vector<Phase>(every.begin(), every.end());
}();

std::vector<Entry> make_entries() {
  using enum Phase;
  using enum Coordinate;
  std::vector<Entry> e;
  e.push_back(
      {{"rail_friction",
        {{"F_f", Dim::Force, "Coulomb friction force between slide and receiver rails", 5.0, 0.1, 200.0, true}},
        "F_s = -F_f tanh(s' / v_eps), v_eps = 0.05 m/s, while the slide is free",
        {{s},
         kFreePhases,
         Stroke::Both,
         "slide velocity: opposes ds, constant magnitude above ~0.05 m/s",
         "dry friction on the slide rails, opposing the slide's motion in both strokes",
         "a slow hand-cycled stroke measured both ways (friction reverses with the stroke, a preload does not)"}},
       &create<RailFriction>});
  e.push_back(
      {{"spring_preload",
        {{"dF_0", Dim::Force, "extra recoil spring preload (negative: a weaker spring)", 10.0, -30.0, 60.0, false}},
        "F_s = -dF_0 while the slide is free (an extra preload; may be negative)",
        {{s},
         kFreePhases,
         Stroke::Both,
         "none: a constant force on the slide while it is free",
         "the recoil spring's preload differs from its nominal value: the spring force "
         "shifts everywhere",
         "a slow hand-cycled stroke measured both ways (friction reverses with the stroke, a preload does not)"}},
       &create<SpringPreload>});
  e.push_back({{"hammer_cocking",
                {{"F_hc", Dim::Force, "hammer spring resistance on the slide while it cocks the hammer", 30.0, 1.0,
                  400.0, true},
                 {"s_hc", Dim::Length, "slide travel over which the hammer is cocked", 0.012, 0.003, 0.025, true}},
                "F_s = -F_hc L((s_hc - s) / d) (1 + tanh(s' / v_eps)) / 2, d = 1 mm, v_eps = 0.05 m/s "
                "(L(u) = 1 / (1 + exp(-u)), the logistic function)",
                {{s},
                 {breech, locked_recoil, unlocking, free_recoil},
                 Stroke::Recoil,
                 "slide position (the first s_hc of the stroke), rearward stroke only",
                 "the slide rotates the hammer back against its spring during the first part of the "
                 "recoil stroke",
                 "a cycle with the hammer already cocked (single action)"}},
               &create<HammerCocking>});
  e.push_back({{"feed_resistance",
                {{"F_fd", Dim::Force, "resistance of stripping and chambering a cartridge", 20.0, 1.0, 300.0, true}},
                "F_s = +F_fd L((s - s_a) / d2) L((s_b - s) / d2) in counter-recoil only, s_a = 5 mm, s_b = 20 mm, "
                "d2 = 0.5 mm",
                {{s},
                 {counter_recoil},
                 Stroke::Counter,
                 "slide position (5-20 mm), counter-recoil only",
                 "the slide strips the next cartridge from the magazine on its forward stroke",
                 "firing with an empty magazine (no cartridge to strip and chamber)"}},
               &create<FeedResistance>});
  e.push_back({{"gas_aftereffect",
                {{"P_r", Dim::Force, "residual breech force at bullet exit", 300.0, 5.0, 5000.0, true},
                 {"tau_g", Dim::Time, "decay time of the residual gas force", 2e-4, 2e-5, 3e-3, true}},
                "Q_e = P_r (1 - exp(-u / t_r)) exp(-u / tau_g) [a - c, cos phi, -sin phi, 1] on [phi, x_r, y_r, s], "
                "u = tau - t_e > 0 (time since bullet exit), t_r = 3 us (a continuous onset); the direction is that of "
                "the breech force P_s",
                {{phi, x_r, y_r, s},
                 {locked_recoil, unlocking, free_recoil},
                 Stroke::Recoil,
                 "time since bullet exit (impulse just after t_e)",
                 "residual gas pressure keeps pushing the slide (and, along the bore, the pistol) "
                 "after the bullet has left the barrel",
                 "a load with another pressure at bullet exit (e.g. a longer barrel)"}},
               &create<GasAftereffect>});
  e.push_back(
      {{"hand_hardening",
        {{"x_0", Dim::Length, "horizontal deflection at which the hand's stiffness has doubled (k_hx (x_r/x_0)^2)",
          0.02, 2e-3, 0.5, true, true, 0.5},
         {"phi_0", Dim::Angle, "rotation at which the hand's angular stiffness has doubled", 0.2, 0.02, 5.0, true, true,
          5.0}},
        "F_x = -k_hx (x_r / x_0)^2 x_r on x_r, M = -k_hphi (phi / phi_0)^2 phi on phi",
        {{x_r, phi},
         kAllPhases,
         Stroke::Both,
         "hand deflection amplitude (cubic in x_r and phi)",
         "the hand stiffens as it is deflected further (tissue and joints harden)",
         "a lighter load, with smaller hand deflections"}},
       &create<HandHardening>});
  e.push_back({{"return_bounce",
                {{"e", Dim::None, "coefficient of restitution of the slide at lock-up", 0.3, 0.02, 0.6, true}},
                "at lock-up the slide rebounds with s' = -e s' instead of locking (a plastic impact when off); the "
                "simulator applies it at the return to battery",
                {{s},
                 {battery, recovery},
                 Stroke::Counter,
                 "impact velocity at lock-up: reverses ds",
                 "the slide rebounds from the breech face instead of locking in a plastic impact",
                 "a record of the slide at lock-up at a higher frame rate"}},
               &create<ReturnBounce>});
  e.push_back({{"muscle_reaction",
                {{"M_0", Dim::Torque, "corrective wrist torque (muzzle down) after the latency", 0.5, 0.01, 10.0, true},
                 {"t_lat", Dim::Time, "reaction latency after the shot", 0.04, 0.01, 0.15, true},
                 {"F_m", Dim::Force, "corrective forward push on the receiver (optional, not fitted)", 0.0, 0.0, 50.0,
                  false, false}},
                "M = -M_0 r(tau - t_lat) on phi, F = -F_m r(tau - t_lat) on x_r, r(u) = 1 - (1 + u / T) exp(-u / T) "
                "for u > 0, else 0 (C1 at u = 0), T = 20 ms; tau is the time since the shot",
                {{phi, x_r},
                 {counter_recoil, battery, recovery},
                 Stroke::Both,
                 "time since the shot, only after a latency of tens of milliseconds",
                 "the shooter's muscles react to the climb and push the muzzle back down",
                 "a shot from a machine rest, without the hand's reaction"}},
               &create<MuscleReaction>});
  return e;
}

const std::vector<Entry>& entries() {
  static const std::vector<Entry> e = make_entries();
  return e;
}

const Entry& entry(std::string_view name) {
  for (const auto& e : entries())
    if (e.spec.name == name) return e;
  std::string all;
  for (const auto& n : effect_names()) all += (all.empty() ? "" : ", ") + n;
  throw InputError("unknown effect '" + text::echo(name) + "'" + text::did_you_mean(name, effect_names()) +
                   " (effects: " + all + ")");
}

}  // namespace

const char* to_string(Stroke s) {
  switch (s) {
    case Stroke::Recoil:
      return "recoil";
    case Stroke::Counter:
      return "counter";
    case Stroke::Both:
      return "both";
  }
  return "?";
}

double logistic(double u) {
  if (u >= 0.0) return 1.0 / (1.0 + std::exp(-u));
  const double e = std::exp(u);
  return e / (1.0 + e);
}

const EffectParamSpec* EffectSpec::param(std::string_view n) const {
  for (const auto& p : params)
    if (p.name == n) return &p;
  return nullptr;
}

const std::vector<std::string>& effect_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& e : entries()) out.push_back(e.spec.name);
    return out;
  }();
  return names;
}

const std::vector<EffectSpec>& effect_specs() {
  static const std::vector<EffectSpec> specs = [] {
    std::vector<EffectSpec> out;
    for (const auto& e : entries()) out.push_back(e.spec);
    return out;
  }();
  return specs;
}

const EffectSpec* find_effect_spec(std::string_view name) {
  for (const auto& s : effect_specs())
    if (s.name == name) return &s;
  return nullptr;
}

const EffectSpec& effect_spec(std::string_view name) {
  const auto& e = entry(name);
  return *find_effect_spec(e.spec.name);
}

std::vector<double> effect_values(const EffectSpec& spec, const EffectParams& given) {
  std::vector<std::string> names;
  for (const auto& p : spec.params) names.push_back(p.name);
  for (const auto& [k, v] : given) {
    const EffectParamSpec* p = spec.param(k);
    if (!p)
      throw InputError("effect " + spec.name + ": unknown parameter '" + text::echo(k) + "'" +
                       text::did_you_mean(k, names) + " (parameters: " +
                       [&] {
                         std::string s;
                         for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
                         return s;
                       }() +
                       ")");
    if (!std::isfinite(v) || v < p->lower || v > p->upper)
      throw InputError("effect " + spec.name + ": " + k + ": must be in [" + text::shortest(p->lower) + ", " +
                       text::shortest(p->upper) + "] " + std::string(units::si_symbol(p->dim)) + ", got " +
                       text::shortest(v));
  }
  std::vector<double> out;
  for (const auto& p : spec.params) {
    auto it = given.find(p.name);
    out.push_back(it == given.end() ? p.default_value : it->second);
  }
  return out;
}

std::shared_ptr<const Effect> make_effect(std::string_view name, const EffectParams& params) {
  const Entry& e = entry(name);
  return e.factory(effect_values(e.spec, params));
}

std::shared_ptr<const Effect> make_effect(std::string_view name, const std::vector<double>& values) {
  const Entry& e = entry(name);
  if (values.size() != e.spec.params.size())
    throw InputError("effect " + e.spec.name + ": expected " + std::to_string(e.spec.params.size()) +
                     " parameter values, got " + std::to_string(values.size()));
  return e.factory(values);
}

}  // namespace recoil::model
