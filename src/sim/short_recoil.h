// The firing-cycle integrator of the locked breech (pistol.action = "short_recoil"; docs/model.md,
// "The locked breech"): the five coordinates q5 = [phi, x_r, y_r, s, s_b] in the constraint states
// battery, coupled, unlocked and parked, their switching events and plastic impact maps. The
// same Options and Result as the blowback integrator (sim/simulator.h), with Result::barrel filled.
#pragma once
#include "sim/simulator.h"

namespace recoil::sim {

/// Runs m.params.shots shots of the locked-breech model. Throws RunFailure like simulate().
Result simulate_short_recoil(const model::Model& m, const Options& o);

/// The 10-component state of the locked breech, [q5, q5'] (SI), with the mode's constraints
/// applied (s = s_b = 0 in battery, s_b = s in coupled, s_b = s_p in parked).
using State5 = std::array<double, 10>;

}  // namespace recoil::sim
