// `recoil diagnose`, the output side: a Diagnosis -> diagnosis.json, the report model ->
// plots, HTML and PDF, in a directory written aside and renamed into place.
#include <filesystem>

#include "app/analysis_json.h"
#include "app/pipeline.h"
#include "common/error.h"
#include "common/files.h"
#include "common/staged_dir.h"
#include "report/build.h"
#include "report/diagnosis.h"
#include "report/html.h"
#include "report/pdf.h"

namespace recoil::app {

namespace {

report::DiagnosisFile file_info(const analysis::Experiment& e, bool held_out) {
  const auto& m = e.data;
  return {m.name,
          held_out,
          m.channels,
          m.t.size(),
          m.t.empty() ? 0.0 : m.t.front(),
          m.t.empty() ? 0.0 : m.t.back(),
          analysis::shots_spanned(e.config.params, m),
          m.sets};
}

}  // namespace

void write_diagnosis(const DiagnosisRun& run, const std::string& out_dir) {
  files::StagedDirectory dir(out_dir);
  write_diagnosis(run, dir);
}

void write_diagnosis(const DiagnosisRun& run, files::StagedDirectory& dir) {
  namespace fs = std::filesystem;
  const analysis::Diagnosis& d = *run.diagnosis;
  const config::Config& base = *run.base;
  const Json meta = run_meta(base, run.command);

  report::DiagnosisInfo info;
  info.name = base.name;
  info.title = base.title;
  info.source = base.source_path.empty() ? "embedded default (reports/p64.toml)" : base.source_path;
  info.config_hash = meta["config_hash"];
  info.version = RECOIL_VERSION;
  info.date = run.date;
  info.command = run.command;
  info.sets = base.sets;
  info.thresholds = run.thresholds;
  if (run.fit)
    for (const auto& e : *run.fit) info.files.push_back(file_info(e, false));
  if (run.holdout)
    for (const auto& e : *run.holdout) info.files.push_back(file_info(e, true));
  const report::ReportModel model = report::build_diagnosis_report(d, info);

  const fs::path root(dir.path(""));
  std::error_code ec;
  fs::create_directories(root / "plots", ec);
  if (ec) throw OutputError("cannot create '" + (root / "plots").string() + "': " + ec.message());

  files::write_atomic((root / "diagnosis.json").string(), diagnosis_json(d, run.thresholds, meta).dump(2) + "\n");
  report::write_figure_pngs(model, root.string());
  files::write_atomic((root / "index.html").string(), report::render_html(model, RECOIL_VERSION));
  report::write_pdf(model, root.string(), (root / "report.pdf").string());
  dir.commit();
}

}  // namespace recoil::app
