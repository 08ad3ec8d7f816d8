// Builds the report model of one configuration from its simulated runs (INTERFACE.md,
// "Outputs"; issue 4, "Content"). Pure: formats numbers and makes plot specs, writes nothing.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "config/config.h"
#include "report/report_model.h"
#include "results/metrics.h"
#include "sim/simulator.h"

namespace recoil::report {

/// One run of the parametric study.
struct Variant {
  std::string group;                  ///< "breech force" or "recoil spring"
  std::string label;                  ///< legend text, e.g. "P_max x1.2"
  double P_max = 0;                   ///< (N)
  double k = 0;                       ///< (N/m)
  std::optional<sim::Result> result;  ///< empty when the run failed
  results::RunMetrics metrics;
  std::string failure;  ///< why it failed (e.g. out of battery)
};

struct Inputs {
  const config::Config* config = nullptr;
  const sim::Result* main = nullptr;  ///< the configuration as given
  const results::RunMetrics* main_metrics = nullptr;
  const sim::Result* series = nullptr;  ///< the study's shot series
  const results::RunMetrics* series_metrics = nullptr;
  std::vector<Variant> variants;
  Animation animation;  ///< frames already written
  std::string version, date, command, config_hash;
};

ReportModel build_report(const Inputs& in);

/// The figures' PNG width: laid out at 170 mm (482 pt, the PDF's text width) and drawn at 3x,
/// so the HTML shows the same figure as the PDF, sharp on HiDPI screens.
inline constexpr int kFigureWidthPx = 1446;
inline constexpr double kFigureScale = kFigureWidthPx / 482.0;

/// Writes every figure of `m` as its PNG (Figure::png, relative to `report_dir`), kFigureWidthPx
/// wide at the figure's aspect. Throws OutputError.
void write_figure_pngs(const ReportModel& m, const std::string& report_dir);

}  // namespace recoil::report
