// Shared fixtures of the render tests: the P-64 geometry and poses, and the locked-breech
// geometry of reports/g17-class.toml with its barrel poses.
#pragma once
#include <string>
#include <utility>

#include "render/scene/scene.h"

namespace recoil::test {

inline scene::Geometry p64_geometry() { return {0.035, -0.015, 0.005, 0.030, 0.002, 0.002}; }

inline scene::Pose pose(double phi, double x_r, double y_r, double s, double t = 0.0) {
  return {t, phi, x_r, y_r, s, s == 0.0, "free", 0.0, 0.0, 0.0};
}

/// reports/g17-class.toml: a, b, c, s_max, e_1, e_2 and the [barrel] d_b, l_p.
inline scene::Geometry g17_geometry() {
  scene::Geometry g{0.057, -0.048, 0.004, 0.033, 0.002, 0.002};
  g.tilting_barrel = scene::TiltingBarrel{-0.037, 0.066};
  return g;
}

/// A locked-breech pose: the receiver and slide as pose(), the barrel at s_b with tilt theta.
inline scene::Pose barrel_pose(double phi, double x_r, double y_r, double s, double s_b, double theta,
                               std::string lock = "unlocked") {
  scene::Pose p = pose(phi, x_r, y_r, s);
  p.barrel = scene::BarrelPose{s_b, theta, std::move(lock)};
  return p;
}

/// Options with nothing but the pistol and the hand (no ghost, trace or HUD).
inline scene::FrameOptions plain(int width = 1280, int height = 720) {
  scene::FrameOptions o;
  o.width = width;
  o.height = height;
  o.ghost = o.trace = o.hud = false;
  return o;
}

}  // namespace recoil::test
