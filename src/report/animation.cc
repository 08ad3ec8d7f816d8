#include "report/animation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "report/format.h"
#include "results/phases.h"

namespace recoil::report {

scene::Geometry frame_geometry(const model::Params& p) {
  scene::Geometry g{p.a, p.b, p.c, p.s_max, p.e_1, p.e_2};
  if (p.action == model::Action::ShortRecoil) g.tilting_barrel = scene::TiltingBarrel{p.barrel.d_b, p.barrel.l_p};
  return g;
}

std::string lock_label(const model::Params& p, const sim::BarrelSample& b) {
  switch (b.mode) {
    case model::Mode::Battery:
      return "locked, in battery";
    case model::Mode::Coupled:
      if (b.s_b <= p.barrel.d_free) return "locked";
      return b.ds_b >= 0.0 ? "unlocking" : "relocking";
    case model::Mode::Unlocked:
      return "unlocked";
    case model::Mode::Parked:
      return "parked";
  }
  return "";
}

scene::Pose pose_of(const model::Params& p, const sim::Sample& s, const std::string& phase,
                    const sim::BarrelSample* barrel) {
  const auto d = sim::derive(p, s.x);
  scene::Pose pose{s.t, s.x[0], s.x[1], s.x[2], s.x[3], !s.free, phase, d.F_h, d.F_v, d.M_h};
  if (barrel)
    pose.barrel = scene::BarrelPose{barrel->s_b, model::cam(p.barrel, barrel->s_b).th, lock_label(p, *barrel)};
  return pose;
}

namespace {

size_t sample_index(const sim::Result& r, double t) {
  const double dt = r.samples.size() > 1 ? r.samples[1].t - r.samples[0].t : 1.0;
  return static_cast<size_t>(std::clamp(std::lround(t / dt), 0L, static_cast<long>(r.samples.size()) - 1));
}

// The pose of the sample nearest to t, with its barrel sample when the run has them.
scene::Pose pose_near(const model::Params& p, const sim::Result& r, double t, const std::string& phase) {
  const size_t i = sample_index(r, t);
  const bool barrel = r.barrel.size() == r.samples.size();
  return pose_of(p, r.samples[i], phase, barrel ? &r.barrel[i] : nullptr);
}

// The label of the phase at t ("" before the first shot).
std::string phase_label_at(const std::vector<results::PhaseSpan>& spans, double t) {
  const auto phase = results::phase_of(spans, t);
  return phase ? results::phase_label(*phase) : "";
}

}  // namespace

const sim::Sample& sample_at(const sim::Result& r, double t) { return r.samples[sample_index(r, t)]; }

FramePlan plan_frames(const model::Params& p, const config::ReportSettings& rs, const sim::Result& r) {
  const std::string ms(units::display(units::Dim::Time).symbol);
  const double t_end_run = std::min(p.shots * p.interval, r.samples.empty() ? 0.0 : r.samples.back().t);
  const auto spans = results::phases(r, t_end_run);
  const double t0 = std::min(rs.t_start, t_end_run), t1 = std::min(rs.t_end, t_end_run);
  FramePlan f;
  const int n = rs.frames;
  if (n <= 0) return f;  // report.frames = 0: no animation section
  for (int i = 0; i < n; ++i) {
    const double t = n == 1 ? t0 : t0 + (t1 - t0) * i / (n - 1);
    const auto& s = sample_at(r, t);
    const std::string phase = phase_label_at(spans, s.t);
    f.poses.push_back(pose_near(p, r, t, phase));
    char name[32];
    std::snprintf(name, sizeof name, "frames/frame_%04d.png", i);
    f.animation.frames.push_back(name);
    f.animation.labels.push_back("t = " + format_display(s.t, units::Dim::Time, 4) + " " + ms +
                                 (phase.empty() ? "" : ", " + phase));
  }
  // Key frames: the initial pose, then each event of the first shot inside the window (a
  // locked breech's barrel events too: the lugs letting go, the barrel at its stop with the breech
  // end down, the pickup and the relock; the parting is at the unlock or on the ramp between them).
  f.key_poses.push_back(f.poses.front());
  using model::EventType;
  for (const auto type :
       {EventType::bullet_exit, EventType::barrel_unlock, EventType::barrel_stop, EventType::backstop_contact,
        EventType::max_slide_travel, EventType::backstop_release, EventType::pickup, EventType::relock,
        EventType::front_zone, EventType::battery, EventType::peak_climb})
    for (const auto& e : r.events)
      if (e.shot == 0 && e.type == type && e.t >= t0 && e.t <= t1) {
        f.key_poses.push_back(pose_near(p, r, e.t, results::event_label(e.type)));
        break;
      }
  f.key_poses.push_back(f.poses.back());
  std::stable_sort(f.key_poses.begin() + 1, f.key_poses.end(),
                   [](const scene::Pose& a, const scene::Pose& b) { return a.t < b.t; });
  f.animation.contact_sheet = "plots/contact_sheet.png";
  const int columns = FramePlan::kSheetColumns;
  const int rows = static_cast<int>((f.key_poses.size() + columns - 1) / columns);
  f.animation.sheet_aspect = (rows * 9.0) / (columns * 16.0);
  f.animation.fps = 24;
  f.animation.note = rs.magnify == 1.0
                         ? "Real scale, " + std::to_string(n) + " frames from " + format_display(t0, units::Dim::Time) +
                               " to " + format_display(t1, units::Dim::Time) + " " + ms
                         : "Receiver motion magnified x" + format_number(rs.magnify, 3) +
                               " (the slide travel s is not), " + std::to_string(n) + " frames";
  return f;
}

std::vector<scene::Pose> poses_at(const model::Params& p, const sim::Result& r, const std::vector<double>& times) {
  const auto spans = results::phases(r, r.samples.empty() ? 0.0 : r.samples.back().t);
  std::vector<scene::Pose> out;
  for (double t : times) out.push_back(pose_near(p, r, t, phase_label_at(spans, sample_at(r, t).t)));
  return out;
}

}  // namespace recoil::report
