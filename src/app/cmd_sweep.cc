// recoil sweep CONFIG --vary K=V1,V2,... [--vary ...] [-o DIR]
// A full grid over the varied keys (analysis/sweep.h), run in parallel; writes sweep.csv (one
// row per point: varied values, every metric, drift, status), overlay plots of phi and x_r,
// and the normalised sensitivities of the main metrics (sensitivity.json, tornado.png).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "analysis/sweep.h"
#include "app/commands.h"
#include "app/pipeline.h"
#include "common/error.h"
#include "common/files.h"
#include "common/limits.h"
#include "common/progress.h"
#include "common/staged_dir.h"
#include "common/text.h"
#include "config/schema.h"
#include "render/plot/writers.h"
#include "results/output.h"

namespace recoil::app {
namespace {

struct SweepArgs {
  std::string config;
  std::vector<std::string> vary, sets;
  int jobs = 0;
  std::string out_dir = "sweep";
  std::string command;
  bool quiet = false;
};

using Json = nlohmann::ordered_json;

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return out + "\"";
}

std::string number_cell(std::optional<double> v) { return v && std::isfinite(*v) ? text::shortest(*v) : ""; }

// sweep.csv: varied values (SI), every metric of metric_table, drift, status, reason.
std::string sweep_csv(const analysis::SweepResult& r) {
  std::string out;
  for (const auto& k : r.keys) out += k + ",";
  for (const auto& m : results::metric_table()) out += std::string(m.name) + ",";
  out += "drift,status,reason\n";
  for (const auto& p : r.points) {
    for (double v : p.values) out += text::shortest(v) + ",";
    for (const auto& m : results::metric_table())
      out += (p.ok ? number_cell(results::metric_value(p.metrics.run, m.name)) : "") + ",";
    out += (p.ok ? number_cell(p.metrics.drift) : "") + ",";
    out += p.ok ? "ok," : "failed," + csv_cell(p.reason);
    out += "\n";
  }
  return out;
}

std::string point_label(const analysis::SweepResult& r, const analysis::SweepPoint& p) {
  std::string s;
  for (size_t i = 0; i < r.keys.size(); ++i) s += (i ? ", " : "") + r.keys[i] + " = " + p.text[i];
  return s;
}

plot::Figure overlay_figure(const analysis::SweepResult& r) {
  plot::Figure fig;
  fig.title = "Sweep: climb and receiver travel of every point";
  plot::XYPanel phi, x_r;
  phi.title = "climb";
  phi.x = x_r.x = {"t", units::Dim::Time, {}, {}};
  phi.y = {"phi", units::Dim::Angle, {}, {}};
  x_r.title = "receiver travel";
  x_r.y = {"x_r", units::Dim::Length, {}, {}};
  for (const auto& p : r.points) {
    if (!p.ok) continue;
    const std::string label = point_label(r, p);
    phi.series.push_back({label, p.t, p.phi, plot::SeriesStyle::Line, -1, 1.2, false});
    x_r.series.push_back({label, p.t, p.x_r, plot::SeriesStyle::Line, -1, 1.2, false});
  }
  fig.panels = {phi, x_r};
  size_t failed = 0;
  for (const auto& p : r.points) failed += p.ok ? 0 : 1;
  if (failed) fig.caption = std::to_string(failed) + " failed point(s) not shown: see sweep.csv";
  return fig;
}

Json sensitivity_json(const analysis::SensitivityResult& s) {
  Json j;
  j["rel_step"] = s.rel_step;
  j["shots"] = s.shots;
  j["definition"] = "S = d ln(metric) / d ln(param) = (M(p (1+h)) - M(p (1-h))) / (M(p) (ln(1+h) - ln(1-h)))";
  j["metrics"] = s.metrics;
  Json nominal = Json::object();
  for (size_t q = 0; q < s.metrics.size(); ++q) nominal[s.metrics[q]] = results::number_or_null(s.nominal[q]);
  j["nominal"] = nominal;
  Json rows = Json::array();
  for (const auto& r : s.rows) {
    Json sj = Json::object();
    for (size_t q = 0; q < s.metrics.size(); ++q) sj[s.metrics[q]] = results::number_or_null(r.s[q]);
    Json row{{"key", r.key}, {"value", r.value}, {"s", sj}};
    if (!r.note.empty()) row["note"] = r.note;
    rows.push_back(row);
  }
  j["params"] = rows;
  j["wall_time_s"] = source_date_epoch() ? 0.0 : s.wall_time_s;
  return j;
}

// One tornado panel per metric: its relative change at -h and +h of each parameter, the ten
// largest first.
plot::Figure tornado_figure(const analysis::SensitivityResult& s) {
  plot::Figure fig;
  fig.title =
      "Sensitivity: change of each metric for a " + text::shortest(100 * s.rel_step) + " % change of one parameter";
  for (size_t q = 0; q < s.metrics.size(); ++q) {
    plot::BarPanel panel;
    panel.title = s.metrics[q];
    panel.value = {"relative change", units::Dim::None, {}, {}};
    panel.low_label = "-" + text::shortest(100 * s.rel_step) + " %";
    panel.high_label = "+" + text::shortest(100 * s.rel_step) + " %";
    std::vector<const analysis::SensitivityRow*> rows;
    for (const auto& r : s.rows)
      if (r.s[q]) rows.push_back(&r);
    std::stable_sort(rows.begin(), rows.end(),
                     [&](auto* a, auto* b) { return std::abs(*a->s[q]) > std::abs(*b->s[q]); });
    if (rows.size() > 10) rows.resize(10);
    const double m0 = *s.nominal[q];
    for (auto* r : rows) panel.rows.push_back({r->key, *r->low[q] / m0 - 1.0, *r->high[q] / m0 - 1.0});
    if (!panel.rows.empty()) fig.panels.emplace_back(std::move(panel));
  }
  fig.columns = 2;
  return fig;
}

int sweep(const SweepArgs& a) {
  const config::Config base = load(a.config, a.sets);
  std::vector<analysis::SweepAxis> axes;
  for (const auto& v : a.vary) axes.push_back(analysis::parse_vary(v));
  double points = 1;
  for (const auto& axis : axes) points *= static_cast<double>(axis.values.size());
  enforce("--vary: the grid", points, "points", "max_sweep_points", base.run_limits.max_sweep_points);
  auto make_config = [&](const std::vector<std::string>& extra) {
    auto sets = a.sets;
    sets.insert(sets.end(), extra.begin(), extra.end());
    return load(a.config, sets);
  };
  analysis::SweepOptions o;
  o.threads = a.jobs;
  o.build_model = build_model;
  files::check_replaceable(a.out_dir);  // refuse a directory of the user's before the sweep, not after
  Progress progress("sweep", a.quiet);
  o.progress = [&](size_t done, size_t total) { progress.update(done, total, "points"); };
  const auto r = analysis::sweep(axes, make_config, o);
  progress.update("sensitivities");

  // Sensitivities over the report study's series, so that the drift is defined.
  const config::Config study = make_config(
      {"series.shots=" + std::to_string(base.study.shots), "series.interval=" + text::shortest(base.study.interval)});
  analysis::SweepOptions so;
  so.threads = a.jobs;
  so.build_model = build_model;
  const auto s = analysis::sensitivities(study, so);

  files::StagedDirectory out(a.out_dir);
  files::write_atomic(out.path("sweep.csv"), sweep_csv(r));
  Json sj = sensitivity_json(s);
  sj["run"] = run_meta(base, a.command);
  files::write_atomic(out.path("sensitivity.json"), sj.dump(2) + "\n");
  const plot::Figure overlay = overlay_figure(r);
  plot::write_png(overlay, out.path("overlay.png"), 1440, 1000, 2.0);
  plot::write_pdf(overlay, out.path("overlay.pdf"), 720, 500);
  const plot::Figure tornado = tornado_figure(s);
  plot::write_png(tornado, out.path("tornado.png"), 1440, 1400, 2.0);
  out.commit();
  progress.finish(a.out_dir + "/ (sweep.csv, sensitivity.json, overlay.png, overlay.pdf, tornado.png)");

  size_t failed = 0;
  for (const auto& p : r.points) failed += p.ok ? 0 : 1;
  if (failed)
    std::fprintf(stderr, "recoil: sweep: %zu of %zu points failed (see %s/sweep.csv)\n", failed, r.points.size(),
                 a.out_dir.c_str());
  return 0;
}

}  // namespace

Command register_sweep(CLI::App& cli, const std::string& command_line) {
  auto a = std::make_shared<SweepArgs>();
  a->command = command_line;
  auto* sub = cli.add_subcommand("sweep", "parametric study: a full grid over some keys, and sensitivities");
  sub->add_option("config", a->config, "configuration TOML")->required();
  sub->add_option("--vary", a->vary, "key and values: section.key=V1,V2,... (units allowed; repeatable)")->required();
  sub->add_option("--set", a->sets, "override a key: section.key=value (repeatable)");
  sub->add_option("-j,--jobs", a->jobs, "threads (default: all cores)")->check(CLI::Range(0, 256));
  sub->add_option("-o,--output", a->out_dir, "output directory (default ./sweep)");
  sub->add_flag("-q,--quiet", a->quiet, "no progress lines on stderr");
  return {sub, [a] { return sweep(*a); }};
}

}  // namespace recoil::app
