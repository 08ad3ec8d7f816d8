#include "results/phases.h"

#include <algorithm>
#include <optional>

namespace recoil::results {

const std::vector<std::string>& phase_names() {
  static const std::vector<std::string> names{"breech",         "free_recoil", "backstop",
                                              "counter_recoil", "battery",     "recovery"};
  return names;
}

std::string phase_label(const std::string& name) {
  std::string s = name;
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}

std::vector<PhaseSpan> phases(const sim::Result& r, double t_end) {
  std::vector<PhaseSpan> out;
  for (size_t k = 0; k < r.shots.size(); ++k) {
    const auto& shot = r.shots[k];
    const double t_next = k + 1 < r.shots.size() ? r.shots[k + 1].t_shot : t_end;
    auto first = [&](const std::string& type) -> std::optional<double> {
      for (const auto& e : r.events)
        if (e.shot == shot.index && e.type == type) return e.t;
      return std::nullopt;
    };
    // Boundaries in cycle order; a missing one is skipped.
    const std::optional<double> bounds[] = {shot.t_shot,
                                            first("bullet_exit"),
                                            first("backstop_contact"),
                                            first("backstop_release"),
                                            first("front_zone"),
                                            first("battery"),
                                            t_next};
    std::optional<double> start;
    int start_phase = 0;
    for (int i = 0; i < 7; ++i) {
      if (!bounds[i]) continue;
      if (start && *bounds[i] > *start)
        out.push_back(
            {phase_names()[static_cast<size_t>(start_phase)], *start, std::min(*bounds[i], t_next), shot.index});
      start = bounds[i];
      start_phase = i;
      if (i == 6) break;
    }
  }
  return out;
}

std::string phase_at(const std::vector<PhaseSpan>& spans, double t) {
  std::string name;
  for (const auto& s : spans)
    if (s.t0 <= t) name = s.name;
  return name;
}

}  // namespace recoil::results
