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
    // The phases this shot can have, in cycle order: a blowback shot has no locked recoil and
    // no unlocking (their rows exist for the locked breech only).
    std::vector<size_t> rows;
    for (size_t i = 0; i < kAllEnds.size(); ++i) {
      const auto ph = static_cast<Phase>(i);
      if (shot.barrel || (ph != Phase::locked_recoil && ph != Phase::unlocking)) rows.push_back(i);
    }
    // Boundaries in cycle order (bounds[j] starts phase rows[j], the last is the next shot); a
    // missing one is skipped, so the phase before it goes on.
    std::vector<std::optional<double>> bounds(rows.size() + 1);
    bounds.front() = shot.t_shot;
    for (size_t j = 0; j + 1 < rows.size(); ++j) bounds[j + 1] = first(kEnds[rows[j]]);
    bounds.back() = t_next;
    std::optional<double> start;
    size_t start_phase = rows.front();
    for (size_t j = 0; j < bounds.size(); ++j) {
      if (!bounds[j]) continue;
      const size_t phase_j = j < rows.size() ? rows[j] : rows.back();
      // An event before the current span's start (a locked breech whose lugs disengage while the
      // bullet is still in the bore) ends no span: the span goes on under the later phase's name.
      if (start && *bounds[j] <= *start) {
        start_phase = phase_j;
        continue;
      }
      if (start) out.push_back({static_cast<Phase>(start_phase), *start, std::min(*bounds[j], t_next), shot.index});
      start = bounds[j];
      start_phase = phase_j;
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
