// Animation frames and the contact sheet of key frames (PNG files), drawn with OffscreenContexts
// reused for every frame.
#pragma once
#include <string>
#include <vector>

#include "common/error.h"
#include "render/gl/offscreen_context.h"
#include "render/scene/scene.h"

namespace recoil::gl {

/// Writes one PNG per pose, `dir`/frame_0000.png, frame_0001.png, ... (zero-padded to 4
/// digits, more if there are more than 10000 poses), at options.width x options.height, as
/// 64-colour palette PNGs. Frames are drawn in parallel: `context` on the calling thread and
/// one context of their own on each further core (up to 4 in all).
/// poses.front() is the initial pose (ghost, magnification reference); each frame's muzzle
/// trace runs through the poses before it. Creates `dir` if needed.
/// Returns the paths written, in order. Throws recoil::OutputError.
std::vector<std::string> write_frames(OffscreenContext& context, const scene::Geometry& geometry,
                                      const std::vector<scene::Pose>& poses, const scene::FrameOptions& options,
                                      const std::string& dir);

/// The ffmpeg program on $PATH, or "" when there is none (the MP4 is then left out).
std::string find_ffmpeg();

/// Encodes frames `dir`/frame_0000.png ... (as write_frames names them, `count` of them) into an
/// H.264 MP4 at `fps` (yuv420p, even size, fast start: plays in every browser). `ffmpeg` is the
/// program (find_ffmpeg()). Throws recoil::OutputError with ffmpeg's last message on a failure,
/// and VideoTimedOut when ffmpeg has not finished within video_timeout_s(count) (it is then
/// killed with its process group and no MP4 is left).
void write_video(const std::string& ffmpeg, const std::string& dir, size_t count, double fps, const std::string& path);

/// ffmpeg did not finish in time (a hung or stopped ffmpeg must not hang the report).
struct VideoTimedOut : OutputError {
  using OutputError::OutputError;
};

/// How long write_video waits for ffmpeg: 60 s + 1 s per frame (about 100 times what it needs),
/// or the seconds in $RECOIL_FFMPEG_TIMEOUT when that is a number > 0 (docs/report.md).
double video_timeout_s(size_t count);

/// Same with a context of its own.
std::vector<std::string> write_frames(const scene::Geometry& geometry, const std::vector<scene::Pose>& poses,
                                      const scene::FrameOptions& options, const std::string& dir);

/// Writes one PNG of the key poses in a grid of `columns` (rows as needed), each tile
/// tile.width x tile.height labelled with its time and phase; the image is
/// (columns * tile.width) x (rows * tile.height). key_poses.front() is the initial pose; a
/// tile's muzzle trace runs through the key poses before it. Throws recoil::OutputError.
void write_contact_sheet(OffscreenContext& context, const scene::Geometry& geometry,
                         const std::vector<scene::Pose>& key_poses, const scene::FrameOptions& tile,
                         const std::string& path, int columns);

/// Same with a context of its own.
void write_contact_sheet(const scene::Geometry& geometry, const std::vector<scene::Pose>& key_poses,
                         const scene::FrameOptions& tile, const std::string& path, int columns);

}  // namespace recoil::gl
