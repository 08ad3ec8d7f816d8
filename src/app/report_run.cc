// `recoil report`: one configuration -> simulation runs -> frames and plots -> HTML and PDF,
// written aside and renamed into place (INTERFACE.md, "Outputs").
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <future>
#include <memory>

#include "app/pipeline.h"
#include "common/error.h"
#include "common/files.h"
#include "common/staged_dir.h"
#include "render/gl/frames.h"
#include "report/build.h"
#include "report/format.h"
#include "report/html.h"
#include "report/pdf.h"
#include "results/output.h"
#include "results/phases.h"

namespace recoil::app {
namespace {

namespace fs = std::filesystem;

scene::Pose pose_of(const model::Params& p, const sim::Sample& s, const std::string& phase) {
  const auto d = sim::derive(p, s.x);
  return {s.t, s.x[0], s.x[1], s.x[2], s.x[3], !s.free, phase, d.F_h, d.F_v, d.M_h};
}

// The sample nearest to t (samples lie on a uniform grid).
const sim::Sample& sample_at(const sim::Result& r, double t) {
  const double dt = r.samples.size() > 1 ? r.samples[1].t - r.samples[0].t : 1.0;
  const auto i = static_cast<size_t>(std::clamp(std::lround(t / dt), 0L, static_cast<long>(r.samples.size()) - 1));
  return r.samples[i];
}

struct Frames {
  report::Animation animation;
  std::vector<scene::Pose> poses, key_poses;
};

// Frame poses over the slow-motion window, and key poses at the cycle's events.
Frames plan_frames(const config::Config& c, const sim::Result& r) {
  const auto& rs = c.report;
  const auto& p = c.params;
  const double t_end_run = p.shots * p.interval;
  const auto spans = results::phases(r, t_end_run);
  const double t0 = std::min(rs.t_start, t_end_run), t1 = std::min(rs.t_end, t_end_run);
  Frames f;
  const int n = rs.frames;
  if (n <= 0) return f;  // report.frames = 0: no animation
  for (int i = 0; i < n; ++i) {
    const double t = n == 1 ? t0 : t0 + (t1 - t0) * i / (n - 1);
    const auto& s = sample_at(r, t);
    const std::string phase = results::phase_at(spans, s.t);
    f.poses.push_back(pose_of(p, s, results::phase_label(phase)));
    char name[32];
    std::snprintf(name, sizeof name, "frames/frame_%04d.png", i);
    f.animation.frames.push_back(name);
    f.animation.labels.push_back("t = " + report::format_display(s.t, units::Dim::Time, 4) + " ms" +
                                 (phase.empty() ? "" : ", " + results::phase_label(phase)));
  }
  // Key frames: the initial pose, then each event of the first shot inside the window.
  f.key_poses.push_back(f.poses.front());
  for (const char* type : {"bullet_exit", "backstop_contact", "max_slide_travel", "backstop_release", "front_zone",
                           "battery", "peak_climb"})
    for (const auto& e : r.events)
      if (e.shot == 0 && e.type == type && e.t >= t0 && e.t <= t1) {
        const auto& s = sample_at(r, e.t);
        f.key_poses.push_back(pose_of(p, s, results::phase_label(e.type)));
        break;
      }
  f.key_poses.push_back(f.poses.back());
  std::stable_sort(f.key_poses.begin() + 1, f.key_poses.end(),
                   [](const scene::Pose& a, const scene::Pose& b) { return a.t < b.t; });
  f.animation.contact_sheet = "plots/contact_sheet.png";
  const int columns = 3;
  const int rows = static_cast<int>((f.key_poses.size() + columns - 1) / columns);
  f.animation.sheet_aspect = (rows * 9.0) / (columns * 16.0);
  f.animation.fps = 24;
  f.animation.note = rs.magnify == 1.0 ? "Real scale, " + std::to_string(n) + " frames from " +
                                             report::format_display(t0, units::Dim::Time) + " to " +
                                             report::format_display(t1, units::Dim::Time) + " ms"
                                       : "Receiver motion magnified x" + report::format_number(rs.magnify, 3) +
                                             " (the slide travel s is not), " + std::to_string(n) + " frames";
  return f;
}

report::Variant run_variant(const config::Config& c, const std::string& group, const std::string& label, double P_max,
                            double k) {
  config::Config v = c;
  v.params.P_max = P_max;
  v.params.k = k;
  v.params.shots = c.study.shots;
  v.params.interval = c.study.interval;
  report::Variant out{group, label, P_max, k, std::nullopt, {}, ""};
  sim::Options o;
  o.dt_out = 1e-4;
  try {
    Run r = run(v, o);
    out.result = std::move(r.result);
    out.metrics = std::move(r.metrics);
  } catch (const SimulationError& e) {
    out.failure = e.what();
  }
  return out;
}

}  // namespace

void write_report(const config::Config& c, const std::string& out_dir, const std::string& command) {
  // The configuration as given, its shot series, and the study variants.
  sim::Options o;
  o.dt_out = c.report.dt_out;
  const Run main = run(c, o);
  config::Config series_cfg = c;
  series_cfg.params.shots = c.study.shots;
  series_cfg.params.interval = c.study.interval;
  sim::Options so;
  so.dt_out = 1e-4;
  const Run series = run(series_cfg, so);
  std::vector<report::Variant> variants;
  for (double f : c.study.P_max_scale)
    variants.push_back(
        run_variant(c, "breech force", "P_max x" + report::format_number(f, 3), c.params.P_max * f, c.params.k));
  for (double k : c.study.k_values)
    variants.push_back(
        run_variant(c, "recoil spring", "k = " + report::format_number(k, 4) + " N/m", c.params.P_max, k));

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw OutputError("cannot create '" + out_dir + "': " + ec.message());
  Frames frames_planned = plan_frames(c, main.result);
  files::StagedDirectory dir(out_dir + "/" + c.name);
  const fs::path root(dir.path(""));
  fs::create_directories(root / "plots", ec);
  if (!frames_planned.poses.empty()) fs::create_directories(root / "frames", ec);
  if (ec) throw OutputError("cannot create '" + (root / "plots").string() + "': " + ec.message());

  // Frames on a second thread (OSMesa) while the figures are drawn here (Cairo).
  Frames frames = std::move(frames_planned);
  const std::string ffmpeg = frames.poses.empty() ? "" : gl::find_ffmpeg();
  if (!ffmpeg.empty()) frames.animation.video = "animation.mp4";
  const scene::Geometry geometry{c.params.a, c.params.b, c.params.c, c.params.s_max, c.params.e_1, c.params.e_2};
  scene::FrameOptions fo;
  fo.width = c.report.width;
  fo.height = c.report.height;
  fo.magnify = c.report.magnify;
  // The contact sheet first: the PDF needs only it, so the PDF is composed while the frames
  // are still being drawn.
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
                                (root / frames.animation.contact_sheet).string(), 3);
        sheet_written.set_value();
      } catch (...) {
        sheet_written.set_exception(std::current_exception());
        throw;
      }
      gl::write_frames(*ctx, geometry, frames.poses, fo, (root / "frames").string());
      if (!ffmpeg.empty())
        gl::write_video(ffmpeg, (root / "frames").string(), frames.poses.size(), frames.animation.fps,
                        (root / frames.animation.video).string());
    });

  report::Inputs in;
  in.config = &c;
  in.main = &main.result;
  in.main_metrics = &main.metrics;
  in.series = &series.result;
  in.series_metrics = &series.metrics;
  in.variants = std::move(variants);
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
                        results::summary_json(c.params, main.result, main.metrics, meta).dump(2) + "\n");
    files::write_atomic((root / "timeseries.csv").string(), results::timeseries_csv(c.params, main.result));
    if (sheet_done.valid()) sheet_done.get();  // rethrows a render failure of the sheet
    report::write_pdf(model, root.string(), (root / "report.pdf").string());
  } catch (...) {
    if (frames_done.valid()) frames_done.wait();
    throw;
  }
  if (frames_done.valid()) frames_done.get();  // rethrows a render failure of the frames
  dir.commit();
}

}  // namespace recoil::app
