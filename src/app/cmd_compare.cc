// recoil compare BASELINE.toml VARIANT.toml... [--set K=V]... [-o DIR] [--quiet]
// Runs each configuration as its report does (its own run and its study series), draws each at
// the same instants, and writes comparison.json, index.html, report.pdf and plots/ to DIR
// (written aside, renamed into place). A configuration whose run fails is compared up to its
// failure, and the command exits 3 after writing; --fail-on-limit: 5 when a design limit fails.
#include <algorithm>
#include <filesystem>
#include <optional>

#include "app/commands.h"
#include "app/pipeline.h"
#include "common/error.h"
#include "common/files.h"
#include "common/output_plan.h"
#include "common/staged_dir.h"
#include "render/gl/frames.h"
#include "report/animation.h"
#include "report/build.h"
#include "report/compare.h"
#include "report/html.h"
#include "report/pdf.h"

namespace recoil::app {
namespace {

namespace fs = std::filesystem;

struct Compared {
  Run main, series;
  results::Assessment assessment;
};

Compared run_compared(const config::Config& c) {
  sim::Options o;
  o.dt_out = c.report.dt_out;  // as `report`: the same metrics as its summary.json
  Run main = run_to_failure(c, o);
  config::Config sc = c;
  sc.params.shots = c.study.shots;
  sc.params.interval = c.study.interval;
  sim::Options so;
  so.dt_out = 1e-4;
  Run series = run_to_failure(sc, so);
  results::Assessment a = results::assess(main.metrics.run, limits_of(c));
  if (main.failure) {
    a = results::assess_failed(main.metrics.run, limits_of(c), *main.failure);
  } else if (series.failure) {
    a = results::assess_failed(main.metrics.run, limits_of(c), *series.failure);
    a.error = "shot series (" + std::to_string(c.study.shots) + " shots): " + a.error;
  }
  return {std::move(main), std::move(series), std::move(a)};
}

// The instants of the frames: the baseline's bullet exit, peak slide travel, the middle of its
// counter-recoil and its return to battery (those it has), in the first shot.
std::vector<double> frame_instants(const sim::Result& base) {
  auto first = [&](model::EventType type) -> std::optional<double> {
    for (const auto& e : base.events)
      if (e.shot == 0 && e.type == type) return e.t;
    return std::nullopt;
  };
  std::vector<double> t;
  using model::EventType;
  const auto exit = first(EventType::bullet_exit), peak = first(EventType::max_slide_travel),
             battery = first(EventType::battery);
  if (exit) t.push_back(*exit);
  if (peak) t.push_back(*peak);
  if (peak && battery) t.push_back(0.5 * (*peak + *battery));
  if (battery) t.push_back(*battery);
  if (t.empty()) t = {1e-3, 3e-3, 6e-3, 12e-3};
  std::sort(t.begin(), t.end());
  return t;
}

}  // namespace

int compare(const CompareArgs& a) {
  std::vector<config::Config> configs{load(a.baseline, a.sets)};
  for (const auto& v : a.variants) configs.push_back(load(v, a.sets));
  check_unique_names(configs);
  Progress progress("compare", a.quiet);

  std::vector<Compared> runs;
  for (size_t i = 0; i < configs.size(); ++i) {
    progress.update(i, configs.size(), "configurations simulated (" + configs[i].name + ")");
    runs.push_back(run_compared(configs[i]));
  }

  {
    files::OutputPlan plan;
    plan.directory(a.out_dir, "-o");
    a.gate.plan(plan);
    plan.check();
  }
  files::StagedDirectory dir(a.out_dir);
  const fs::path root(dir.path(""));
  std::error_code ec;
  fs::create_directories(root / "plots", ec);
  if (ec) throw OutputError("cannot create '" + (root / "plots").string() + "': " + ec.message());

  report::CompareInputs in;
  in.instants = frame_instants(runs.front().main.result);
  in.version = RECOIL_VERSION;
  in.date = today_utc();
  in.command = a.command;
  progress.update("drawing frames");
  {
    gl::OffscreenContext ctx;
    for (size_t i = 0; i < configs.size(); ++i) {
      const auto& c = configs[i];
      const scene::Geometry geometry = report::frame_geometry(c.params);
      scene::FrameOptions tile;
      tile.width = 640;
      tile.height = 360;
      tile.magnify = c.report.magnify;
      // The initial pose first (the ghost and the reference of the muzzle trace), then the instants.
      std::vector<double> times{0.0};
      times.insert(times.end(), in.instants.begin(), in.instants.end());
      const auto poses = report::poses_at(c.params, runs[i].main.result, times);
      const std::string sheet = "plots/frames_" + c.name + ".png";
      gl::write_contact_sheet(ctx, geometry, poses, tile, (root / sheet).string(), static_cast<int>(poses.size()));
      in.entries.push_back({&c, &runs[i].main.result, &runs[i].main.metrics, &runs[i].series.result,
                            &runs[i].series.metrics, &runs[i].assessment, sheet});
    }
  }
  progress.update("writing the report");
  const report::ReportModel model = report::build_comparison(in);
  report::write_figure_pngs(model, root.string());
  files::write_atomic((root / "comparison.json").string(), report::comparison_json(in).dump(2) + "\n");
  files::write_atomic((root / "index.html").string(), report::render_html(model, RECOIL_VERSION));
  report::write_pdf(model, root.string(), (root / "report.pdf").string());
  dir.commit();

  int code = 0;
  std::vector<results::JunitSuite> suites;
  for (size_t i = 0; i < configs.size(); ++i) {
    suites.push_back({configs[i].name, configs[i].source_path, runs[i].assessment, 0.0});
    if (runs[i].assessment.status == results::Status::FailedRun) {
      std::fprintf(stderr, "recoil: simulation failed: %s: %s (compared up to the failure)\n", configs[i].name.c_str(),
                   runs[i].assessment.error.c_str());
      code = 3;
    }
  }
  std::string written = a.out_dir + "/ (comparison.json, index.html, report.pdf)";
  code = a.gate.finish(suites, code, &written);
  progress.finish(written);
  return code;
}

Command register_compare(CLI::App& cli, const std::string& command_line) {
  auto a = std::make_shared<CompareArgs>();
  a->command = command_line;
  auto* sub = cli.add_subcommand(
      "compare", "compare a baseline configuration with variants: differing keys, metric deltas, limits, overlays");
  sub->add_option("baseline", a->baseline, "the baseline configuration TOML")->required();
  sub->add_option("variants", a->variants, "variant configuration TOML files")->required();
  sub->add_option("--set", a->sets, "override a key in every configuration: section.key=value (repeatable)");
  sub->add_option("-o,--output", a->out_dir, "output directory (default ./comparison)");
  sub->add_flag("-q,--quiet", a->quiet, "no progress lines on stderr");
  a->gate.add_options(sub, "one testsuite per configuration", "a design limit of any configuration fails");
  return {sub, [a] { return compare(*a); }};
}

}  // namespace recoil::app
