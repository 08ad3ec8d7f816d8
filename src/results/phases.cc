#include "results/phases.h"

#include <algorithm>

namespace recoil::results {

std::string phase_label(const std::string& name) {
  std::string s = name;
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}

std::string phase_label(Phase phase) { return phase_label(std::string(model::name(phase))); }

std::string event_label(model::EventType type) { return phase_label(std::string(model::name(type))); }

std::vector<PhaseSpan> phases(const sim::Result& r, double t_end) {
  using model::EventType;
  // The event that ends each phase, in cycle order (model/phases.def; the last phase, whose row
  // says none, ends at the next shot).
  constexpr std::array kAllEnds{
#define RECOIL_PHASE(name, ends_at, holds) model::parse<EventType>(#ends_at),
#include "model/phases.def"
#undef RECOIL_PHASE
  };
  static_assert(!kAllEnds.back() && kAllEnds.size() == model::Names<Phase>::table.size());
  static_assert(std::all_of(kAllEnds.begin(), kAllEnds.end() - 1, [](auto e) { return e.has_value(); }),
                "model/phases.def: every phase but the last ends at an event the simulator locates");
  constexpr auto kEnds = [&] {
    std::array<EventType, kAllEnds.size() - 1> out{};
    for (size_t i = 0; i < out.size(); ++i) out[i] = *kAllEnds[i];
    return out;
  }();
  std::vector<PhaseSpan> out;
  for (size_t k = 0; k < r.shots.size(); ++k) {
    const auto& shot = r.shots[k];
    const double t_next = k + 1 < r.shots.size() ? r.shots[k + 1].t_shot : t_end;
    auto first = [&](EventType type) -> std::optional<double> {
      for (const auto& e : r.events)
        if (e.shot == shot.index && e.type == type) return e.t;
      return std::nullopt;
    };
    // Boundaries in cycle order (bounds[i] starts phase i); a missing one is skipped.
    std::array<std::optional<double>, kEnds.size() + 2> bounds;
    bounds.front() = shot.t_shot;
    for (size_t i = 0; i < kEnds.size(); ++i) bounds[i + 1] = first(kEnds[i]);
    bounds.back() = t_next;
    std::optional<double> start;
    size_t start_phase = 0;
    for (size_t i = 0; i < bounds.size(); ++i) {
      if (!bounds[i]) continue;
      if (start && *bounds[i] > *start) {
        const auto phase = static_cast<Phase>(start_phase);
        out.push_back({phase, *start, std::min(*bounds[i], t_next), shot.index});
      }
      start = bounds[i];
      start_phase = i;
    }
  }
  return out;
}

std::optional<Phase> phase_of(const std::vector<PhaseSpan>& spans, double t) {
  std::optional<Phase> phase;
  for (const auto& s : spans)
    if (s.t0 <= t) phase = s.phase;
  return phase;
}

}  // namespace recoil::results
