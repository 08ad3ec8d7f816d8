// Animation frames and the contact sheet of key frames (PNG files), drawn with OffscreenContexts
// reused for every frame.
#pragma once
#include <string>
#include <vector>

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
