// Builds the report model of a sim-to-real gap diagnosis (docs/diagnosis.md; docs/interface.md, "diagnose"):
// the verdict in one sentence, the data and the method, the gap map (channel x phase, before
// and after calibration), feature residuals, the reconstructed missing force, the candidate
// ranking, the calibration, and overlays of the models on the scoring files. Pure: formats
// numbers and makes plot specs, writes nothing; the writers of html.h and pdf.h render it.
#pragma once
#include <string>
#include <vector>

#include "analysis/diagnose.h"
#include "report/report_model.h"

namespace recoil::report {

/// A measurement file of the diagnosis, as the report lists it.
struct DiagnosisFile {
  std::string name;
  bool held_out = false;  ///< scoring only, never fitted
  std::vector<std::string> channels;
  std::size_t samples = 0;
  double t0 = 0, t1 = 0;          ///< first and last sample time (s)
  int shots = 1;                  ///< shots of the series the record spans (analysis::shots_spanned)
  std::vector<std::string> sets;  ///< its "# set:" overrides
};

/// What the diagnosis report says about its own making (title block) and its data.
struct DiagnosisInfo {
  std::string name;         ///< configuration name (the report's name)
  std::string title;        ///< configuration title
  std::string source;       ///< configuration file, or "embedded default (reports/p64.toml)"
  std::string config_hash;  ///< of the configuration and its --set overrides
  std::string version, date, command;
  std::vector<std::string> sets;     ///< --set overrides of the command line
  analysis::Thresholds thresholds;   ///< the decision thresholds the verdict used
  std::vector<DiagnosisFile> files;  ///< fitting files, then held-out files (may be empty)
};

ReportModel build_diagnosis_report(const analysis::Diagnosis& d, const DiagnosisInfo& info);

/// Human label of a verdict status (Attributed -> "one cause ... explains the gap ...").
std::string status_meaning(analysis::VerdictStatus status);

/// Human label of a feature residual name ("s_peak" -> "peak slide travel").
std::string feature_label(const std::string& name);

/// Human label of a cause: "feed resistance", "m_s (slide mass)", "low-pass on x_r",
/// "control: constant force on s in counter recoil".
std::string candidate_label(const analysis::CauseId& c);

/// What would tell two causes apart, in words (Verdict::separate; diagnosis.json's
/// verdict.separating_experiment): a check of a sensor alone, the experiment of an effect's
/// signature, a direct measurement of a parameter.
std::string separating_experiment(const analysis::CauseId& best, const analysis::CauseId& rival);

/// Dimension of a candidate parameter (library spec; a control's force is N, or N m on phi).
units::Dim candidate_param_dim(const analysis::CandidateFit& c, const std::string& param);

/// Where the gap lies, in words: "counter-recoil, in s" (empty when nothing was localised).
std::string verdict_where(const analysis::Verdict& v);

/// The verdict in one sentence, with its numbers in display units (diagnosis.json's
/// verdict.sentence, the report's first paragraph and the command's answer on stdout).
std::string verdict_sentence(const analysis::Diagnosis& d);

/// "The diagnosis stopped after 12.1 s, its time budget of 10 s (--budget) spent; not tried:
/// refit of a, b; control of ...": empty when the budget was not spent.
std::string budget_sentence(const analysis::Diagnosis& d);

}  // namespace recoil::report
