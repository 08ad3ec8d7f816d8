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
  // The event that ends each phase, in cycle order (the last phase ends at the next shot).
  constexpr std::array<EventType, 5> kEnds{EventType::bullet_exit, EventType::backstop_contact,
                                           EventType::backstop_release, EventType::front_zone, EventType::battery};
  static_assert(kEnds.size() + 1 == model::Names<Phase>::table.size());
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
