// recoil sweep CONFIG --vary K=V1,V2,... [--vary ...] [-o DIR]
// A full grid over the varied keys (analysis/sweep.h), run in parallel; writes sweep.csv (one
// row per point: varied values, every metric, drift, status), overlay plots of phi and x_r,
// the tornado chart of the swept keys over their ranges (tornado.png) and the normalised
// sensitivities of the main metrics to every parameter (sensitivity.json, sensitivity.png).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <tuple>

#include "analysis/sweep.h"
#include "app/analysis_json.h"
#include "app/commands.h"
#include "app/limit_gate.h"
#include "app/montecarlo_files.h"
#include "app/mpi_world.h"
#include "app/pipeline.h"
#include "common/error.h"
#include "common/files.h"
#include "common/limits.h"
#include "common/output_plan.h"
#include "common/progress.h"
#include "common/staged_dir.h"
#include "common/text.h"
#include "config/schema.h"
#include "render/plot/writers.h"
#include "report/sweep_figures.h"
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
  std::string shard;
  LimitGate gate;  ///< --junit (one testsuite per point), --fail-on-limit
};

using Json = nlohmann::ordered_json;

// The grid's identity in shard.json: shards merge only with shards of the same grid.
Json sweep_study(const config::Config& base, const SweepArgs& a, std::size_t points) {
  const Json meta = run_meta(base, a.command);
  return {{"vary", a.vary}, {"points", points}, {"config", meta["config"]}, {"config_hash", meta["config_hash"]}};
}

// The JUnit testsuite of each point: "<name> [key=value, ...]", its limits checked against its
// metrics (a failed point is a failed run).
std::vector<results::JunitSuite> point_suites(const config::Config& base, const analysis::SweepResult& r) {
  std::vector<results::JunitSuite> suites;
  const auto limits = limits_of(base);
  for (const auto& p : r.points) {
    std::string name = base.name + " [";
    for (size_t k = 0; k < r.keys.size(); ++k) name += (k ? ", " : "") + r.keys[k] + "=" + p.text[k];
    suites.push_back({name + "]", base.source_path,
                      p.ok ? results::assess(p.metrics.run, limits) : results::assess({}, limits, p.reason), 0.0});
  }
  return suites;
}

// sensitivity.json and sensitivity.png into `out`; a nominal run that failed is written as such
// (status failed_run and its error, every S null) and has no figure. Returns what was written.
std::string write_sensitivities(files::StagedDirectory& out, const analysis::SensitivityResult& s,
                                const config::Config& base, const std::string& command) {
  Json sj = sensitivity_json(s);
  sj["run"] = run_meta(base, command);
  if (!s.failure.empty()) {
    sj["status"] = "failed_run";
    sj["error"] = s.failure;
  }
  files::write_atomic(out.path("sensitivity.json"), sj.dump(2) + "\n");
  if (!s.failure.empty()) return ", sensitivity.json (the base design failed)";
  plot::write_png(report::tornado_figure(s), out.path("sensitivity.png"), 1440, 1400, 2.0);
  return ", sensitivity.json, sensitivity.png";
}

// The overlay and the swept-range tornado (a whole grid in one process: they need every point's
// traces). Returns what was written.
std::string write_sweep_figures(files::StagedDirectory& out, const analysis::SweepResult& r,
                                const analysis::SensitivityResult& s) {
  const plot::Figure overlay = report::sweep_overlay_figure(r);
  plot::write_png(overlay, out.path("overlay.png"), 1440, 1000, 2.0);
  plot::write_pdf(overlay, out.path("overlay.pdf"), 720, 500);
  const plot::Figure tornado = report::tornado_figure(r, s);
  // As tall as its bars need: a row of two panels per 2 metrics, a bar per swept key.
  const int tornado_rows = static_cast<int>((tornado.panels.size() + 1) / 2);
  const int tornado_h = std::clamp(2 * (50 + tornado_rows * (70 + 24 * static_cast<int>(r.keys.size()))), 400, 2800);
  plot::write_png(tornado, out.path("tornado.png"), 1440, tornado_h, 2.0);
  return ", overlay.png, overlay.pdf, tornado.png";
}

int sweep_run(const SweepArgs& a, const MpiWorld& world) {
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
  o.drawn_traces = report::kMaxLines;  // the overlay's lines (memory model)
  const bool root = world.rank() == 0;
  if (!a.gate.junit.empty() && world.size() > 1)
    throw InputError(
        "--junit: not under mpirun with several ranks (each rank holds its own points); run --shard i/N "
        "instead, or write the JUnit file from a single process");
  if (root) {  // a directory of the user's: before the sweep
    files::OutputPlan plan;
    plan.directory(a.out_dir, "-o");
    a.gate.plan(plan);
    plan.check();
  }
  // --shard i/N: the i-th of N contiguous blocks of grid points; several MPI ranks split
  // the block again into contiguous parts, gathered in rank order on rank 0.
  int shard_index = 0, shard_count = 0;
  std::uint64_t first = 0, last = static_cast<std::uint64_t>(points);
  const std::size_t grid = static_cast<std::size_t>(last);
  if (!a.shard.empty()) std::tie(first, last) = mc::shard_range(a.shard, last, "grid points", shard_index, shard_count);
  const auto rank = static_cast<std::uint64_t>(world.rank()), ranks = static_cast<std::uint64_t>(world.size());
  o.first = first + (last - first) * rank / ranks;
  o.last = first + (last - first) * (rank + 1) / ranks;
  Progress progress("sweep", a.quiet || !root);
  o.progress = [&](size_t done, size_t total) { progress.update(done, total, "points"); };
  const auto r = analysis::sweep(axes, make_config, o);
  std::vector<results::SweepRow> rows;
  for (const auto& p : r.points) rows.push_back({p.values, p.ok ? &p.metrics : nullptr, p.reason});
  const std::string mine = results::sweep_csv(r.keys, rows);
  const size_t header_end = mine.find('\n') + 1;
  const auto parts = world.gather(mine.substr(header_end));
  const std::vector<results::JunitSuite> suites = point_suites(base, r);
  size_t failed = 0, over_limit = 0;
  for (const auto& p : r.points) failed += p.ok ? 0 : 1;
  for (const auto& sj : suites) over_limit += fails_limits(sj.assessment) ? 1 : 0;
  const auto failed_per_rank = world.gather(std::to_string(failed) + " " + std::to_string(over_limit));
  if (!root) return 0;
  failed = over_limit = 0;
  for (const auto& f : failed_per_rank) {
    const size_t space = f.find(' ');
    failed += std::stoul(f.substr(0, space));
    over_limit += std::stoul(f.substr(space + 1));
  }
  std::string csv = mine.substr(0, header_end);
  for (const auto& p : parts) csv += p;

  // The sensitivities do not depend on the grid: a shard run computes them in shard 1 only.
  const bool with_sensitivities = shard_count == 0 || shard_index == 1;
  if (with_sensitivities) progress.update("sensitivities");

  // Sensitivities over the report study's series, so that the drift is defined.
  const config::Config study = make_config(
      {"series.shots=" + std::to_string(base.study.shots), "series.interval=" + text::shortest(base.study.interval)});
  analysis::SweepOptions so;
  so.threads = a.jobs;
  so.build_model = build_model;
  std::optional<analysis::SensitivityResult> s;
  if (with_sensitivities) s = analysis::sensitivities(study, so);

  files::StagedDirectory out(a.out_dir);
  files::write_atomic(out.path("sweep.csv"), csv);
  std::string written = "sweep.csv";
  if (s) written += write_sensitivities(out, *s, base, a.command);
  // The overlay and the swept-range tornado need every point, which only a single whole-grid
  // process holds (a shard or an MPI rank has its block; the traces stay there).
  if (shard_count == 0 && world.size() == 1) written += write_sweep_figures(out, r, *s);
  if (shard_count) {
    const Json shard = {{"kind", "sweep"},
                        {"study", sweep_study(base, a, grid)},
                        {"shard", {{"index", shard_index}, {"count", shard_count}, {"first", first}, {"last", last}}}};
    files::write_atomic(out.path("shard.json"), shard.dump(2) + "\n");
    written += ", shard.json";
  }
  out.commit();
  // The base design's failure is the finding: said even with --quiet, like any error.
  const bool base_failed = s && !s->failure.empty();
  if (base_failed)
    std::fprintf(stderr,
                 "recoil: simulation failed: the base design (%s as given, %d shots of the study series): %s; the "
                 "points were run and written, the sensitivities are undefined (%s/sensitivity.json)\n",
                 base.name.c_str(), base.study.shots, s->failure.c_str(), a.out_dir.c_str());
  if (failed)
    std::fprintf(stderr, "recoil: sweep: %zu of %zu points failed (see %s/sweep.csv)\n", failed,
                 static_cast<std::size_t>(last - first), a.out_dir.c_str());
  const int code = a.gate.finish(suites, base_failed ? 3 : 0, &written);
  progress.finish(a.out_dir + "/ (" + written + ")");
  if (code == 0 && a.gate.fail_on_limit && over_limit)
    return 5;  // points of other ranks over a limit (this rank's are in its suites)
  return code;
}

int sweep(const SweepArgs& a) {
  MpiWorld world;
  return world.run([&] { return sweep_run(a, world); });
}

}  // namespace

Command register_sweep(CLI::App& cli, const std::string& command_line) {
  auto a = std::make_shared<SweepArgs>();
  a->command = command_line;
  auto* sub = cli.add_subcommand("sweep", "parametric study: a full grid over some keys, and sensitivities");
  sub->add_option("config", a->config, "configuration TOML")->required();
  sub->add_option("--vary", a->vary, "key and values: section.key=V1,V2,... (units allowed; repeatable)")->required();
  sub->add_option("--set", a->sets, "override a key: section.key=value (repeatable)");
  sub->add_option("-j,--jobs", a->jobs, "threads (default: all cores)")
      ->check(in_range(0, 256, Low::Closed, Whole::Yes));
  sub->add_option("-o,--output", a->out_dir, "output directory (default ./sweep)");
  sub->add_flag("-q,--quiet", a->quiet, "no progress lines on stderr");
  sub->add_option("--shard", a->shard,
                  "run only the i-th of N contiguous blocks of grid points (1-based) and write a partial result "
                  "for recoil merge");
  a->gate.add_options(sub, "one testsuite per grid point",
                      "a design limit fails at any grid point (a point that fails to run fails its limits)");
  return {sub, [a] { return sweep(*a); }};
}

}  // namespace recoil::app
