// Optional extra generalized forces ("effects") added to the nominal model's b vector, and
// the immutable Model that the simulator runs (parameters + effects). The nominal model has
// no effects. The effect library of the sim-to-real diagnosis (docs/diagnosis.md) implements Effect.
#pragma once
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "model/cycle.h"
#include "model/dynamics.h"
#include "model/params.h"

namespace recoil::model {

/// What an effect may know about the firing cycle at one instant.
struct EffectContext {
  double t = 0;                 ///< time (s)
  double tau = 0;               ///< time since the latest shot (s); < 0 before the first shot
  int shot = -1;                ///< index of the latest shot (-1 before the first)
  bool slide_free = false;      ///< slide unlocked (4 DOF)
  Regions regions;              ///< contact regions in force
  bool counter_recoil = false;  ///< slide past its maximum travel, returning (set at the event)
  /// pistol.action = "short_recoil": barrel and slide locked together, from the shot until the lugs
  /// disengage (barrel_unlock); then unlocking until the barrel stop. Both false under blowback.
  bool barrel_locked = false, barrel_unlocking = false;
};

/// The phase of the firing cycle an effect sees at `c`, decided from the simulator's own state
/// so that a force that depends on it switches exactly at the switching surfaces and
/// breakpoints, where the integrator restarts (smooth within every phase); std::nullopt before
/// the first shot.
std::optional<Phase> phase_of(const Params& p, const EffectContext& c);

/// An extra generalized force Q_e(q, q', context) on [phi, x_r, y_r, s].
class Effect {
 public:
  virtual ~Effect() = default;
  virtual std::string name() const = 0;
  /// Generalized force (N m, N, N, N). Must be smooth within a phase of the firing cycle.
  virtual Vec4 force(const Params& p, const Vec4& q, const Vec4& qd, const EffectContext& c) const = 0;
  /// Coefficient of restitution of the slide at lock-up (0: perfectly plastic, the nominal model).
  virtual double lock_restitution() const { return 0.0; }
};

/// Immutable model: parameters and effects, shared safely by many runs.
struct Model {
  Params params;
  std::vector<std::shared_ptr<const Effect>> effects;

  /// Sum of the effects' generalized forces (zero without effects).
  Vec4 extra_force(const Vec4& q, const Vec4& qd, const EffectContext& c) const;
  /// Largest lock-up restitution of the effects (0 without effects).
  double lock_restitution() const;
};

}  // namespace recoil::model
