// Frame planning of a report's animation: which poses the frames show (the slow-motion window
// of [report]), the key poses of the contact sheet (the first shot's events), and the
// Animation block that names the files. Pure: the frames are drawn by render/gl.
#pragma once
#include <vector>

#include "config/config.h"
#include "render/scene/scene.h"
#include "report/report_model.h"
#include "sim/simulator.h"

namespace recoil::report {

struct FramePlan {
  Animation animation;                     ///< frames/frame_NNNN.png, labels, contact sheet
  std::vector<scene::Pose> poses;          ///< one per frame
  std::vector<scene::Pose> key_poses;      ///< contact sheet: initial pose, events, last frame
  static constexpr int kSheetColumns = 3;  ///< contact sheet columns
};

/// The drawn geometry of a configuration: a locked-breech pistol (pistol.action = "short_recoil")
/// with its tilting barrel where the model puts it, a blowback pistol with its barrel fixed.
scene::Geometry frame_geometry(const model::Params& p);

/// The pose of a sample, labelled with `phase`; with `barrel` (the sample's barrel sample under
/// pistol.action = "short_recoil") also the barrel's travel, tilt and lock state.
scene::Pose pose_of(const model::Params& p, const sim::Sample& s, const std::string& phase,
                    const sim::BarrelSample* barrel = nullptr);

/// The HUD's name of a barrel sample's lock state: "locked, in battery", "locked" (coupled on the
/// locked travel), "unlocking" / "relocking" (coupled on the cam ramp, barrel moving rearward /
/// forward), "unlocked" (the slide running free of the barrel), "parked" (the barrel caught).
std::string lock_label(const model::Params& p, const sim::BarrelSample& b);

/// The sample nearest to t (samples lie on a uniform grid; t beyond the last sample, e.g. of
/// a run that failed, gives the last one).
const sim::Sample& sample_at(const sim::Result& r, double t);

/// The frames over [rs.t_start, rs.t_end] (clipped to the run and to the samples there are).
FramePlan plan_frames(const model::Params& p, const config::ReportSettings& rs, const sim::Result& r);

/// Poses of `r` at the given times (compare: baseline and variant at the same instants).
std::vector<scene::Pose> poses_at(const model::Params& p, const sim::Result& r, const std::vector<double>& times);

}  // namespace recoil::report
