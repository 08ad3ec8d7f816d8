// The phases of the firing cycle (docs/interface.md, "Phase names"), from the simulator's own
// events: breech (shot to bullet exit), free_recoil (to backstop contact), backstop (in
// contact), counter_recoil (to the front zone), battery (front zone to lock), recovery
// (locked, until the next shot). Used by plots (shaded spans) and by the gap diagnosis.
#pragma once
#include <string>
#include <vector>

#include "sim/simulator.h"

namespace recoil::results {

struct PhaseSpan {
  std::string name;  ///< one of phase_names()
  double t0, t1;     ///< (s)
  int shot;          ///< shot index
};

/// The six phase names, in cycle order.
const std::vector<std::string>& phase_names();

/// Human label of a phase name ("free recoil").
std::string phase_label(const std::string& name);

/// Phase spans of every shot of a run ending at t_end; a phase whose events are missing
/// (e.g. no backstop contact on a weak load) is left out, and the next one starts earlier.
std::vector<PhaseSpan> phases(const sim::Result& r, double t_end);

/// The phase at time t (the last span starting at or before t), or "" before the first shot.
std::string phase_at(const std::vector<PhaseSpan>& spans, double t);

}  // namespace recoil::results
