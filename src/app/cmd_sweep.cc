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
};

using Json = nlohmann::ordered_json;

// The grid's identity in shard.json: shards merge only with shards of the same grid.
Json sweep_study(const config::Config& base, const SweepArgs& a, std::size_t points) {
  const Json meta = run_meta(base, a.command);
  return {{"vary", a.vary}, {"points", points}, {"config", meta["config"]}, {"config_hash", meta["config_hash"]}};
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
  if (root) files::OutputPlan().directory(a.out_dir, "-o").check();  // a directory of the user's: before the sweep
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
  size_t failed = 0;
  for (const auto& p : r.points) failed += p.ok ? 0 : 1;
  const auto failed_per_rank = world.gather(std::to_string(failed));
  if (!root) return 0;
  failed = 0;
  for (const auto& f : failed_per_rank) failed += std::stoul(f);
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
  if (s) {
    Json sj = sensitivity_json(*s);
    sj["run"] = run_meta(base, a.command);
    files::write_atomic(out.path("sensitivity.json"), sj.dump(2) + "\n");
    const plot::Figure local = report::tornado_figure(*s);
    plot::write_png(local, out.path("sensitivity.png"), 1440, 1400, 2.0);
    written += ", sensitivity.json, sensitivity.png";
  }
  // The overlay and the swept-range tornado need every point, which only a single whole-grid
  // process holds (a shard or an MPI rank has its block; the traces stay there).
  if (shard_count == 0 && world.size() == 1) {
    const plot::Figure overlay = report::sweep_overlay_figure(r);
    plot::write_png(overlay, out.path("overlay.png"), 1440, 1000, 2.0);
    plot::write_pdf(overlay, out.path("overlay.pdf"), 720, 500);
    const plot::Figure tornado = report::tornado_figure(r, *s);
    // As tall as its bars need: a row of two panels per 2 metrics, a bar per swept key.
    const int tornado_rows = static_cast<int>((tornado.panels.size() + 1) / 2);
    const int tornado_h = std::clamp(2 * (50 + tornado_rows * (70 + 24 * static_cast<int>(r.keys.size()))), 400, 2800);
    plot::write_png(tornado, out.path("tornado.png"), 1440, tornado_h, 2.0);
    written += ", overlay.png, overlay.pdf, tornado.png";
  }
  if (shard_count) {
    const Json shard = {{"kind", "sweep"},
                        {"study", sweep_study(base, a, grid)},
                        {"shard", {{"index", shard_index}, {"count", shard_count}, {"first", first}, {"last", last}}}};
    files::write_atomic(out.path("shard.json"), shard.dump(2) + "\n");
    written += ", shard.json";
  }
  out.commit();
  progress.finish(a.out_dir + "/ (" + written + ")");
  if (failed)
    std::fprintf(stderr, "recoil: sweep: %zu of %zu points failed (see %s/sweep.csv)\n", failed,
                 static_cast<std::size_t>(last - first), a.out_dir.c_str());
  return 0;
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
  return {sub, [a] { return sweep(*a); }};
}

}  // namespace recoil::app
