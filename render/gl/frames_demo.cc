// frames_demo DIR [WIDTHxHEIGHT] [MAGNIFY]: a synthetic P-64 firing cycle (slide to 28 mm in
// 4 ms and back in battery by 24 ms, muzzle climb up to 6 deg) drawn as 120 frames plus a
// contact sheet in DIR; prints the timings. Exit codes as the main program: 4 output failure.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "common/error.h"
#include "render/gl/demo_cycle.h"
#include "render/gl/frames.h"

namespace {

using recoil::scene::Pose;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::printf("usage: frames_demo DIR [WIDTHxHEIGHT] [MAGNIFY]\n");
    return 0;
  }
  if (argc < 2 || argv[1][0] == '-') {
    std::fprintf(stderr, "usage: frames_demo DIR [WIDTHxHEIGHT] [MAGNIFY]\n");
    return 2;
  }
  const std::string dir = argv[1];
  recoil::scene::FrameOptions options;
  if (argc > 2 && std::sscanf(argv[2], "%dx%d", &options.width, &options.height) != 2) {
    std::fprintf(stderr, "frames_demo: size must be WIDTHxHEIGHT, got '%s'\n", argv[2]);
    return 2;
  }
  if (argc > 3) options.magnify = std::atof(argv[3]);

  const recoil::scene::Geometry geometry = recoil::gl::demo::p64_geometry();
  const int frames = 120;
  const std::vector<Pose> poses = recoil::gl::demo::firing_cycle(frames);

  try {
    auto t0 = std::chrono::steady_clock::now();
    recoil::gl::OffscreenContext context;
    const double t_context = seconds_since(t0);

    t0 = std::chrono::steady_clock::now();
    const auto paths = recoil::gl::write_frames(context, geometry, poses, options, dir);
    const double t_frames = seconds_since(t0);

    std::vector<Pose> keys;
    for (const double t_key : {0.0, 1.25, 2.0, 5.0, 8.0, 12.0, 18.0, 26.0})
      keys.push_back(poses[static_cast<size_t>(std::lround(t_key / 30.0 * (frames - 1)))]);
    recoil::scene::FrameOptions tile = options;
    tile.width = 640;
    tile.height = 360;
    t0 = std::chrono::steady_clock::now();
    recoil::gl::write_contact_sheet(context, geometry, keys, tile, dir + "/contact_sheet.png", 4);
    const double t_sheet = seconds_since(t0);

    std::printf("renderer: %s, %d sample per pixel (analytic coverage)\n", context.renderer().c_str(),
                context.samples());
    std::printf("context: %.1f ms\n", t_context * 1e3);
    std::printf("%zu frames %dx%d: %.3f s, %.1f frames/s (%.1f ms per frame, first draw included)\n", paths.size(),
                options.width, options.height, t_frames, paths.size() / t_frames, t_frames / paths.size() * 1e3);
    std::printf("contact sheet (8 tiles 640x360): %.1f ms\n", t_sheet * 1e3);
  } catch (const recoil::OutputError& e) {
    std::fprintf(stderr, "frames_demo: %s\n", e.what());
    return 4;
  }
  return 0;
}
