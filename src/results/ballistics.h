// What `recoil ballistics` writes of a fixed-breech solve (docs/outputs.md, "ballistics.json"):
// the proof-barrel figures as JSON, the pressure-time history as CSV, and the table it prints.
#pragma once
#include <string>

#include <nlohmann/json.hpp>

#include "model/params.h"
#include "sim/ballistics.h"

namespace recoil::results {

/// ballistics.json: the figures (SI), the shot start, burnout, the after-effect and the checks
/// (momentum identity, energy closure); `meta` is the run's record (name, config, version).
nlohmann::ordered_json ballistics_json(const model::Ballistics& in, const sim::BallisticsResult& r,
                                       nlohmann::ordered_json meta);

/// ballistics.csv: t, p, p_b, p_s, v, l, psi (s, Pa, Pa, Pa, m/s, m, -), one row per sample.
std::string ballistics_csv(const sim::BallisticsResult& r);

/// The figures as a plain-text table in display units (what the command prints).
std::string ballistics_table(const model::Ballistics& in, const sim::BallisticsResult& r);

}  // namespace recoil::results
