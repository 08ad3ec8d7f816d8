// The TRUTH forms of `recoil synth` (docs/diagnosis.md, "How it must be checked"): the effects that make
// the bench's synthetic measurements. They deliberately differ from the library's candidate
// forms (model/effect_library.h), so that a diagnosis test is never an inverse crime:
//
//   name              library form (fitted)                 truth form (synth only)
//   rail_friction     -F_f tanh(v / 0.05)                    Stribeck curve: -(F_f + (r_st - 1) F_f exp(-(v/v_s)^2))
//                                                            * v / sqrt(v^2 + v_eps^2) - b_v v
//   spring_preload    -dF_0                                  -dF_0 (1 + beta s / 30 mm)  (preload with a rate change)
//   hammer_cocking    logistic window [0, s_hc], tanh(v)     -F_hc sin^2(pi s / s_hc) on [0, s_hc], algebraic step in v
//   feed_resistance   logistic window 5-20 mm                Tukey window s_a..s_b with cosine tapers, (1 + c_v |v|)
//   gas_aftereffect   P_r (1 - e^(-u / 3 us)) exp(-u / tau_g) P_r u / (u + 4 us) (1 + u / ((n - 1) tau_g))^-n (power
//   law,
//                                                            same impulse)
//   hand_hardening    -k (x / x_0)^2 x                       -k |x / x_0|^p x, p = 1.5
//   return_bounce     restitution e                          restitution e + a viscous front buffer (raised cosine over
//                                                            the last d_b before battery): rebound speed depends on
//                                                            the impact speed
//   muscle_reaction   1 - (1 + u/T) e^(-u/T), T = 20 ms,      smoothstep ramp over T_r = 30 ms, latency 55 ms, phi only
//                     latency 40 ms
// and effects outside the library (named only here):
//   barrel_whip       oscillatory torque A sin(2 pi f tau) exp(-tau / T_d) on phi after each shot
//   grip_slip         the hand's horizontal damper saturates (the grip slips): b_hx v -> F_s tanh(b_hx v / F_s)
//   sensor_drift      the camera wanders: d (1 - cos(2 pi t / T)) / 2 added to phi, x_r and x_s
//
// Pure: no files.
#pragma once
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common/units.h"
#include "model/effects.h"

namespace recoil::analysis {

struct TruthParamSpec {
  std::string name;      ///< e.g. "F_f"
  units::Dim dim;        ///< SI dimension
  double default_value;  ///< SI
  double lower, upper;   ///< admissible range (SI), closed
  std::string meaning;
};

struct TruthSpec {
  std::string name;  ///< a library name or an out-of-library one
  std::string form;  ///< one line: the truth's formula
  std::vector<TruthParamSpec> params;

  /// Whether `name` is a library effect (model/effect_library.h), i.e. a candidate of the diagnosis.
  bool in_library() const;
};

/// Every truth effect: the library's names first (in their order), then the out-of-library ones.
const std::vector<TruthSpec>& truth_specs();

/// The spec called `name`. Throws InputError ("unknown effect 'x', did you mean 'y'?").
const TruthSpec& truth_spec(std::string_view name);

/// A truth effect to switch on: name and parameters (SI; the rest take their defaults).
struct TruthSetting {
  std::string name;
  std::map<std::string, double> params;
};

struct TruthEffect {
  std::shared_ptr<const model::Effect> force;  ///< null when it acts on the sensor only
  /// Added to a channel's value at time t (s); null when it does not touch the sensor.
  std::function<double(std::string_view channel, double t)> sensor;
};

/// Builds the truth effect. Throws InputError on an unknown effect or parameter (with the
/// nearest name) or a value out of range.
TruthEffect make_truth_effect(const TruthSetting& s);

}  // namespace recoil::analysis
