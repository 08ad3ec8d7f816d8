// `recoil report`: one configuration -> simulation runs -> frames and plots -> HTML and PDF,
// written aside and renamed into place (docs/interface.md, "Output files"). A run that fails part-way is
// reported with its trajectory up to the failure (status failed_run).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <future>
#include <memory>

#include "app/pipeline.h"
#include "common/error.h"
#include "common/files.h"
#include "common/staged_dir.h"
#include "config/loader.h"
#include "render/gl/frames.h"
#include "report/animation.h"
#include "report/build.h"
#include "report/compare.h"
#include "report/html.h"
#include "report/pdf.h"
#include "results/output.h"

namespace recoil::app {
namespace {

namespace fs = std::filesystem;

report::Variant run_variant(const config::Config& c, report::Variant v) {
  config::Config vc = c;
  vc.params.P_max = v.P_max;
  vc.params.k = v.k;
  vc.params.shots = c.study.shots;
  vc.params.interval = c.study.interval;
  sim::Options o;
  o.dt_out = 1e-4;
  try {
    Run r = run(vc, o);
    v.result = std::move(r.result);
    v.metrics = std::move(r.metrics);
  } catch (const SimulationError& e) {
    v.failure = e.what();
  }
  return v;
}

// The report's timeseries.csv: every sample at a report.dt_out of kCsvStep or more, else every
// k-th (k = kCsvStep / dt_out) so the file stays about 0.5 MB per 250 ms shot; the full rate is
// `recoil simulate --dt-out S -o FILE.csv` (docs/interface.md).
constexpr double kCsvStep = 1e-4;

sim::Result csv_samples(const sim::Result& r, double dt_out) {
  sim::Result out;
  const auto every = static_cast<size_t>(std::max(1.0, std::floor(kCsvStep / dt_out * (1.0 + 1e-9))));
  out.samples.reserve(r.samples.size() / every + 1);
  // A locked breech's barrel samples (s_b, theta_b, lambda, ...) go with their samples.
  const bool barrel = r.barrel.size() == r.samples.size();
  auto keep = [&](size_t i) {
    out.samples.push_back(r.samples[i]);
    if (barrel) out.barrel.push_back(r.barrel[i]);
  };
  for (size_t i = 0; i < r.samples.size(); i += every) keep(i);
  if (every > 1 && !r.samples.empty() && (r.samples.size() - 1) % every) keep(r.samples.size() - 1);
  return out;
}

// The runs of a report: the configuration as given, its shot series, the study variants, and
// the assessment against [limits].
struct ReportRuns {
  Run main, series;
  std::vector<report::Variant> variants;
  results::Assessment assessment;
};

ReportRuns simulate_report(const config::Config& c) {
  // The first two runs are the design itself: when one fails, the report shows it up to the failure.
  sim::Options o;
  o.dt_out = c.report.dt_out;
  config::Config series_cfg = c;
  series_cfg.params.shots = c.study.shots;
  series_cfg.params.interval = c.study.interval;
  sim::Options so;
  so.dt_out = 1e-4;
  // Sizes first ([limits.run]): nothing runs when the report could not be built.
  config::check_output_size(c, o.dt_out, "report.dt_out");
  config::check_output_size(series_cfg, so.dt_out, "the study's output step");
  ReportRuns out{run_to_failure(c, o), run_to_failure(series_cfg, so), {}, {}};
  for (auto& v : report::plan_study(c)) out.variants.push_back(run_variant(c, std::move(v)));

  out.assessment = results::assess(out.main.metrics.run, limits_of(c));
  if (out.main.failure) {
    out.assessment = results::assess_failed(out.main.metrics.run, limits_of(c), *out.main.failure);
  } else if (out.series.failure) {
    out.assessment = results::assess_failed(out.main.metrics.run, limits_of(c), *out.series.failure);
    out.assessment.error = "shot series (" + std::to_string(c.study.shots) + " shots): " + out.assessment.error;
  }
  return out;
}

}  // namespace

results::Assessment write_report(const config::Config& c, const std::string& out_dir, const std::string& command,
                                 Progress* progress) {
  auto stage = [&](const std::string& what) {
    if (progress) progress->update(c.name + ": " + what);
  };
  stage("simulating");
  ReportRuns runs = simulate_report(c);
  const Run& main = runs.main;
  const Run& series = runs.series;
  results::Assessment& assessment = runs.assessment;

  std::error_code ec;  // out_dir exists: `report` made it a collection (files::make_collection) first
  report::FramePlan frames = report::plan_frames(c.params, c.report, main.result);
  files::StagedDirectory dir(out_dir + "/" + c.name);
  const fs::path root(dir.path(""));
  fs::create_directories(root / "plots", ec);
  if (!frames.poses.empty()) fs::create_directories(root / "frames", ec);
  if (ec) throw OutputError("cannot create '" + (root / "plots").string() + "': " + ec.message());

  // Frames on a second thread (OSMesa) while the figures are drawn here (Cairo).
  stage("drawing frames and figures");
  const std::string ffmpeg = frames.poses.empty() ? "" : gl::find_ffmpeg();
  if (!ffmpeg.empty()) frames.animation.video = "animation.mp4";
  const scene::Geometry geometry = report::frame_geometry(c.params);
  scene::FrameOptions fo;
  fo.width = c.report.width;
  fo.height = c.report.height;
  fo.magnify = c.report.magnify;
  // The contact sheet first: the PDF needs only it, so the PDF is composed while the frames
  // are still being drawn.
  std::string video_stopped;  // why the MP4 was left out (a hung ffmpeg), set by the frames thread
  std::promise<void> sheet_written;
  std::future<void> sheet_done, frames_done;
  if (!frames.poses.empty()) sheet_done = sheet_written.get_future();
  if (!frames.poses.empty())
    frames_done = std::async(std::launch::async, [&] {
      std::unique_ptr<gl::OffscreenContext> ctx;
      try {
        ctx = std::make_unique<gl::OffscreenContext>();  // inside: a missing renderer must not hang the sheet
        scene::FrameOptions tile = fo;
        tile.width = 640;
        tile.height = 360;
        gl::write_contact_sheet(*ctx, geometry, frames.key_poses, tile,
                                (root / frames.animation.contact_sheet).string(), report::FramePlan::kSheetColumns);
        sheet_written.set_value();
      } catch (...) {
        sheet_written.set_exception(std::current_exception());
        throw;
      }
      gl::write_frames(*ctx, geometry, frames.poses, fo, (root / "frames").string());
      if (!ffmpeg.empty()) try {
          gl::write_video(ffmpeg, (root / "frames").string(), frames.poses.size(), frames.animation.fps,
                          (root / frames.animation.video).string());
        } catch (const gl::VideoTimedOut& e) {
          video_stopped = e.what();  // the report goes on with the frames alone
        }
    });

  report::Inputs in;
  in.config = &c;
  in.assessment = &assessment;
  in.main = &main.result;
  in.main_metrics = &main.metrics;
  in.series = &series.result;
  in.series_metrics = &series.metrics;
  in.variants = std::move(runs.variants);
  in.animation = frames.animation;
  const auto meta = run_meta(c, command);
  in.version = RECOIL_VERSION;
  in.date = today_utc();
  in.command = command;
  in.config_hash = meta["config_hash"];
  const report::ReportModel model = report::build_report(in);

  try {
    report::write_figure_pngs(model, root.string());
    files::write_atomic((root / "index.html").string(), report::render_html(model, RECOIL_VERSION));
    files::write_atomic((root / "summary.json").string(),
                        results::summary_json(c.params, main.result, main.metrics, meta, &assessment).dump(2) + "\n");
    files::write_atomic((root / "timeseries.csv").string(),
                        results::timeseries_csv(c.params, csv_samples(main.result, c.report.dt_out)));
    if (sheet_done.valid()) sheet_done.get();  // rethrows a render failure of the sheet
    stage("writing the PDF");
    report::write_pdf(model, root.string(), (root / "report.pdf").string());
  } catch (...) {
    if (frames_done.valid()) frames_done.wait();
    throw;
  }
  if (frames_done.valid()) frames_done.get();  // rethrows a render failure of the frames
  if (!video_stopped.empty()) {
    // The page was written naming the MP4: again, with the frame player alone.
    std::fprintf(stderr, "recoil: warning: %s/%s/%s left out: %s; the report has the frames without the video\n",
                 out_dir.c_str(), c.name.c_str(), frames.animation.video.c_str(), video_stopped.c_str());
    in.animation.video.clear();
    files::write_atomic((root / "index.html").string(), report::render_html(report::build_report(in), RECOIL_VERSION));
  }
  dir.commit();
  return assessment;
}

}  // namespace recoil::app

namespace recoil::app {

void write_report_index(const std::string& out_dir) {
  std::vector<std::pair<std::string, nlohmann::json>> summaries;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(out_dir, ec)) {
    const fs::path summary = entry.path() / "summary.json";
    if (!entry.is_directory() || !fs::is_regular_file(summary)) continue;
    try {
      summaries.emplace_back(entry.path().filename().string(),
                             nlohmann::json::parse(files::read_all(summary.string(), "summary")));
    } catch (const std::exception&) {
      continue;  // not one of ours (or damaged): not listed
    }
  }
  if (ec) throw OutputError("cannot list '" + out_dir + "': " + ec.message());
  std::sort(summaries.begin(), summaries.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  files::write_atomic(out_dir + "/index.html",
                      report::render_html(report::build_index(summaries, RECOIL_VERSION), RECOIL_VERSION));
}

}  // namespace recoil::app
