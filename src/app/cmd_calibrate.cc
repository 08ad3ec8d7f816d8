// recoil calibrate CONFIG --data FILE.csv [--data ...] [--fit K1,K2,...] [-o DIR]
// Fits the model to measurement files (analysis/calibrate.h) and writes calibration.json,
// calibrated.toml and the fit plot (the paper's Fig. 7) to DIR, which appears whole.
// A fit that does not converge still writes its outputs, says so, and exits 3; a converged
// fit exits 0, also a misfit (not at the noise level: said on stderr and in calibration.json).
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string_view>

#include "analysis/calibrate.h"
#include "app/analysis_json.h"
#include "app/commands.h"
#include "app/pipeline.h"
#include "common/error.h"
#include "common/files.h"
#include "common/output_plan.h"
#include "common/staged_dir.h"
#include "common/text.h"
#include "config/schema.h"
#include "config/toml_writer.h"
#include "model/channels.h"
#include "render/plot/writers.h"
#include "results/output.h"

namespace recoil::app {
namespace {

// The name of calibrated.toml's design: "<name>-calibrated", the base name cut so that the whole
// stays within the 64 characters of a name (files::output_name_problem), so that `recoil compare
// base.toml calibrated.toml` compares two designs of different names.
std::string calibrated_name(const std::string& base) {
  constexpr std::string_view kSuffix = "-calibrated";
  constexpr size_t kMaxName = 64;
  return base.substr(0, kMaxName - kSuffix.size()) + std::string(kSuffix);
}

struct CalibrateArgs {
  std::string config;
  std::vector<std::string> data, sets;
  std::string fit;               // "K1,K2,..."; empty: the default set
  bool time_offset = false;      // accepted for old command lines: offsets are fitted by default
  bool fix_time_offset = false;  // --fix-time-offset: no offset fitted
  int starts = 8;
  double budget = 300;
  std::string solver = "own";
  int max_iterations = 60;
  int jobs = 0;
  std::string out_dir = "calibration";
  std::string command;
  bool quiet = false;
};

// Every k-th point, so that a long record stays legible (markers) and light (lines).
std::vector<double> thin(const std::vector<double>& v, size_t most) {
  const size_t k = std::max<size_t>(1, (v.size() + most - 1) / most);
  std::vector<double> out;
  for (size_t i = 0; i < v.size(); i += k) out.push_back(v[i]);
  return out;
}

// The paper's Fig. 7: per channel, measured markers over the model line, bullet exit marked.
plot::Figure fit_figure(const std::vector<analysis::Experiment>& e, const analysis::CalibrationResult& r) {
  plot::Figure fig;
  fig.title = "Calibration: measured (markers) and fitted model (lines)";
  fig.caption = "nrmse in noise units (1 = fitted to the noise); " + r.reason;
  std::vector<std::string> all;
  for (const auto& x : e) all.insert(all.end(), x.data.channels.begin(), x.data.channels.end());
  for (const auto& name : model::ordered_channels(all)) {
    plot::XYPanel panel;
    panel.x = {"t", units::Dim::Time, {}, {}};
    panel.y = {name, model::find_channel(name)->row->dim, {}, {}};
    for (size_t f = 0; f < e.size(); ++f) {
      const int c = e[f].data.column(name);
      if (c < 0) continue;
      const auto& ff = r.files[f];
      const std::string tag = e.size() > 1 ? ff.name + " " : "";
      plot::Series measured{tag + "measured",
                            thin(e[f].data.t, 400),
                            thin(e[f].data.values[c], 400),
                            plot::SeriesStyle::Markers,
                            static_cast<int>(2 * f),
                            1.0,
                            false};
      // The model line over the data's window only.
      std::vector<double> mt, mv;
      for (size_t i = 0; i < ff.model_t.size(); ++i)
        if (ff.model_t[i] >= e[f].data.t.front() && ff.model_t[i] <= e[f].data.t.back())
          mt.push_back(ff.model_t[i]), mv.push_back(ff.model_values[c][i]);
      plot::Series model{
          tag + "model", thin(mt, 4000), thin(mv, 4000), plot::SeriesStyle::Line, static_cast<int>(2 * f + 1),
          1.4,           false};
      panel.series.push_back(std::move(measured));
      panel.series.push_back(std::move(model));
      if (panel.markers.empty())
        for (double t : ff.bullet_exits)
          if (t >= e[f].data.t.front() && t <= e[f].data.t.back()) panel.markers.push_back({t, "bullet exit"});
      panel.title += (panel.title.empty() ? name + ": nrmse " : ", ") +
                     text::shortest(std::round(ff.channels[c].nrmse * 100) / 100);
    }
    if (!panel.series.empty()) fig.panels.emplace_back(std::move(panel));
  }
  fig.columns = fig.panels.size() > 1 ? 2 : 1;
  return fig;
}

// The fit figure's page: two panels a row, 190 pt each; fit.png is drawn at twice that.
struct FigureSize {
  double w_pt, h_pt;
};
FigureSize fit_figure_size(size_t panels) {
  const size_t rows_of_two = (panels + 1) / 2;  // two panels a row, the last row possibly half full
  const auto rows = static_cast<double>(rows_of_two);
  return {720, 80 + 190 * rows};
}
constexpr double kPngScale = 2.0;
constexpr double kMaxPngSide = 32767;  // Cairo's largest image side (px)

// The channels of the fit figure (one panel each), checked before the fit: past what one PNG
// can hold, fit.png could not be written after all the work.
void check_figure_fits(const std::vector<analysis::Experiment>& e) {
  std::vector<std::string> all;
  for (const auto& x : e) all.insert(all.end(), x.data.channels.begin(), x.data.channels.end());
  const size_t channels = model::ordered_channels(all).size();
  size_t most = 0;
  while (kPngScale * fit_figure_size(most + 1).h_pt <= kMaxPngSide) ++most;
  if (channels > most)
    throw InputError("--data: " + std::to_string(channels) + " channels in the measurement files, more than the " +
                     std::to_string(most) + " the fit figure (fit.png, one panel each) can show; calibrate with " +
                     "fewer channels at a time");
}

int calibrate(const CalibrateArgs& a) {
  const config::Config base = load(a.config, a.sets);

  const std::vector<analysis::Experiment> experiments = load_experiments(a.config, a.sets, a.data);

  analysis::CalibrationOptions o;
  if (!a.fit.empty()) o.fit = split_list(a.fit);
  o.fit = analysis::resolve_fit_keys(o.fit);
  o.fit_time_offset = !a.fix_time_offset;
  o.starts = a.starts;
  o.profile_loose = true;  // a user reads these intervals: the loose ones from their profiles
  o.wall_budget_s = a.budget;
  o.threads = a.jobs;
  o.solver.max_iterations = a.max_iterations;
  o.solver.solver = a.solver == "eigen" ? analysis::Solver::Eigen : analysis::Solver::ProjectedLM;
  o.build_model = build_model;
  Progress progress("calibrate", a.quiet);
  o.solver.progress = [&](int it, double cost, double) {
    progress.update("iteration " + std::to_string(it) + ", cost " + text::shortest(cost));
  };

  check_figure_fits(experiments);
  files::OutputPlan().directory(a.out_dir, "-o").check();  // refuse a directory of the user's before the fit
  const auto r = analysis::calibrate(experiments, o);
  note_files(r.files);

  for (const auto& f : r.files)
    if (!f.model_error.empty())
      std::fprintf(stderr, "recoil: note: %s: the fitted model could not be simulated for the plot: %s\n",
                   f.name.c_str(), f.model_error.c_str());

  // Outputs, whole or not at all; also for a fit that did not converge (the best point).
  files::StagedDirectory out(a.out_dir);
  config::Config fitted = analysis::apply_fit(base, r);
  fitted.name = calibrated_name(base.name);
  files::write_atomic(out.path("calibration.json"), calibration_json(r, run_meta(base, a.command)).dump(2) + "\n");
  files::write_atomic(out.path("calibrated.toml"), config::to_toml(fitted));
  const plot::Figure fig = fit_figure(experiments, r);
  const auto [w_pt, h_pt] = fit_figure_size(fig.panels.size());
  plot::write_png(fig, out.path("fit.png"), static_cast<int>(kPngScale * w_pt), static_cast<int>(kPngScale * h_pt),
                  kPngScale);
  plot::write_pdf(fig, out.path("fit.pdf"), w_pt, h_pt);
  out.commit();
  progress.finish(a.out_dir + "/ (calibration.json, calibrated.toml, fit.png, fit.pdf)");

  std::fprintf(
      stderr, "recoil: calibrate: %d of %zu start(s) reached the best basin (best: start %d, %s)\n",
      r.starts_in_best_basin, r.starts.size(), r.best_start,
      r.best_start < static_cast<int>(r.starts.size()) ? r.starts[static_cast<size_t>(r.best_start)].kind.c_str() : "");
  if (r.misfit) {
    std::string where;
    for (const auto& c : r.cells)
      if (c.misfit)
        where += (where.empty() ? "" : ", ") + c.channel + " in " + std::string(model::name(c.phase)) + " (rms " +
                 text::shortest(std::round(c.nrmse * 100) / 100) + ")";
    for (const auto& f : r.files)
      if (f.offset_at_bound)
        where += (where.empty() ? "" : ", ") + std::string("the time offset of ") + f.name + " (" +
                 text::shortest(*f.time_offset * 1e6) + " us, on its bound)";
    std::fprintf(stderr,
                 "recoil: note: misfit: the fit is not at the noise level in %s; its intervals are not valid "
                 "(calibration.json: chi2_cells)\n",
                 where.c_str());
  }
  if (!r.converged) {
    std::string best;
    for (const auto& p : r.params) best += (best.empty() ? "" : ", ") + p.key + " = " + text::shortest(p.value);
    std::fprintf(stderr, "recoil: calibration did not converge: %s; best point found (cost %s): %s; written to %s\n",
                 r.reason.c_str(), text::shortest(r.cost).c_str(), best.c_str(), a.out_dir.c_str());
    return 3;
  }
  return 0;
}

}  // namespace

Command register_calibrate(CLI::App& cli, const std::string& command_line) {
  auto a = std::make_shared<CalibrateArgs>();
  a->command = command_line;
  auto* sub =
      cli.add_subcommand("calibrate", "fit model parameters to measurement files (output error, Levenberg-Marquardt)");
  sub->add_option("config", a->config, "configuration TOML (the start point and everything not fitted)")->required();
  sub->add_option("--data", a->data,
                  "measurement file (CSV; format: docs/measurement-files.md); repeat to fit several jointly")
      ->required();
  sub->add_option("--fit", a->fit,
                  "keys to fit, comma-separated (default: k_c1,b_c1,b_c2,k_hx,k_hy,k_hphi,b_hx,b_hy,b_hphi)");
  sub->add_option("--set", a->sets, "override a key: section.key=value (repeatable)");
  sub->add_flag("--time-offset", a->time_offset,
                "fit one time offset per file, bounded to +-50 us (the default; kept for old command lines)");
  sub->add_flag("--fix-time-offset", a->fix_time_offset, "fit no time offset (the files' clocks are taken as exact)");
  sub->add_option("--starts", a->starts,
                  "start points of the global search (default 8; 1: the configuration's values only)")
      ->check(in_range(1, 256, Low::Closed, Whole::Yes));
  sub->add_option("--budget", a->budget, "wall-time budget in seconds (default 300): then the best point so far")
      ->check(in_range(0, kMaxBudgetS, Low::Open, Whole::No, "s"));
  sub->add_option("--solver", a->solver, "least-squares solver: own (projected LM, default) or eigen")
      ->check(CLI::IsMember({"own", "eigen"}));
  sub->add_option("--max-iterations", a->max_iterations, "Jacobian evaluations at most (default 60)")
      ->check(in_range(1, 10000, Low::Closed, Whole::Yes));
  sub->add_option("-j,--jobs", a->jobs, "threads (default: all cores)")
      ->check(in_range(0, 256, Low::Closed, Whole::Yes));
  sub->add_option("-o,--output", a->out_dir, "output directory (default ./calibration)");
  sub->add_flag("-q,--quiet", a->quiet, "no progress lines on stderr");
  return {sub, [a] { return calibrate(*a); }};
}

}  // namespace recoil::app
