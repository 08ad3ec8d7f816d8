// The figures of `recoil sweep`: the overlay of every point's climb and receiver travel, and
// the tornado chart of the sensitivities. Pure plot specs (drawn by render/plot).
#pragma once
#include "analysis/sweep.h"
#include "render/plot/spec.h"

namespace recoil::report {

/// Most series a legend names; beyond, a colour bar of the swept key replaces it.
inline constexpr size_t kMaxLegend = 8;
/// Most points drawn as lines in an overlay; beyond, as many evenly spread and the envelope.
inline constexpr size_t kMaxLines = 60;

/// Climb and receiver travel of every point that ran; the failed ones named in the caption.
/// Beyond kMaxLegend points the lines are coloured by a swept key on a colour bar; over
/// several shots a second row shows the first cycle.
plot::Figure sweep_overlay_figure(const analysis::SweepResult& r);

/// The tornado chart of the sweep: one panel per metric of `s`, one bar per swept key from its
/// lowest to its highest swept value (the other keys at the grid value nearest their nominal
/// one in `s`), relative to the point nearest the nominal design.
plot::Figure tornado_figure(const analysis::SweepResult& r, const analysis::SensitivityResult& s);

/// One tornado panel per metric: its relative change at -h and +h of each parameter, the ten
/// largest first (the local sensitivities of every parameter).
plot::Figure tornado_figure(const analysis::SensitivityResult& s);

}  // namespace recoil::report
