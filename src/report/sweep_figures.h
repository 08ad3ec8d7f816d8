// The figures of `recoil sweep`: the overlay of every point's climb and receiver travel, and
// the tornado chart of the sensitivities. Pure plot specs (drawn by render/plot).
#pragma once
#include "analysis/sweep.h"
#include "render/plot/spec.h"

namespace recoil::report {

/// Climb and receiver travel of every point that ran; the failed ones named in the caption.
plot::Figure sweep_overlay_figure(const analysis::SweepResult& r);

/// One tornado panel per metric: its relative change at -h and +h of each parameter, the ten
/// largest first.
plot::Figure tornado_figure(const analysis::SensitivityResult& s);

}  // namespace recoil::report
