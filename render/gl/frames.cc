#include "render/gl/frames.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <filesystem>
#include <future>
#include <system_error>
#include <thread>

#include "common/error.h"
#include "render/image/image.h"

namespace recoil::gl {
namespace {

void make_directory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw OutputError("cannot create the frames directory '" + dir + "': " + ec.message());
}

std::string frame_name(const std::string& dir, size_t index, int digits) {
  std::string number = std::to_string(index);
  if (static_cast<int>(number.size()) < digits) number.insert(0, digits - number.size(), '0');
  return (std::filesystem::path(dir) / ("frame_" + number + ".png")).string();
}

// Frames are opaque flat drawings: 64-colour palette files (a quarter of the RGB size, no
// visible difference; tests/render) at a low zlib level.
constexpr image::PngOptions kFramePng{2, true, 64};

// Frames drawn at once (one OSMesa context each).
constexpr size_t kMaxFrameWorkers = 4;

// One pose drawn into `out`: the scene of poses[i] with poses[0..i) as its trace history.
void draw(OffscreenContext& context, const scene::Geometry& geometry, const std::vector<scene::Pose>& poses, size_t i,
          const scene::FrameOptions& options, std::vector<scene::Pose>& history, bool brief_hud, image::Image& out) {
  history.assign(poses.begin(), poses.begin() + static_cast<std::ptrdiff_t>(i));
  scene::Scene sc = scene::build_scene(geometry, poses[i], poses.front(), history, options);
  if (brief_hud && options.hud) sc.hud = scene::hud_lines(poses[i], options.magnify, /*brief=*/true);
  context.render(sc, options.width, options.height, out);
}

}  // namespace

std::vector<std::string> write_frames(OffscreenContext& context, const scene::Geometry& geometry,
                                      const std::vector<scene::Pose>& poses, const scene::FrameOptions& options,
                                      const std::string& dir) {
  make_directory(dir);
  int digits = 4;
  for (size_t n = poses.size(); n > 10000; n /= 10) ++digits;
  std::vector<std::string> paths;
  for (size_t i = 0; i < poses.size(); ++i) paths.push_back(frame_name(dir, i, digits));

  // Workers take the next frame, draw it and encode it: `context` on this thread, one context
  // of their own on the others (a GL context is current on one thread at a time).
  const size_t workers =
      std::min<size_t>({std::max(1u, std::thread::hardware_concurrency()), kMaxFrameWorkers, poses.size()});
  std::atomic<size_t> next{0};
  auto work = [&](OffscreenContext& ctx) {
    std::vector<scene::Pose> history;
    image::Image frame;
    try {
      for (size_t i; (i = next++) < poses.size();) {
        draw(ctx, geometry, poses, i, options, history, false, frame);
        image::write_png(frame, paths[i], kFramePng);
      }
    } catch (...) {
      next = poses.size();  // the others stop after their current frame
      throw;
    }
  };
  std::vector<std::future<void>> others;
  for (size_t w = 1; w < workers; ++w)
    others.push_back(std::async(std::launch::async, [&] {
      OffscreenContext own;
      work(own);
    }));
  std::exception_ptr error;
  try {
    work(context);
  } catch (...) {
    error = std::current_exception();
  }
  for (auto& f : others) try {
      f.get();
    } catch (...) {
      next = poses.size();
      if (!error) error = std::current_exception();
    }
  if (error) std::rethrow_exception(error);
  return paths;
}

std::vector<std::string> write_frames(const scene::Geometry& geometry, const std::vector<scene::Pose>& poses,
                                      const scene::FrameOptions& options, const std::string& dir) {
  OffscreenContext context;
  return write_frames(context, geometry, poses, options, dir);
}

void write_contact_sheet(OffscreenContext& context, const scene::Geometry& geometry,
                         const std::vector<scene::Pose>& key_poses, const scene::FrameOptions& tile,
                         const std::string& path, int columns) {
  if (key_poses.empty()) throw OutputError("contact sheet '" + path + "': no key poses given");
  if (columns < 1)
    throw OutputError("contact sheet '" + path + "': columns must be >= 1, got " + std::to_string(columns));
  const int n = static_cast<int>(key_poses.size());
  const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
  const long long sheet_w = static_cast<long long>(cols) * tile.width;
  const long long sheet_h = static_cast<long long>(rows) * tile.height;
  if (tile.width < 1 || tile.height < 1 || sheet_w * sheet_h > (1LL << 26))
    throw OutputError("contact sheet '" + path + "': impossible size " + std::to_string(sheet_w) + "x" +
                      std::to_string(sheet_h));

  // Tiles are copied into place; a 1 px grey frame separates them.
  image::Image sheet(static_cast<int>(sheet_w), static_cast<int>(sheet_h), 0xffffffff);
  std::vector<scene::Pose> history;
  image::Image img;
  for (int k = 0; k < n; ++k) {
    draw(context, geometry, key_poses, static_cast<size_t>(k), tile, history, true, img);
    const int x0 = (k % cols) * tile.width, y0 = (k / cols) * tile.height;
    for (int y = 0; y < tile.height; ++y) {
      uint8_t* row = sheet.at(x0, y0 + y);
      std::copy_n(img.at(0, y), 4 * static_cast<size_t>(tile.width), row);
      const bool edge_row = y == 0 || y == tile.height - 1;
      for (int x = 0; x < tile.width; ++x)
        if (edge_row || x == 0 || x == tile.width - 1) std::fill_n(row + 4 * x, 3, static_cast<uint8_t>(150));
    }
  }
  image::write_png(sheet, path, kFramePng);
}

void write_contact_sheet(const scene::Geometry& geometry, const std::vector<scene::Pose>& key_poses,
                         const scene::FrameOptions& tile, const std::string& path, int columns) {
  OffscreenContext context;
  write_contact_sheet(context, geometry, key_poses, tile, path, columns);
}

}  // namespace recoil::gl
