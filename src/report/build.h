// Builds the report model of one configuration from its simulated runs (docs/interface.md,
// "Output files"). Pure: formats numbers and makes plot specs, writes nothing.
#pragma once
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "config/config.h"
#include "report/report_model.h"
#include "results/limits.h"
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

/// The study's variants as declared in [study] (labels, P_max, k), not yet run: the breech
/// force scaled by each P_max_scale, then each recoil spring rate of k_values.
std::vector<Variant> plan_study(const config::Config& c);

struct Inputs {
  const config::Config* config = nullptr;
  const results::Assessment* assessment = nullptr;  ///< limits and status (none: no limits section rows)
  const sim::Result* main = nullptr;                ///< the configuration as given
  const results::RunMetrics* main_metrics = nullptr;
  const sim::Result* series = nullptr;  ///< the study's shot series
  const results::RunMetrics* series_metrics = nullptr;
  std::vector<Variant> variants;
  Animation animation;  ///< frames already written
  std::string version, date, command, config_hash;
};

ReportModel build_report(const Inputs& in);

/// The energy ledger of a run as (item, J) rows, ending with the largest balance residual.
std::vector<std::pair<std::string, double>> ledger_items(const sim::Result& r);

/// value(i) of every sample i in [t0, t1], thinned to about n points (plots need no more than
/// the pixels).
plot::Series thinned_series(const sim::Result& r, double t0, double t1, const std::string& label,
                            const std::function<double(size_t)>& value, size_t n = 3000);

/// A channel of the samples in [t0, t1] (phi, x_r, y_r, s, x_s, F_h, F_v, M_h, P_s, Q), SI,
/// thinned to about n points; and a time panel for it.
plot::Series channel_series(const model::Params& p, const sim::Result& r, const std::string& ch, double t0, double t1,
                            const std::string& label, size_t n = 3000);
plot::XYPanel channel_panel(const std::string& title, const std::string& ch, double t0, double t1);

/// The first shot's cycle window: from the shot to well after the return to battery.
double first_cycle_window(const sim::Result& r, double t_end);

/// A time panel whose y axis is `label` in dimension `dim` (a quantity that is no channel).
plot::XYPanel quantity_panel(const std::string& title, const std::string& label, units::Dim dim, double t0, double t1);

/// The first event of `type` in shot `shot`, or nullptr.
const sim::Event* first_event_of(const sim::Result& r, model::EventType type, int shot = 0);

/// The design limit of `metric` in [limits], if any (SI).
std::optional<double> design_limit(const config::Config& c, const std::string& metric);

/// pistol.action = "short_recoil": the action section (report/action.cc): the designer's checks
/// of the locked breech, the barrel's travel, tilt, speed and the lock load, the lock-up
/// timeline. std::nullopt under blowback.
std::optional<Section> action_section(const Inputs& in);

/// Numbers the sections in their order ("1. About this report", ...).
void number_sections(ReportModel& m);

/// The report's key statement about a failed run: what failed, when, and the state there.
Section failure_section(const results::Assessment& a);

/// The summary table of every metric with its limit and pass/fail (from `a`, may be null).
Table metrics_table(const results::Metrics& m, const results::Assessment* a);

/// The figures' PNG width: laid out at 170 mm (482 pt, the PDF's text width) and drawn at 3x,
/// so the HTML shows the same figure as the PDF, sharp on HiDPI screens.
inline constexpr int kFigureWidthPx = 1446;
inline constexpr double kFigureScale = kFigureWidthPx / 482.0;

/// Writes every figure of `m` as its PNG (Figure::png, relative to `report_dir`), kFigureWidthPx
/// wide at the figure's aspect. Throws OutputError.
void write_figure_pngs(const ReportModel& m, const std::string& report_dir);

}  // namespace recoil::report
