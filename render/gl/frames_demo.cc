// frames_demo DIR [WIDTHxHEIGHT] [MAGNIFY]: a synthetic P-64 firing cycle (slide to 28 mm in
// 4 ms and back in battery by 24 ms, muzzle climb up to 6 deg) drawn as 120 frames plus a
// contact sheet in DIR; prints the timings. Exit codes as the main program: 4 output failure.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>
#include <vector>

#include "common/error.h"
#include "render/gl/frames.h"

namespace {

using recoil::scene::Pose;
constexpr double ms = 1e-3, deg = std::numbers::pi / 180.0;

// Pulse shape (tau / tp) exp(1 - tau / tp): 0 at tau = 0, peak 1 at tau = tp.
double pulse(double tau, double tp) { return tau <= 0.0 ? 0.0 : tau / tp * std::exp(1.0 - tau / tp); }

Pose synthetic_pose(double t) {
  const double t_shot = 1.0 * ms, tau = t - t_shot, s_peak = 0.028;
  const double phi0 = -0.00177, y0 = -0.0013;  // static equilibrium of the P-64 in the hand
  double s = 0.0;
  if (tau > 0.0 && tau < 4 * ms)
    s = s_peak * (1.0 - std::pow(1.0 - tau / (4 * ms), 2));
  else if (tau >= 4 * ms && tau < 24 * ms)
    s = s_peak * 0.5 * (1.0 + std::cos(std::numbers::pi * (tau - 4 * ms) / (20 * ms)));
  const double x_r = 0.004 * pulse(tau, 3 * ms);
  const double dx_r = (0.004 * pulse(tau + 1e-6, 3 * ms) - x_r) / 1e-6;
  std::string phase = "before shot";
  if (tau >= 0.0) phase = tau < 0.375 * ms ? "breech pressure" : tau < 4 * ms ? "recoil" : "counter-recoil";
  if (tau >= 3.6 * ms && tau < 4.4 * ms) phase = "backstop";
  if (tau >= 24 * ms) phase = "in battery";
  const bool locked = tau < 0.0 || tau >= 24 * ms;
  return {t,     phi0 + 6.0 * deg * pulse(tau, 8 * ms),
          x_r,   y0 + 0.001 * pulse(tau, 6 * ms),
          s,     locked,
          phase, 1000.0 * x_r + 200.0 * dx_r,
          0.0,   0.0};
}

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

  const recoil::scene::Geometry geometry{0.035, -0.015, 0.005, 0.030, 0.002, 0.002};
  std::vector<Pose> poses;
  const int frames = 120;
  for (int i = 0; i < frames; ++i) poses.push_back(synthetic_pose(30 * ms * i / (frames - 1)));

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

    std::printf("renderer: %s, %d samples per pixel\n", context.renderer().c_str(), context.samples());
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
