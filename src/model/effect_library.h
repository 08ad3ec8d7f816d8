// The effect library of the sim-to-real diagnosis (docs/diagnosis.md, step 5): the candidate forms of
// the unmodelled effects that `recoil diagnose` fits, and that a configuration may switch on
// with `[effects.<name>]` for "what if" runs. Each effect is a generalized force
// Q_e(q, q', context) on q = [phi, x_r, y_r, s] (N m, N, N, N), added to the model's b vector,
// smooth within every phase of the firing cycle (tanh / logistic regularisation, never a raw
// sign or step inside a phase), with one to three named parameters and a declared signature.
//
// Each entry of the registry (effect_library.cc) carries its form (the documented force law),
// its parameters with their bounds and its signature; `recoil doc effects` prints them
// (docs/effects.md).
//
// Pure physics: no files (docs/architecture.md). Thread-safe: effects are immutable.
#pragma once
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common/units.h"
#include "model/cycle.h"
#include "model/effects.h"

namespace recoil::model {

/// Which way of the slide's stroke an effect acts in.
enum class Stroke {
  Recoil,   ///< rearward stroke only (s' > 0)
  Counter,  ///< forward stroke only (s' < 0, counter-recoil)
  Both,     ///< both strokes (or not tied to the stroke)
};

/// "recoil", "counter" or "both".
const char* to_string(Stroke s);

/// Where and how an effect acts: what the diagnosis matches the localised gap against.
struct EffectSignature {
  std::vector<Coordinate> acts_on;  ///< coordinates it acts on
  std::vector<Phase> acts_in;       ///< phases it acts in
  Stroke stroke = Stroke::Both;     ///< stroke direction
  std::string state_dependence;     ///< e.g. "slide velocity (sign of ds)"
  std::string description;          ///< one line of physics
  /// An experiment that changes this effect and not its look-alikes (what the diagnosis
  /// proposes when it cannot tell the effect from another)
  std::string separating_experiment;
};

/// One parameter of an effect. Values are SI in `dim`.
struct EffectParamSpec {
  std::string name;      ///< key in [effects.<name>], e.g. "F_f"
  units::Dim dim;        ///< its dimension (SI unit: units::si_symbol(dim))
  std::string meaning;   ///< e.g. "Coulomb friction force between slide and receiver"
  double default_value;  ///< used when not given (SI)
  double lower, upper;   ///< admissible range, closed (SI); also the fit's bounds
  bool log = false;      ///< fitted in log space (positive parameters)
  bool fitted = true;    ///< fitted by the diagnosis (false: kept at its value, e.g. an optional term)
  /// The bound at which this parameter's term vanishes (NaN: none), e.g. hand_hardening's phi_0
  /// at its upper bound (no hardening in phi). A fit ending there has switched that part of
  /// the effect off: a physical answer, not a fit caged by its search range.
  double off = std::numeric_limits<double>::quiet_NaN();
};

struct EffectSpec {
  std::string name;                     ///< docs/interface.md vocabulary, e.g. "rail_friction"
  std::vector<EffectParamSpec> params;  ///< in a fixed order (the order of values vectors)
  /// The documented force law, one line in the parameters' names (docs/effects.md shows it)
  std::string form;
  EffectSignature signature;

  /// The parameter called `name`, or nullptr.
  const EffectParamSpec* param(std::string_view name) const;
};

/// Parameter values by name (SI). A parameter left out takes its default.
using EffectParams = std::map<std::string, double>;

/// The library's effect names in docs/interface.md order.
const std::vector<std::string>& effect_names();

/// Every effect's spec, in effect_names() order.
const std::vector<EffectSpec>& effect_specs();

/// The spec of `name`, or nullptr.
const EffectSpec* find_effect_spec(std::string_view name);

/// The spec of `name`. Throws InputError ("unknown effect 'x', did you mean 'y'?").
const EffectSpec& effect_spec(std::string_view name);

/// Every parameter of `spec` in spec order: the given value or the default.
/// Throws InputError on an unknown parameter name (with the nearest one) or a value out of bounds.
std::vector<double> effect_values(const EffectSpec& spec, const EffectParams& given);

/// The effect `name` with `params` (defaults for those left out). Throws InputError on an
/// unknown effect, an unknown parameter or a value out of its bounds.
std::shared_ptr<const Effect> make_effect(std::string_view name, const EffectParams& params = {});

/// As make_effect, with every parameter given in spec order (values.size() == params.size());
/// for fitting. Values are not checked against the bounds (a fit keeps them inside).
/// Throws InputError on an unknown effect or a wrong count.
std::shared_ptr<const Effect> make_effect(std::string_view name, const std::vector<double>& values);

/// Fixed shape constants of the library forms (not fitted; documented here so that the
/// diagnosis and the report can quote them).
namespace library_constants {
inline constexpr double kRailVEps = 0.05;     ///< rail friction regularisation speed (m/s)
inline constexpr double kHammerVEps = 0.05;   ///< hammer cocking stroke-direction speed (m/s)
inline constexpr double kHammerEdge = 1e-3;   ///< hammer window edge width (m)
inline constexpr double kFeedStart = 5e-3;    ///< feed window start s_a (m)
inline constexpr double kFeedEnd = 20e-3;     ///< feed window end s_b (m)
inline constexpr double kFeedEdge = 0.5e-3;   ///< feed window edge width (m)
inline constexpr double kMuscleRamp = 20e-3;  ///< muscle reaction ramp time T (s)
inline constexpr double kGasRise = 3e-6;      ///< gas after-effect onset time t_r (s)
}  // namespace library_constants

/// Smooth helpers shared with synth's truth forms.
double logistic(double u);  ///< 1 / (1 + exp(-u)), overflow-safe

}  // namespace recoil::model
