// A synthetic P-64 firing cycle for frames_demo and bench/frames_bench.cc: the slide to 28 mm
// in 4 ms and back in battery by 24 ms, the muzzle climbing up to 6 deg, the phases named as
// the report names them. No simulation: the frames' cost depends on what they show, not on
// where the poses come from.
#pragma once
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "render/scene/scene.h"

namespace recoil::gl::demo {

/// The P-64's a, b, c, s_max, e_1, e_2.
inline scene::Geometry p64_geometry() { return {0.035, -0.015, 0.005, 0.030, 0.002, 0.002}; }

/// The pose at time t (s); the shot at 1 ms.
inline scene::Pose pose_at(double t) {
  constexpr double ms = 1e-3, deg = std::numbers::pi / 180.0;
  // Pulse shape (tau / tp) exp(1 - tau / tp): 0 at tau = 0, peak 1 at tau = tp.
  const auto pulse = [](double tau, double tp) { return tau <= 0.0 ? 0.0 : tau / tp * std::exp(1.0 - tau / tp); };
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

/// `frames` poses evenly over the first 30 ms.
inline std::vector<scene::Pose> firing_cycle(int frames) {
  std::vector<scene::Pose> poses;
  for (int i = 0; i < frames; ++i) poses.push_back(pose_at(frames > 1 ? 30e-3 * i / (frames - 1) : 0.0));
  return poses;
}

}  // namespace recoil::gl::demo
