// The JSON files of the analysis commands (docs/interface.md, "Outputs"): calibration.json of
// `recoil calibrate` and diagnosis.json of `recoil diagnose`. SI units; a number that is
// absent or not finite is null.
#pragma once
#include <nlohmann/json.hpp>

#include "analysis/calibrate.h"
#include "analysis/diagnose.h"
#include "analysis/sweep.h"

namespace recoil::app {

using Json = nlohmann::ordered_json;

/// calibration.json: params, ci95, start, bounds, nrmse per channel, files (offsets, sigmas),
/// identifiability, solver statistics; `meta` under "run".
Json calibration_json(const analysis::CalibrationResult& r, const Json& meta);

/// diagnosis.json (docs/interface.md, "diagnose"): verdict, localization (sorted by share),
/// candidates, control, calibration, gap map, features, forces, gaps, scoring, thresholds,
/// `meta` under "run". Deterministic: the only clock reading is under "timing".
Json diagnosis_json(const analysis::Diagnosis& d, const analysis::Thresholds& thresholds, const Json& meta);

/// sensitivity.json of `recoil sweep`: rel_step, shots, definition, metrics, nominal values and
/// one row per parameter (key, value, s per metric, note).
Json sensitivity_json(const analysis::SensitivityResult& s);

}  // namespace recoil::app
