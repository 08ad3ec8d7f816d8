// The phases of the firing cycle (model::Phase, docs/interface.md "Phase names") as time spans,
// from the simulator's own events: breech (shot to bullet exit), under a locked breech
// locked_recoil (to the barrel's unlock) and unlocking (to the barrel stop), free_recoil (to backstop
// contact), backstop (in contact), counter_recoil (to the front zone), battery (front zone to
// lock), recovery (locked, until the next shot). Used by plots (shaded spans) and by the gap
// diagnosis.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "model/cycle.h"
#include "sim/simulator.h"

namespace recoil::results {

using model::Phase;

struct PhaseSpan {
  Phase phase;
  double t0, t1;  ///< (s)
  int shot;       ///< shot index
};

/// Human label of a phase ("free recoil").
std::string phase_label(Phase phase);

/// Human label of an event type ("bullet exit").
std::string event_label(model::EventType type);

/// Phase spans of every shot of a run ending at t_end; a phase whose events are missing
/// (e.g. no backstop contact on a weak load) is left out, and the next one starts earlier.
std::vector<PhaseSpan> phases(const sim::Result& r, double t_end);

/// The phase at time t (that of the last span starting at or before t), or std::nullopt before
/// the first shot.
std::optional<Phase> phase_of(const std::vector<PhaseSpan>& spans, double t);

/// The label of a name with '_' as ' ' ("free_recoil" -> "free recoil"); also used for effect
/// names.
std::string phase_label(const std::string& name);

}  // namespace recoil::results
